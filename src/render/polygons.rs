//! The blade's outline in the image: the membrane, edge tapes and batten as pixel polygons,
//! sampled uniformly in 1/r along the span so each segment spans about the same image length.

use nalgebra::Point2;

use super::scene::Scene;
use crate::camera::MountedCamera;
use crate::geometry::{scallop_inset_m, DeformedBlade};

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

/// Project a chordwise line `s_of_r(r)` along the spans; None if any point is behind the camera.
fn curve(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    span: &[f64],
    s_of_r: impl Fn(f64) -> f64,
) -> Option<Vec<Point2<f64>>> {
    let projector = camera.projector();
    span.iter()
        .map(|&r| {
            projector
                .pixel_unbounded(&blade.point_in_blade(r, s_of_r(r)))
                .ok()
        })
        .collect()
}

/// The blade's polygons in pixels: (membrane body, edge tapes, batten).
pub(super) struct Polygons {
    pub(super) body: Vec<Point2<f64>>,
    pub(super) tapes: Vec<Vec<Point2<f64>>>,
    pub(super) batten: Option<Vec<Point2<f64>>>,
}

pub(super) fn polygons(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
) -> Option<Polygons> {
    let span_m = blade.coning.span_m;
    let half = blade.chord_m / 2.0;
    let tape = scene.edge_tape_width_m.clamp(0.0, half);
    let samples = spans(near_span_m(camera, blade), span_m, EDGE_SAMPLES);
    // A chordwise line `s_m` from the edge (sign: which edge), following the edge's scallop.
    let inset = |r: f64| scallop_inset_m(scene.rung_spacing_m, scene.edge_scallop_m, r);
    let curve_at = |s_m: f64| {
        if scene.edge_scallop_m == 0.0 {
            return curve(camera, blade, &samples, |_| s_m);
        }
        let (sign, from_edge) = (s_m.signum(), half - s_m.abs());
        curve(camera, blade, &samples, |r| {
            sign * (half - inset(r) - from_edge)
        })
    };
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
