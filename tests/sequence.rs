//! `measure-sequence` on frames the renderer wrote to disk (`identify --frames --write-frames`):
//! read back in time order from their timestamps, measured at the four battens of the lab blade,
//! against the twist the blade model gave each frame (truth.csv), which the measurement never saw.

use std::process::Command;

fn heliotwist() -> Command {
    Command::new(env!("CARGO_BIN_EXE_heliotwist"))
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("reads");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// 31 frames (3 s at 10 Hz) of the lab blade's free decay: every frame valid at every batten, and
/// the twist within 5 of its sigmas of the truth at each; over the frames the error's RMS is within
/// 2.5 sigma (measured 1.2-2.0: the offline measurer's sigma is the noise's share alone, and the
/// twisting blade's frames carry more, docs/validation/identification.md).
#[test]
fn frames_written_to_disk_measure_back_to_their_truth() {
    let dir = std::env::temp_dir().join(format!("heliotwist-seq-{}", std::process::id()));
    let frames = dir.join("frames");
    std::fs::create_dir_all(&dir).expect("dir");
    let lab = ["--config", "scenarios/lab-hanging-blade.toml"];
    let out = heliotwist()
        .args(lab)
        .args(["identify", "--frames", "--duration", "3", "--write-frames"])
        .arg(&frames)
        .output()
        .expect("runs");
    // Too short a record for ERA: the frames are written all the same.
    assert!(String::from_utf8_lossy(&out.stderr).contains("no mode to fit"));
    let series = dir.join("series.csv");
    let out = heliotwist()
        .args(lab)
        .arg("measure-sequence")
        .arg(&frames)
        .arg("--out")
        .arg(&series)
        .arg("--json")
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["frames"], 31);
    let (th, truth) = read_csv(&frames.join("truth.csv"));
    let (sh, measured) = read_csv(&series);
    assert_eq!(truth.len(), 31);
    for (k, name) in th.iter().enumerate().skip(1) {
        let col = sh.iter().position(|h| h == name).expect("channel");
        let sig = sh
            .iter()
            .position(|h| *h == format!("{name}_sigma"))
            .expect("sigma");
        let mut sum = 0.0;
        for (t, m) in truth.iter().zip(&measured) {
            assert!((t[0] - m[0]).abs() < 1e-9, "times");
            let z = (m[col] - t[k]) / m[sig];
            assert!(z.abs() < 5.0, "{name} at {} s: z = {z}", t[0]);
            sum += z * z;
        }
        let rms = (sum / truth.len() as f64).sqrt();
        assert!(rms < 2.5, "{name}: RMS error {rms} sigmas");
    }
    // Bad input names what is wrong.
    let out = heliotwist()
        .arg("measure-sequence")
        .arg(dir.join("series.csv"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("dir");
    let out = heliotwist()
        .args(["measure-sequence", "--rate-hz", "10"])
        .arg(&empty)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no frame"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The same frames as an H.264 video (`identify --frames --video`, OpenCV's writer through FFmpeg's
/// libx264) read back by `measure-sequence` through OpenCV's reader: every frame, at its time,
/// valid at every batten, the error's RMS under 0.05 deg and its largest under 0.12 deg at each
/// (measured: RMS 0.004 / 0.006 / 0.009 / 0.037 deg from the nearest batten to the tip, largest
/// 0.077 deg: the 8-bit, lossy video, 4-6x the pipeline's sigma, which knows nothing of the codec;
/// the 16-bit PNGs' RMS is 0.001-0.016 deg).
#[test]
fn a_video_of_the_frames_measures_back_to_their_truth() {
    let dir = std::env::temp_dir().join(format!("heliotwist-vid-{}", std::process::id()));
    let frames = dir.join("frames");
    std::fs::create_dir_all(&dir).expect("dir");
    let video = dir.join("decay.mp4");
    let lab = ["--config", "scenarios/lab-hanging-blade.toml"];
    heliotwist()
        .args(lab)
        .args(["identify", "--frames", "--duration", "3", "--write-frames"])
        .arg(&frames)
        .arg("--video")
        .arg(&video)
        .output()
        .expect("runs");
    let series = dir.join("series.csv");
    let out = heliotwist()
        .args(lab)
        .arg("measure-sequence")
        .arg(&video)
        .arg("--out")
        .arg(&series)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (th, truth) = read_csv(&frames.join("truth.csv"));
    let (sh, measured) = read_csv(&series);
    assert_eq!(measured.len(), truth.len());
    for (k, name) in th.iter().enumerate().skip(1) {
        let col = sh.iter().position(|h| h == name).expect("channel");
        let mut sum = 0.0;
        for (t, m) in truth.iter().zip(&measured) {
            assert!((t[0] - m[0]).abs() < 1e-3, "times {} {}", t[0], m[0]);
            let err_deg = (m[col] - t[k]).to_degrees();
            assert!(err_deg.abs() < 0.12, "{name} at {} s: {err_deg} deg", t[0]);
            sum += err_deg * err_deg;
        }
        let rms = (sum / truth.len() as f64).sqrt();
        assert!(rms < 0.05, "{name}: RMS {rms} deg");
    }
    std::fs::remove_dir_all(&dir).ok();
}
