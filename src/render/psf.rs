//! The optics' point-spread function: a separable Gaussian blur, restricted to where the signal is.

/// A row-major f64 image that remembers which row ranges were written, so it can be cleared
/// sparsely and reused frame after frame.
#[derive(Debug, Default, Clone)]
pub(super) struct Sparse {
    data: Vec<f64>,
    width: usize,
    written: Vec<(usize, usize)>,
}

impl Sparse {
    pub(super) fn prepare(&mut self, width: usize, height: usize) {
        for (a, b) in self.written.drain(..) {
            self.data[a..b].fill(0.0);
        }
        if self.data.len() < width * height {
            self.data.resize(width * height, 0.0);
        }
        self.width = width;
    }
    pub(super) fn row(&mut self, r: usize, a: usize, b: usize) -> &mut [f64] {
        let (s, e) = (r * self.width + a, r * self.width + b);
        self.written.push((s, e));
        &mut self.data[s..e]
    }
    pub(super) fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.width + c]
    }
}

/// Gaussian kernel of the given radius, normalised.
fn kernel(sigma: f64, radius: usize) -> Vec<f64> {
    let k: Vec<f64> = (0..=2 * radius)
        .map(|i| {
            let x = i as f64 - radius as f64;
            (-0.5 * x * x / (sigma * sigma)).exp()
        })
        .collect();
    let sum: f64 = k.iter().sum();
    k.into_iter().map(|v| v / sum).collect()
}

/// Separable blur restricted to each row's support (widened by the radius horizontally, and over
/// the rows within the radius vertically); `spans` becomes the blurred signal's support.
#[allow(clippy::too_many_arguments)]
pub(super) fn blur_sparse(
    src: &Sparse,
    tmp: &mut Sparse,
    out: &mut Sparse,
    w: usize,
    h: usize,
    sigma: f64,
    radius: usize,
    spans: &mut [(usize, usize)],
) {
    let k = kernel(sigma, radius);
    tmp.prepare(w, h);
    out.prepare(w, h);
    let hspans: Vec<(usize, usize)> = spans
        .iter()
        .map(|&(a, b)| {
            if a >= b {
                (0, 0)
            } else {
                (a.saturating_sub(radius), (b + radius).min(w))
            }
        })
        .collect();
    for (y, &(a, b)) in hspans.iter().enumerate() {
        if a >= b {
            continue;
        }
        let row_src = &src.data[y * src.width..y * src.width + w];
        let dst = tmp.row(y, a, b);
        for (x, d) in (a..b).zip(dst.iter_mut()) {
            let mut acc = 0.0;
            if x >= radius && x + radius < w {
                for (kv, sv) in k.iter().zip(&row_src[x - radius..=x + radius]) {
                    acc += kv * sv;
                }
            } else {
                for (i, kv) in k.iter().enumerate() {
                    let xx = x as i64 + i as i64 - radius as i64;
                    if xx >= 0 && (xx as usize) < w {
                        acc += kv * row_src[xx as usize];
                    }
                }
            }
            *d = acc;
        }
    }
    for (y, span_out) in spans.iter_mut().enumerate().take(h) {
        let (mut a, mut b) = (usize::MAX, 0usize);
        let (r0, r1) = (y.saturating_sub(radius), (y + radius + 1).min(h));
        for span in &hspans[r0..r1] {
            if span.0 < span.1 {
                a = a.min(span.0);
                b = b.max(span.1);
            }
        }
        if a >= b {
            *span_out = (0, 0);
            continue;
        }
        let dst = out.row(y, a, b);
        for (i, kv) in k.iter().enumerate() {
            let yy = y as i64 + i as i64 - radius as i64;
            if yy < 0 || yy as usize >= h {
                continue;
            }
            let row = &tmp.data[yy as usize * tmp.width + a..yy as usize * tmp.width + b];
            for (d, t) in dst.iter_mut().zip(row) {
                *d += kv * t;
            }
        }
        *span_out = (a, b);
    }
}

/// Separable Gaussian blur (sigma px, kernel radius px) of a w x h row-major image, zero padded.
pub fn blur(src: &[f64], w: usize, h: usize, sigma: f64, radius: usize) -> Vec<f64> {
    let s = Sparse {
        data: src.to_vec(),
        width: w,
        written: Vec::new(),
    };
    let (mut tmp, mut out) = (Sparse::default(), Sparse::default());
    let mut spans = vec![(0, w); h];
    blur_sparse(&s, &mut tmp, &mut out, w, h, sigma, radius, &mut spans);
    out.data.truncate(w * h);
    out.data
}

/// The Gaussian PSF's truncation radius (px) for a sigma (px): 3 sigma, none without a PSF.
pub(super) fn psf_radius(sigma_px: f64) -> usize {
    if sigma_px > 0.0 {
        (3.0 * sigma_px).ceil() as usize
    } else {
        0
    }
}
