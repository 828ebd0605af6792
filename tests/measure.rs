//! The measurement pipeline on rendered frames with known truth: accuracy (a smaller sample than
//! `heliotwist resolution --measured`), response to 0.01 deg steps, and every invalid case.

use heliotwist::experiment::accuracy::{monte_carlo, PriorMode};
use heliotwist::geometry::TwistProfile;
use heliotwist::measure::{InvalidReason, Prior};
use heliotwist::render::{render_frame, Frame};
use heliotwist::scenario::Scenario;

/// Issue 5's targets on 24 frames (twist -45..45 deg, collective and cyclic, random coning, default
/// noise, no prior so every frame also exercises the search): RMS <= 0.02 deg, |bias| < 0.005 deg.
/// Measured on 200 frames (`cargo run --release --example measure_accuracy -- 200`): RMS 0.0062,
/// bias +0.0003 deg; the 24-frame mean has a standard error of 0.0013 deg.
#[test]
fn accuracy_targets_on_rendered_frames() {
    let r = monte_carlo(&Scenario::default(), 24, 500, PriorMode::None).expect("scenario");
    assert_eq!(r.valid, r.count, "all frames measurable");
    assert!(r.measured_rms_deg <= 0.02, "RMS {}", r.measured_rms_deg);
    assert!(
        r.measured_bias_deg.abs() < 0.005,
        "bias {}",
        r.measured_bias_deg
    );
}

fn frame_with(theta_deg: f64, seed: u64, noise: bool) -> (Frame, f64) {
    let s = Scenario::default();
    let cam = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(
        TwistProfile::Uniform,
        (theta_deg * 200.0 / s.station_m()).to_radians(),
    );
    let truth = blade.twist_at(s.station_m());
    (
        render_frame(&cam, &blade, &s.scene(1023, noise), s.station_m(), seed),
        truth,
    )
}

/// Steps of 0.01 deg (0.014 px at the edges) from 2.00 to 2.10 deg: the noiseless estimates rise
/// monotonically, each step reads 0.01 deg to within 0.004 deg (no pixel locking), and the absolute
/// error stays under 0.008 deg (measured: 0.004 deg, the edge-peak estimator's systematic part).
#[test]
fn monotone_unbiased_response_to_small_steps() {
    let m = Scenario::default().measurer().expect("measurer");
    let mut last = f64::NEG_INFINITY;
    for k in 0..=10 {
        let (frame, truth) = frame_with(2.0 + 0.01 * k as f64, 1, false);
        let prior = Prior::new(truth, 9.23e-7);
        let est = m
            .measure(&frame, Some(prior))
            .expect("valid")
            .differential_twist_rad
            .to_degrees();
        assert!(est > last, "not monotone at step {k}: {est} after {last}");
        if k > 0 {
            assert!(
                (est - last - 0.01).abs() < 0.004,
                "step {k}: {} deg",
                est - last
            );
        }
        assert!(
            (est - truth.to_degrees()).abs() < 0.008,
            "step {k}: {est} vs {}",
            truth.to_degrees()
        );
        last = est;
    }
}

fn reason_of(frame: &Frame) -> Option<InvalidReason> {
    let m = Scenario::default().measurer().expect("measurer");
    m.measure(frame, None).err().map(|r| r.reason)
}

#[test]
fn blank_saturated_wrong_size_and_bit_depth_are_invalid() {
    let blank = Frame::from_pixel(2048, 1536, image::Luma([20]));
    assert_eq!(reason_of(&blank), Some(InvalidReason::NoEdges));
    let saturated = Frame::from_pixel(2048, 1536, image::Luma([1023]));
    assert!(matches!(
        reason_of(&saturated),
        Some(InvalidReason::Saturated { .. }) | Some(InvalidReason::NoEdges)
    ));
    let small = Frame::from_pixel(640, 480, image::Luma([20]));
    assert!(matches!(
        reason_of(&small),
        Some(InvalidReason::WrongSize(heliotwist::measure::WrongSize {
            width: 640,
            ..
        }))
    ));
    let (mut frame, _) = frame_with(5.0, 2, true);
    for p in frame.pixels_mut() {
        p.0[0] = p.0[0].saturating_mul(64); // a 10-bit frame scaled to 16 bits
    }
    assert!(matches!(
        reason_of(&frame),
        Some(InvalidReason::WrongBitDepth { .. })
    ));
}

/// The blade out of view (the camera tilted away) and edges too weak (the membrane at 3 DN above
/// the sky in the noise) are invalid, never a confident number.
#[test]
fn out_of_view_and_weak_edges_are_invalid() {
    let mut s = Scenario::default();
    let blade = s.deformed_blade(TwistProfile::Uniform, 0.1);
    let mut cam = s.mounted_camera().expect("camera");
    cam.mount.tilt_rad = -0.2;
    let frame = render_frame(&cam, &blade, &s.scene(1023, true), s.station_m(), 3);
    assert!(reason_of(&frame).is_some(), "out of view must be invalid");
    s.render.membrane_dn_per_ms = 0.3;
    let cam = s.mounted_camera().expect("camera");
    let frame = render_frame(&cam, &blade, &s.scene(1023, true), s.station_m(), 4);
    assert!(reason_of(&frame).is_some(), "weak edges must be invalid");
}

#[test]
fn corrupt_and_colour_files_are_clear_errors() {
    let dir = tempfile::tempdir().expect("dir");
    let bad = dir.path().join("bad.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").expect("write");
    let e = heliotwist::measure::read_frame(&bad).expect_err("corrupt");
    assert!(e.to_string().contains("bad.png"));
    let rgb = dir.path().join("rgb.png");
    image::RgbImage::new(8, 8).save(&rgb).expect("save");
    let e = heliotwist::measure::read_frame(&rgb).expect_err("colour");
    assert!(e.to_string().contains("single-channel"));
}

/// Honest uncertainty (issue 13): the z-scores (estimate - truth) / sigma have unit variance
/// within 20 %, over 400 frames with a near-truth prior (twist -45..45 deg, collective and cyclic,
/// random coning, default noise) and over 200 frames of a 1 px PSF (where the edge points' errors
/// are most correlated: the textbook covariance was 2.4 times optimistic there). The sigma is
/// propagated from the sensor's noise model through the edge locator and the fit
/// (`measure::sigma`), so it holds the noise's share; what it leaves out is the deterministic
/// error (`cargo run --release --example error_budget`: 0.0004-0.0007 deg at the default PSF
/// against 0.0021 deg of noise, which adds 4-11 % to the variance). The sampling error of the
/// variance is sqrt(2 / n): 0.07 over 400 frames, 0.10 over 200. Measured: printed.
#[test]
fn reported_sigma_is_honest() {
    let mut wide = Scenario::default();
    wide.render.psf_sigma_px = 1.0;
    for (scenario, count) in [(Scenario::default(), 400), (wide, 200)] {
        let r = monte_carlo(&scenario, count, 1000, PriorMode::NearTruth).expect("scenario");
        assert_eq!(r.valid, count);
        eprintln!(
            "PSF {} px: z-score variance {:.3} (mean sigma {:.4} deg, RMS {:.4} deg)",
            scenario.render.psf_sigma_px, r.z_score_variance, r.mean_sigma_deg, r.measured_rms_deg
        );
        assert!(
            (0.8..=1.2).contains(&r.z_score_variance),
            "PSF {} px: z-score variance {} (mean sigma {} deg, RMS {} deg)",
            scenario.render.psf_sigma_px,
            r.z_score_variance,
            r.mean_sigma_deg,
            r.measured_rms_deg
        );
    }
}

/// The closed loop's measurer (`Scenario::loop_measurer`) differs in its sigma and in leaving the
/// locator's pixel-phase bias in: without the correction the full measurer gives the same twist to
/// the last bit; the loop's textbook sigma is 1.5-2.2 times the propagated one at this sharp default
/// edge (the locator's pixel-grid pattern counted as noise); the propagated one is within 25 % of
/// the 0.0021 deg noise part that `error_budget` measures over 1600 frames; and the correction
/// moves the twist by less than 0.002 deg at the sensing station, where the two edges' locking
/// mostly cancels (measured: printed).
#[test]
fn the_loops_measurer_differs_in_sigma_and_the_locking_correction() {
    let s = Scenario::default();
    let (full, loop_m) = (s.measurer().expect("m"), s.loop_measurer().expect("m"));
    let mut uncorrected = full.clone();
    uncorrected.config.correct_locking = false;
    for (theta, seed) in [(-10.0, 3), (2.0, 4), (12.0, 5)] {
        let (frame, _) = frame_with(theta, seed, true);
        let a = full.measure(&frame, None).expect("valid");
        let u = uncorrected.measure(&frame, None).expect("valid");
        let b = loop_m.measure(&frame, None).expect("valid");
        assert_eq!(u.differential_twist_rad, b.differential_twist_rad);
        let (pix, tb) = (a.sigma_rad.to_degrees(), b.sigma_rad.to_degrees());
        let moved = (a.differential_twist_rad - b.differential_twist_rad).to_degrees();
        eprintln!("{theta} deg: propagated {pix:.5}, textbook {tb:.5}, correction {moved:+.5} deg");
        assert!((1.5..=2.2).contains(&(tb / pix)), "{theta}: {pix} vs {tb}");
        assert!(
            (0.0021 / 1.25..=0.0021 * 1.25).contains(&pix),
            "{theta}: {pix}"
        );
        assert!(moved.abs() < 0.002, "{theta}: {moved}");
    }
}

/// The locking correction against the truth where the locator's pixel-phase bias matters: at
/// rung 10 (94.7 m), on noiseless cyclic profiles from -44 to 44 deg, it cuts the RMS error by at
/// least 30 % (measured over -45..45 deg in 1 deg steps: 0.0135 -> 0.0080 deg; docs/validation.md,
/// "Honest uncertainty"). A correction of the wrong sign, or one that did not follow the pixels,
/// would raise it.
#[test]
fn the_locking_correction_cuts_the_far_stations_error() {
    let mut s = Scenario::default();
    s.sensing.station_rung = 10;
    let on = s.measurer().expect("m");
    let mut off = on.clone();
    off.config.correct_locking = false;
    let cam = s.mounted_camera().expect("camera");
    let (mut before, mut after, mut n) = (0.0, 0.0, 0);
    for k in -11..=11 {
        let amp = (4.0 * k as f64).to_radians();
        let blade = s.deformed_blade(TwistProfile::Cyclic, amp);
        let truth = blade.twist_at(s.station_m());
        let frame = render_frame(&cam, &blade, &s.scene(1023, false), s.station_m(), 1);
        let (Ok(a), Ok(b)) = (off.measure(&frame, None), on.measure(&frame, None)) else {
            continue;
        };
        before += (a.differential_twist_rad - truth).powi(2);
        after += (b.differential_twist_rad - truth).powi(2);
        n += 1;
    }
    let rms = |v: f64| (v / n as f64).sqrt().to_degrees();
    eprintln!(
        "rung 10, {n} frames: RMS {:.5} -> {:.5} deg",
        rms(before),
        rms(after)
    );
    assert!(n >= 20, "{n} valid frames");
    assert!(
        rms(after) < 0.7 * rms(before),
        "{} -> {}",
        rms(before),
        rms(after)
    );
}

/// The whole span from one frame (issue 13): on a linear and a sine twist profile of 10 deg, every
/// rung of the dynamics model from 10 to 150 m is measured with an RMS error of at most 0.03 deg,
/// and the sensing rung reads exactly what the single-station measurement reads.
#[test]
fn all_stations_along_the_span() {
    let s = Scenario::default();
    let m = s.measurer().expect("measurer");
    let cam = s.mounted_camera().expect("camera");
    let stations = s.rung_stations();
    for (profile, seed) in [(TwistProfile::Uniform, 41), (TwistProfile::Cyclic, 42)] {
        let blade = s.deformed_blade(profile, 10f64.to_radians());
        let frame = render_frame(&cam, &blade, &s.scene(1023, true), s.station_m(), seed);
        let reports = m.measure_stations(&frame, &stations);
        let errors: Vec<f64> = reports
            .iter()
            .filter(|r| (10.0..=150.0).contains(&r.station_m))
            .map(|r| {
                r.differential_twist_deg
                    .unwrap_or_else(|| panic!("{profile:?} at {} m: {:?}", r.station_m, r.reason))
                    - blade.twist_at(r.station_m).to_degrees()
            })
            .collect();
        assert_eq!(errors.len(), 14);
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        let max = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        eprintln!("{profile:?}: RMS {rms:.4} deg, max {max:.4} deg over the 14 rungs");
        assert!(rms <= 0.03, "{profile:?}: RMS {rms} deg over {errors:?}");
        let single = m
            .measure(&frame, None)
            .expect("valid")
            .differential_twist_rad
            .to_degrees();
        let at_station = reports.iter().find(|r| r.rung == 6).expect("rung 6");
        assert_eq!(at_station.differential_twist_deg, Some(single));
    }
}

/// With `search_on_failure` off, a frame the default prior cannot find (a 60 deg collective: 27 deg
/// of twist at the station, the edges 10 px from where no twist puts them) is rejected at once
/// instead of searched; with it on (the default) it is measured.
#[test]
fn search_can_be_switched_off() {
    let s = Scenario::default();
    let cam = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(TwistProfile::Collective, 60f64.to_radians());
    let frame = render_frame(&cam, &blade, &s.scene(1023, true), s.station_m(), 8);
    let truth = blade.twist_at(s.station_m());
    let mut m = s.measurer().expect("measurer");
    let found = m.measure(&frame, None).expect("found by the search");
    assert!(found.quality.fallback_used);
    assert!((found.differential_twist_rad - truth).abs().to_degrees() < 0.05);
    m.config.search_on_failure = false;
    let r = m.measure(&frame, None).expect_err("no search");
    assert!(!r.quality.fallback_used);
}

/// Self-occlusion on rendered frames: collective profiles of 65 and 72 deg amplitude straddle the
/// closed-form limit (70 deg at the default station, `measure::occlusion`): the first is measured
/// within 0.05 deg, the second is rejected as self-occluded (not a number that is wrong). (At
/// 75 deg the whole-region search lands near 37 deg on the renderer's frame, which does not draw
/// the occlusion, and the frame is rejected for too few edge points: rejected, but for a reason
/// that says less.)
#[test]
fn self_occlusion_is_rejected_past_the_derived_limit() {
    let s = Scenario::default();
    let m = s.measurer().expect("measurer");
    let scene = s.scene(m.max_dn, true);
    for (amplitude, visible) in [(65f64, true), (72.0, false)] {
        let blade = s.deformed_blade(TwistProfile::Collective, amplitude.to_radians());
        let frame = render_frame(&m.camera, &blade, &scene, m.station_m, 4);
        match (m.measure(&frame, None), visible) {
            (Ok(x), true) => {
                let err = (x.differential_twist_rad - blade.twist_at(m.station_m)).to_degrees();
                assert!(err.abs() < 0.05, "{amplitude} deg: error {err}");
            }
            (Err(r), false) => assert!(
                matches!(r.reason, InvalidReason::SelfOccluded { ratio, .. } if ratio > 1.0),
                "{amplitude} deg: {}",
                r.reason
            ),
            (other, _) => panic!("{amplitude} deg: {other:?}"),
        }
    }
}

/// An edge scallop between the rungs that the measurer is not told (issue 13): rendered 3 mm
/// deep, the measurement is rejected with the scallop's own reason and a depth within 0.5 mm of
/// the rendered one (the regression's noise is ~0.13 mm, 1/z per mm); told, the same frames are
/// measured within 0.05 deg; and without a scallop the test statistic stays within 3.5, its
/// limit's 5 less a margin (it is close to a standard normal there: the largest |z| of 900 clean
/// frames is 3.3, docs/validation.md).
#[test]
fn an_untold_edge_scallop_is_rejected_with_its_depth() {
    let mut s = Scenario::default();
    s.render.edge_scallop_m = 3e-3;
    let told = s.measurer().expect("measurer");
    let mut untold = told.clone();
    untold.config.edge_scallop_m = 0.0;
    let clean = Scenario::default();
    let clean_measurer = clean.measurer().expect("measurer");
    for (k, amplitude) in [(0u64, 12f64), (1, -25.0), (2, 3.0)] {
        let blade = s.deformed_blade(
            if k % 2 == 0 {
                TwistProfile::Collective
            } else {
                TwistProfile::Cyclic
            },
            amplitude.to_radians(),
        );
        let truth = blade.twist_at(told.station_m);
        let frame = render_frame(
            &told.camera,
            &blade,
            &s.scene(told.max_dn, true),
            told.station_m,
            70 + k,
        );
        match untold.measure(&frame, None) {
            Err(r) => match r.reason {
                InvalidReason::UntoldScallop { depth_mm, .. } => assert!(
                    (depth_mm - 3.0).abs() < 0.5,
                    "{amplitude} deg: indicated depth {depth_mm} mm"
                ),
                other => panic!("{amplitude} deg: {other}"),
            },
            Ok(m) => panic!(
                "{amplitude} deg: untold scallop measured, z = {}",
                m.quality.scallop_z
            ),
        }
        let m = told.measure(&frame, None).expect("told: valid");
        let err = (m.differential_twist_rad - truth).to_degrees();
        assert!(err.abs() < 0.05, "{amplitude} deg, told: error {err}");
        let plain = render_frame(
            &clean_measurer.camera,
            &blade,
            &clean.scene(clean_measurer.max_dn, true),
            clean_measurer.station_m,
            70 + k,
        );
        let z = clean_measurer
            .measure(&plain, None)
            .expect("clean: valid")
            .quality
            .scallop_z;
        assert!(z.abs() < 3.5, "{amplitude} deg, no scallop: z = {z}");
    }
}

/// The scallop test without false alarms (issue 25): a blade coned by its tip mass's tension as
/// well as the membrane's (`[geometry] coning = "tip-mass"`, 0.58 and 1.74 m at the tip) is
/// never called scalloped by a measurer that assumes Eq. 4.1 (before the test took the
/// pattern's smooth part out and became one-sided, the 1.74 m frames were rejected as sagging by
/// "-0.4 mm", a bulge); told the shape, the measurement is valid within 0.01 deg (measured:
/// under 3e-4 deg). And edges that bulge between the rungs, which a tensioned edge cannot do,
/// are no scallop whatever the pattern's size.
#[test]
fn the_scallop_test_has_no_false_alarms() {
    for pressure in [3e-6, 9.08e-6] {
        let mut told = Scenario::default();
        told.geometry.solar_pressure_pa = pressure;
        told.geometry.coning = heliotwist::scenario::ConingShape::TipMass;
        let mut untold = told.clone();
        untold.geometry.coning = heliotwist::scenario::ConingShape::Membrane;
        let (mt, mu) = (
            told.measurer().expect("measurer"),
            untold.measurer().expect("measurer"),
        );
        for (k, amplitude) in [(0u64, -11f64), (1, 7.0), (2, 25.0)] {
            let blade = told.deformed_blade(TwistProfile::Cyclic, amplitude.to_radians());
            let truth = blade.twist_at(mt.station_m);
            let frame = render_frame(
                &mt.camera,
                &blade,
                &told.scene(mt.max_dn, true),
                mt.station_m,
                300 + k,
            );
            if let Err(r) = mu.measure(&frame, None) {
                assert!(
                    !matches!(r.reason, InvalidReason::UntoldScallop { .. }),
                    "{pressure} Pa, {amplitude} deg: {}",
                    r.reason
                );
            }
            let m = mt.measure(&frame, None).expect("told: valid");
            let err = (m.differential_twist_rad - truth).to_degrees();
            assert!(
                err.abs() < 0.01,
                "{pressure} Pa, {amplitude} deg: error {err}"
            );
        }
    }
    // A bulge of 3 mm: the pattern is strong (|z| far above 5) but points the wrong way.
    let s = Scenario::default();
    let m = s.measurer().expect("measurer");
    let mut scene = s.scene(m.max_dn, true);
    scene.edge_scallop_m = -3e-3;
    let blade = s.deformed_blade(TwistProfile::Collective, 0.2);
    let frame = render_frame(&m.camera, &blade, &scene, m.station_m, 9);
    match m.measure(&frame, None) {
        Ok(measured) => assert!(measured.quality.scallop_z.abs() > 5.0),
        Err(r) => assert!(
            !matches!(r.reason, InvalidReason::UntoldScallop { .. }),
            "a bulge: {}",
            r.reason
        ),
    }
}

/// The Cramer-Rao bound (`resolution --crlb`): no unbiased estimator reading the same pixels does
/// better, so the measurement's scatter over 40 noisy frames of a 5 deg collective (its RMS about
/// the truth) must be above it, and so must the sigma it reports; the bound with the nuisance
/// parameters is above the one with them known. Measured: bound 0.00139 deg over the 1477
/// pixels of the band the measurement reads, the twist alone 0.00079, the edge fit's RMS 0.0027
/// here, 0.0022 over 400 frames of -45..45 deg (docs/validation/measurement.md, "The resolution limit").
#[test]
fn the_measurement_does_not_beat_the_cramer_rao_bound() {
    use heliotwist::experiment::accuracy::twist_bound;
    let s = heliotwist::scenario::Scenario::default();
    let bound = twist_bound(&s, 5.0)
        .expect("scenario")
        .expect("edges in view");
    assert!(bound.sigma_rad > bound.sigma_known_shape_rad);
    assert!(bound.pixels > 1000, "{bound:?}");
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(
        heliotwist::geometry::TwistProfile::Collective,
        5f64.to_radians(),
    );
    let truth = blade.twist_at(s.station_m());
    let scene = s.scene(camera.model.max_dn(), true);
    let m = s.measurer().expect("measurer");
    let mut sq = 0.0;
    let mut sigma = 0.0;
    let n = 40;
    for seed in 0..n {
        let frame =
            heliotwist::render::render_frame(&camera, &blade, &scene, s.station_m(), 100 + seed);
        let t = m.measure(&frame, None).expect("valid");
        sq += (t.differential_twist_rad - truth).powi(2);
        sigma += t.sigma_rad / n as f64;
    }
    let rms = (sq / n as f64).sqrt();
    // 40 frames: the RMS's own scatter is 11 %; the 0.9 leaves room for it.
    assert!(
        rms > 0.9 * bound.sigma_rad,
        "RMS {rms} against the bound {}",
        bound.sigma_rad
    );
    assert!(
        sigma > bound.sigma_rad,
        "sigma {sigma} against the bound {}",
        bound.sigma_rad
    );
    eprintln!(
        "bound {:.5} deg, known shape {:.5}, RMS {:.5}, mean sigma {:.5}",
        bound.sigma_rad.to_degrees(),
        bound.sigma_known_shape_rad.to_degrees(),
        rms.to_degrees(),
        sigma.to_degrees()
    );
}

/// A glint or a bright body beside the station's edges (issue 25, item 5): a saturated disc of
/// 2 or 4 px radius, or a saturated streak 60 px long and 2 or 4 px wide along the edge, 3 to 12 px
/// outside either edge of a 5 deg frame. Every frame is either measured within 0.015 deg of the
/// truth (none taken for a scallop) or refused; before the opposite-polarity check, a streak 3 px
/// outside the leading edge was measured at -1.9 deg, valid. Measured: every disc and every streak
/// 8 px or more away is measured (errors 0.0001-0.014 deg); streaks 3-5 px away are refused
/// (too few edge points on that edge).
#[test]
fn a_glint_beside_an_edge_is_measured_or_refused_never_taken_for_the_edge() {
    let s = Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(TwistProfile::Collective, 5f64.to_radians());
    let scene = s.scene(camera.model.max_dn(), true);
    let truth = blade.twist_at(s.station_m());
    let near = camera.edge_pixels(&blade.edges_at(s.station_m()));
    let far = camera.edge_pixels(&blade.edges_at(s.station_m() + 3.0));
    let (near, far) = (near.both().expect("edges"), far.both().expect("edges"));
    let m = s.measurer().expect("measurer");
    let clean = render_frame(&camera, &blade, &scene, s.station_m(), 3);
    let (mut measured, mut refused) = (0, 0);
    for k in 0..2 {
        let dir = (far[k] - near[k]).normalize();
        // The outward normal: the side where the clean frame is dark.
        let mut normal = nalgebra::Vector2::new(-dir.y, dir.x);
        let probe = near[k] + normal * 4.0;
        if clean.get_pixel(probe.x as u32, probe.y as u32).0[0] > 100 {
            normal = -normal;
        }
        for off in [3.0, 5.0, 8.0, 12.0] {
            for width in [2.0f64, 4.0] {
                for streak in [false, true] {
                    let mut f = clean.clone();
                    if streak {
                        for t in -30..=30 {
                            for w in 0..width as i32 {
                                let p = near[k] + dir * t as f64 + normal * (off + w as f64);
                                f.put_pixel(
                                    p.x.round() as u32,
                                    p.y.round() as u32,
                                    image::Luma([1023]),
                                );
                            }
                        }
                    } else {
                        let c = near[k] + normal * (off + width);
                        for v in (c.y - 6.0) as u32..(c.y + 6.0) as u32 {
                            for u in (c.x - 6.0) as u32..(c.x + 6.0) as u32 {
                                if (nalgebra::Point2::new(u as f64, v as f64) - c).norm() <= width {
                                    f.put_pixel(u, v, image::Luma([1023]));
                                }
                            }
                        }
                    }
                    match m.measure(&f, None) {
                        Ok(t) => {
                            let e = (t.differential_twist_rad - truth).to_degrees();
                            assert!(
                                e.abs() < 0.015,
                                "edge {k}, {off} px, {width} px, streak {streak}: {e} deg"
                            );
                            measured += 1;
                        }
                        Err(r) => {
                            assert!(
                                streak,
                                "a disc {off} px from edge {k} refused: {:?}",
                                r.reason
                            );
                            assert!(
                                !matches!(r.reason, InvalidReason::UntoldScallop { .. }),
                                "a glint taken for a scallop: {}",
                                r.reason
                            );
                            refused += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(measured >= 20, "{measured} measured, {refused} refused");
}
