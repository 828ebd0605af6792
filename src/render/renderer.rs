//! The frame renderer: exact-coverage polygons, PSF, then the sensor's noise, into a reused frame.

use super::frame::Frame;
use super::noise::{counter_bits, normal_from_bits, Rng, SensorNoise};
use super::outline::{BladeBuffers, Optics};
pub use super::rect::Rect;
use super::scene::{ColorFilter, Scene, SignalWindow};
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

/// Renders frames, keeping its scratch buffers between calls (the closed loop renders thousands).
#[derive(Debug, Default)]
pub struct Renderer {
    /// The blade's outline and signal buffers.
    blade: BladeBuffers,
    sky: Option<(SensorNoise, Vec<u16>)>,
}

impl Renderer {
    /// A renderer with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The noiseless blurred signal of the blade (see [`render_signal`]).
    pub fn signal(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
    ) -> Option<SignalWindow> {
        let optics = Optics::new(camera, blade, scene);
        let outline = self
            .blade
            .outline(camera, blade, scene, station_m, None, optics)?;
        self.blade.signal_in(scene, &outline, None)?;
        let win = self.blade.window?;
        let mut signal = vec![0.0; win.width * win.height];
        let src = self.blade.result();
        for (r, &(a, b)) in self.blade.spans.iter().enumerate() {
            for c in a..b.max(a) {
                signal[r * win.width + c] = src.get(r, c);
            }
        }
        Some(SignalWindow {
            x0: win.x0,
            y0: win.y0,
            width: win.width,
            height: win.height,
            signal,
            spans: self.blade.spans.iter().map(|&(a, b)| a..b.max(a)).collect(),
        })
    }

    /// Render a full frame into `frame` (resized if needed).
    pub fn render_into(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        seed: u64,
        frame: &mut Frame,
    ) {
        self.render_region(camera, blade, scene, station_m, seed, None, frame);
    }

    /// Render only the pixels of `rects` (each clipped to the frame) into `frame`, leaving the
    /// others as they were: bit for bit the same values as those pixels of
    /// [`Renderer::render_into`] (the noise is counter-based, the blade's coverage exact in any
    /// window; a pixel in two rectangles is written twice, the same both times). The outline is
    /// computed once for all of them.
    #[allow(clippy::too_many_arguments)]
    pub fn render_window_into(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        seed: u64,
        rects: &[Rect],
        frame: &mut Frame,
    ) {
        self.render_region(camera, blade, scene, station_m, seed, Some(rects), frame);
    }

    #[allow(clippy::too_many_arguments)]
    fn render_region(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        seed: u64,
        rects: Option<&[Rect]>,
        frame: &mut Frame,
    ) {
        let (fw, fh) = (camera.model.width_px, camera.model.height_px);
        if frame.dimensions() != (fw, fh) {
            *frame = Frame::new(fw, fh);
        }
        let (w, h) = (fw as usize, fh as usize);
        let full = Rect {
            x0: 0,
            y0: 0,
            width: fw,
            height: fh,
        };
        let clips: Vec<Rect> = match rects {
            None => vec![full],
            Some(rs) => rs
                .iter()
                .map(|r| r.clipped(fw, fh))
                .filter(|r| r.width > 0 && r.height > 0)
                .collect(),
        };
        if clips.is_empty() {
            return;
        }
        let data: &mut [u16] = frame;
        self.sky_into(scene, seed, &clips, full, data);
        let put = |data: &mut [u16], u: usize, v: usize, signal: f64| {
            put_signal(scene, seed, w, data, u, v, signal)
        };
        self.blade_into(
            camera,
            blade,
            scene,
            station_m,
            &clips,
            rects.is_some(),
            |u, v, s| put(data, u, v, s),
        );
        self.stars_into(scene, seed, &clips, (w, h), data);
        super::pattern::fixed_pattern_into(scene, &clips, w, data);
    }

    /// The blade's blurred signal (DN above dark) at every pixel of `clips` it reaches, each
    /// handed to `put(u, v, signal)`: one outline (sampled finely over the rows the clips need,
    /// with the PSF's reach, when `windowed`; the whole blade otherwise), then each clip's signal.
    #[allow(clippy::too_many_arguments)]
    fn blade_into(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        clips: &[Rect],
        windowed: bool,
        mut put: impl FnMut(usize, usize, f64),
    ) {
        let optics = Optics::new(camera, blade, scene);
        let margin = optics.margin();
        let rows = windowed.then(|| {
            let top = clips.iter().map(|c| c.y0 as i64).min().unwrap_or(0);
            let bottom = clips
                .iter()
                .map(|c| (c.y0 + c.height) as i64)
                .max()
                .unwrap_or(0);
            ((top - margin) as f64 - 0.5, (bottom + margin) as f64 - 0.5)
        });
        if let Some(outline) = self
            .blade
            .outline(camera, blade, scene, station_m, rows, optics)
        {
            for clip in clips {
                let restrict = windowed.then_some(*clip);
                if self.blade.signal_in(scene, &outline, restrict).is_none() {
                    continue;
                }
                let Some(win) = self.blade.window else {
                    continue;
                };
                let (rx0, ry0) = (clip.x0 as usize, clip.y0 as usize);
                let (rx1, ry1) = (rx0 + clip.width as usize, ry0 + clip.height as usize);
                let src = self.blade.result();
                for (row, &(a, b)) in self.blade.spans.iter().enumerate() {
                    let v = win.y0 as usize + row;
                    if v < ry0 || v >= ry1 {
                        continue;
                    }
                    let (c0, c1) = (
                        a.max(rx0.saturating_sub(win.x0 as usize)),
                        b.min(rx1.saturating_sub(win.x0 as usize)),
                    );
                    for c in c0..c1.max(c0) {
                        put(win.x0 as usize + c, v, src.get(row, c));
                    }
                }
            }
        }
    }

    /// The noiseless blurred signal (DN above dark) of every pixel of `rects` (each clipped to
    /// the frame), rectangle after rectangle, row-major, 0 where the blade is not: the mean of
    /// those pixels of [`Renderer::render_window_into`] less the dark offset, without the stars
    /// and the fixed pattern. What a fit of the pixels' intensities compares with the frame.
    pub fn signal_within(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
        rects: &[Rect],
        out: &mut Vec<f64>,
    ) {
        let (fw, fh) = (camera.model.width_px, camera.model.height_px);
        let clips: Vec<Rect> = rects.iter().map(|r| r.clipped(fw, fh)).collect();
        // Where each clip's pixels start in `out`.
        let mut starts = Vec::with_capacity(clips.len());
        let mut total = 0;
        for c in &clips {
            starts.push(total);
            total += (c.width * c.height) as usize;
        }
        out.clear();
        out.resize(total, 0.0);
        let live: Vec<Rect> = clips
            .iter()
            .copied()
            .filter(|r| r.width > 0 && r.height > 0)
            .collect();
        if live.is_empty() {
            return;
        }
        self.blade_into(camera, blade, scene, station_m, &live, true, |u, v, s| {
            // The first clip holding the pixel (a pixel in two clips is the same signal in both).
            for (c, start) in clips.iter().zip(&starts) {
                let (x, y) = (u as i64 - c.x0 as i64, v as i64 - c.y0 as i64);
                if x >= 0 && y >= 0 && (x as u32) < c.width && (y as u32) < c.height {
                    out[start + y as usize * c.width as usize + x as usize] = s;
                }
            }
        });
    }

    /// Stars: PSF-shaped points at seeded positions, outside the blade's (whole) window, into
    /// the pixels of `clips` of a `size` (width, height) frame.
    fn stars_into(
        &self,
        scene: &Scene,
        seed: u64,
        clips: &[Rect],
        (w, h): (usize, usize),
        data: &mut [u16],
    ) {
        let sigma = scene.psf_sigma_px.max(0.3);
        let mut rng = Rng::new(counter_bits(seed, STREAM_STARS, 0));
        let blade_box = self.blade.blade_box;
        for _ in 0..scene.stars {
            let (su, sv) = (
                rng.uniform() * (w as f64 - 1.0),
                rng.uniform() * (h as f64 - 1.0),
            );
            let inside = blade_box.is_some_and(|win| {
                su >= win.x0 as f64 - 3.0
                    && su <= (win.x0 + win.width as i64) as f64 + 3.0
                    && sv >= win.y0 as f64 - 3.0
                    && sv <= (win.y0 + win.height as i64) as f64 + 3.0
            });
            if inside {
                continue;
            }
            let (cu, cv) = (su.round() as i64, sv.round() as i64);
            for dv in -2..=2 {
                for du in -2..=2 {
                    let (u, v) = (cu + du, cv + dv);
                    if !clips.iter().any(|c| c.contains(u as f64, v as f64)) {
                        continue;
                    }
                    let d2 = (u as f64 - su).powi(2) + (v as f64 - sv).powi(2);
                    put_signal(
                        scene,
                        seed,
                        w,
                        data,
                        u as usize,
                        v as usize,
                        scene.star_dn * (-0.5 * d2 / (sigma * sigma)).exp(),
                    );
                }
            }
        }
    }

    /// The sky (dark offset and read noise) into the pixels of `clips`: pixel i takes 12 bits of
    /// the draw for group i / 5, so any window draws what the whole frame does.
    fn sky_into(&mut self, scene: &Scene, seed: u64, clips: &[Rect], full: Rect, data: &mut [u16]) {
        let sensor = scene.sensor;
        let w = full.width as usize;
        if !scene.noise {
            let dark = sensor.quantise(sensor.dark_offset_dn);
            for c in clips {
                let (x0, x1) = (c.x0 as usize, (c.x0 + c.width) as usize);
                for v in c.y0 as usize..(c.y0 + c.height) as usize {
                    data[v * w + x0..v * w + x1].fill(dark);
                }
            }
            return;
        }
        if self.sky.as_ref().map(|(s, _)| *s) != Some(sensor) {
            self.sky = Some((sensor, sensor.sky_table()));
        }
        let Some((_, table)) = &self.sky else {
            return;
        };
        for c in clips {
            if *c == full {
                let len = data.len();
                let mut chunks = data.chunks_exact_mut(5);
                for (g, chunk) in (&mut chunks).enumerate() {
                    let bits = counter_bits(seed, STREAM_SKY, g as u64);
                    chunk[0] = table[(bits & 0xFFF) as usize];
                    chunk[1] = table[((bits >> 12) & 0xFFF) as usize];
                    chunk[2] = table[((bits >> 24) & 0xFFF) as usize];
                    chunk[3] = table[((bits >> 36) & 0xFFF) as usize];
                    chunk[4] = table[((bits >> 48) & 0xFFF) as usize];
                }
                let done = (len / 5) * 5;
                let rest = chunks.into_remainder();
                let bits = counter_bits(seed, STREAM_SKY, (done / 5) as u64);
                for (k, px) in rest.iter_mut().enumerate() {
                    *px = table[((bits >> (12 * k)) & 0xFFF) as usize];
                }
                continue;
            }
            // The same draws as the whole frame's, one per group of five pixels.
            let (x0, x1) = (c.x0 as usize, (c.x0 + c.width) as usize);
            for v in c.y0 as usize..(c.y0 + c.height) as usize {
                let (start, end) = (v * w + x0, v * w + x1);
                let mut i = start;
                while i < end {
                    let (group, first) = (i / 5, i % 5);
                    let bits = counter_bits(seed, STREAM_SKY, group as u64);
                    let stop = end.min((group + 1) * 5);
                    for (k, px) in data[i..stop].iter_mut().enumerate() {
                        *px = table[((bits >> (12 * (first + k))) & 0xFFF) as usize];
                    }
                    i = stop;
                }
            }
        }
    }
}

/// The noise streams of a frame (see [`counter_bits`]).
const STREAM_SKY: u64 = 1;
const STREAM_SIGNAL: u64 = 2;
const STREAM_STARS: u64 = 3;

/// The noiseless blurred signal of the blade. None when the blade is entirely outside the frame
/// or behind the camera.
pub fn render_signal(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
) -> Option<SignalWindow> {
    Renderer::new().signal(camera, blade, scene, station_m)
}

/// Render a full frame (with a temporary [`Renderer`]; keep one to render many).
pub fn render_frame(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
    seed: u64,
) -> Frame {
    let mut frame = Frame::new(camera.model.width_px, camera.model.height_px);
    Renderer::new().render_into(camera, blade, scene, station_m, seed, &mut frame);
    frame
}

/// Pixel (u, v) of a `w`-wide frame holding `signal` DN above the dark offset: the sensor's noisy
/// sample keyed by the seed and the pixel (so any window draws what the whole frame does), or the
/// quantised value without noise.
/// A calibration frame of the sensor, no blade and no stars: the dark level (`signal_dn` 0: a
/// dark frame, the sensor capped) or a uniform light of `signal_dn` DN above it (a flat frame),
/// with the scene's noise (keyed by `seed`), colour filter and fixed pattern.
pub fn render_calibration_frame(
    camera: &crate::camera::CameraModel,
    scene: &Scene,
    signal_dn: f64,
    seed: u64,
) -> Frame {
    let (fw, fh) = (camera.width_px, camera.height_px);
    let mut frame = Frame::new(fw, fh);
    let full = Rect {
        x0: 0,
        y0: 0,
        width: fw,
        height: fh,
    };
    let w = fw as usize;
    let data: &mut [u16] = &mut frame;
    if signal_dn > 0.0 {
        for v in 0..fh as usize {
            for u in 0..w {
                put_signal(scene, seed, w, data, u, v, signal_dn);
            }
        }
    } else {
        Renderer::new().sky_into(scene, seed, &[full], full, data);
    }
    super::pattern::fixed_pattern_into(scene, &[full], w, data);
    frame
}

fn put_signal(
    scene: &Scene,
    seed: u64,
    w: usize,
    data: &mut [u16],
    u: usize,
    v: usize,
    signal: f64,
) {
    let sensor = scene.sensor;
    let i = v * w + u;
    // The colour filter's response at the pixel (1 for a mono sensor: the same arithmetic).
    let signal = match scene.color_filter {
        ColorFilter::Mono => signal,
        filter => signal * filter.gain(u, v),
    };
    data[i] = if scene.noise {
        sensor.sample_with(
            signal,
            normal_from_bits(counter_bits(seed, STREAM_SIGNAL, i as u64)),
        )
    } else {
        sensor.quantise(sensor.dark_offset_dn + signal)
    };
}
