//! Whether a video is measured at no less than real time (issue 33's goal: 10 minutes of H.264 at
//! the full frame on two cores): the frames of IN.mp4 (e.g. 60 s of the lab blade from
//! `heliotwist --config scenarios/lab-hanging-blade.toml identify --frames --duration 60 --video
//! IN.mp4`) written REPEAT times in a row into OUT.mp4 (H.264, libx264), then OUT.mp4 measured at
//! the lab scenario's four battens as `measure-sequence` does, timed. Prints the video's length,
//! the wall time and their ratio (above 1: faster than real time), and the valid share per rung.
//! Run: `cargo run --release --example video_realtime -- IN.mp4 OUT.mp4 [REPEAT]` (default 10).

use std::time::Instant;

use heliotwist::cv::video::{read_grey_frames, GreyVideoWriter};
use heliotwist::experiment::sequence::measure_video;
use heliotwist::scenario::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: video_realtime IN.mp4 OUT.mp4 [REPEAT]");
        std::process::exit(2);
    }
    let (input, output) = (
        std::path::Path::new(&args[1]),
        std::path::Path::new(&args[2]),
    );
    let repeat: usize = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(10);
    let mut frames = Vec::new();
    let (_, fps) = read_grey_frames(input, |_, f| {
        frames.push(f);
        true
    })
    .expect("reads the input video");
    let mut writer = GreyVideoWriter::new(output, "avc1", fps).expect("H.264 writer");
    for _ in 0..repeat {
        for f in &frames {
            writer.write(f).expect("writes");
        }
    }
    let n = writer.finish().expect("closes");
    let length_s = n as f64 / fps;
    let scenario =
        Scenario::load(std::path::Path::new("scenarios/lab-hanging-blade.toml")).expect("scenario");
    let rungs = [26, 51, 76, 101];
    let start = Instant::now();
    let record = measure_video(&scenario, output, &rungs, &|| {}).expect("measures");
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{n} frames ({length_s:.1} s of video at {fps} Hz, {} x {}) read and measured at {} rungs in {wall:.1} s: {:.2}x real time, {:.1} ms a frame",
        frames[0].width(),
        frames[0].height(),
        rungs.len(),
        length_s / wall,
        1e3 * wall / n as f64
    );
    for c in &record.channels {
        let valid = c.values.iter().filter(|v| v.is_finite()).count();
        println!("  {}: {valid} of {} frames valid", c.name, c.values.len());
    }
}
