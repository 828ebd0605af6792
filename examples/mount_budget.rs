//! The mount and lens error budget of docs/validation.md (issue 25, item 1): frames rendered
//! through a camera whose mount or lens is off by a small amount, measured with the nominal camera;
//! the twist error per unit of each. Central differences of noiseless frames (+/- the step), so the
//! table is the measurement's first-order sensitivity at the default scene and at a 10 deg
//! collective. Run: `cargo run --release --example mount_budget`.
use heliotwist::geometry::TwistProfile;
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

/// Measured minus true twist (deg) of a frame through `truth`'s camera (or `camera` when given),
/// measured with the nominal scenario.
fn error_deg(
    truth: &Scenario,
    camera: Option<heliotwist::camera::CameraModel>,
    twist_deg: f64,
) -> f64 {
    let nominal = Scenario::default();
    let mut mounted = truth.mounted_camera().expect("camera");
    if let Some(c) = camera {
        mounted.model = c;
    }
    let blade = truth.deformed_blade(TwistProfile::Collective, twist_deg.to_radians());
    let scene = truth.scene(mounted.model.max_dn(), false);
    let frame = render_frame(&mounted, &blade, &scene, truth.station_m(), 1);
    let m = nominal
        .measurer()
        .expect("measurer")
        .measure(&frame, None)
        .expect("valid");
    (m.differential_twist_rad - blade.twist_at(truth.station_m())).to_degrees()
}

fn main() {
    let s = Scenario::default();
    let cam = s.camera_model().expect("camera");
    println!("| error source | step | twist error per unit at 0 deg | at 10 deg collective |");
    println!("| --- | --- | --- | --- |");
    type Perturb = Box<dyn Fn(f64) -> (Scenario, Option<heliotwist::camera::CameraModel>)>;
    let rows: Vec<(&str, &str, f64, Perturb)> = vec![
        ("principal point x", "deg per px", 0.5, {
            let (s, cam) = (s.clone(), cam.clone());
            Box::new(move |d| {
                let mut c = cam.clone();
                c.cx += d;
                (s.clone(), Some(c))
            })
        }),
        ("principal point y", "deg per px", 0.5, {
            let (s, cam) = (s.clone(), cam.clone());
            Box::new(move |d| {
                let mut c = cam.clone();
                c.cy += d;
                (s.clone(), Some(c))
            })
        }),
        ("mount yaw", "deg per arcsec", 5.0, {
            let s = s.clone();
            Box::new(move |d| {
                let mut t = s.clone();
                t.camera.yaw_deg += d / 3600.0;
                (t, None)
            })
        }),
        ("mount tilt", "deg per arcsec", 5.0, {
            let s = s.clone();
            Box::new(move |d| {
                let mut t = s.clone();
                t.camera.tilt_deg += d / 3600.0;
                (t, None)
            })
        }),
        ("mount roll", "deg per arcsec", 30.0, {
            let s = s.clone();
            Box::new(move |d| {
                let mut t = s.clone();
                t.camera.roll_deg += d / 3600.0;
                (t, None)
            })
        }),
        ("lens k1", "deg per 0.01", 0.01, {
            let (s, cam) = (s.clone(), cam.clone());
            Box::new(move |d| {
                let mut c = cam.clone();
                c.distortion.k1 += d;
                (s.clone(), Some(c))
            })
        }),
        ("focal length", "deg per %", 0.1, {
            let (s, cam) = (s.clone(), cam.clone());
            Box::new(move |d| {
                let mut c = cam.clone();
                c.fx *= 1.0 + d / 100.0;
                c.fy *= 1.0 + d / 100.0;
                (s.clone(), Some(c))
            })
        }),
    ];
    for (name, unit, step, perturb) in rows {
        let per_unit = |twist: f64| {
            let (sp, cp) = perturb(step);
            let (sm, cm) = perturb(-step);
            (error_deg(&sp, cp, twist) - error_deg(&sm, cm, twist)) / (2.0 * step)
        };
        println!(
            "| {name} | +/- {step} | {:.5} {unit} | {:.5} {unit} |",
            per_unit(0.0),
            per_unit(10.0)
        );
    }
}
