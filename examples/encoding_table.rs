//! The accuracy of the camera's own encodings (docs/validation/camera.md, "Frames as the camera delivers
//! them"): COUNT frames of the default scene (collective and cyclic profiles, amplitude uniform in
//! +/-30 deg, a new noise seed each), each written as 16-bit PNG, RAW10 packed and unpacked, and
//! the on-board 8-bit JPEG at quality 95 / 90 / 85 / 75, read back as `measure` reads a file and
//! measured without a prior; and the same frames through the RGGB mosaic (`[render] color_filter
//! = "rggb"`, the default responses), made mono by balancing each channel or by OpenCV's
//! demosaicing. Prints valid share, RMS error, largest error, the mean sigma and the mosaic's
//! conversion time.
//! Run: `cargo run --release --example encoding_table -- [COUNT]` (default 100).
use heliotwist::experiment::frame::{render_scenario_frame, TwistSource};
use heliotwist::geometry::TwistProfile;
use heliotwist::measure::mosaic::{to_mono, MosaicMethod};
use heliotwist::measure::read_camera_frame;
use heliotwist::render::noise::Rng;
use heliotwist::render::truth::{write_encoded_frame, Encoded};
use heliotwist::scenario::ColorFilterKind;
use heliotwist::scenario::Scenario;

fn main() {
    let count: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100);
    let s = Scenario::default();
    let measurer = s.measurer().expect("the default scenario's measurer");
    let model = &measurer.camera.model;
    let dir = tempfile_dir();
    let encodings: Vec<(&str, &str, Encoded)> = vec![
        ("16-bit PNG", "png", Encoded::Png),
        ("RAW10 packed", "raw10", Encoded::Raw10Packed),
        ("RAW10 in 16 bits", "raw", Encoded::Raw10Unpacked),
        ("JPEG 95", "jpg", jpeg(measurer.max_dn, 95)),
        ("JPEG 90", "jpg", jpeg(measurer.max_dn, 90)),
        ("JPEG 85", "jpg", jpeg(measurer.max_dn, 85)),
        ("JPEG 75", "jpg", jpeg(measurer.max_dn, 75)),
    ];
    let mut colour = s.clone();
    colour.render.color_filter = ColorFilterKind::Rggb;
    let filter = colour.scene(measurer.max_dn, true).color_filter;
    let dark = colour.render.dark_offset_dn;
    let methods = [
        ("RGGB mosaic, balanced", MosaicMethod::Balance),
        ("RGGB mosaic, OpenCV demosaic", MosaicMethod::OpenCv),
    ];
    let mut mosaic_errors = vec![Vec::new(); methods.len()];
    let mut mosaic_sigmas = vec![Vec::new(); methods.len()];
    let mut mosaic_ms = vec![0.0; methods.len()];
    let mut errors = vec![Vec::new(); encodings.len()];
    let mut sigmas = vec![Vec::new(); encodings.len()];
    let mut rng = Rng::new(20_261_217);
    for k in 0..count {
        let profile = if k % 2 == 0 {
            TwistProfile::Collective
        } else {
            TwistProfile::Cyclic
        };
        let amplitude_deg = 60.0 * rng.uniform() - 30.0;
        let source = TwistSource::Profile {
            profile,
            amplitude_deg,
        };
        let rendered =
            render_scenario_frame(&s, &source, 5000 + k as u64, true, "frame").expect("renders");
        let truth = rendered.truth.station.true_differential_twist_rad;
        let mosaic = render_scenario_frame(&colour, &source, 5000 + k as u64, true, "frame")
            .expect("renders");
        for (i, (_, method)) in methods.iter().enumerate() {
            let t0 = std::time::Instant::now();
            let mono =
                to_mono(&mosaic.frame, &filter, dark, measurer.max_dn, *method).expect("converts");
            mosaic_ms[i] += 1e3 * t0.elapsed().as_secs_f64();
            if let Ok(m) = measurer.measure(&mono, None) {
                mosaic_errors[i].push((m.differential_twist_rad - truth).to_degrees());
                mosaic_sigmas[i].push(m.sigma_rad.to_degrees());
            }
        }
        for (i, (_, ext, encoded)) in encodings.iter().enumerate() {
            let path = dir.join(format!("frame.{ext}"));
            write_encoded_frame(
                &rendered.frame,
                &rendered.truth,
                &path,
                &dir.join("frame.json"),
                encoded,
            )
            .expect("writes");
            let frame = read_camera_frame(&path, model.width_px, model.height_px, measurer.max_dn)
                .expect("reads");
            if let Ok(m) = measurer.measure(&frame, None) {
                errors[i].push((m.differential_twist_rad - truth).to_degrees());
                sigmas[i].push(m.sigma_rad.to_degrees());
            }
        }
    }
    println!(
        "| encoding | valid | RMS error (deg) | largest (deg) | mean sigma (deg) | conversion (ms) |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    let row = |label: &str, e: &[f64], sigmas: &[f64], ms: Option<f64>| {
        let n = e.len().max(1) as f64;
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        let max = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let sigma = sigmas.iter().sum::<f64>() / n;
        let ms = ms.map_or("-".to_string(), |t| format!("{t:.1}"));
        println!(
            "| {label} | {}/{count} | {rms:.4} | {max:.4} | {sigma:.4} | {ms} |",
            e.len()
        );
    };
    for (i, (label, _, _)) in encodings.iter().enumerate() {
        row(label, &errors[i], &sigmas[i], None);
    }
    for (i, (label, _)) in methods.iter().enumerate() {
        row(
            label,
            &mosaic_errors[i],
            &mosaic_sigmas[i],
            Some(mosaic_ms[i] / count as f64),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn jpeg(max_dn: u16, quality: u8) -> Encoded {
    Encoded::Jpeg { max_dn, quality }
}

/// A fresh folder under the system's temporary directory.
fn tempfile_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("heliotwist-encoding-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}
