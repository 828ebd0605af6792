//! The whole-region search: when the prior does not find the edges, the best (twist, coning) by
//! OpenCV's Sobel gradient along the predicted edges, coarse to fine.

use super::estimate::Prior;
use super::model::Measurer;
use super::types::{Edge, Params};
use crate::cv::{sobel_magnitude, sobel_magnitude_decimated, GradientWindow, PixelWindow};
use crate::render::Frame;

impl Measurer {
    /// The whole-region search: the best (twist, pressure) by the smoothed Sobel gradient along
    /// the predicted edges, first on a coarse grid over everything the station can look like
    /// (-85 to 85 deg, 0 to 1.2e-5 Pa) on a 4x decimated gradient, then on a fine grid around the
    /// best with 1.5 px smoothing at full resolution. The coarse grid is scored sparsely first
    /// (every other twist, every fourth pressure, then the full spacing around the best four);
    /// `exhaustive` scores all of it. None if nothing resembling edges is found.
    pub(super) fn search(&self, frame: &Frame, exhaustive: bool) -> Option<Prior> {
        let deg = std::f64::consts::PI / 180.0;
        let coarse_t: Vec<f64> = (-34..=34).map(|k| 2.5 * k as f64 * deg).collect();
        let coarse_p: Vec<f64> = (0..=80).map(|k| 0.15e-6 * k as f64).collect();
        let window = self.search_window(frame, &coarse_t, &coarse_p)?;
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        // Coarse: the gradient on a decimated window (two halvings smooth as a 4 px Gaussian does,
        // on 1/16 of the pixels), as long as the chord stays 12 pyramid pixels wide; at a far
        // station, where it does not, the full-resolution gradient with the 4 px Gaussian.
        let flat = Params::uniform(0.0, self.coning.solar_pressure_pa);
        let chord_px = match (
            self.edge_px(Edge::Leading, self.station_m, &flat),
            self.edge_px(Edge::Trailing, self.station_m, &flat),
        ) {
            (Some(a), Some(b)) => (a - b).norm(),
            _ => 0.0,
        };
        let g4 = if chord_px >= 48.0 {
            sobel_magnitude_decimated(frame.as_raw(), w, h, window, 2).ok()?
        } else if chord_px >= 24.0 {
            sobel_magnitude_decimated(frame.as_raw(), w, h, window, 1).ok()?
        } else {
            sobel_magnitude(frame.as_raw(), w, h, window, 4.0).ok()?
        };
        // The coarse grid in two levels: every other twist and every fourth pressure of it, then
        // the full coarse spacing around the best few (the 4 px smoothing makes the score vary
        // over several grid steps, so the sparse level lands in the right basin).
        let sparse_t: Vec<f64> = coarse_t.iter().step_by(2).copied().collect();
        let sparse_p: Vec<f64> = coarse_p.iter().step_by(4).copied().collect();
        let candidates = if exhaustive {
            // Every coarse point (the first search's sparse level can step over a near station's
            // edges, which move by tens of pixels per grid step).
            self.grid_top(&g4, &coarse_t, &coarse_p, 1)
        } else {
            self.grid_top(&g4, &sparse_t, &sparse_p, 4)
        };
        let mut best: Option<(f64, Prior)> = None;
        for (_, c) in candidates {
            let near_t: Vec<f64> = coarse_t
                .iter()
                .copied()
                .filter(|t| (t - c.differential_twist_rad).abs() <= 2.6 * 2.5 * deg)
                .collect();
            let near_p: Vec<f64> = coarse_p
                .iter()
                .copied()
                .filter(|p| (p - c.solar_pressure_pa).abs() <= 4.1 * 0.15e-6)
                .collect();
            if let Some(found) = self.grid_best(&g4, &near_t, &near_p) {
                if best.is_none_or(|(b, _)| found.0 > b) {
                    best = Some(found);
                }
            }
        }
        let (s1, p1) = best?;
        if s1 < 0.1 * self.config.min_contrast_dn {
            return None;
        }
        let fine_t: Vec<f64> = (-10..=10)
            .map(|k| p1.differential_twist_rad + 0.25 * k as f64 * deg)
            .collect();
        let fine_p: Vec<f64> = (-10..=10)
            .map(|k| (p1.solar_pressure_pa + 0.02e-6 * k as f64).max(0.0))
            .collect();
        // Fine: full resolution, only where the fine grid's edges can lie.
        let fine_window = self.search_window(frame, &fine_t, &fine_p)?;
        let g1 = sobel_magnitude(frame.as_raw(), w, h, fine_window, 1.5).ok()?;
        let (_, p2) = self.grid_best(&g1, &fine_t, &fine_p)?;
        Some(p2)
    }

    /// The frame window holding every predicted station edge stretch of the grid.
    fn search_window(
        &self,
        frame: &Frame,
        thetas: &[f64],
        pressures: &[f64],
    ) -> Option<PixelWindow> {
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for &pr in [pressures[0], pressures[pressures.len() - 1]].iter() {
            for &th in thetas {
                let p = Params::uniform(th, pr);
                for edge in [Edge::Leading, Edge::Trailing] {
                    let half = self.span_for_px(edge, &p, 20.0);
                    for r in [self.station_m - half, self.station_m + half] {
                        if let Some(q) = self.edge_px(edge, r.max(self.fd_step_m()), &p) {
                            x0 = x0.min(q.x);
                            x1 = x1.max(q.x);
                            y0 = y0.min(q.y);
                            y1 = y1.max(q.y);
                        }
                    }
                }
            }
        }
        let (w, h) = (frame.width() as f64, frame.height() as f64);
        let (x0, y0) = (
            (x0 - 12.0).clamp(0.0, w - 1.0) as usize,
            (y0 - 12.0).clamp(0.0, h - 1.0) as usize,
        );
        let (x1, y1) = (
            (x1 + 12.0).clamp(0.0, w) as usize,
            (y1 + 12.0).clamp(0.0, h) as usize,
        );
        (x1 >= x0 + 3 && y1 >= y0 + 3).then_some(PixelWindow {
            x0,
            y0,
            width: x1 - x0,
            height: y1 - y0,
        })
    }

    /// The grid point whose predicted edges (both, +/-12 m of span) collect the largest mean
    /// gradient, scored by the weaker edge so one edge alone cannot win.
    fn grid_best(
        &self,
        grad: &GradientWindow,
        thetas: &[f64],
        pressures: &[f64],
    ) -> Option<(f64, Prior)> {
        self.grid_top(grad, thetas, pressures, 1).into_iter().next()
    }

    /// The `keep` best-scoring grid points, best first.
    fn grid_top(
        &self,
        grad: &GradientWindow,
        thetas: &[f64],
        pressures: &[f64],
        keep: usize,
    ) -> Vec<(f64, Prior)> {
        let mut scored: Vec<(f64, Prior)> = Vec::new();
        for &pr in pressures {
            for &th in thetas {
                let p = Params::uniform(th, pr);
                let mut edge_scores = [0.0; 2];
                for (e, edge) in [Edge::Leading, Edge::Trailing].into_iter().enumerate() {
                    let mut n = 0;
                    let half = self.span_for_px(edge, &p, 20.0);
                    for r in self.span_samples(half, 16) {
                        if let Some(q) = self.edge_px(edge, r, &p) {
                            edge_scores[e] += grad.sample(q.x, q.y);
                            n += 1;
                        }
                    }
                    edge_scores[e] /= n.max(1) as f64;
                }
                let s = edge_scores[0].min(edge_scores[1]);
                scored.push((s, Prior::new(th, pr)));
            }
        }
        scored.retain(|(s, _)| s.is_finite());
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        scored.truncate(keep);
        scored
    }
}

/// The gradient window sampled where the search scores a candidate.
impl GradientWindow {
    /// Bilinear sample at frame coordinates (u, v); 0 outside.
    pub fn sample(&self, u: f64, v: f64) -> f64 {
        super::sample::bilinear(
            &self.magnitude,
            self.width,
            self.height,
            (u - self.x0 as f64) / self.scale,
            (v - self.y0 as f64) / self.scale,
        )
        .unwrap_or(0.0)
    }
}
