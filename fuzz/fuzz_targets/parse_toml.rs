//! Arbitrary text into the scenario and camera-model parsers and their validation: an error that
//! names the key, never a panic. Run:
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run parse_toml -s none --release -- -max_total_time=600`
#![no_main]

use heliotwist::camera::CameraModel;
use heliotwist::scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text) {
        // A valid scenario builds every stage's values without panicking.
        let _ = s.closed_loop();
        let _ = s.reference();
        let _ = s.blade_geometry();
    }
    let _ = CameraModel::from_toml_str(text, "fuzz");
});
