//! One frame of the image loop, timed in one run: heliotwist (render + measure with the last
//! estimate as prior, buffers reused, as `simulate --sensor image` does: only the window the
//! measurement reads is rendered, the whole frame when it needs more; the whole-frame path is
//! timed too) against a baseline written
//! with OpenCV calls as a user would write it (the blade's outline filled anti-aliased with
//! `fill_poly` into an 8-bit frame, `randn` noise, then Canny and `fit_line` in the station's region
//! of interest). Nine rounds alternate the two; prints the ratio of each side's fastest round (the
//! machine's interference only ever slows a round), the medians, and every round's ratio.
//! Run: `cargo bench --bench loop`.
//!
//! The baseline's twist estimate (from the fitted edge lines' separation at the station) is a
//! timing stand-in: it is returned so the work is not optimised away, not scored.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Instant;

use heliotwist::camera::MountedCamera;
use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::measure::Measurer;
use heliotwist::render::Scene;
use heliotwist::render::{Frame, Renderer};
use heliotwist::scenario::Scenario;
use heliotwist::sensing::image::PriorTrack;
use opencv::core::{self, Mat, Point, Point2f, Rect, Scalar, Vector};
use opencv::prelude::*;

const FRAMES: usize = 120;
const ROUNDS: usize = 9;

/// heliotwist's side: the image sensor's path, buffers reused, the prior tracked.
struct Ours<'a> {
    measurer: &'a Measurer,
    scene: &'a Scene,
    renderer: Renderer,
    frame: Frame,
    // The prior as the image sensor predicts it: constant rate from the last two estimates.
    track: PriorTrack,
    count: u64,
    render_s: f64,
    whole: usize,
}

impl Ours<'_> {
    /// One frame: the window the measurement reads when there is a prior (`windowed`), else the
    /// whole frame.
    fn frame(&mut self, b: &DeformedBlade, seed: u64, windowed: bool) -> Option<f64> {
        let (measurer, camera, station) = (
            self.measurer,
            &self.measurer.camera,
            self.measurer.station_m,
        );
        let prior = self.track.prior_for(self.count);
        let window = prior
            .filter(|_| windowed)
            .and_then(|p| measurer.read_rects(p).map(|r| (p, r)));
        let m = match window.and_then(|(p, rect)| {
            let t = Instant::now();
            self.renderer.render_window_into(
                camera,
                b,
                self.scene,
                station,
                seed,
                &rect,
                &mut self.frame,
            );
            self.render_s += t.elapsed().as_secs_f64();
            measurer.measure_within(&self.frame, p, &rect)
        }) {
            Some(m) => m,
            None => {
                self.whole += 1;
                let t = Instant::now();
                self.renderer
                    .render_into(camera, b, self.scene, station, seed, &mut self.frame);
                self.render_s += t.elapsed().as_secs_f64();
                measurer.measure(&self.frame, prior)
            }
        };
        if let Ok(m) = &m {
            self.track.update(self.count, m.as_prior());
        }
        self.count += 1;
        black_box(m.map(|m| m.differential_twist_rad).ok())
    }

    /// Ten warm-up frames, then the timed ones: (ms a frame, ms of it rendering, whole frames).
    fn time(&mut self, blades: &[DeformedBlade], windowed: bool) -> (f64, f64, usize) {
        for (k, b) in blades.iter().enumerate().take(10) {
            self.frame(b, k as u64, windowed);
        }
        self.render_s = 0.0;
        self.whole = 0;
        let t = Instant::now();
        for (k, b) in blades.iter().enumerate().skip(10) {
            self.frame(b, k as u64, windowed);
        }
        let ms = |s: f64| 1e3 * s / FRAMES as f64;
        (ms(t.elapsed().as_secs_f64()), ms(self.render_s), self.whole)
    }
}

/// The OpenCV baseline, its buffers reused.
struct Baseline<'a> {
    camera: &'a MountedCamera,
    station: f64,
    size: (i32, i32),
    zero_width: f64,
    img: Mat,
    noise: Mat,
    noisy: Mat,
    signal: Mat,
    roi8: Mat,
    edges: Mat,
}

impl<'a> Baseline<'a> {
    fn new(camera: &'a MountedCamera, station: f64, flat: &DeformedBlade) -> opencv::Result<Self> {
        let (w, h) = (camera.model.width_px as i32, camera.model.height_px as i32);
        let e = camera
            .edge_pixels(&flat.edges_at(station))
            .both()
            .expect("in view");
        Ok(Self {
            camera,
            station,
            size: (w, h),
            zero_width: (e[0] - e[1]).norm(),
            img: Mat::new_rows_cols_with_default(h, w, core::CV_8U, Scalar::all(0.0))?,
            noise: Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0))?,
            noisy: Mat::default(),
            signal: Mat::default(),
            roi8: Mat::default(),
            edges: Mat::default(),
        })
    }

    /// The outline, 1/16 px sub-pixel vertices: the leading edge out, the trailing edge back.
    fn outline(&self, b: &DeformedBlade) -> Vector<Vector<Point>> {
        let spans: Vec<f64> = (0..=400).map(|i| 8.0 + 192.0 * i as f64 / 400.0).collect();
        let mut poly: Vector<Point> = Vector::new();
        let mut push = |s_m: f64, r: f64| {
            if let Ok(p) = self
                .camera
                .pixel_from_blade_unbounded(&b.point_in_blade(r, s_m))
            {
                poly.push(Point::new((p.x * 16.0) as i32, (p.y * 16.0) as i32));
            }
        };
        for &r in &spans {
            push(b.chord_m / 2.0, r);
        }
        for &r in spans.iter().rev() {
            push(-b.chord_m / 2.0, r);
        }
        let mut polys: Vector<Vector<Point>> = Vector::new();
        polys.push(poly);
        polys
    }

    /// One frame: fill, noise, Canny and a line fit to either edge in the station's region.
    fn frame(&mut self, b: &DeformedBlade) -> opencv::Result<f64> {
        self.img.set_to_def(&Scalar::all(0.0))?;
        let polys = self.outline(b);
        opencv::imgproc::fill_poly(
            &mut self.img,
            &polys,
            Scalar::all(145.0),
            opencv::imgproc::LINE_AA,
            4,
            Point::default(),
        )?;
        // Sensor: signal x 4 + dark 20 DN + Gaussian noise (2 DN read, shot noise ignored).
        self.img
            .convert_to(&mut self.signal, core::CV_32F, 4.0, 20.0)?;
        core::randn(&mut self.noise, &Scalar::all(0.0), &Scalar::all(2.0))?;
        core::add_def(&self.signal, &self.noise, &mut self.noisy)?;
        // The station's region of interest, edges, lines.
        let (w, h) = self.size;
        let e = self
            .camera
            .edge_pixels(&b.edges_at(self.station))
            .both()
            .expect("in view");
        let (x0, y0) = (
            (e[0].x.min(e[1].x) - 40.0).max(0.0),
            (e[0].y.min(e[1].y) - 40.0).max(0.0),
        );
        let (x1, y1) = (
            (e[0].x.max(e[1].x) + 40.0).min(w as f64 - 1.0),
            (e[0].y.max(e[1].y) + 40.0).min(h as f64 - 1.0),
        );
        let rect = Rect::new(x0 as i32, y0 as i32, (x1 - x0) as i32, (y1 - y0) as i32);
        let roi = Mat::roi(&self.noisy, rect)?;
        roi.convert_to(&mut self.roi8, core::CV_8U, 0.25, 0.0)?;
        opencv::imgproc::canny(&self.roi8, &mut self.edges, 20.0, 60.0, 3, false)?;
        let mut idx: Vector<Point> = Vector::new();
        core::find_non_zero(&self.edges, &mut idx)?;
        let mid = (e[0] + e[1].coords) / 2.0;
        let (mut le, mut te): (Vector<Point2f>, Vector<Point2f>) = (Vector::new(), Vector::new());
        for p in idx.iter() {
            let q = Point2f::new(p.x as f32 + x0 as f32, p.y as f32 + y0 as f32);
            if (q.x as f64) > mid.x {
                le.push(q)
            } else {
                te.push(q)
            }
        }
        let (a, c) = (fit(&le)?, fit(&te)?);
        let width = ((a[2] - c[2]).powi(2) + (a[3] - c[3]).powi(2)).sqrt() as f64;
        Ok((width / self.zero_width).clamp(-1.0, 1.0).acos())
    }

    /// Ten warm-up frames, then the timed ones: ms a frame.
    fn time(&mut self, blades: &[DeformedBlade]) -> opencv::Result<f64> {
        for b in blades.iter().take(10) {
            black_box(self.frame(b)?);
        }
        let t = Instant::now();
        for b in blades.iter().skip(10) {
            black_box(self.frame(b)?);
        }
        Ok(1e3 * t.elapsed().as_secs_f64() / FRAMES as f64)
    }
}

/// `fit_line` through the points (a point and a direction), zeros for fewer than two.
fn fit(pts: &Vector<Point2f>) -> opencv::Result<[f32; 4]> {
    let mut line = core::Vec4f::default();
    if pts.len() >= 2 {
        opencv::imgproc::fit_line(pts, &mut line, opencv::imgproc::DIST_L2, 0.0, 0.01, 0.01)?;
    }
    Ok([line[0], line[1], line[2], line[3]])
}

/// Every round's times.
#[derive(Default)]
struct Rounds {
    ours: Vec<f64>,
    renders: Vec<f64>,
    wholes: Vec<f64>,
    baselines: Vec<f64>,
    ratios: Vec<f64>,
    needed_whole: usize,
}

fn main() -> opencv::Result<()> {
    let s = Scenario::default();
    // The loop's own measurer (its sigma the textbook one: the loop reads only the twist).
    let measurer = s.loop_measurer().expect("default scenario");
    let camera = measurer.camera.clone();
    let scene = s.scene(camera.model.max_dn(), true);
    let geometry = s.blade_geometry();
    // Ten warm-up frames lead into the timed ones, so the prior is a continuation throughout.
    let blades: Vec<DeformedBlade> = (0..FRAMES + 10)
        .map(|k| {
            let amp = 10.0 * (k as f64 * 0.1).sin();
            DeformedBlade::from_profile(&geometry, TwistProfile::Collective, amp.to_radians())
        })
        .collect();
    let mut ours = Ours {
        measurer: &measurer,
        scene: &scene,
        renderer: Renderer::new(),
        frame: Frame::new(camera.model.width_px, camera.model.height_px),
        track: PriorTrack::default(),
        count: 0,
        render_s: 0.0,
        whole: 0,
    };
    let flat = DeformedBlade::from_profile(&geometry, TwistProfile::Uniform, 0.0);
    let mut baseline = Baseline::new(&camera, measurer.station_m, &flat)?;
    // Rounds alternate the two, so both see the same state of the machine. This machine is a
    // shared virtual one: now and then a round of either side runs 1.5-2 times slower, never
    // faster, so the fastest round of each side is the estimate of its own cost and their ratio
    // the figure; the medians and every round's ratio are printed beside it.
    let mut r = Rounds::default();
    for _ in 0..ROUNDS {
        let (ms, render_ms, whole) = ours.time(&blades, true);
        let (whole_ms, _, _) = ours.time(&blades, false);
        let base_ms = baseline.time(&blades)?;
        r.ours.push(ms);
        r.renders.push(render_ms);
        r.wholes.push(whole_ms);
        r.baselines.push(base_ms);
        r.ratios.push(base_ms / ms);
        r.needed_whole += whole;
    }
    report(r);
    Ok(())
}

/// The medians, ranges and the ratio of the fastest rounds.
fn report(mut r: Rounds) {
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("{lo:.3}-{hi:.3}")
    };
    println!("{ROUNDS} alternating rounds of {FRAMES} frames each; medians (range)");
    println!(
        "heliotwist frame (window render + measure with prior): {:.3} ms ({}; render {:.3} ms; {} of {} frames needed the whole frame)",
        median(&mut r.ours),
        range(&r.ours),
        median(&mut r.renders),
        r.needed_whole,
        ROUNDS * FRAMES
    );
    println!(
        "heliotwist frame, whole-frame render: {:.3} ms",
        median(&mut r.wholes)
    );
    println!(
        "OpenCV baseline (fill_poly AA, randn, Canny, fit_line): {:.3} ms ({})",
        median(&mut r.baselines),
        range(&r.baselines)
    );
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let each: Vec<String> = r.ratios.iter().map(|x| format!("{x:.1}")).collect();
    println!(
        "ratio baseline / heliotwist, fastest rounds: {:.1} ({:.3} ms / {:.3} ms); median of the rounds' ratios {:.1} ({}; rounds {})",
        fastest(&r.baselines) / fastest(&r.ours),
        fastest(&r.baselines),
        fastest(&r.ours),
        median(&mut r.ratios),
        range(&r.ratios),
        each.join(" ")
    );
}
