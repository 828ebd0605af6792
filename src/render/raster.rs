//! Exact area coverage of polygons on the pixel grid (the signed-area accumulation scheme used by
//! font rasterisers such as font-rs): each polygon edge deposits, into an accumulation buffer, the
//! exact area it sweeps in every pixel it crosses; a prefix sum along each row then gives every
//! pixel's covered fraction. Exact for any simple polygon, O(perimeter + bounding box).
//!
//! Coordinates are heliotwist pixel coordinates (pixel centres at integers): pixel (i, j) covers
//! [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5].

use nalgebra::Point2;

/// A coverage buffer over a rectangular window of the image.
#[derive(Debug, Clone)]
pub struct Coverage {
    /// First column of the window.
    pub x0: i64,
    /// First row of the window.
    pub y0: i64,
    /// Window width (px).
    pub width: usize,
    /// Window height (px).
    pub height: usize,
    acc: Vec<f64>,
    /// Per row, the half-open range of accumulator columns that received deposits; coverage is
    /// zero outside it (a closed polygon's deposits in a row sum to zero).
    spans: Vec<(usize, usize)>,
}

/// An empty row span.
const EMPTY: (usize, usize) = (usize::MAX, 0);

impl Coverage {
    /// An empty window (all zero coverage). Columns x0..x0+width, rows y0..y0+height.
    pub fn new(x0: i64, y0: i64, width: usize, height: usize) -> Self {
        Self {
            x0,
            y0,
            width,
            height,
            acc: vec![0.0; (width + 2) * height],
            spans: vec![EMPTY; height],
        }
    }

    /// Reuse this buffer for a new window: only the entries the previous polygons touched are
    /// cleared (the rest is already zero), so a renderer can keep one buffer for thousands of frames.
    pub fn reset(&mut self, x0: i64, y0: i64, width: usize, height: usize) {
        let stride = self.width + 2;
        for (r, &(c0, c1)) in self.spans.iter().enumerate() {
            if c0 < c1 {
                self.acc[r * stride + c0..r * stride + c1].fill(0.0);
            }
        }
        let needed = (width + 2) * height;
        if self.acc.len() < needed {
            self.acc.resize(needed, 0.0);
        }
        self.spans.clear();
        self.spans.resize(height, EMPTY);
        self.x0 = x0;
        self.y0 = y0;
        self.width = width;
        self.height = height;
    }

    /// Add a closed polygon (vertices in order, either orientation). Parts outside the window are
    /// clipped exactly.
    pub fn add_polygon(&mut self, vertices: &[Point2<f64>]) {
        self.add_weighted(vertices, 1.0);
    }

    /// Add a closed polygon whose coverage is multiplied by `weight`, whatever its orientation.
    /// Several polygons added this way superpose linearly (read them with [`Coverage::row_deposits`]):
    /// a polygon inside another adds its weight on top, as a marking on the membrane does.
    pub fn add_polygon_weighted(&mut self, vertices: &[Point2<f64>], weight: f64) {
        let n = vertices.len();
        let twice_area: f64 = (0..n)
            .map(|i| {
                let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                a.x * b.y - b.x * a.y
            })
            .sum();
        // The accumulation yields -1 inside a polygon with a positive shoelace sum (clockwise on
        // screen, y down) and +1 inside a counter-clockwise one.
        self.add_weighted(vertices, -weight * twice_area.signum());
    }

    fn add_weighted(&mut self, vertices: &[Point2<f64>], weight: f64) {
        let n = vertices.len();
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            // Window-local coordinates with pixel corners at integers.
            let (ax, ay) = (a.x + 0.5 - self.x0 as f64, a.y + 0.5 - self.y0 as f64);
            let (bx, by) = (b.x + 0.5 - self.x0 as f64, b.y + 0.5 - self.y0 as f64);
            self.line(ax, ay, bx, by, weight);
        }
    }

    /// Deposit one edge. Its parts beyond the window's sides are moved onto them (x clamped into
    /// [0, width]), each row's piece split where it crosses a side, which keeps the coverage of
    /// the pixels inside the window exact (until 2026-12-19 a row's piece crossing a side was
    /// clamped whole, which spread a shallow edge's area wrongly over the columns near the side).
    fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, weight: f64) {
        if (y0 - y1).abs() < 1e-12
            || !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite())
        {
            return;
        }
        let (dir, (x0, y0), (x1, y1)) = if y0 < y1 {
            (1.0, (x0, y0), (x1, y1))
        } else {
            (-1.0, (x1, y1), (x0, y0))
        };
        let h = self.height as f64;
        if y1 <= 0.0 || y0 >= h {
            return;
        }
        let dxdy = (x1 - x0) / (y1 - y0);
        let ys = y0.max(0.0);
        let ye = y1.min(h);
        let mut x = x0 + (ys - y0) * dxdy;
        let w = self.width as f64;
        let mut row = ys.floor() as usize;
        let mut ycur = ys;
        while ycur < ye && row < self.height {
            let ynext = ((row + 1) as f64).min(ye);
            let dy = ynext - ycur;
            let xnext = x + dxdy * dy;
            // The row's piece, split where it crosses the window's sides: a part beyond a side
            // runs along it (all its area on the side's far column), the rest is deposited as is.
            let d = dy * dir * weight;
            let mut cuts = [0.0, 1.0, 1.0, 1.0];
            let mut n = 1;
            for side in [0.0, w] {
                let t = (side - x) / (xnext - x);
                if t > 0.0 && t < 1.0 {
                    cuts[n] = t;
                    n += 1;
                }
            }
            cuts[..=n].sort_by(f64::total_cmp);
            for k in 0..n {
                let (ta, tb) = (cuts[k], cuts[k + 1]);
                let (xa, xb) = (x + (xnext - x) * ta, x + (xnext - x) * tb);
                self.deposit(row, xa.clamp(0.0, w), xb.clamp(0.0, w), d * (tb - ta));
            }
            x = xnext;
            ycur = ynext;
            row += 1;
        }
    }

    /// Deposit `d` (the piece's height times its sign and weight) of an edge piece crossing row
    /// `row` from x = `xa` to `xb` (both within [0, width]): each column gets the part of the
    /// piece's area to its right that falls in it.
    fn deposit(&mut self, row: usize, xa: f64, xb: f64, d: f64) {
        let stride = self.width + 2;
        let (lo, hi) = if xa < xb { (xa, xb) } else { (xb, xa) };
        let base = row * stride;
        let lo_floor = lo.floor();
        let li = lo_floor as usize;
        let hi_ceil = hi.ceil();
        let hi_i = hi_ceil as usize;
        let span = &mut self.spans[row];
        span.0 = span.0.min(li);
        span.1 = span.1.max(hi_i.max(li + 1) + 1).min(stride);
        if hi_i <= li + 1 {
            // Within one pixel column: split by the mean x.
            let xm = 0.5 * (xa + xb) - lo_floor;
            self.acc[base + li] += d * (1.0 - xm);
            self.acc[base + li + 1] += d * xm;
        } else {
            let s = 1.0 / (hi - lo);
            let f0 = lo - lo_floor;
            let a0 = 0.5 * s * (1.0 - f0) * (1.0 - f0);
            let f1 = hi - hi_ceil + 1.0;
            let am = 0.5 * s * f1 * f1;
            self.acc[base + li] += d * a0;
            if hi_i == li + 2 {
                self.acc[base + li + 1] += d * (1.0 - a0 - am);
            } else {
                let a1 = s * (1.5 - f0);
                self.acc[base + li + 1] += d * (a1 - a0);
                for k in li + 2..hi_i - 1 {
                    self.acc[base + k] += d * s;
                }
                let a2 = a1 + (hi_i - li - 3) as f64 * s;
                self.acc[base + hi_i - 1] += d * (1.0 - a2 - am);
            }
            self.acc[base + hi_i] += d * am;
        }
    }

    /// The covered fraction of every window pixel, row-major (width x height), in [0, 1].
    pub fn resolve(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.width * self.height];
        for r in 0..self.height {
            if let Some((c0, deposits)) = self.row_deposits(r) {
                let mut acc = 0.0;
                for (c, d) in deposits.iter().enumerate() {
                    acc += d;
                    out[r * self.width + c0 + c] = acc.abs().min(1.0);
                }
            }
        }
        out
    }

    /// The raw deposits of row `r` within the columns that received any, `(c0, deposits)`:
    /// the running sum of `deposits` from c0 is the weighted coverage of columns c0.. (see
    /// [`Coverage::add_polygon_weighted`]). None for rows no polygon touches.
    pub fn row_deposits(&self, r: usize) -> Option<(usize, &[f64])> {
        let stride = self.width + 2;
        let (c0, c1) = self.spans[r];
        let c1 = c1.min(self.width);
        (c0 < c1).then(|| (c0, &self.acc[r * stride + c0..r * stride + c1]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(poly: &[Point2<f64>]) -> f64 {
        let n = poly.len();
        0.5 * (0..n)
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                a.x * b.y - b.x * a.y
            })
            .sum::<f64>()
            .abs()
    }

    /// The sum of coverage equals the polygon's area (shoelace formula) to 1e-9 px^2, for triangles
    /// and a thin sliver like the far blade, at arbitrary sub-pixel positions.
    #[test]
    fn coverage_sums_to_area() {
        let polys = [
            vec![
                Point2::new(3.3, 2.1),
                Point2::new(40.7, 9.45),
                Point2::new(12.2, 30.9),
            ],
            vec![
                Point2::new(5.05, 5.0),
                Point2::new(60.3, 7.2),
                Point2::new(60.3, 7.9),
                Point2::new(5.05, 5.4),
            ],
            vec![
                Point2::new(10.25, 10.25),
                Point2::new(10.75, 10.25),
                Point2::new(10.75, 10.75),
                Point2::new(10.25, 10.75),
            ],
        ];
        for p in polys {
            let mut c = Coverage::new(0, 0, 70, 40);
            c.add_polygon(&p);
            let total: f64 = c.resolve().iter().sum();
            assert!((total - area(&p)).abs() < 1e-9, "{total} vs {}", area(&p));
        }
    }

    /// Pixel centres are at integers: the square [0.5, 1.5]^2 is exactly pixel (1, 1); the square
    /// [0, 1]^2 covers a quarter of each of pixels (0, 0), (1, 0), (0, 1) and (1, 1).
    #[test]
    fn exact_pixel_fractions() {
        let square = |a: f64, b: f64| {
            [
                Point2::new(a, a),
                Point2::new(b, a),
                Point2::new(b, b),
                Point2::new(a, b),
            ]
        };
        let mut c = Coverage::new(0, 0, 4, 4);
        c.add_polygon(&square(0.5, 1.5));
        let cov = c.resolve();
        assert!((cov[4 + 1] - 1.0).abs() < 1e-12);
        assert!((cov.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut c = Coverage::new(0, 0, 4, 4);
        c.add_polygon(&square(0.0, 1.0));
        let cov = c.resolve();
        for idx in [0, 1, 4, 5] {
            assert!((cov[idx] - 0.25).abs() < 1e-12, "pixel {idx}: {}", cov[idx]);
        }
    }

    /// Weighted superposition: a polygon of either orientation adds +weight inside it, and a smaller
    /// polygon inside adds on top (as the batten on the membrane).
    #[test]
    fn weighted_polygons_superpose() {
        let square = |a: f64, b: f64| {
            vec![
                Point2::new(a, a),
                Point2::new(b, a),
                Point2::new(b, b),
                Point2::new(a, b),
            ]
        };
        for reverse in [false, true] {
            let mut outer = square(0.5, 8.5);
            if reverse {
                outer.reverse();
            }
            let mut c = Coverage::new(0, 0, 10, 10);
            c.add_polygon_weighted(&outer, 580.0);
            c.add_polygon_weighted(&square(2.5, 4.5), 300.0);
            let (c0, dep) = c.row_deposits(3).expect("row 3 covered");
            let mut acc = 0.0;
            let row: Vec<f64> = dep
                .iter()
                .map(|d| {
                    acc += d;
                    acc
                })
                .collect();
            assert!((row[1 - c0] - 580.0).abs() < 1e-9, "{row:?}");
            assert!((row[3 - c0] - 880.0).abs() < 1e-9, "{row:?}");
        }
    }

    /// Clipping: a polygon larger than the window fills it exactly.
    #[test]
    fn clips_to_window() {
        let mut c = Coverage::new(10, 20, 8, 6);
        c.add_polygon(&[
            Point2::new(-100.0, -100.0),
            Point2::new(500.0, -90.0),
            Point2::new(400.0, 300.0),
            Point2::new(-80.0, 250.0),
        ]);
        assert!(c.resolve().iter().all(|v| (v - 1.0).abs() < 1e-9));
    }

    /// A window's pixels are covered as the same pixels of a larger window, where a shallow
    /// edge (a batten's side, nearly along the rows) crosses the window's left and right sides
    /// within one row: the coverage is the polygon's, not the window's (2026-12-19: clamping
    /// each row's piece whole into the window put up to 1 % of a pixel's area in the wrong
    /// columns there, 6 DN of a batten's signal).
    #[test]
    fn a_window_covers_its_pixels_as_a_larger_one() {
        let sliver = [
            Point2::new(-3.3, 10.2),
            Point2::new(46.1, 13.9),
            Point2::new(45.7, 15.1),
            Point2::new(-3.6, 11.0),
        ];
        let mut whole = Coverage::new(-10, 0, 70, 30);
        whole.add_polygon(&sliver);
        let whole_cov = whole.resolve();
        for (x0, width) in [(0, 20), (5, 12), (17, 40), (30, 5)] {
            let mut part = Coverage::new(x0, 0, width, 30);
            part.add_polygon(&sliver);
            let cov = part.resolve();
            for r in 0..30 {
                for c in 0..width {
                    let big = whole_cov[r * 70 + (c as i64 + x0 + 10) as usize];
                    let small = cov[r * width + c];
                    assert!(
                        (big - small).abs() < 1e-12,
                        "window at {x0}, row {r}, column {c}: {small} against {big}"
                    );
                }
            }
        }
    }
}
