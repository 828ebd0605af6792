//! The PSF kernels: the disc through the Gaussian, on a radius grid, cached per thread (see the
//! module above).

use std::cell::RefCell;
use std::collections::HashMap;

/// The radius grid of the cached kernels: steps of 1/128 px up to 2 px, then steps of 1/256 in
/// the logarithm (a radius rounded by at most 0.2 %).
const LINEAR_GRID_PX: f64 = 2.0;

/// A PSF kernel (the disc through the Gaussian): half-size `m` (entries -m..=m each way),
/// row-major, and each row's non-zero columns.
#[derive(Debug)]
pub(super) struct PsfKernel {
    pub(super) m: usize,
    pub(super) weights: Vec<f64>,
    pub(super) rows: Vec<(usize, usize)>,
}

thread_local! {
    /// Kernels computed so far, per Gaussian sigma (its bits), indexed by [`grid_index`].
    static KERNELS: RefCell<HashMap<u64, Vec<Option<PsfKernel>>>> = RefCell::new(HashMap::new());
}

/// The index of the grid radius nearest `radius_px`: 128 per px up to 2 px, then 256 per unit
/// of the logarithm.
pub(super) fn grid_index(radius_px: f64) -> usize {
    let r = radius_px.max(0.0);
    if r <= LINEAR_GRID_PX {
        (r * 128.0).round() as usize
    } else {
        256 + ((r / LINEAR_GRID_PX).ln() * 256.0).round() as usize
    }
}

/// The grid radius of an index (px).
fn grid_radius(index: usize) -> f64 {
    if index <= 256 {
        index as f64 / 128.0
    } else {
        LINEAR_GRID_PX * ((index - 256) as f64 / 256.0).exp()
    }
}

/// The grid radius nearest `radius_px`.
pub(super) fn on_grid(radius_px: f64) -> f64 {
    grid_radius(grid_index(radius_px))
}

/// Run `f` with this thread's kernels of the Gaussian `sigma_px` (computed as asked for).
pub(super) fn with_kernels<T>(
    sigma_px: f64,
    f: impl FnOnce(&mut Vec<Option<PsfKernel>>) -> T,
) -> T {
    KERNELS.with(|cache| f(cache.borrow_mut().entry(sigma_px.to_bits()).or_default()))
}

/// The kernel of grid index `index` from `table`, computed on first use.
pub(super) fn kernel_at(
    table: &mut Vec<Option<PsfKernel>>,
    index: usize,
    sigma_px: f64,
) -> &PsfKernel {
    if table.len() <= index {
        table.resize_with(index + 1, || None);
    }
    table[index].get_or_insert_with(|| compute_kernel(grid_radius(index), sigma_px))
}

/// 16-point Gauss-Legendre nodes (positive half) and weights on [-1, 1].
const GL_NODES: [f64; 8] = [
    0.095_012_509_837_637_44,
    0.281_603_550_779_258_9,
    0.458_016_777_657_227_4,
    0.617_876_244_402_643_8,
    0.755_404_408_355_003,
    0.865_631_202_387_831_8,
    0.944_575_023_073_232_6,
    0.989_400_934_991_649_9,
];
const GL_WEIGHTS: [f64; 8] = [
    0.189_450_610_455_068_5,
    0.182_603_415_044_923_6,
    0.169_156_519_395_002_5,
    0.149_595_988_816_576_7,
    0.124_628_971_255_533_9,
    0.095_158_511_682_492_78,
    0.062_253_523_938_647_89,
    0.027_152_459_411_754_1,
];

/// The Gaussian's reach in sigmas beyond the disc's rim (the kernel is zero farther from its
/// centre than `R + 3 sigma`): the renderer's separable PSF stops at 3 sigma too.
pub(super) const SIGMAS: f64 = 3.0;

/// The disc of radius `r` (px) through the Gaussian of `sigma` (px), sampled at the pixel
/// centres and normalised to a sum of 1. Each entry is `(1 / pi r^2) int_{-r}^{r} g(i - u)
/// [Phi((j + s(u)) / sigma) - Phi((j - s(u)) / sigma)] du` (s the disc's half-height at u, g
/// and Phi the Gaussian's density and distribution): the chordwise integral in closed form, the
/// other by Gauss-Legendre in the angle (u = r sin phi, smooth where the circle turns) over the
/// Gaussian's reach of i, two panels of 16 points; deeper than 6 sigma inside the rim the entry is
/// the disc's own density. Without a disc it is the sampled Gaussian;
/// without a Gaussian the disc's area over each pixel would be needed instead, which the
/// scenario does not allow (`render.psf_sigma_px` at least 0.3 px with a focus).
pub(super) fn compute_kernel(r: f64, sigma: f64) -> PsfKernel {
    compute_kernel_with(r, sigma, 2)
}

/// [`compute_kernel`] with `panels` panels of 16 points.
fn compute_kernel_with(r: f64, sigma: f64, panels: usize) -> PsfKernel {
    let m = (r + SIGMAS * sigma).ceil() as usize;
    let n = 2 * m + 1;
    let mut weights = vec![0.0; n * n];
    let sqrt2 = std::f64::consts::SQRT_2;
    let norm_pdf = |x: f64| (-0.5 * (x / sigma).powi(2)).exp();
    let reach = r + SIGMAS * sigma;
    for jj in 0..n {
        let j = jj as f64 - m as f64;
        for ii in 0..n {
            let i = ii as f64 - m as f64;
            if i.hypot(j) > reach {
                continue;
            }
            let w = if r < 1e-6 {
                norm_pdf(i) * norm_pdf(j)
            } else if i.hypot(j) + 6.0 * sigma < r {
                // Deep inside the disc the Gaussian's whole mass is in it: sigma sqrt(2 pi) of
                // the integral below, to 1e-8.
                sigma * (2.0 * std::f64::consts::PI).sqrt()
            } else {
                // Phi((j + s) / sigma) - Phi((j - s) / sigma), as erfc for accuracy in the tails.
                let band = |s: f64| {
                    0.5 * (libm::erfc((j - s) / (sigma * sqrt2))
                        - libm::erfc((j + s) / (sigma * sqrt2)))
                };
                let lo = (i - 6.0 * sigma).max(-r);
                let hi = (i + 6.0 * sigma).min(r);
                if lo >= hi {
                    continue;
                }
                let (p0, p1) = (
                    (lo / r).clamp(-1.0, 1.0).asin(),
                    (hi / r).clamp(-1.0, 1.0).asin(),
                );
                let mut acc = 0.0;
                let panel = (p1 - p0) / panels as f64;
                for k in 0..panels {
                    let a = p0 + panel * k as f64;
                    let (mid, half) = (a + 0.5 * panel, 0.5 * panel);
                    for (node, weight) in GL_NODES.iter().zip(&GL_WEIGHTS) {
                        for phi in [mid - half * node, mid + half * node] {
                            let (sp, cp) = phi.sin_cos();
                            let (u, s) = (r * sp, r * cp);
                            acc += weight * half * r * cp * norm_pdf(i - u) * band(s);
                        }
                    }
                }
                acc
            };
            weights[jj * n + ii] = w;
        }
    }
    let sum: f64 = weights.iter().sum();
    weights.iter_mut().for_each(|w| *w /= sum);
    let rows = weights
        .chunks(n)
        .map(|line| {
            let first = line.iter().position(|&w| w != 0.0).unwrap_or(n);
            let last = line
                .iter()
                .rposition(|&w| w != 0.0)
                .map_or(first, |l| l + 1);
            (first, last.max(first))
        })
        .collect();
    PsfKernel { m, weights, rows }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel sums to one and is symmetric; each entry is the disc through the Gaussian,
    /// checked against a brute-force average of the Gaussian over 1.6 million points of the disc
    /// (to 1e-4 of the peak: the count's own resolution at the disc's rim is about 6e-5) and
    /// against the same quadrature on eight panels (to 1e-10: converged); without a disc it is the sampled Gaussian;
    /// for wide discs its variance is the disc's R^2 / 4 plus the Gaussian's sigma^2, to 1 %.
    /// The radius grid: a grid radius is its own nearest, the rounding stays within half a step
    /// (1/256 px up to 2 px, 0.2 % beyond), and a frame's sources share a few hundred kernels.
    #[test]
    fn radii_round_to_a_grid() {
        let mut distinct = std::collections::BTreeSet::new();
        for k in 0..200_000 {
            let r = k as f64 * 15.0 / 200_000.0;
            let g = on_grid(r);
            assert_eq!(on_grid(g), g, "r = {r}");
            assert!(
                (g - r).abs() <= (0.5 / 128.0f64).max(0.002 * r),
                "r = {r}: {g}"
            );
            distinct.insert(g.to_bits());
        }
        assert!(distinct.len() < 1000, "{} kernels", distinct.len());
    }

    #[test]
    fn the_kernel_is_the_disc_through_the_gaussian() {
        let sigma = 0.52;
        for r in [0.0, 0.3, 0.77, 2.0, 3.3, 12.0] {
            let k = compute_kernel(r, sigma);
            let n = 2 * k.m + 1;
            let sum: f64 = k.weights.iter().sum();
            assert!((sum - 1.0).abs() < 1e-12);
            let mut var_x = 0.0;
            for j in 0..n {
                for i in 0..n {
                    let w = k.weights[j * n + i];
                    assert!(
                        (w - k.weights[i * n + j]).abs() < 1e-9,
                        "transpose at r = {r}: {w} vs {}",
                        k.weights[i * n + j]
                    );
                    assert!(
                        (w - k.weights[j * n + (n - 1 - i)]).abs() < 1e-12,
                        "mirror at r = {r}"
                    );
                    let x = i as f64 - k.m as f64;
                    var_x += w * x * x;
                }
            }
            if r >= 2.0 {
                let expected = r * r / 4.0 + sigma * sigma;
                assert!(
                    (var_x / expected - 1.0).abs() < 0.01,
                    "r = {r}: variance {var_x} against {expected}"
                );
            }
        }
        // Without a disc: the sampled Gaussian within 3 sigma of the centre, normalised.
        let g0 = compute_kernel(0.0, sigma);
        let g = |i: i32, j: i32| {
            let (x, y) = (i as f64, j as f64);
            if x.hypot(y) > 3.0 * sigma {
                0.0
            } else {
                (-0.5 * (x * x + y * y) / (sigma * sigma)).exp()
            }
        };
        let total: f64 = (-2..=2).flat_map(|j| (-2..=2).map(move |i| g(i, j))).sum();
        for j in -2..=2i32 {
            for i in -2..=2i32 {
                let e = g(i, j) / total;
                assert!((g0.weights[((j + 2) * 5 + i + 2) as usize] - e).abs() < 1e-15);
            }
        }
        for r in [0.3, 2.3, 4.5] {
            let k = compute_kernel(r, sigma);
            let n = 2 * k.m + 1;
            let g = 1264;
            let mut brute = vec![0.0; n * n];
            for p in 0..g {
                for q in 0..g {
                    let x = -r + 2.0 * r * (p as f64 + 0.5) / g as f64;
                    let y = -r + 2.0 * r * (q as f64 + 0.5) / g as f64;
                    if x * x + y * y > r * r {
                        continue;
                    }
                    for j in 0..n {
                        let dy = j as f64 - k.m as f64 - y;
                        let wy = (-0.5 * (dy / sigma).powi(2)).exp();
                        for i in 0..n {
                            let dx = i as f64 - k.m as f64 - x;
                            brute[j * n + i] += wy * (-0.5 * (dx / sigma).powi(2)).exp();
                        }
                    }
                }
            }
            // The kernel stops at R + 3 sigma: the brute force over the same support.
            for (b, e) in brute.iter_mut().zip(&k.weights) {
                if *e == 0.0 {
                    *b = 0.0;
                }
            }
            let total: f64 = brute.iter().sum();
            let peak = k.weights.iter().cloned().fold(0.0, f64::max);
            let fine = compute_kernel_with(r, sigma, 8);
            for ((e, b), f) in k.weights.iter().zip(&brute).zip(&fine.weights) {
                assert!(
                    (e - b / total).abs() < 1e-4 * peak,
                    "r = {r}: {e} against {}",
                    b / total
                );
                assert!(
                    (e - f).abs() < 1e-10,
                    "r = {r}: {e} against eight panels' {f}"
                );
            }
        }
    }
}
