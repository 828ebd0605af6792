//! The closed loop's window: the measurement that reads only the pixels of
//! [`Measurer::read_rects`] (so the loop renders only them).

use super::estimate::{InvalidReason, MeasureResult, Prior, Rejection};
use super::model::Measurer;
use super::pipeline::reject;
use super::sample::ReadLimit;
use crate::render::{Frame, Rect};

impl Measurer {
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
