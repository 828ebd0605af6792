//! The NanoCam model, the root mount and the deformed blade against independent values: OpenCV's
//! `projectPoints`, round trips, the analytic projection Jacobian, and the thesis's ch. 4 figures.

use heliotwist::analysis::resolution::{resolution_report, station_resolution, visible_span_m};
use heliotwist::camera::{Distortion, MountedCamera};
use heliotwist::cv::project_points_px;
use heliotwist::geometry::{BladeGeometry, DeformedBlade, TwistProfile};
use heliotwist::scenario::Scenario;
use nalgebra::{Point2, Point3};

/// A small deterministic generator (64-bit LCG), so the "random" points are the same every run.
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn default_camera() -> MountedCamera {
    Scenario::default()
        .mounted_camera()
        .expect("default camera")
}

/// Our projection (mount pose + intrinsics + distortion) agrees with OpenCV's projectPoints to
/// 1e-6 px on 500 random blade-frame points in view, with zero and with non-zero distortion.
/// Both evaluate the same closed form in f64; the observed difference is ~1e-9 px.
#[test]
fn projection_matches_opencv_project_points() {
    let mut rng = Lcg(42);
    for distortion in [
        Distortion::default(),
        Distortion {
            k1: -0.15,
            k2: 0.04,
            p1: 8e-4,
            p2: -6e-4,
            k3: 0.01,
        },
    ] {
        let mut cam = default_camera();
        cam.model.distortion = distortion;
        let points: Vec<Point3<f64>> = (0..500)
            .map(|_| {
                Point3::new(
                    rng.uniform(-1.0, 1.0),
                    rng.uniform(8.0, 200.0),
                    rng.uniform(-0.6, 0.2),
                )
            })
            .filter(|p| cam.pixel_from_blade_unbounded(p).is_ok())
            .collect();
        assert!(points.len() > 400);
        let ours: Vec<Point2<f64>> = points
            .iter()
            .map(|p| cam.pixel_from_blade_unbounded(p).expect("in front"))
            .collect();
        let theirs = project_points_px(
            &points,
            &cam.mount.camera_from_blade(),
            &cam.model.k_matrix(),
            &cam.model.distortion.to_opencv(),
        )
        .expect("opencv");
        let worst = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "worst difference {worst} px");
    }
}

/// pixel -> ray in the blade frame -> a point along it -> pixel, to 1e-9 px.
#[test]
fn pixel_to_blade_ray_round_trip() {
    let cam = default_camera();
    for (u, v) in [(10.0, 10.0), (1023.5, 1300.0), (2040.0, 1530.0)] {
        let ray = cam.ray_in_blade(&Point2::new(u, v));
        for t in [5.0, 52.63, 180.0] {
            let point = ray.origin_in_blade + ray.direction_in_blade * t;
            let back = cam.pixel_from_blade(&point).expect("in view");
            assert!((back.x - u).abs() < 1e-9 && (back.y - v).abs() < 1e-9);
        }
    }
}

/// For small twist the station's leading-edge image motion is linear in twist with the slope of
/// the analytic Jacobian: dp/dtheta = -(c/2) n (Eq. 4.2 differentiated), pushed through
/// R_BN and the pinhole's d(u, v) = f (dX Z - X dZ, dY Z - Y dZ) / Z^2. Over +/-0.1 deg the
/// displacement per radian matches the slope to 2 theta relative (the neglected second order term).
#[test]
fn small_twist_response_is_linear_with_predicted_slope() {
    let s = Scenario::default();
    let cam = default_camera();
    let station = s.station_m();
    let one_element = BladeGeometry {
        elements: 1,
        ..s.blade_geometry()
    };
    let edge_px = |theta: f64| {
        let b = DeformedBlade::from_profile(
            &one_element,
            TwistProfile::Uniform,
            theta * 200.0 / station,
        );
        cam.pixel_from_blade(&b.edges_at(station).leading)
            .expect("in view")
    };
    // Analytic slope.
    let flat = DeformedBlade::from_profile(&one_element, TwistProfile::Uniform, 0.0);
    let p = cam.mount.point_in_camera(&flat.edges_at(station).leading);
    let slope_beta = s.coning().slope_rad(station);
    let normal = nalgebra::Vector3::new(0.0, slope_beta, 1.0).normalize();
    let dp = cam.mount.camera_from_blade_rotation() * (normal * -0.375);
    let du = cam.model.fx * (dp.x * p.z - p.x * dp.z) / (p.z * p.z);
    let dv = cam.model.fy * (dp.y * p.z - p.y * dp.z) / (p.z * p.z);
    let p0 = edge_px(0.0);
    for k in 1..=10 {
        let theta = (0.01 * k as f64).to_radians();
        for sign in [1.0, -1.0] {
            let d = edge_px(sign * theta) - p0;
            let rel_u = (d.x / (sign * theta) - du).abs() / du.hypot(dv);
            let rel_v = (d.y / (sign * theta) - dv).abs() / du.hypot(dv);
            assert!(
                rel_u < 2.0 * theta && rel_v < 2.0 * theta,
                "theta {theta}: {d} vs ({du}, {dv})"
            );
        }
    }
    // 0.01 deg moves the edge by about 0.014 px: the thesis's 1-px resolution is 0.71 deg.
    let one_hundredth = (edge_px(0.01f64.to_radians()) - p0).norm();
    assert!(
        (one_hundredth - 0.01 / 0.7107).abs() < 1e-4,
        "{one_hundredth}"
    );
}

/// Thesis ch. 4: 0.0051 deg per pixel; 4.6 mm per pixel and 0.71 deg twist resolution at 52 m;
/// each reproduced within 2 %. (Ours at the exact 52.63 m station: 0.005075 deg, 4.662 mm,
/// 0.712 deg; at 52.0 m: 4.606 mm.)
#[test]
fn thesis_resolution_figures_within_2_percent() {
    let s = Scenario::default();
    let cam = default_camera();
    let at_station = station_resolution(&cam, 0.75, s.coning(), s.station_m()).expect("in view");
    let within = |ours: f64, thesis: f64| ((ours / thesis) - 1.0).abs() < 0.02;
    assert!(
        within(at_station.pixel_angle_deg, 0.0051),
        "{}",
        at_station.pixel_angle_deg
    );
    assert!(
        within(at_station.displacement_per_pixel_mm, 4.6),
        "{}",
        at_station.displacement_per_pixel_mm
    );
    assert!(
        within(at_station.twist_resolution_deg, 0.71),
        "{}",
        at_station.twist_resolution_deg
    );
    assert!(within(at_station.twist_resolution_geometric_deg, 0.71));
    let at_52 = station_resolution(&cam, 0.75, s.coning(), 52.0).expect("in view");
    assert!(within(at_52.displacement_per_pixel_mm, 4.6));
    // The chord at 52.63 m: 0.75 m at 52.63 m range is 0.01425 rad = 160.9 px (small-angle closed form).
    assert!((at_station.chord_width_px - 0.75 / 52.63 * cam.model.fx).abs() < 0.5);
}

/// The default tilt puts the near edge of the view at about 8 m (thesis: "from eight meters away
/// from the root until the blade tip"), and the tip is in view.
#[test]
fn blade_in_view_from_about_8_m_to_the_tip() {
    let s = Scenario::default();
    let visible = visible_span_m(&default_camera(), 0.75, s.coning()).expect("visible");
    assert!(
        (visible.from_m - 8.0).abs() < 0.25,
        "visible from {}",
        visible.from_m
    );
    assert_eq!(visible.to_m, 200.0);
    let report =
        resolution_report(&default_camera(), 0.75, s.coning(), &[52.63, 100.0]).expect("ok");
    assert_eq!(report.stations.len(), 2);
    assert!((report.fov_horizontal_deg - 10.365).abs() < 0.01);
}
