//! The measurement's model share (issue 25, item 4): `systematic_sigma_deg` and
//! `total_sigma_deg`, checked on frames the measurement's model did not make: a camera yawed,
//! rolled or with its principal point off, and frames reconstructed by a path tracer's pixel
//! filters (`render::filtered`).

use heliotwist::camera::MountedCamera;
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::Measurer;
use heliotwist::render::filtered::{render_filtered, PixelFilter};
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

fn blade_of(s: &Scenario, twist_deg: f64) -> DeformedBlade {
    s.deformed_blade(TwistProfile::Collective, twist_deg.to_radians())
}

/// The twist error (deg) and the measurement of a frame rendered through `truth_camera`,
/// measured by `measurer` (the nominal camera).
fn measured(
    s: &Scenario,
    measurer: &Measurer,
    truth_camera: &MountedCamera,
    twist_deg: f64,
    noise: bool,
    seed: u64,
) -> (f64, heliotwist::measure::TwistMeasurement) {
    let blade = blade_of(s, twist_deg);
    let scene = s.scene(measurer.max_dn, noise);
    let frame = render_frame(truth_camera, &blade, &scene, s.station_m(), seed);
    let m = measurer.measure(&frame, None).expect("measured");
    let error = (m.differential_twist_rad - blade.twist_at(s.station_m())).to_degrees();
    (error, m)
}

/// The sensitivity each measurement reports (formed on its own points through the fit's
/// influence) against the error of rendered frames whose camera is off either way, measured with
/// the nominal camera (central differences: the whole render-and-measure chain, a second method).
/// Noiseless 10 deg frames; steps small enough to be linear (the budget's 0.002 deg of yaw is
/// 0.16 deg of twist) and large against the locator's pixel-phase jitter between the frames
/// (~2e-4 deg): within 1 % (measured: 0.09 %, 0.03 %, 0.10 %).
#[test]
fn the_mount_sensitivity_matches_rendered_differences() {
    let s = Scenario::default();
    let measurer = s.measurer().expect("measurer");
    let nominal = measurer.camera.clone();
    let (_, m) = measured(&s, &measurer, &nominal, 10.0, false, 1);
    let reported = m.systematic.mount;
    type Perturb = fn(&mut MountedCamera, f64);
    let cases: [(&str, Perturb, f64, f64); 3] = [
        (
            "yaw",
            |c, d| c.mount.yaw_rad += d,
            0.002f64.to_radians(),
            reported.per_yaw,
        ),
        (
            "roll",
            |c, d| c.mount.roll_rad += d,
            0.05f64.to_radians(),
            reported.per_roll,
        ),
        (
            "principal point x",
            |c, d| c.model.cx += d,
            0.4,
            reported.per_cx_px,
        ),
    ];
    for (name, perturb, step, per_unit) in cases {
        let error = |sign: f64| {
            let mut cam = nominal.clone();
            perturb(&mut cam, sign * step);
            measured(&s, &measurer, &cam, 10.0, false, 1).0.to_radians()
        };
        let rendered = (error(1.0) - error(-1.0)) / (2.0 * step);
        assert!(
            (per_unit - rendered).abs() <= 0.01 * rendered.abs(),
            "{name}: reported {per_unit:e} per unit, rendered frames {rendered:e}"
        );
    }
    // The yaw and the principal point are one error: fx px per rad of yaw.
    let fx = nominal.model.fx;
    assert!(
        (reported.per_yaw / fx + reported.per_cx_px).abs() < 0.01 * reported.per_cx_px.abs(),
        "yaw {:e} per rad over fx {fx} against {:e} per px",
        reported.per_yaw,
        reported.per_cx_px
    );
}

/// The frames: a principal point 1 px off and a mount yawed by 0.01 deg, measured with
/// the nominal camera (no calibration). With the default scenario's uncertainty (a lens
/// calibrated to 1 px, a mount aligned to 0.01 deg) the error is within 3 total sigmas; told
/// that the mount is known exactly, the total is the noise's alone and the same error is
/// hundreds of sigmas (so the check is not empty).
#[test]
fn a_shifted_or_yawed_camera_is_covered_by_the_total_sigma() {
    let s = Scenario::default();
    let measurer = s.measurer().expect("measurer");
    let mut exact = measurer.clone();
    exact.config.mount_uncertainty = Default::default();
    let nominal = measurer.camera.clone();
    let mut shifted = nominal.clone();
    shifted.model.cx += 1.0;
    let mut yawed = nominal.clone();
    yawed.mount.yaw_rad += 0.01f64.to_radians();
    for (name, camera) in [("shifted 1 px", &shifted), ("yawed 0.01 deg", &yawed)] {
        let (error, m) = measured(&s, &measurer, camera, 10.0, true, 3);
        let total = m.total_sigma_rad().to_degrees();
        assert!(error.abs() > 0.3, "{name}: the error {error} deg");
        assert!(
            error.abs() <= 3.0 * total,
            "{name}: error {error} deg, total sigma {total} deg"
        );
        let (error, m) = measured(&s, &exact, camera, 10.0, true, 3);
        assert!(
            error.abs() > 100.0 * m.total_sigma_rad().to_degrees(),
            "{name}, mount told exact: error {error} deg, total {} deg",
            m.total_sigma_rad().to_degrees()
        );
    }
}

/// The supersampled renderer against the renderer's own exact area coverage: with no PSF, a box
/// filter over 4 x 4 sub-pixels of exact coverage is the pixel's exact coverage (area adds up),
/// so the two noiseless frames agree to the rounding (1 DN) everywhere; a Mitchell frame does
/// not (its negative lobes ring at the edges), which shows the comparison can fail.
#[test]
fn a_box_filter_over_sub_pixels_is_the_exact_coverage() {
    let mut s = Scenario::default();
    s.render.psf_sigma_px = 0.0;
    let measurer = s.measurer().expect("measurer");
    let camera = &measurer.camera;
    let blade = blade_of(&s, 7.0);
    let scene = s.scene(measurer.max_dn, false);
    let ours = render_frame(camera, &blade, &scene, s.station_m(), 1);
    let max_diff = |f: PixelFilter| {
        let other =
            render_filtered(camera, &blade, &scene, s.station_m(), 1, f, 4).expect("rendered");
        ours.iter()
            .zip(other.iter())
            .map(|(a, b)| (i32::from(*a) - i32::from(*b)).abs())
            .max()
            .unwrap_or(0)
    };
    assert!(
        max_diff(PixelFilter::Box) <= 1,
        "box: {}",
        max_diff(PixelFilter::Box)
    );
    assert!(max_diff(PixelFilter::Mitchell) > 10);
}

/// The goal: over a population of frames made by the four pixel filters (collective and cyclic
/// twists up to +/-20 deg, the scenario's lens, noise), at the station and at every visible
/// rung, at least 99 % of |error| / total sigma within 3 (the mount known exactly, as the frames
/// are rendered through it: the mount's share is the test above). 6 frames per filter, some 330
/// stations; `cargo run --release --example sigma_off_renderer` runs the populations of
/// docs/validation.md.
#[test]
fn the_total_sigma_holds_on_frames_of_other_pixel_filters() {
    use heliotwist::experiment::accuracy::population_blade;
    let s = Scenario::default();
    let mut measurer = s.measurer().expect("measurer");
    measurer.config.mount_uncertainty = Default::default();
    let scene = s.scene(measurer.max_dn, true);
    let stations = s.rung_stations();
    let (mut within, mut all) = (0usize, 0usize);
    for filter in [
        PixelFilter::Box,
        PixelFilter::BlackmanHarris,
        PixelFilter::Mitchell,
        PixelFilter::Gaussian,
    ] {
        for k in 0..6 {
            let blade = population_blade(&s.blade_geometry(), k, 20.0, 0.0);
            let frame = render_filtered(
                &measurer.camera,
                &blade,
                &scene,
                s.station_m(),
                700 + k,
                filter,
                4,
            )
            .expect("rendered");
            for r in measurer.measure_stations(&frame, &stations) {
                let (Some(twist), Some(total)) = (r.differential_twist_deg, r.total_sigma_deg)
                else {
                    continue;
                };
                let error = twist - blade.twist_at(r.station_m).to_degrees();
                all += 1;
                within += usize::from(error.abs() <= 3.0 * total);
            }
        }
    }
    assert!(all > 250, "{all} stations measured");
    assert!(
        within as f64 >= 0.99 * all as f64,
        "{within} of {all} within 3 total sigmas"
    );
}
