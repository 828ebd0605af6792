//! Which pixels a measurement from a prior reads: the rectangles a closed loop renders
//! ([`Measurer::read_rects`]) and, within them, the band the measurement's model describes
//! ([`Measurer::read_band`], what the intensity fit and the Cramer-Rao bound read).

use nalgebra::{Point2, Vector2};

use super::estimate::Prior;
use super::model::Measurer;
use super::types::{Edge, Params};
use crate::render::Rect;

/// The pixels a measurement from a prior reads, exactly: those within `profile_half_px` of
/// either edge's predicted curve over the span the edge fit samples (its window along the
/// edge) and inside that edge's loop window ([`Measurer::read_rects`]), in one rectangle per
/// edge around them (a pixel wider, for the intensity fit's response correction). [`Measurer::read_rects`]'s rectangles, larger for a loop's sake, also
/// hold the edges' images at spans well outside the fit's +/-18 m (the blade is seen nearly
/// edge-on: 30 m of span past the station is some 15 rows), where the fit's local cubic twist
/// does not describe the blade.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadBand {
    /// The rectangles (leading edge's band, trailing edge's band).
    pub rects: [Rect; 2],
    /// Per pixel of the rectangles, rectangle after rectangle, row-major: read or not.
    pub read: Vec<bool>,
    /// Each edge's predicted curve over the edge fit's span (px), the band's spine.
    pub curves: [Vec<Point2<f64>>; 2],
}

impl ReadBand {
    /// Every pixel of the rectangles with whether it is read, in the band's order.
    pub fn pixels(&self) -> impl Iterator<Item = ((u32, u32), bool)> + '_ {
        self.rects
            .iter()
            .flat_map(|r| {
                (r.y0..r.y0 + r.height)
                    .flat_map(move |v| (r.x0..r.x0 + r.width).map(move |u| (u, v)))
            })
            .zip(self.read.iter().copied())
    }

    /// How far along edge `edge`'s curve (0 leading, 1 trailing; px of arc from its first
    /// sample) the foot of the perpendicular from `q` lies; None when it falls beyond the curve.
    pub fn along(&self, edge: usize, q: Point2<f64>) -> Option<f64> {
        let mut arc = 0.0;
        let mut best: Option<(f64, f64)> = None;
        for s in self.curves[edge].windows(2) {
            let d = s[1] - s[0];
            let len = d.norm();
            if len > 0.0 {
                let t = (q - s[0]).dot(&d) / (len * len);
                if (0.0..=1.0).contains(&t) {
                    let dist = (q - s[0] - d * t).norm();
                    if best.is_none_or(|(b, _)| dist < b) {
                        best = Some((dist, arc + t * len));
                    }
                }
            }
            arc += len;
        }
        best.map(|(_, a)| a)
    }

    /// Pixels read.
    pub fn count(&self) -> usize {
        self.read.iter().filter(|&&r| r).count()
    }
}

/// Samples along each edge's predicted curve for the band (its polyline's vertices).
const BAND_SAMPLES: usize = 48;

impl Measurer {
    /// The pixels a measurement from `prior` reads ([`ReadBand`]); None when an edge is out of
    /// view.
    pub fn read_band(&self, prior: Prior) -> Option<ReadBand> {
        let p = Params::from_prior(&prior);
        let half_px = self.config.profile_half_px;
        let (w, h) = (self.camera.model.width_px, self.camera.model.height_px);
        let mut rects = [Rect::EMPTY; 2];
        let mut read = Vec::new();
        let mut curves: [Vec<Point2<f64>>; 2] = [Vec::new(), Vec::new()];
        let windows = self.read_rects(prior)?;
        for (((slot, edge), window), spine) in rects
            .iter_mut()
            .zip(Edge::BOTH)
            .zip(windows)
            .zip(curves.iter_mut())
        {
            let half = self.span_for_px(edge, &p, self.window_px(edge, &p));
            let curve = self
                .span_samples(half, BAND_SAMPLES)
                .into_iter()
                .map(|r| self.edge_px(edge, r, &p))
                .collect::<Option<Vec<_>>>()?;
            // The curve's box widened by the band and one pixel more (the intensity fit's
            // response correction reads each band pixel's neighbours).
            let tight = bounding_rect(&curve, half_px + 1.0, (w, h), 2.0)?;
            // Within the loop's window along the edge's tangent: where the curve bends out of
            // it toward the window's ends (the edge's image turns toward the vanishing point,
            // most at the far stations), the edge fit's profiles do not reach, and those pixels
            // made the intensity fit's sigma fail along the span (99 % points of 3.3-6.6
            // instead of 2.3-2.9 on filtered frames).
            *slot = intersection(tight, window)?;
            // Within half_px of a segment, the foot of the perpendicular on it.
            let near = |q: Point2<f64>| {
                curve.windows(2).any(|s| {
                    let d = s[1] - s[0];
                    let len2 = d.norm_squared();
                    let t = (q - s[0]).dot(&d) / len2;
                    len2 > 0.0 && (0.0..=1.0).contains(&t) && (q - s[0] - d * t).norm() <= half_px
                })
            };
            let r = *slot;
            read.extend((r.y0..r.y0 + r.height).flat_map(|v| {
                (r.x0..r.x0 + r.width).map(move |u| near(Point2::new(f64::from(u), f64::from(v))))
            }));
            *spine = curve;
        }
        Some(ReadBand {
            rects,
            read,
            curves,
        })
    }

    /// The pixels a measurement from `prior` reads, one rectangle per edge (leading, trailing),
    /// with room for the fit's second pass to move the edges by 2 deg of twist (and 4 px
    /// besides): the windows a closed loop needs rendered. None when the prior puts an edge out
    /// of view. (The blade's inside between the edges, ~60 % of one rectangle over both, is never
    /// read.)
    pub fn read_rects(&self, prior: Prior) -> Option<[Rect; 2]> {
        let (w, h) = (self.camera.model.width_px, self.camera.model.height_px);
        let half = self.config.profile_half_px;
        let mut rects = [Rect::EMPTY; 2];
        for (slot, edge) in rects.iter_mut().zip(Edge::BOTH) {
            let mut corners = Vec::with_capacity(12);
            for dtheta in [-2f64, 0.0, 2.0] {
                let p = Params {
                    theta: prior.differential_twist_rad + dtheta.to_radians(),
                    ..Params::from_prior(&prior)
                };
                let (q0, t) = self.edge_frame(edge, &p)?;
                let along = self.window_px(edge, &p) + self.config.spacing_px;
                let n = Vector2::new(-t.y, t.x);
                for a in [-along, along] {
                    for b in [-half, half] {
                        corners.push(q0 + t * a + n * b);
                    }
                }
            }
            *slot = bounding_rect(&corners, 4.0, (w, h), 3.0)?;
        }
        Some(rects)
    }
}

/// The pixels two rectangles share; None when none.
fn intersection(a: Rect, b: Rect) -> Option<Rect> {
    let (x0, y0) = (a.x0.max(b.x0), a.y0.max(b.y0));
    let (x1, y1) = (
        (a.x0 + a.width).min(b.x0 + b.width),
        (a.y0 + a.height).min(b.y0 + b.height),
    );
    (x1 > x0 && y1 > y0).then_some(Rect {
        x0,
        y0,
        width: x1 - x0,
        height: y1 - y0,
    })
}

/// The pixels' rectangle around `points` widened by `margin` (px) and clamped to a `w` x `h`
/// frame; None when less than `min_side` px of it is left either way.
fn bounding_rect(
    points: &[Point2<f64>],
    margin: f64,
    (w, h): (u32, u32),
    min_side: f64,
) -> Option<Rect> {
    let (mut x0, mut y0, mut x1, mut y1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for q in points {
        (x0, y0, x1, y1) = (x0.min(q.x), y0.min(q.y), x1.max(q.x), y1.max(q.y));
    }
    let (x0, y0) = (
        (x0 - margin).floor().max(0.0),
        (y0 - margin).floor().max(0.0),
    );
    let (x1, y1) = (
        (x1 + margin).ceil().min(f64::from(w)),
        (y1 + margin).ceil().min(f64::from(h)),
    );
    (x1 > x0 + min_side && y1 > y0 + min_side).then_some(Rect {
        x0: x0 as u32,
        y0: y0 as u32,
        width: (x1 - x0) as u32,
        height: (y1 - y0) as u32,
    })
}
