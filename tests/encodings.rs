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
