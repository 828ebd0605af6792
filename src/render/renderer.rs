//! The frame renderer: exact-coverage polygons, PSF, then the sensor's noise, into a reused frame.

use super::frame::Frame;
use super::noise::{Rng, SensorNoise};
use super::polygons::polygons;
use super::psf::{blur_sparse, Sparse};
use super::raster::Coverage;
use super::scene::{Scene, SignalWindow};
use crate::camera::MountedCamera;
use crate::geometry::DeformedBlade;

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
            spans: self.spans.iter().map(|&(a, b)| a..b.max(a)).collect(),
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
