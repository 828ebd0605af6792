//! Per-frame errors of the twist pipeline, noisy and noiseless, over profiles, amplitudes and coning,
//! to see what limits accuracy. `TAPE=0.02` renders 2 cm edge tape; `NOTAPE=1` forces none.
//! Run: `cargo run --release --example measure_errors`
use heliotwist::geometry::{Coning, DeformedBlade, TwistProfile};
use heliotwist::measure::{Measurer, Prior};
use heliotwist::render::{Frame, Renderer};
use heliotwist::scenario::Scenario;

fn main() {
    let mut s = Scenario::default();
    if let Some(w) = std::env::var("TAPE").ok().and_then(|v| v.parse().ok()) {
        s.render.edge_tape_width_m = w;
    }
    let m = Measurer::from_scenario(&s).expect("scenario");
    let cam = s.mounted_camera().expect("camera");
    let mut renderer = Renderer::new();
    let mut frame = Frame::new(2048, 1536);
    for noise in [false, true] {
        let mut scene = s.scene(10, noise);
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
                    let coning = Coning {
                        solar_pressure_pa: p,
                        ..s.coning()
                    };
                    let blade = DeformedBlade::from_profile(
                        51,
                        0.75,
                        coning,
                        profile,
                        f64::to_radians(amp),
                    );
                    renderer.render_into(&cam, &blade, &scene, s.station_m(), 7, &mut frame);
                    let truth = blade.twist_at(s.station_m());
                    let est = m.measure(
                        &frame,
                        Some(Prior {
                            differential_twist_rad: truth,
                            solar_pressure_pa: p,
                        }),
                    );
                    let e = est.differential_twist_rad.map(|v| (v - truth).to_degrees());
                    println!(
                        "noise {noise} {profile:?} amp {amp:>5} p {p:.1e}: err {:?} deg, resid {:.3} px, pts {}, p_fit {:?}",
                        e.map(|x| (x * 1e4).round() / 1e4),
                        est.quality.fit_residual_px,
                        est.quality.edge_points,
                        est.solar_pressure_pa
                    );
                }
            }
        }
    }
}
