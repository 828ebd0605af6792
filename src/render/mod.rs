//! Synthetic NanoCam frames of the coned, twisted blade, with ground truth.
//!
//! # The scene
//!
//! * The membrane: a diffuse fraction of the sunlit aluminised film, `membrane_dn_per_ms` times the
//!   exposure (default 58 DN/ms x 10 ms = 580 DN above the dark level, about 600 DN in the frame).
//! * Edge markings a real blade could carry: a batten of reflective tape `batten_width_m` wide
//!   across the chord at the sensing station (default 5 cm), and optionally tape `edge_tape_width_m`
//!   wide along the leading and trailing edges (default off: at large twist its inner boundary comes
//!   within a pixel of the edge and biases the edge fit; docs/validation.md).
//! * A black sky at the dark offset, optional stars (off by default). The Sun is outside the view:
//!   the camera looks along the span, nearly edge-on to the sail, and the Sun is on the sail's normal
//!   side; no Sun is rendered.
//!
//! # Geometry to a hundredth of a pixel
//!
//! The membrane and the markings are polygons in the image: each edge curve is sampled at spans
//! uniformly spaced in `1/r` (so each segment spans about the same image length), projected with the
//! camera model, and rasterised with exact area coverage ([`raster`]). A straight edge's rendered
//! profile therefore puts its 50 % crossing where the geometry says, to the polygon's own accuracy
//! (a test checks 0.01 px); the Gaussian PSF is symmetric and does not move it.
//!
//! # The sensor
//!
//! The noiseless signal is blurred by a Gaussian PSF (`psf_sigma_px`, 0.5 px), then each pixel gets
//! the dark offset, shot noise (variance signal / gain) and read noise, and is rounded and clipped to
//! 10 bits ([`noise`]). A seed gives the same frame bit for bit. Only a window around the blade is
//! rendered in full; the rest of the frame is sky, drawn from a table.

pub mod dataset;
pub mod noise;
pub mod raster;
pub mod truth;

use image::{ImageBuffer, Luma};
use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;
use noise::{Rng, SensorNoise};
use raster::Coverage;

/// A frame: 16-bit samples holding the sensor's `bit_depth`-bit values.
pub type Frame = ImageBuffer<Luma<u16>, Vec<u16>>;

/// The radiometric scene and the sensor settings (scenario `[render]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Exposure time (ms).
    pub exposure_ms: f64,
    /// Membrane signal rate (DN per ms of exposure).
    pub membrane_dn_per_ms: f64,
    /// Edge tape and batten signal rate (DN/ms).
    pub tape_dn_per_ms: f64,
    /// Width of the edge tape, measured along the chord from each edge (m); 0 for no tape.
    pub edge_tape_width_m: f64,
    /// Width of the batten at the station, along the span (m); 0 for none.
    pub batten_width_m: f64,
    /// Number of stars in the frame.
    pub stars: usize,
    /// Peak signal of a star (DN above dark).
    pub star_dn: f64,
    /// Gaussian PSF sigma (px); 0 for none.
    pub psf_sigma_px: f64,
    /// The sensor's noise model.
    pub sensor: SensorNoise,
    /// Whether to add noise (false: the noiseless signal, rounded).
    pub noise: bool,
}

impl Scene {
    /// Membrane signal (DN above dark).
    pub fn membrane_dn(&self) -> f64 {
        self.membrane_dn_per_ms * self.exposure_ms
    }
    /// Tape signal (DN above dark).
    pub fn tape_dn(&self) -> f64 {
        self.tape_dn_per_ms * self.exposure_ms
    }
}

/// The noiseless, blurred signal (DN above dark) over the window that holds the blade.
#[derive(Debug, Clone)]
pub struct SignalWindow {
    /// First column.
    pub x0: i64,
    /// First row.
    pub y0: i64,
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Row-major signal (DN above dark).
    pub signal: Vec<f64>,
    /// Per row, the half-open column range outside which the signal is zero.
    pub spans: Vec<(usize, usize)>,
}

/// Nearest span sampled for the blade's polygons (m); it projects below the frame.
const NEAR_SPAN_M: f64 = 2.0;
/// Samples along each edge curve (uniform in 1/r, in which the projected edge is nearly linear).
const EDGE_SAMPLES: usize = 800;

/// Spans from `near` to `far`, uniform in 1/r.
fn spans(near: f64, far: f64, n: usize) -> Vec<f64> {
    let (a, b) = (1.0 / near, 1.0 / far);
    (0..=n)
        .map(|k| 1.0 / (a + (b - a) * k as f64 / n as f64))
        .collect()
}

/// Project a chordwise line `s_m` along the spans; None if any point is behind the camera.
fn curve(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    span: &[f64],
    s_m: f64,
) -> Option<Vec<Point2<f64>>> {
    span.iter()
        .map(|&r| {
            camera
                .pixel_from_blade_unbounded(&blade.point_in_blade(r, s_m))
                .ok()
        })
        .collect()
}

/// The blade's polygons in pixels: (membrane body, edge tapes, batten).
struct Polygons {
    body: Vec<Point2<f64>>,
    tapes: Vec<Vec<Point2<f64>>>,
    batten: Option<Vec<Point2<f64>>>,
}

fn polygons(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
) -> Option<Polygons> {
    let span_m = blade.coning.span_m;
    let half = blade.chord_m / 2.0;
    let tape = scene.edge_tape_width_m.clamp(0.0, half);
    let samples = spans(near_span_m(camera, blade), span_m, EDGE_SAMPLES);
    let curve_at = |s_m: f64| curve(camera, blade, &samples, s_m);
    let join = |a: &[Point2<f64>], b: &[Point2<f64>]| -> Vec<Point2<f64>> {
        a.iter().copied().chain(b.iter().rev().copied()).collect()
    };
    let le_inner = curve_at(half - tape)?;
    let te_inner = curve_at(-(half - tape))?;
    let body = join(&le_inner, &te_inner);
    let mut tapes = Vec::new();
    if tape > 0.0 {
        tapes.push(join(&curve_at(half)?, &le_inner));
        tapes.push(join(&te_inner, &curve_at(-half)?));
    }
    let batten = if scene.batten_width_m > 0.0 {
        let lo = (station_m - scene.batten_width_m / 2.0).max(samples[0]);
        let hi = (station_m + scene.batten_width_m / 2.0).min(span_m);
        let chord: Vec<f64> = (0..=16)
            .map(|k| (half - tape) * (1.0 - 2.0 * k as f64 / 16.0))
            .collect();
        let mut poly = Vec::new();
        for &s in &chord {
            poly.push(
                camera
                    .pixel_from_blade_unbounded(&blade.point_in_blade(lo, s))
                    .ok()?,
            );
        }
        for &s in chord.iter().rev() {
            poly.push(
                camera
                    .pixel_from_blade_unbounded(&blade.point_in_blade(hi, s))
                    .ok()?,
            );
        }
        Some(poly)
    } else {
        None
    };
    Some(Polygons {
        body,
        tapes,
        batten,
    })
}

/// The nearest span worth sampling: where the blade's centreline leaves the bottom of the frame by
/// a margin (found by bisection; the centreline's image row falls monotonically with span), or
/// `NEAR_SPAN_M` if it never does. Nearer sections are below the frame and are clipped anyway.
fn near_span_m(camera: &MountedCamera, blade: &DeformedBlade) -> f64 {
    let span = blade.coning.span_m;
    let margin_row = camera.model.height_px as f64 + 20.0 + blade.chord_m * camera.model.fy / span;
    let below = |r: f64| {
        camera
            .pixel_from_blade_unbounded(&blade.point_in_blade(r, 0.0))
            .map_or(true, |p| p.y > margin_row)
    };
    let (mut lo, mut hi) = (NEAR_SPAN_M.min(span / 2.0), span);
    if !below(lo) {
        return lo;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if below(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // Step back a little so the polygon's near end is safely below the frame.
    (lo * 0.9).max(NEAR_SPAN_M.min(span / 2.0))
}

/// A row-major f64 image that remembers which row ranges were written, so it can be cleared
/// sparsely and reused frame after frame.
#[derive(Debug, Default, Clone)]
struct Sparse {
    data: Vec<f64>,
    width: usize,
    written: Vec<(usize, usize)>,
}

impl Sparse {
    fn prepare(&mut self, width: usize, height: usize) {
        for (a, b) in self.written.drain(..) {
            self.data[a..b].fill(0.0);
        }
        if self.data.len() < width * height {
            self.data.resize(width * height, 0.0);
        }
        self.width = width;
    }
    fn row(&mut self, r: usize, a: usize, b: usize) -> &mut [f64] {
        let (s, e) = (r * self.width + a, r * self.width + b);
        self.written.push((s, e));
        &mut self.data[s..e]
    }
    fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.width + c]
    }
}

/// Renders frames, keeping its scratch buffers between calls (the closed loop renders thousands).
#[derive(Debug)]
pub struct Renderer {
    coverage: Coverage,
    signal: Sparse,
    tmp: Sparse,
    out: Sparse,
    sky: Option<(SensorNoise, Vec<u16>)>,
    spans: Vec<(usize, usize)>,
    window: Option<Window>,
}

impl Default for Renderer {
    fn default() -> Self {
        Self {
            coverage: Coverage::new(0, 0, 0, 0),
            signal: Sparse::default(),
            tmp: Sparse::default(),
            out: Sparse::default(),
            sky: None,
            spans: Vec::new(),
            window: None,
        }
    }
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
        self.signal_window(camera, blade, scene, station_m)?;
        let win = self.window?;
        let mut signal = vec![0.0; win.width * win.height];
        let src = if scene.psf_sigma_px > 0.0 {
            &self.out
        } else {
            &self.signal
        };
        for (r, &(a, b)) in self.spans.iter().enumerate() {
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
            spans: self.spans.clone(),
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
        let (w, h) = (camera.model.width_px, camera.model.height_px);
        if frame.dimensions() != (w, h) {
            *frame = Frame::new(w, h);
        }
        let (w, h) = (w as usize, h as usize);
        let in_view = self
            .signal_window(camera, blade, scene, station_m)
            .is_some();
        let mut rng = Rng::new(seed);
        let sensor = scene.sensor;
        let data: &mut [u16] = frame;
        if scene.noise {
            if self.sky.as_ref().map(|(s, _)| *s) != Some(sensor) {
                self.sky = Some((sensor, sensor.sky_table()));
            }
            let table = match &self.sky {
                Some((_, t)) => t.as_slice(),
                None => unreachable!("set above"),
            };
            let mut chunks = data.chunks_exact_mut(5);
            for chunk in &mut chunks {
                let bits = rng.next_u64();
                chunk[0] = table[(bits & 0xFFF) as usize];
                chunk[1] = table[((bits >> 12) & 0xFFF) as usize];
                chunk[2] = table[((bits >> 24) & 0xFFF) as usize];
                chunk[3] = table[((bits >> 36) & 0xFFF) as usize];
                chunk[4] = table[((bits >> 48) & 0xFFF) as usize];
            }
            let rest = chunks.into_remainder();
            let bits = rng.next_u64();
            for (k, px) in rest.iter_mut().enumerate() {
                *px = table[((bits >> (12 * k)) & 0xFFF) as usize];
            }
        } else {
            data.fill(sensor.quantise(sensor.dark_offset_dn));
        }
        let put = |data: &mut [u16], u: usize, v: usize, signal: f64, rng: &mut Rng| {
            data[v * w + u] = if scene.noise {
                sensor.sample(signal, rng)
            } else {
                sensor.quantise(sensor.dark_offset_dn + signal)
            };
        };
        let window = if in_view { self.window } else { None };
        if let Some(win) = window {
            let src = if scene.psf_sigma_px > 0.0 {
                &self.out
            } else {
                &self.signal
            };
            for (r, &(a, b)) in self.spans.iter().enumerate() {
                let v = win.y0 as usize + r;
                for c in a..b.max(a) {
                    put(data, win.x0 as usize + c, v, src.get(r, c), &mut rng);
                }
            }
        }
        // Stars: PSF-shaped points at seeded positions, outside the blade's window.
        let sigma = scene.psf_sigma_px.max(0.3);
        for _ in 0..scene.stars {
            let (su, sv) = (
                rng.uniform() * (w as f64 - 1.0),
                rng.uniform() * (h as f64 - 1.0),
            );
            let inside = window.is_some_and(|win| {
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
                    if u < 0 || v < 0 || u >= w as i64 || v >= h as i64 {
                        continue;
                    }
                    let d2 = (u as f64 - su).powi(2) + (v as f64 - sv).powi(2);
                    put(
                        data,
                        u as usize,
                        v as usize,
                        scene.star_dn * (-0.5 * d2 / (sigma * sigma)).exp(),
                        &mut rng,
                    );
                }
            }
        }
    }
}

/// Where the last window is, for the renderer's internal use.
#[derive(Debug, Clone, Copy)]
struct Window {
    x0: i64,
    y0: i64,
    width: usize,
    height: usize,
}

impl Renderer {
    /// Compute the window's signal into the scratch buffers (`signal`, blurred into `out`).
    fn signal_window(
        &mut self,
        camera: &MountedCamera,
        blade: &DeformedBlade,
        scene: &Scene,
        station_m: f64,
    ) -> Option<()> {
        self.window = None;
        let polys = polygons(camera, blade, scene, station_m)?;
        let (w, h) = (camera.model.width_px as i64, camera.model.height_px as i64);
        let radius = if scene.psf_sigma_px > 0.0 {
            (3.0 * scene.psf_sigma_px).ceil() as usize
        } else {
            0
        };
        let margin = radius as i64 + 1;
        let (mut xmin, mut ymin, mut xmax, mut ymax) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for p in polys.body.iter().chain(polys.tapes.iter().flatten()) {
            xmin = xmin.min(p.x);
            xmax = xmax.max(p.x);
            ymin = ymin.min(p.y);
            ymax = ymax.max(p.y);
        }
        let x0 = ((xmin.floor() as i64) - margin).clamp(0, w);
        let x1 = ((xmax.ceil() as i64) + margin + 1).clamp(0, w);
        let y0 = ((ymin.floor() as i64) - margin).clamp(0, h);
        let y1 = ((ymax.ceil() as i64) + margin + 1).clamp(0, h);
        if x1 <= x0 || y1 <= y0 {
            return None;
        }
        let (ww, wh) = ((x1 - x0) as usize, (y1 - y0) as usize);
        let (mem, tape_dn) = (scene.membrane_dn(), scene.tape_dn());
        // All polygons in one accumulation, weighted by their signal: body and tapes are disjoint,
        // the batten lies on the body and adds the tape-minus-membrane difference.
        self.coverage.reset(x0, y0, ww, wh);
        self.coverage.add_polygon_weighted(&polys.body, mem);
        for t in &polys.tapes {
            self.coverage.add_polygon_weighted(t, tape_dn);
        }
        if let Some(b) = &polys.batten {
            self.coverage.add_polygon_weighted(b, tape_dn - mem);
        }
        self.signal.prepare(ww, wh);
        self.spans = vec![(0, 0); wh];
        for r in 0..wh {
            if let Some((c0, deposits)) = self.coverage.row_deposits(r) {
                let dst = self.signal.row(r, c0, c0 + deposits.len());
                let mut acc = 0.0;
                for (d, a) in dst.iter_mut().zip(deposits) {
                    acc += a;
                    *d = acc;
                }
                self.spans[r] = (c0, c0 + deposits.len());
            }
        }
        if radius > 0 {
            blur_sparse(
                &self.signal,
                &mut self.tmp,
                &mut self.out,
                ww,
                wh,
                scene.psf_sigma_px,
                radius,
                &mut self.spans,
            );
        }
        self.window = Some(Window {
            x0,
            y0,
            width: ww,
            height: wh,
        });
        Some(())
    }
}

/// Gaussian kernel of the given radius, normalised.
fn kernel(sigma: f64, radius: usize) -> Vec<f64> {
    let k: Vec<f64> = (0..=2 * radius)
        .map(|i| {
            let x = i as f64 - radius as f64;
            (-0.5 * x * x / (sigma * sigma)).exp()
        })
        .collect();
    let sum: f64 = k.iter().sum();
    k.into_iter().map(|v| v / sum).collect()
}

/// Separable blur restricted to each row's support (widened by the radius horizontally, and over
/// the rows within the radius vertically); `spans` becomes the blurred signal's support.
#[allow(clippy::too_many_arguments)]
fn blur_sparse(
    src: &Sparse,
    tmp: &mut Sparse,
    out: &mut Sparse,
    w: usize,
    h: usize,
    sigma: f64,
    radius: usize,
    spans: &mut [(usize, usize)],
) {
    let k = kernel(sigma, radius);
    tmp.prepare(w, h);
    out.prepare(w, h);
    let hspans: Vec<(usize, usize)> = spans
        .iter()
        .map(|&(a, b)| {
            if a >= b {
                (0, 0)
            } else {
                (a.saturating_sub(radius), (b + radius).min(w))
            }
        })
        .collect();
    for (y, &(a, b)) in hspans.iter().enumerate() {
        if a >= b {
            continue;
        }
        let row_src = &src.data[y * src.width..y * src.width + w];
        let dst = tmp.row(y, a, b);
        for (x, d) in (a..b).zip(dst.iter_mut()) {
            let mut acc = 0.0;
            if x >= radius && x + radius < w {
                for (kv, sv) in k.iter().zip(&row_src[x - radius..=x + radius]) {
                    acc += kv * sv;
                }
            } else {
                for (i, kv) in k.iter().enumerate() {
                    let xx = x as i64 + i as i64 - radius as i64;
                    if xx >= 0 && (xx as usize) < w {
                        acc += kv * row_src[xx as usize];
                    }
                }
            }
            *d = acc;
        }
    }
    for (y, span_out) in spans.iter_mut().enumerate().take(h) {
        let (mut a, mut b) = (usize::MAX, 0usize);
        let (r0, r1) = (y.saturating_sub(radius), (y + radius + 1).min(h));
        for span in &hspans[r0..r1] {
            if span.0 < span.1 {
                a = a.min(span.0);
                b = b.max(span.1);
            }
        }
        if a >= b {
            *span_out = (0, 0);
            continue;
        }
        let dst = out.row(y, a, b);
        for (i, kv) in k.iter().enumerate() {
            let yy = y as i64 + i as i64 - radius as i64;
            if yy < 0 || yy as usize >= h {
                continue;
            }
            let row = &tmp.data[yy as usize * tmp.width + a..yy as usize * tmp.width + b];
            for (d, t) in dst.iter_mut().zip(row) {
                *d += kv * t;
            }
        }
        *span_out = (a, b);
    }
}

/// Separable Gaussian blur (sigma px, kernel radius px) of a w x h row-major image, zero padded.
pub fn blur(src: &[f64], w: usize, h: usize, sigma: f64, radius: usize) -> Vec<f64> {
    let s = Sparse {
        data: src.to_vec(),
        width: w,
        written: Vec::new(),
    };
    let (mut tmp, mut out) = (Sparse::default(), Sparse::default());
    let mut spans = vec![(0, w); h];
    blur_sparse(&s, &mut tmp, &mut out, w, h, sigma, radius, &mut spans);
    out.data.truncate(w * h);
    out.data
}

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

/// An 8-bit preview of a frame (linear, full scale = the sensor's maximum).
pub fn preview(frame: &Frame, max_dn: u16) -> image::GrayImage {
    let scale = 255.0 / max_dn.max(1) as f64;
    image::GrayImage::from_fn(frame.width(), frame.height(), |x, y| {
        Luma([((frame.get_pixel(x, y).0[0] as f64) * scale)
            .round()
            .min(255.0) as u8])
    })
}
