//! The measurement's prior (region-of-interest) path on small frames: a 64 x 48 camera (the
//! NanoCam scaled down 32 times, so the blade's station is a few pixels across) whose frame and
//! prior come from the input. It must never panic; thousands of executions per second reach the
//! edge sampling, the outlier rejection and the fit.
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run measure_roi -s none --release -- -max_total_time=600`
#![no_main]

use std::sync::OnceLock;

use heliotwist::camera::{CameraModel, MountedCamera};
use heliotwist::measure::{Measurer, Prior};
use heliotwist::render::Frame;
use heliotwist::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

const CAMERA: &str = r#"
name = "NanoCam C1U / 32"
focal_length_mm = 1.09375
width_px = 64
height_px = 48
pixel_pitch_um = 3.1
bit_depth = 10
"#;

fn measurer() -> &'static Measurer {
    static M: OnceLock<Measurer> = OnceLock::new();
    M.get_or_init(|| {
        let s = Scenario::default();
        let camera = MountedCamera {
            model: CameraModel::from_toml_str(CAMERA, "small").expect("valid camera"),
            mount: s.camera_mount(),
        };
        let mut m = s.measurer_for(camera);
        // The prior's path only: the whole-region search is the other target's (measure_frame).
        m.config.search_on_failure = false;
        m
    })
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 3 {
        return;
    }
    let (head, pixels) = data.split_at(2);
    let mut frame = Frame::new(64, 48);
    for (i, px) in frame.pixels_mut().enumerate() {
        px.0[0] = (pixels[i % pixels.len()] as u16) << (head[1] % 3);
    }
    let prior = Prior::new((head[0] as f64 - 128.0) / 80.0, head[1] as f64 * 4e-8);
    let _ = measurer().measure(&frame, Some(prior));
});
