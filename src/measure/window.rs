//! The closed loop's window: which pixels a measurement from a prior reads, and the measurement
//! that reads only those (so the loop renders only them).

use nalgebra::Vector2;

use super::estimate::{InvalidReason, MeasureResult, Prior, Rejection};
use super::model::Measurer;
use super::pipeline::reject;
use super::sample::ReadLimit;
use super::types::{Edge, Params};
use crate::render::{Frame, Rect};

impl Measurer {
    /// The pixels a measurement from `prior` reads, one rectangle per edge (leading, trailing),
    /// with room for the fit's second pass to move the edges by 2 deg of twist (and 4 px
    /// besides): the windows a closed loop needs rendered. None when the prior puts an edge out
    /// of view. (The blade's inside between the edges, ~60 % of one rectangle over both, is never
    /// read.)
    pub fn read_rects(&self, prior: Prior) -> Option<[Rect; 2]> {
        let (w, h) = (self.camera.model.width_px, self.camera.model.height_px);
        let half = self.config.profile_half_px;
        let mut rects = [Rect {
            x0: 0,
            y0: 0,
            width: 0,
            height: 0,
        }; 2];
        for (slot, edge) in rects.iter_mut().zip(Edge::BOTH) {
            let (mut x0, mut y0, mut x1, mut y1) = (
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            );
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
                        let c = q0 + t * a + n * b;
                        x0 = x0.min(c.x);
                        x1 = x1.max(c.x);
                        y0 = y0.min(c.y);
                        y1 = y1.max(c.y);
                    }
                }
            }
            let margin = 4.0;
            let (x0, y0) = (
                (x0 - margin).floor().max(0.0),
                (y0 - margin).floor().max(0.0),
            );
            let (x1, y1) = (
                (x1 + margin).ceil().min(w as f64),
                (y1 + margin).ceil().min(h as f64),
            );
            if !(x1 > x0 + 3.0 && y1 > y0 + 3.0) {
                return None;
            }
            *slot = Rect {
                x0: x0 as u32,
                y0: y0 as u32,
                width: (x1 - x0) as u32,
                height: (y1 - y0) as u32,
            };
        }
        Some(rects)
    }

    /// Measure from `prior` reading only the pixels of `rects` (the rest of `frame` may be
    /// stale): the same result as [`Measurer::measure`] whenever it returns one. None when the
    /// measurement would read outside them or needs the whole-region search: render the full
    /// frame then.
    pub fn measure_within(
        &self,
        frame: &Frame,
        prior: Prior,
        rects: &[Rect],
    ) -> Option<MeasureResult> {
        if frame.dimensions() != (self.camera.model.width_px, self.camera.model.height_px) {
            return Some(self.measure(frame, Some(prior)));
        }
        let limit = ReadLimit {
            rects: rects.to_vec(),
            escaped: std::cell::Cell::new(false),
        };
        let result = self.measure_from_limited(frame, prior, false, Some(&limit));
        if limit.escaped.get() {
            return None;
        }
        match &result {
            Err(Rejection {
                reason:
                    InvalidReason::WeakEdges { .. }
                    | InvalidReason::FitFailed { .. }
                    | InvalidReason::NoEdges,
                ..
            }) if self.config.search_on_failure => None,
            Err(Rejection {
                reason: InvalidReason::NoEdges,
                quality,
            }) => Some(reject(InvalidReason::NoEdges, *quality)),
            _ => Some(result),
        }
    }
}
