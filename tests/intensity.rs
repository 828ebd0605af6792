//! The intensity fit (`measure::intensity`, `[sensing] twist_estimator = "intensity-fit"`),
//! checked against what it did not compute itself: the Cramer-Rao bound's Fisher information
//! (`measure::crlb`, its own renders and nuisance set), the frames' truth, and frames made by
//! another pixel model (`render::filtered`).

use heliotwist::experiment::accuracy::twist_bound;
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::{IntensityFailure, IntensityOutcome, Measurer, TwistEstimator};
use heliotwist::render::filtered::{render_filtered, PixelFilter};
use heliotwist::render::render_frame;
use heliotwist::scenario::Scenario;

fn intensity_measurer(s: &Scenario) -> Measurer {
    let mut m = s.measurer().expect("default scenario");
    m.config.estimator = TwistEstimator::IntensityFit;
    // The frames are rendered through the scenario's own mount.
    m.config.mount_uncertainty = Default::default();
    m
}

fn blade(s: &Scenario, profile: TwistProfile, twist_deg: f64) -> DeformedBlade {
    s.deformed_blade(profile, twist_deg.to_radians())
}

/// 40 noisy frames of a 5 deg collective: the intensity fit's scatter about the truth is at the
/// bound (the goal of issue 25 item 6: within 1.3 times it), and the sigma it reports is the
/// bound's. Measured: bound 0.00139 deg, RMS 0.00136 (0.99 times) over 400 frames of -45..45
/// deg, mean sigma 0.00140 (`examples/intensity_fit.rs`). 40 frames: the RMS's own scatter is
/// 11 %, so 0.7 below (2.7 of it) and the goal's 1.3 above; the sigma is the information of the
/// same pixels with the photometric gain, offset and blur as nuisance besides the bound's five
/// parameters, so at or a little above the bound (1.0-1.15).
#[test]
fn the_intensity_fit_reaches_the_cramer_rao_bound() {
    let s = Scenario::default();
    let bound = twist_bound(&s, 5.0)
        .expect("scenario")
        .expect("edges in view")
        .sigma_rad;
    let m = intensity_measurer(&s);
    let b = blade(&s, TwistProfile::Collective, 5.0);
    let truth = b.twist_at(s.station_m());
    let scene = s.scene(m.max_dn, true);
    let n = 40;
    let (mut sq, mut sigma) = (0.0, 0.0);
    for seed in 0..n {
        let frame = render_frame(&m.camera, &b, &scene, s.station_m(), 300 + seed);
        let t = m.measure(&frame, None).expect("valid");
        assert!(
            matches!(t.intensity, Some(IntensityOutcome::Fitted(_))),
            "seed {seed}: {:?}",
            t.intensity
        );
        sq += (t.differential_twist_rad - truth).powi(2);
        sigma += t.sigma_rad / n as f64;
    }
    let rms = (sq / n as f64).sqrt();
    eprintln!(
        "bound {:.5} deg, RMS {:.5} ({:.2} x), mean sigma {:.5}",
        bound.to_degrees(),
        rms.to_degrees(),
        rms / bound,
        sigma.to_degrees()
    );
    assert!(
        rms < 1.3 * bound && rms > 0.7 * bound,
        "RMS {rms}, bound {bound}"
    );
    assert!(
        sigma >= bound && sigma < 1.15 * bound,
        "sigma {sigma}, bound {bound}"
    );
}

/// A noiseless frame (the signal rounded to whole DN) of a collective and a cyclic profile: the
/// fit lands on the truth within the rounding's share, 3 times its sigma (the bound at 1/12
/// DN^2 of variance per pixel instead of the read and shot noise's ~4-10: ~0.0002 deg).
/// Measured: 0.00003-0.00032 deg over eight frames of -30..20 deg.
#[test]
fn a_noiseless_frame_is_fitted_to_its_truth() {
    let s = Scenario::default();
    let m = intensity_measurer(&s);
    let scene = s.scene(m.max_dn, false);
    for (profile, twist) in [
        (TwistProfile::Collective, 10.0),
        (TwistProfile::Cyclic, -25.0),
    ] {
        let b = blade(&s, profile, twist);
        let frame = render_frame(&m.camera, &b, &scene, s.station_m(), 1);
        let t = m.measure(&frame, None).expect("valid");
        let Some(IntensityOutcome::Fitted(fit)) = t.intensity else {
            panic!("{profile:?}: {:?}", t.intensity)
        };
        let err = (t.differential_twist_rad - b.twist_at(s.station_m())).to_degrees();
        assert!(err.abs() < 6e-4, "{profile:?} {twist} deg: error {err} deg");
        // The pixel response and the photometry come back as the scene's, every band pixel used.
        assert!(fit.response_side_weight.abs() < 0.005, "{fit:?}");
        assert_eq!(fit.excluded_pixels, 0, "{fit:?}");
        assert!((fit.gain - 1.0).abs() < 1e-3, "{fit:?}");
    }
}

/// Frames made by a path tracer's box pixel filter over 4 x 4 sub-pixels (another pixel model
/// than the fit's exact-area one): the fit widens its sigma by the root of its reduced chi^2,
/// so the z-scores stay honest. Measured over 200 frames of +/-45 deg: RMS 0.00170 deg,
/// reduced chi^2 1.54, z^2 mean with the widened sigma ~1 (`examples/intensity_fit.rs 200 45 -1
/// box`). 24 frames: the z^2 mean's own scatter is ~30 %, so at most 2.
#[test]
fn frames_from_another_pixel_filter_keep_an_honest_sigma() {
    let s = Scenario::default();
    let m = intensity_measurer(&s);
    let scene = s.scene(m.max_dn, true);
    let geometry = s.blade_geometry();
    let n = 24;
    let mut z2 = 0.0;
    for k in 0..n {
        let b = heliotwist::experiment::accuracy::population_blade(&geometry, k, 30.0, 0.0);
        let frame = render_filtered(
            &m.camera,
            &b,
            &scene,
            s.station_m(),
            500 + k,
            PixelFilter::Box,
            4,
        )
        .expect("supersample 4 is allowed");
        let t = m.measure(&frame, None).expect("valid");
        let Some(IntensityOutcome::Fitted(fit)) = t.intensity else {
            panic!("frame {k}: {:?}", t.intensity)
        };
        assert!(fit.sigma_rad >= fit.information_sigma_rad);
        z2 += ((t.differential_twist_rad - b.twist_at(s.station_m())) / t.sigma_rad).powi(2)
            / n as f64;
    }
    eprintln!("z^2 mean {z2:.2}");
    assert!(z2 < 2.0 && z2 > 0.3, "z^2 mean {z2}");
}

/// An unlit bar in front of the leading edge, from the station 20 px tipward and 40 px either
/// side (the scene table's occluder): the edge fit leaves the points there out, and so does
/// the intensity fit (the pixels along the gap in its points); the twist stays within 0.01 deg.
/// Without leaving them out the scene table's occluder rows erred by 0.013-0.030 deg RMS (z 4),
/// against the edge fit's 0.003.
#[test]
fn an_occluded_stretch_of_edge_is_left_out() {
    let s = Scenario::default();
    let m = intensity_measurer(&s);
    let scene = s.scene(m.max_dn, true);
    let b = blade(&s, TwistProfile::Collective, 5.0);
    let mut frame = render_frame(&m.camera, &b, &scene, s.station_m(), 21);
    let station = s.station_m();
    let at = |r: f64| {
        m.camera
            .edge_pixels(&b.edges_at(r))
            .leading_edge_px
            .expect("in view")
    };
    let (le, further) = (at(station), at(station + 1.0));
    let tip = (further - le).normalize();
    let w = frame.width() as usize;
    let data: &mut [u16] = &mut frame;
    let mut covered = 0;
    for (i, px) in data.iter_mut().enumerate() {
        let d = nalgebra::Vector2::new((i % w) as f64 - le.x, (i / w) as f64 - le.y);
        let (along, across) = (d.dot(&tip), d.x * tip.y - d.y * tip.x);
        if (0.0..=20.0).contains(&along) && across.abs() < 40.0 {
            *px = scene.sensor.dark_offset_dn as u16;
            covered += 1;
        }
    }
    assert!(covered > 1000);
    let t = m.measure(&frame, None).expect("valid");
    let Some(IntensityOutcome::Fitted(fit)) = t.intensity else {
        panic!("{:?}", t.intensity)
    };
    let err = (t.differential_twist_rad - b.twist_at(station)).to_degrees();
    eprintln!(
        "occluded: error {err} deg, {} pixels left out",
        fit.excluded_pixels
    );
    assert!(fit.excluded_pixels > 50, "{fit:?}");
    assert!(err.abs() < 0.01, "{err}");
}

/// Asked for the intensity fit without the blade's appearance, the measurement is the edge
/// fit's, bit for bit, and says why.
#[test]
fn without_an_appearance_the_edge_fit_stands() {
    let s = Scenario::default();
    let mut m = intensity_measurer(&s);
    m.appearance = None;
    let mut edge = m.clone();
    edge.config.estimator = TwistEstimator::EdgeFit;
    let b = blade(&s, TwistProfile::Collective, 5.0);
    let frame = render_frame(&m.camera, &b, &s.scene(m.max_dn, true), s.station_m(), 9);
    let (asked, plain) = (
        m.measure(&frame, None).expect("valid"),
        edge.measure(&frame, None).expect("valid"),
    );
    assert_eq!(
        asked.intensity,
        Some(IntensityOutcome::Failed(IntensityFailure::NoAppearance))
    );
    assert_eq!(asked.differential_twist_rad, plain.differential_twist_rad);
    assert_eq!(asked.sigma_rad, plain.sigma_rad);
    assert_eq!(plain.intensity, None);
}

/// `[sensing] twist_estimator` takes the two words and names the key for any other.
#[test]
fn the_estimator_is_chosen_by_its_word() {
    let s = Scenario::from_toml_str("[sensing]\ntwist_estimator = \"intensity-fit\"\n")
        .expect("a valid word");
    assert_eq!(s.sensing.twist_estimator, TwistEstimator::IntensityFit);
    assert_eq!(
        s.measurer().expect("measurer").config.estimator,
        TwistEstimator::IntensityFit
    );
    // The closed loop's measurer keeps the edge fit (it renders only the edge fit's windows).
    assert_eq!(
        s.loop_measurer().expect("measurer").config.estimator,
        TwistEstimator::EdgeFit
    );
    let e = Scenario::from_toml_str("[sensing]\ntwist_estimator = \"pixels\"\n")
        .expect_err("not a word")
        .to_string();
    assert!(
        e.contains("twist_estimator") && e.contains("edge-fit") && e.contains("intensity-fit"),
        "{e}"
    );
}
