//! Per-frame errors of the twist pipeline, noisy and noiseless, over profiles, amplitudes and coning,
//! to see what limits accuracy. `TAPE=0.02` renders 2 cm edge tape; `NOTAPE=1` forces none.
//! Run: `cargo run --release --example measure_errors`
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::Prior;
use heliotwist::render::{Frame, Renderer};
use heliotwist::scenario::Scenario;

fn main() {
    let mut s = Scenario::default();
    if let Some(w) = std::env::var("TAPE").ok().and_then(|v| v.parse().ok()) {
        s.render.edge_tape_width_m = w;
    }
    let m = s.measurer().expect("scenario");
    let cam = m.camera.clone();
    let mut renderer = Renderer::new();
    let mut frame = Frame::new(2048, 1536);
    for noise in [false, true] {
        let mut scene = s.scene(1023, noise);
        if std::env::var("NOTAPE").is_ok() {
            scene.edge_tape_width_m = 0.0;
        }
        for profile in [
            TwistProfile::Collective,
            TwistProfile::Cyclic,
            TwistProfile::Uniform,
        ] {
            for amp in [-45.0, -20.0, 0.0, 5.0, 20.0, 45.0] {
                for p in [0.0, 9.23e-7, 5e-6] {
                    let blade = DeformedBlade::from_profile(
                        &s.blade_geometry().with_solar_pressure(p),
                        profile,
                        f64::to_radians(amp),
                    );
                    renderer.render_into(&cam, &blade, &scene, s.station_m(), 7, &mut frame);
                    let truth = blade.twist_at(s.station_m());
                    let est = m.measure(&frame, Some(Prior::new(truth, p)));
                    match est {
                        Ok(m) => println!(
                            "noise {noise} {profile:?} amp {amp:>5} p {p:.1e}: err {:.4} deg, resid {:.3} px, pts {}, p_fit {:.3e}",
                            (m.differential_twist_rad - truth).to_degrees(),
                            m.quality.fit_residual_px,
                            m.quality.edge_points,
                            m.solar_pressure_pa
                        ),
                        Err(r) => println!(
                            "noise {noise} {profile:?} amp {amp:>5} p {p:.1e}: invalid ({})",
                            r.reason
                        ),
                    }
                }
            }
        }
    }
}
