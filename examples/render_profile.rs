//! Where a frame's time goes: the blade window (polygons, exact coverage, PSF) and the sky, with a
//! reused renderer as the closed loop uses it. Run: `cargo run --release --example render_profile`.
use std::time::Instant;

use heliotwist::geometry::TwistProfile;
use heliotwist::render::{Frame, Renderer};
use heliotwist::scenario::Scenario;

fn main() {
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(TwistProfile::Collective, 20f64.to_radians());
    let station = s.station_m();
    let n = 200;
    let mut renderer = Renderer::new();
    let mut frame = Frame::new(2048, 1536);
    let mut time = |label: &str,
                    scene: &heliotwist::render::Scene,
                    cam: &heliotwist::camera::MountedCamera| {
        renderer.render_into(cam, &blade, scene, station, 0, &mut frame);
        let t = Instant::now();
        for k in 0..n {
            renderer.render_into(cam, &blade, scene, station, k as u64, &mut frame);
        }
        println!(
            "{label}: {:.2} ms per frame",
            t.elapsed().as_secs_f64() * 1e3 / n as f64
        );
    };
    let noisy = s.scene(1023, true);
    time("full noisy frame", &noisy, &camera);
    let mut no_psf = noisy;
    no_psf.psf_sigma_px = 0.0;
    time("full noisy frame, no PSF", &no_psf, &camera);
    time("noiseless frame", &s.scene(1023, false), &camera);
    let mut away = camera.clone();
    away.mount.tilt_rad = -0.3; // the blade below the view: sky only
    time("sky only (blade out of view)", &noisy, &away);
}
