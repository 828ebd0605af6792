//! The blade's outline in the image: the membrane, edge tapes and batten as pixel polygons,
//! sampled uniformly in 1/r along the span so each segment spans about the same image length.

use nalgebra::Point2;

use super::scene::Scene;
use crate::camera::MountedCamera;
use crate::geometry::{scallop_inset_m, DeformedBlade};

/// Nearest span sampled for the blade's polygons (m); it projects below the frame.
/// The nearest span sampled, as a share of the span (2 m of the thesis's 200 m blade).
const NEAR_SPAN_SHARE: f64 = 0.01;
/// Samples along each edge curve (uniform in 1/r, in which the projected edge is nearly linear).
const EDGE_SAMPLES: usize = 800;

/// Spans from `near` to `far`, uniform in 1/r.
fn spans(near: f64, far: f64, n: usize) -> Vec<f64> {
    let (a, b) = (1.0 / near, 1.0 / far);
    (0..=n)
        .map(|k| 1.0 / (a + (b - a) * k as f64 / n as f64))
        .collect()
}

/// Every `COARSE`-th sample is projected first; with a row range, only the coarse intervals that
/// may reach it are filled in with their samples.
const COARSE: usize = 16;
const _: () = assert!(EDGE_SAMPLES.is_multiple_of(COARSE));
/// Rows (px) added to each coarse interval's reach besides its bend: the pixel's half height and
/// the rounding of the caller's row range.
const REACH_PX: f64 = 2.0;

/// A bounding box (xmin, ymin, xmax, ymax, px) holding nothing yet.
pub(super) const EMPTY_BOUNDS: [f64; 4] = [
    f64::INFINITY,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NEG_INFINITY,
];

/// The bounding box `b` grown to hold `p`.
pub(super) fn grow_bounds(b: [f64; 4], p: &Point2<f64>) -> [f64; 4] {
    [b[0].min(p.x), b[1].min(p.y), b[2].max(p.x), b[3].max(p.y)]
}

/// Project a chordwise line `s_of_r(r)` along the spans; None if any point is behind the camera.
///
/// With `rows` (the image rows, px, whose pixels the caller needs) the samples of a coarse interval
/// are projected only if the interval may reach those rows; elsewhere the curve runs straight from
/// one coarse sample to the next. The samples kept are the same points as the full curve's, so
/// every segment that crosses those rows is the full curve's segment, and the pixels in them come
/// out the same (the coverage of a row depends only on the segments crossing it). An interval's
/// reach is its end rows widened by `REACH_PX` plus twice the largest second difference of the
/// coarse rows at its ends: a smooth curve strays from its chord by about a second difference / 8
/// (a parabola's sagitta), so the widening is 16 times that.
///
/// Returns the points and the bounding box of the coarse samples (xmin, ymin, xmax, ymax), which
/// is the same whether or not `rows` is given.
fn curve(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    span: &[f64],
    s_of_r: impl Fn(f64) -> f64,
    rows: Option<(f64, f64)>,
) -> Option<(Vec<Point2<f64>>, [f64; 4])> {
    let projector = camera.projector();
    let at = |i: usize| {
        let r = span[i];
        projector
            .pixel_unbounded(&blade.point_in_blade(r, s_of_r(r)))
            .ok()
    };
    let coarse: Vec<Point2<f64>> = (0..span.len())
        .step_by(COARSE)
        .map(at)
        .collect::<Option<_>>()?;
    let bounds = coarse.iter().fold(EMPTY_BOUNDS, grow_bounds);
    let Some((top, bottom)) = rows else {
        return Some(((0..span.len()).map(at).collect::<Option<_>>()?, bounds));
    };
    let bend = |j: usize| {
        if j == 0 || j + 1 >= coarse.len() {
            0.0
        } else {
            (coarse[j - 1].y - 2.0 * coarse[j].y + coarse[j + 1].y).abs()
        }
    };
    let mut out = Vec::with_capacity(coarse.len() + 4 * COARSE);
    for k in 0..coarse.len() - 1 {
        let (a, b) = (coarse[k].y, coarse[k + 1].y);
        let reach = REACH_PX + 2.0 * bend(k).max(bend(k + 1));
        out.push(coarse[k]);
        if a.min(b) - reach <= bottom && a.max(b) + reach >= top {
            for i in k * COARSE + 1..(k + 1) * COARSE {
                out.push(at(i)?);
            }
        }
    }
    out.extend(coarse.last());
    Some((out, bounds))
}

/// The blade's polygons in pixels: (membrane body, edge tapes, batten).
pub(super) struct Polygons {
    pub(super) body: Vec<Point2<f64>>,
    pub(super) tapes: Vec<Vec<Point2<f64>>>,
    pub(super) batten: Option<Vec<Point2<f64>>>,
    /// The bounding box (xmin, ymin, xmax, ymax, px) of the edge curves' coarse samples: the same
    /// with or without a row range.
    pub(super) coarse_bounds: [f64; 4],
}

pub(super) fn polygons(
    camera: &MountedCamera,
    blade: &DeformedBlade,
    scene: &Scene,
    station_m: f64,
    rows: Option<(f64, f64)>,
) -> Option<Polygons> {
    let span_m = blade.coning.span_m;
    let half = blade.chord_m / 2.0;
    let tape = scene.edge_tape_width_m.clamp(0.0, half);
    let samples = spans(near_span_m(camera, blade), span_m, EDGE_SAMPLES);
    // A chordwise line `s_m` from the edge (sign: which edge), following the edge's scallop.
    let inset = |r: f64| scallop_inset_m(scene.rung_spacing_m, scene.edge_scallop_m, r);
    let mut coarse_bounds = EMPTY_BOUNDS;
    let mut curve_at = |s_m: f64| {
        let (points, b) = if scene.edge_scallop_m == 0.0 {
            curve(camera, blade, &samples, |_| s_m, rows)?
        } else {
            let (sign, from_edge) = (s_m.signum(), half - s_m.abs());
            curve(
                camera,
                blade,
                &samples,
                |r| sign * (half - inset(r) - from_edge),
                rows,
            )?
        };
        coarse_bounds = [
            coarse_bounds[0].min(b[0]),
            coarse_bounds[1].min(b[1]),
            coarse_bounds[2].max(b[2]),
            coarse_bounds[3].max(b[3]),
        ];
        Some(points)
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
        coarse_bounds,
    })
}

/// The nearest span worth sampling: where the blade's centreline leaves the bottom of the frame by
/// a margin (found by bisection; the centreline's image row falls monotonically with span), or
/// `NEAR_SPAN_SHARE` of the span if it never does. Nearer sections are below the frame and are clipped anyway.
pub(super) fn near_span_m(camera: &MountedCamera, blade: &DeformedBlade) -> f64 {
    let span = blade.coning.span_m;
    let margin_row = camera.model.height_px as f64 + 20.0 + blade.chord_m * camera.model.fy / span;
    let below = |r: f64| {
        camera
            .pixel_from_blade_unbounded(&blade.point_in_blade(r, 0.0))
            .map_or(true, |p| p.y > margin_row)
    };
    let nearest = span / (1.0 / NEAR_SPAN_SHARE);
    let (mut lo, mut hi) = (nearest, span);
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
    (lo * 0.9).max(nearest)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BladeGeometry, Coning, TwistProfile};

    /// The reach given to each coarse interval covers the rows its fine samples actually take,
    /// four times over, on blades twisted to +/-30 deg (collective and cyclic) at one and four
    /// times the solar pressure's coning: the fine samples, computed here in full, never stray
    /// from their interval's end rows by more than a quarter of its reach.
    #[test]
    fn coarse_reach_covers_the_fine_samples() {
        let camera = crate::camera::thesis_camera();
        let mut worst: f64 = 0.0;
        for pressure in [9.23e-7, 4.0 * 9.23e-7] {
            let geometry = BladeGeometry {
                elements: 19,
                chord_m: 0.75,
                coning: Coning {
                    solar_pressure_pa: pressure,
                    thickness_m: 2.5e-6,
                    density_kg_m3: 1500.0,
                    spin_rate_rad_s: std::f64::consts::PI / 90.0,
                    span_m: 200.0,
                    tip_tension_n_per_m: 0.0,
                },
            };
            for profile in [TwistProfile::Collective, TwistProfile::Cyclic] {
                for deg in [-30.0f64, -5.0, 0.0, 12.0, 30.0] {
                    let blade = DeformedBlade::from_profile(&geometry, profile, deg.to_radians());
                    let samples = spans(near_span_m(&camera, &blade), 200.0, EDGE_SAMPLES);
                    for s_m in [0.375, -0.375] {
                        let (fine, _) =
                            curve(&camera, &blade, &samples, |_| s_m, None).expect("in front");
                        let coarse: Vec<f64> = fine.iter().step_by(COARSE).map(|p| p.y).collect();
                        for k in 0..coarse.len() - 1 {
                            let bend = |j: usize| {
                                if j == 0 || j + 1 >= coarse.len() {
                                    0.0
                                } else {
                                    (coarse[j - 1] - 2.0 * coarse[j] + coarse[j + 1]).abs()
                                }
                            };
                            let reach = REACH_PX + 2.0 * bend(k).max(bend(k + 1));
                            let (lo, hi) =
                                (coarse[k].min(coarse[k + 1]), coarse[k].max(coarse[k + 1]));
                            for p in &fine[k * COARSE..=(k + 1) * COARSE] {
                                let stray = (lo - p.y).max(p.y - hi).max(0.0);
                                worst = worst.max(stray / reach);
                            }
                        }
                    }
                }
            }
        }
        assert!(worst < 0.25, "a fine sample strays {worst:.3} of its reach");
    }
}
