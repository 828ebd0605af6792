//! Arbitrary bytes and arbitrary images into the measurement entry point: it must never panic.
//! Byte 0 chooses the mode: even -> the bytes are a file (decoded like `heliotwist measure FILE`);
//! odd -> the bytes tile a 2048 x 1536 16-bit frame, measured with and without a prior.
//! Run: `RUSTC_BOOTSTRAP=1 cargo fuzz run measure_frame -s none -- -max_total_time=600`
#![no_main]

use std::sync::OnceLock;

use heliotwist::measure::{Measurer, Prior};
use heliotwist::render::Frame;
use heliotwist::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fn measurer() -> &'static Measurer {
    static M: OnceLock<Measurer> = OnceLock::new();
    M.get_or_init(|| Scenario::default().measurer().expect("default scenario"))
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    if mode % 2 == 0 {
        let dir = std::env::temp_dir().join(format!("heliotwist-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("frame.png");
        if std::fs::write(&path, rest).is_ok() {
            if let Ok(frame) = heliotwist::measure::read_frame(&path) {
                let _ = measurer().measure(&frame, None);
            }
        }
    } else if !rest.is_empty() {
        let mut frame = Frame::new(2048, 1536);
        for (i, px) in frame.pixels_mut().enumerate() {
            let k = (2 * i) % rest.len();
            let hi = rest[k] as u16;
            let lo = rest[(k + 1) % rest.len()] as u16;
            // Mostly 10-bit values, sometimes out of range.
            px.0[0] = ((hi << 8) | lo) & if mode & 2 == 0 { 0x03FF } else { 0xFFFF };
        }
        let prior = Prior::new((mode as f64 - 128.0) / 100.0, rest[0] as f64 * 1e-7);
        let _ = measurer().measure(&frame, Some(prior));
        let _ = measurer().measure(&frame, None);
    }
});
