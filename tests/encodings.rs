//! Frames as the camera delivers them (issue 25, item 3 in part): RAW10 packed and unpacked and
//! the on-board JPEG, written as `render` writes them and read as `measure` reads them.

use heliotwist::experiment::frame::{render_scenario_frame, RenderedFrame, TwistSource};
use heliotwist::geometry::TwistProfile;
use heliotwist::measure::{read_camera_frame, FrameReadError};
use heliotwist::render::truth::{write_encoded_frame, Encoded};
use heliotwist::scenario::Scenario;

fn rendered(s: &Scenario, amplitude_deg: f64, seed: u64) -> RenderedFrame {
    let source = TwistSource::Profile {
        profile: TwistProfile::Cyclic,
        amplitude_deg,
    };
    render_scenario_frame(s, &source, seed, true, "frame").expect("renders")
}

/// RAW10 packed, RAW10 in 16 bits and the PNG all read back as the rendered frame, bit for bit
/// (the packing itself is checked against the MIPI byte order in `render::encoding`).
#[test]
fn raw10_files_read_back_as_the_frame() {
    let s = Scenario::default();
    let m = s.measurer().expect("measurer");
    let (w, h) = (m.camera.model.width_px, m.camera.model.height_px);
    let r = rendered(&s, 12.0, 3);
    let dir = tempfile::tempdir().expect("temporary folder");
    for (name, encoded, bytes) in [
        ("f.raw10", Encoded::Raw10Packed, w as u64 * h as u64 * 5 / 4),
        ("f.raw", Encoded::Raw10Unpacked, w as u64 * h as u64 * 2),
        ("f.png", Encoded::Png, 0),
    ] {
        let path = dir.path().join(name);
        write_encoded_frame(
            &r.frame,
            &r.truth,
            &path,
            &dir.path().join("f.json"),
            &encoded,
        )
        .expect("writes");
        if bytes > 0 {
            assert_eq!(std::fs::metadata(&path).expect("written").len(), bytes);
        }
        let back = read_camera_frame(&path, w, h, m.max_dn).expect("reads");
        assert!(back == r.frame, "{name} differs");
    }
    // A raw file of another camera's size is an error naming the sizes, not a frame.
    let path = dir.path().join("f.raw10");
    let e = read_camera_frame(&path, w, h - 4, m.max_dn).expect_err("wrong size");
    assert!(matches!(e, FrameReadError::Encoding { .. }), "{e}");
    assert!(e.to_string().contains("2048 x 1532"), "{e}");
    let e = read_camera_frame(&dir.path().join("f.tiff"), w, h, m.max_dn).expect_err("extension");
    assert!(matches!(e, FrameReadError::Extension { .. }), "{e}");
}

/// The camera's 8-bit JPEG at quality 90 of the default scene: valid and within 0.02 deg of the
/// truth (the bar; `examples/encoding_table` over 100 frames: RMS 0.0048 deg, largest
/// 0.011).
#[test]
fn jpeg_frames_measure_within_two_hundredths_of_a_degree() {
    let s = Scenario::default();
    let m = s.measurer().expect("measurer");
    let (w, h) = (m.camera.model.width_px, m.camera.model.height_px);
    let dir = tempfile::tempdir().expect("temporary folder");
    for (k, amplitude) in [(0u64, -21f64), (1, 4.0), (2, 17.0)] {
        let r = rendered(&s, amplitude, 40 + k);
        let path = dir.path().join("f.jpg");
        let jpeg = Encoded::Jpeg {
            max_dn: m.max_dn,
            quality: 90,
        };
        write_encoded_frame(&r.frame, &r.truth, &path, &dir.path().join("f.json"), &jpeg)
            .expect("writes");
        let frame = read_camera_frame(&path, w, h, m.max_dn).expect("reads");
        let measured = m.measure(&frame, None).expect("valid");
        let err = (measured.differential_twist_rad - r.truth.station.true_differential_twist_rad)
            .to_degrees();
        assert!(err.abs() < 0.02, "{amplitude} deg: {err}");
    }
}

/// The RGGB mosaic (`[render] color_filter = "rggb"`, the default responses), made mono both ways:
/// valid and within 0.01 deg, three times the RMS `examples/encoding_table` measures over 100
/// frames (balanced 0.0033 deg, OpenCV's demosaic 0.0035; largest 0.0094 / 0.0083).
#[test]
fn rggb_mosaics_measure_balanced_and_demosaiced() {
    use heliotwist::measure::mosaic::{to_mono, MosaicMethod};
    use heliotwist::scenario::ColorFilterKind;
    let mut s = Scenario::default();
    s.render.color_filter = ColorFilterKind::Rggb;
    let m = s.measurer().expect("measurer");
    let scene = s.scene(m.max_dn, true);
    for (k, amplitude) in [(0u64, -14f64), (1, 9.0), (2, 26.0)] {
        let r = rendered(&s, amplitude, 70 + k);
        for method in [MosaicMethod::Balance, MosaicMethod::OpenCv] {
            let mono = to_mono(
                &r.frame,
                &scene.color_filter,
                scene.sensor.dark_offset_dn,
                m.max_dn,
                method,
            )
            .expect("converts");
            let measured = m.measure(&mono, None).expect("valid");
            let err = (measured.differential_twist_rad
                - r.truth.station.true_differential_twist_rad)
                .to_degrees();
            assert!(err.abs() < 0.01, "{method:?}, {amplitude} deg: {err}");
        }
    }
}

/// Dark and flat correction (`measure --dark --flat`): the default frame given a 2 % pixel response
/// non-uniformity and 2000 hot pixels (300-1000 DN of dark signal, some beside the station's edges),
/// its dark and flat frames made with the same pattern; corrected, it equals the clean frame within
/// the rounding (1 DN) and measures the same twist within 0.001 deg (the noise is the same draw).
#[test]
fn dark_and_flat_correction_gives_back_the_clean_frame() {
    use heliotwist::calibrate::flat::correct;
    use heliotwist::render::noise::counter_bits;
    let s = heliotwist::scenario::Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(
        heliotwist::geometry::TwistProfile::Collective,
        5f64.to_radians(),
    );
    let scene = s.scene(camera.model.max_dn(), true);
    let clean = heliotwist::render::render_frame(&camera, &blade, &scene, s.station_m(), 4);
    let dark_dn = scene.sensor.dark_offset_dn;
    let n = clean.as_raw().len();
    let uniform = |stream: u64, i: usize| {
        (counter_bits(9, stream, i as u64) >> 11) as f64 / (1u64 << 53) as f64
    };
    let gain: Vec<f64> = (0..n).map(|i| 1.0 + 0.04 * (uniform(1, i) - 0.5)).collect();
    let mut hot = vec![0.0; n];
    for k in 0..2000 {
        let i = (uniform(2, k) * n as f64) as usize;
        hot[i] = 300.0 + 700.0 * uniform(3, k);
    }
    let make = |signal: &dyn Fn(usize) -> f64| {
        let px: Vec<u16> = (0..n)
            .map(|i| (dark_dn + hot[i] + signal(i) * gain[i]).round().min(1023.0) as u16)
            .collect();
        heliotwist::render::Frame::from_raw(clean.width(), clean.height(), px).expect("frame")
    };
    let raw = make(&|i| clean.as_raw()[i] as f64 - dark_dn);
    let dark = make(&|_| 0.0);
    let flat = make(&|_| 500.0);
    let fixed = correct(&raw, Some(&dark), Some(&flat), dark_dn, 1023).expect("corrects");
    // Hot pixels that saturate lose their signal: the clean value is back everywhere else.
    let off = fixed
        .as_raw()
        .iter()
        .zip(clean.as_raw())
        .zip(&hot)
        .filter(|((a, b), h)| **h + 620.0 < 1003.0 && a.abs_diff(**b) > 1)
        .count();
    assert_eq!(off, 0, "{off} pixels off by more than 1 DN");
    assert_same_twist(&s, &clean, &fixed, 1e-3);
}

/// The renderer's own fixed pattern (`[render] prnu_percent = 2`, `hot_pixels = 20000` of 100-300
/// DN, so that none saturates on the 600 DN membrane: a saturated pixel's signal is lost, and
/// 20000 hot pixels of 400 DN moved the twist by 0.0009 deg), noiseless so the frames are exact: the
/// blade frame, a dark frame and a flat frame of the same sensor; `calibrate::flat::correct` gives
/// back the pattern-free frame within the rounding (1 DN) and the same twist within 5e-4 deg: the
/// pattern's and the correction's two roundings leave about 0.4 DN rms per pixel, a fifth of the
/// read noise alone, whose twist sigma is 0.002 deg (measured: 1.5e-4).
#[test]
fn the_renderers_dark_and_flat_frames_take_its_pattern_out() {
    use heliotwist::calibrate::flat::correct;
    use heliotwist::render::{render_calibration_frame, render_frame};
    let mut s = heliotwist::scenario::Scenario::default();
    let camera = s.mounted_camera().expect("camera");
    let blade = s.deformed_blade(
        heliotwist::geometry::TwistProfile::Collective,
        5f64.to_radians(),
    );
    let max = camera.model.max_dn();
    let clean = render_frame(&camera, &blade, &s.scene(max, false), s.station_m(), 4);
    s.render.prnu_percent = 2.0;
    s.render.hot_pixels = 20000.0;
    s.render.hot_pixel_dn = 200.0;
    s.validate().expect("valid scenario");
    let scene = s.scene(max, false);
    let raw = render_frame(&camera, &blade, &scene, s.station_m(), 4);
    let dark = render_calibration_frame(&camera.model, &scene, 0.0, 5);
    let flat = render_calibration_frame(&camera.model, &scene, 500.0, 6);
    let hot = dark.as_raw().iter().filter(|v| **v > 20).count();
    assert!(
        (hot as f64 - 20000.0).abs() < 4.0 * 20000f64.sqrt(),
        "{hot} hot pixels"
    );
    let d = scene.sensor.dark_offset_dn;
    let fixed = correct(&raw, Some(&dark), Some(&flat), d, max).expect("corrects");
    let off = (0..clean.as_raw().len())
        .filter(|&i| fixed.as_raw()[i].abs_diff(clean.as_raw()[i]) > 1)
        .count();
    assert_eq!(off, 0, "{off} pixels off by more than 1 DN");
    assert_same_twist(&s, &clean, &fixed, 5e-4);
}

/// The clean frame and the corrected one measure the same twist, within `tolerance_deg`.
fn assert_same_twist(
    s: &heliotwist::scenario::Scenario,
    clean: &heliotwist::render::Frame,
    fixed: &heliotwist::render::Frame,
    tolerance_deg: f64,
) {
    let m = s.measurer().expect("measurer");
    let twist = |f: &heliotwist::render::Frame| {
        m.measure(f, None)
            .map(|t| t.differential_twist_rad.to_degrees())
            .expect("valid")
    };
    let (a, b) = (twist(clean), twist(fixed));
    assert!((a - b).abs() < tolerance_deg, "clean {a}, corrected {b}");
}
