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

use heliotwist::geometry::{DeformedBlade, TwistProfile};
use heliotwist::render::{Frame, Renderer};
use heliotwist::scenario::Scenario;
use heliotwist::sensing::image::PriorTrack;
use opencv::core::{self, Mat, Point, Point2f, Rect, Scalar, Vector};
use opencv::prelude::*;

const FRAMES: usize = 120;
const ROUNDS: usize = 9;

fn main() -> opencv::Result<()> {
    let s = Scenario::default();
    // The loop's own measurer (its sigma the textbook one: the loop reads only the twist).
    let measurer = s.loop_measurer().expect("default scenario");
    let camera = measurer.camera.clone();
    let scene = s.scene(camera.model.max_dn(), true);
    let geometry = s.blade_geometry();
    let station = measurer.station_m;
    // Ten warm-up frames lead into the timed ones, so the prior is a continuation throughout.
    let blades: Vec<DeformedBlade> = (0..FRAMES + 10)
        .map(|k| {
            let amp = 10.0 * (k as f64 * 0.1).sin();
            DeformedBlade::from_profile(&geometry, TwistProfile::Collective, amp.to_radians())
        })
        .collect();

    // heliotwist.
    let mut renderer = Renderer::new();
    let mut frame = Frame::new(camera.model.width_px, camera.model.height_px);
    // The prior as the image sensor predicts it: constant rate from the last two estimates.
    let mut track = PriorTrack::default();
    let mut count = 0u64;
    let render_s = std::cell::Cell::new(0.0);
    let whole = std::cell::Cell::new(0usize);
    let mut run_ours = |b: &DeformedBlade, seed: u64, windowed: bool| {
        let prior = track.prior_for(count);
        let window = prior
            .filter(|_| windowed)
            .and_then(|p| measurer.read_rects(p).map(|r| (p, r)));
        let m = match window.and_then(|(p, rect)| {
            let t = Instant::now();
            renderer.render_window_into(&camera, b, &scene, station, seed, &rect, &mut frame);
            render_s.set(render_s.get() + t.elapsed().as_secs_f64());
            measurer.measure_within(&frame, p, &rect)
        }) {
            Some(m) => m,
            None => {
                whole.set(whole.get() + 1);
                let t = Instant::now();
                renderer.render_into(&camera, b, &scene, station, seed, &mut frame);
                render_s.set(render_s.get() + t.elapsed().as_secs_f64());
                measurer.measure(&frame, prior)
            }
        };
        if let Ok(m) = &m {
            track.update(count, m.as_prior());
        }
        count += 1;
        black_box(m.map(|m| m.differential_twist_rad).ok())
    };
    let mut time_ours = |windowed: bool| {
        for (k, b) in blades.iter().enumerate().take(10) {
            run_ours(b, k as u64, windowed);
        }
        render_s.set(0.0);
        whole.set(0);
        let t = Instant::now();
        for (k, b) in blades.iter().enumerate().skip(10) {
            run_ours(b, k as u64, windowed);
        }
        let ms = |s: f64| 1e3 * s / FRAMES as f64;
        (
            ms(t.elapsed().as_secs_f64()),
            ms(render_s.get()),
            whole.get(),
        )
    };

    // The OpenCV baseline.
    let (w, h) = (camera.model.width_px as i32, camera.model.height_px as i32);
    let zero_width = {
        let flat = DeformedBlade::from_profile(&geometry, TwistProfile::Uniform, 0.0);
        let e = camera
            .edge_pixels(&flat.edges_at(station))
            .both()
            .expect("in view");
        (e[0] - e[1]).norm()
    };
    let mut img = Mat::new_rows_cols_with_default(h, w, core::CV_8U, Scalar::all(0.0))?;
    let mut noise = Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0))?;
    let mut noisy = Mat::default();
    let mut signal = Mat::default();
    let mut roi8 = Mat::default();
    let mut edges = Mat::default();
    let mut run_baseline = |b: &DeformedBlade| -> opencv::Result<f64> {
        img.set_to_def(&Scalar::all(0.0))?;
        // The outline, 1/16 px sub-pixel vertices: the leading edge out, the trailing edge back.
        let spans: Vec<f64> = (0..=400).map(|i| 8.0 + 192.0 * i as f64 / 400.0).collect();
        let mut poly: Vector<Point> = Vector::new();
        let mut push = |s_m: f64, r: f64| {
            if let Ok(p) = camera.pixel_from_blade_unbounded(&b.point_in_blade(r, s_m)) {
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
        opencv::imgproc::fill_poly(
            &mut img,
            &polys,
            Scalar::all(145.0),
            opencv::imgproc::LINE_AA,
            4,
            Point::default(),
        )?;
        // Sensor: signal x 4 + dark 20 DN + Gaussian noise (2 DN read, shot noise ignored).
        img.convert_to(&mut signal, core::CV_32F, 4.0, 20.0)?;
        core::randn(&mut noise, &Scalar::all(0.0), &Scalar::all(2.0))?;
        core::add_def(&signal, &noise, &mut noisy)?;
        // The station's region of interest, edges, lines.
        let e = camera
            .edge_pixels(&b.edges_at(station))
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
        let roi = Mat::roi(&noisy, rect)?;
        roi.convert_to(&mut roi8, core::CV_8U, 0.25, 0.0)?;
        opencv::imgproc::canny(&roi8, &mut edges, 20.0, 60.0, 3, false)?;
        let mut idx: Vector<Point> = Vector::new();
        core::find_non_zero(&edges, &mut idx)?;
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
        let fit = |pts: &Vector<Point2f>| -> opencv::Result<[f32; 4]> {
            let mut line = core::Vec4f::default();
            if pts.len() >= 2 {
                opencv::imgproc::fit_line(
                    pts,
                    &mut line,
                    opencv::imgproc::DIST_L2,
                    0.0,
                    0.01,
                    0.01,
                )?;
            }
            Ok([line[0], line[1], line[2], line[3]])
        };
        let (a, c) = (fit(&le)?, fit(&te)?);
        let width = ((a[2] - c[2]).powi(2) + (a[3] - c[3]).powi(2)).sqrt() as f64;
        Ok((width / zero_width).clamp(-1.0, 1.0).acos())
    };
    let mut time_baseline = || -> opencv::Result<f64> {
        for b in blades.iter().take(10) {
            black_box(run_baseline(b)?);
        }
        let t = Instant::now();
        for b in blades.iter().skip(10) {
            black_box(run_baseline(b)?);
        }
        Ok(1e3 * t.elapsed().as_secs_f64() / FRAMES as f64)
    };
    // Rounds alternate the two, so both see the same state of the machine. This machine is a
    // shared virtual one: now and then a round of either side runs 1.5-2 times slower, never
    // faster, so the fastest round of each side is the estimate of its own cost and their ratio
    // the figure; the medians and every round's ratio are printed beside it.
    let (mut ours, mut renders, mut wholes, mut baselines, mut ratios) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut needed_whole = 0;
    for _ in 0..ROUNDS {
        let (ms, render_ms, whole) = time_ours(true);
        let (whole_ms, _, _) = time_ours(false);
        let base_ms = time_baseline()?;
        ours.push(ms);
        renders.push(render_ms);
        wholes.push(whole_ms);
        baselines.push(base_ms);
        ratios.push(base_ms / ms);
        needed_whole += whole;
    }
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
        "heliotwist frame (window render + measure with prior): {:.3} ms ({}; render {:.3} ms; {needed_whole} of {} frames needed the whole frame)",
        median(&mut ours),
        range(&ours),
        median(&mut renders),
        ROUNDS * FRAMES
    );
    println!(
        "heliotwist frame, whole-frame render: {:.3} ms",
        median(&mut wholes)
    );
    println!(
        "OpenCV baseline (fill_poly AA, randn, Canny, fit_line): {:.3} ms ({})",
        median(&mut baselines),
        range(&baselines)
    );
    let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let each: Vec<String> = ratios.iter().map(|r| format!("{r:.1}")).collect();
    println!(
        "ratio baseline / heliotwist, fastest rounds: {:.1} ({:.3} ms / {:.3} ms); median of the rounds' ratios {:.1} ({}; rounds {})",
        fastest(&baselines) / fastest(&ours),
        fastest(&baselines),
        fastest(&ours),
        median(&mut ratios),
        range(&ratios),
        each.join(" ")
    );
    Ok(())
}
