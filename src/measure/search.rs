//! The whole-region search: when the prior does not find the edges, the best (twist, coning) by
//! OpenCV's Sobel gradient along the predicted edges, coarse to fine.

use super::cv::{sobel_magnitude, GradientWindow, PixelWindow};
use super::estimate::Prior;
use super::measurer::{Edge, Measurer, Params};
use crate::render::Frame;

impl Measurer {
    /// The whole-region search: the best (twist, pressure) by the smoothed Sobel gradient along
    /// the predicted edges, first on a coarse grid over everything the station can look like
    /// (-85 to 85 deg, 0 to 1.2e-5 Pa) with a 4 px smoothing, then on a fine grid around the best
    /// with 1.5 px smoothing. None if nothing resembling edges is found.
    pub(super) fn search(&self, frame: &Frame) -> Option<Prior> {
        let deg = std::f64::consts::PI / 180.0;
        let coarse_t: Vec<f64> = (-34..=34).map(|k| 2.5 * k as f64 * deg).collect();
        let coarse_p: Vec<f64> = (0..=80).map(|k| 0.15e-6 * k as f64).collect();
        let window = self.search_window(frame, &coarse_t, &coarse_p)?;
        let (w, h) = (frame.width() as usize, frame.height() as usize);
        let g4 = sobel_magnitude(frame.as_raw(), w, h, window, 4.0).ok()?;
        let (s1, p1) = self.grid_best(&g4, &coarse_t, &coarse_p)?;
        if s1 < 0.1 * self.config.min_contrast_dn {
            return None;
        }
        let fine_t: Vec<f64> = (-10..=10)
            .map(|k| p1.differential_twist_rad + 0.25 * k as f64 * deg)
            .collect();
        let fine_p: Vec<f64> = (-10..=10)
            .map(|k| (p1.solar_pressure_pa + 0.02e-6 * k as f64).max(0.0))
            .collect();
        let g1 = sobel_magnitude(frame.as_raw(), w, h, window, 1.5).ok()?;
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
                let p = Params {
                    theta: th,
                    gradient: 0.0,
                    curvature: 0.0,
                    pressure: pr,
                };
                for edge in [Edge::Leading, Edge::Trailing] {
                    let half = self.span_for_px(edge, &p, 20.0);
                    for r in [self.station_m - half, self.station_m + half] {
                        if let Some(q) = self.edge_px(edge, r.max(0.5), &p) {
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
        let mut best: Option<(f64, Prior)> = None;
        for &pr in pressures {
            for &th in thetas {
                let p = Params {
                    theta: th,
                    gradient: 0.0,
                    curvature: 0.0,
                    pressure: pr,
                };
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
                if best.is_none_or(|(b, _)| s > b) {
                    best = Some((s, Prior::new(th, pr)));
                }
            }
        }
        best
    }
}
