//! Arbitrary bytes as the camera's files: `read_camera_frame` on RAW10 (MIPI-packed), RAW10 in
//! 16 bits and the camera's JPEG, and OpenCV FileStorage camera files through
//! `camera::storage::load_camera`. None may panic; a raw frame comes back at the size asked for; a
//! decoded frame of the camera's size is measured.
//! Byte 0 chooses the format (0: .raw10, 1: .raw, 2: .jpg, 3: .yaml), bytes 1-2 the frame's width
//! and height (1 to 64 px, or the camera's 2048 x 1536 when 0); `HELIOTWIST_FUZZ_FORMAT=N` holds
//! the format at N for a run of one reader.
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run read_camera_file -s none -- -max_total_time=600`
#![no_main]

use std::sync::OnceLock;

use heliotwist::measure::Measurer;
use heliotwist::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fn measurer() -> &'static Measurer {
    static M: OnceLock<Measurer> = OnceLock::new();
    M.get_or_init(|| Scenario::default().measurer().expect("default scenario"))
}

fuzz_target!(|data: &[u8]| {
    let [mode, w, h, rest @ ..] = data else {
        return;
    };
    // HELIOTWIST_FUZZ_FORMAT (0-3) holds the format for a run that fuzzes one reader alone.
    static HELD: OnceLock<Option<u8>> = OnceLock::new();
    let held = HELD.get_or_init(|| {
        std::env::var("HELIOTWIST_FUZZ_FORMAT")
            .ok()
            .and_then(|v| v.parse::<u8>().ok())
    });
    let mode = held.unwrap_or(*mode);
    let ext = match mode % 4 {
        0 => "raw10",
        1 => "raw",
        2 => "jpg",
        _ => "yaml",
    };
    let size = |b: u8, full: u32| if b == 0 { full } else { 1 + (b as u32 % 64) };
    let (width, height) = (size(*w, 2048), size(*h, 1536));
    let dir = std::env::temp_dir().join(format!("heliotwist-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("frame.{ext}"));
    if std::fs::write(&path, rest).is_err() {
        return;
    }
    if ext == "yaml" {
        let _ = heliotwist::camera::storage::load_camera(&path);
        return;
    }
    if let Ok(frame) = heliotwist::measure::read_camera_frame(&path, width, height, 1023) {
        if ext != "jpg" {
            // A raw file has no header: its size is the one asked for (a JPEG carries its own).
            assert_eq!(
                frame.dimensions(),
                (width, height),
                "a raw frame has the size asked for"
            );
        }
        if frame.dimensions() == (2048, 1536) {
            let _ = measurer().measure(&frame, None);
        }
    }
});
