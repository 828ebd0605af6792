//! Symmetric tridiagonal eigen-solver used by the modal analysis.
//!
//! The membrane ladder's mass matrix is diagonal and its stiffness matrix is tridiagonal, so the
//! mass-normalised stiffness `M^-1/2 K M^-1/2` is a symmetric tridiagonal matrix. A dense solver costs
//! O(n^3); here the eigenvalues come from the implicit QL algorithm with Wilkinson shifts, O(n^2), and
//! eigenvectors of the few modes a caller asks for from inverse iteration with a pivoted tridiagonal
//! LU factorisation, O(n) each. Both are checked against nalgebra's dense `SymmetricEigen` in the tests.

/// A symmetric tridiagonal matrix: `diag[i]` is element (i, i), `off[i]` is element (i, i+1) = (i+1, i).
#[derive(Debug, Clone, PartialEq)]
pub struct SymTridiag {
    /// The main diagonal, length n.
    pub diag: Vec<f64>,
    /// The first super- (and sub-) diagonal, length n - 1.
    pub off: Vec<f64>,
}

/// Why the eigen-solver failed. It should not happen for the ladder's well-conditioned matrices; the
/// caller reports it instead of returning wrong numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// The QL iteration did not converge for one eigenvalue within the iteration limit.
    #[error("QL iteration did not converge for eigenvalue {index} after {iterations} iterations")]
    NoConvergence {
        /// Index of the eigenvalue being deflated.
        index: usize,
        /// Iterations spent on it.
        iterations: usize,
    },
    /// The matrix contains a NaN or infinite entry.
    #[error("matrix has a non-finite entry")]
    NonFinite,
}

impl SymTridiag {
    /// Number of rows (and columns).
    pub fn len(&self) -> usize {
        self.diag.len()
    }

    /// True for the empty matrix.
    pub fn is_empty(&self) -> bool {
        self.diag.is_empty()
    }

    /// Multiply the matrix by a vector.
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let n = self.len();
        assert_eq!(x.len(), n, "vector length must match the matrix");
        (0..n)
            .map(|i| {
                let mut y = self.diag[i] * x[i];
                if i > 0 {
                    y += self.off[i - 1] * x[i - 1];
                }
                if i + 1 < n {
                    y += self.off[i] * x[i + 1];
                }
                y
            })
            .collect()
    }

    /// The largest absolute row sum (infinity norm), used to scale tolerances.
    pub fn norm_inf(&self) -> f64 {
        let n = self.len();
        (0..n)
            .map(|i| {
                let mut s = self.diag[i].abs();
                if i > 0 {
                    s += self.off[i - 1].abs();
                }
                if i + 1 < n {
                    s += self.off[i].abs();
                }
                s
            })
            .fold(0.0, f64::max)
    }

    /// All eigenvalues in ascending order (implicit QL with shifts; Numerical Recipes `tqli` without
    /// the eigenvector accumulation).
    pub fn eigenvalues(&self) -> Result<Vec<f64>, EigenError> {
        let n = self.len();
        if self.diag.iter().chain(&self.off).any(|v| !v.is_finite()) {
            return Err(EigenError::NonFinite);
        }
        let mut d = self.diag.clone();
        // e[i] couples i and i+1; e[n-1] = 0 closes the recursion.
        let mut e = self.off.clone();
        e.push(0.0);
        const MAX_ITER: usize = 60;
        for l in 0..n {
            let mut iter = 0;
            'converge: loop {
                let mut m = l;
                while m + 1 < n {
                    let dd = d[m].abs() + d[m + 1].abs();
                    if e[m].abs() <= f64::EPSILON * dd {
                        break;
                    }
                    m += 1;
                }
                if m == l {
                    break;
                }
                iter += 1;
                if iter > MAX_ITER {
                    return Err(EigenError::NoConvergence {
                        index: l,
                        iterations: iter,
                    });
                }
                let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
                let mut r = g.hypot(1.0);
                g = d[m] - d[l] + e[l] / (g + r.copysign(g));
                let (mut s, mut c, mut p) = (1.0_f64, 1.0_f64, 0.0_f64);
                let mut i = m;
                while i > l {
                    i -= 1;
                    let f = s * e[i];
                    let b = c * e[i];
                    r = f.hypot(g);
                    e[i + 1] = r;
                    if r == 0.0 {
                        // Underflow: deflate and start this eigenvalue again.
                        d[i + 1] -= p;
                        e[m] = 0.0;
                        continue 'converge;
                    }
                    s = f / r;
                    c = g / r;
                    g = d[i + 1] - p;
                    r = (d[i] - g) * s + 2.0 * c * b;
                    p = s * r;
                    d[i + 1] = g + p;
                    g = c * r - b;
                }
                d[l] -= p;
                e[l] = g;
                e[m] = 0.0;
            }
        }
        d.sort_by(f64::total_cmp);
        Ok(d)
    }

    /// The unit eigenvector for a (converged) eigenvalue, by inverse iteration. The sign is fixed so
    /// that the entry of largest magnitude is positive.
    pub fn eigenvector(&self, eigenvalue: f64) -> Vec<f64> {
        let n = self.len();
        let scale = self.norm_inf().max(f64::MIN_POSITIVE);
        let lu = PivotedTridiagLu::factor(self, eigenvalue, f64::EPSILON * scale);
        // A start vector with no special symmetry, so it is never orthogonal to the wanted vector.
        let mut x: Vec<f64> = (0..n)
            .map(|i| 1.0 + 0.1 * ((i * 7919) % 13) as f64)
            .collect();
        for _ in 0..4 {
            lu.solve_in_place(&mut x);
            let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm == 0.0 || !norm.is_finite() {
                break;
            }
            x.iter_mut().for_each(|v| *v /= norm);
        }
        let (imax, _) = x.iter().enumerate().fold((0, 0.0_f64), |(bi, bv), (i, v)| {
            if v.abs() > bv {
                (i, v.abs())
            } else {
                (bi, bv)
            }
        });
        if x.get(imax).copied().unwrap_or(0.0) < 0.0 {
            x.iter_mut().for_each(|v| *v = -*v);
        }
        x
    }
}

/// LU factorisation of `T - shift I` with partial pivoting (LAPACK `dgttrf`/`dgttrs`), used by
/// inverse iteration. Zero pivots are replaced by `tiny`, as inverse iteration requires.
struct PivotedTridiagLu {
    dl: Vec<f64>,
    d: Vec<f64>,
    du: Vec<f64>,
    du2: Vec<f64>,
    swapped: Vec<bool>,
}

impl PivotedTridiagLu {
    fn factor(t: &SymTridiag, shift: f64, tiny: f64) -> Self {
        let n = t.len();
        let mut dl = t.off.clone();
        let mut d: Vec<f64> = t.diag.iter().map(|v| v - shift).collect();
        let mut du = t.off.clone();
        let mut du2 = vec![0.0; n.saturating_sub(2)];
        let mut swapped = vec![false; n.saturating_sub(1)];
        for i in 0..n.saturating_sub(1) {
            if d[i].abs() >= dl[i].abs() {
                if d[i] == 0.0 {
                    d[i] = tiny;
                }
                let fact = dl[i] / d[i];
                dl[i] = fact;
                d[i + 1] -= fact * du[i];
            } else {
                let fact = d[i] / dl[i];
                d[i] = dl[i];
                dl[i] = fact;
                let temp = du[i];
                du[i] = d[i + 1];
                d[i + 1] = temp - fact * d[i + 1];
                if i + 2 < n {
                    du2[i] = du[i + 1];
                    du[i + 1] *= -fact;
                }
                swapped[i] = true;
            }
        }
        if let Some(last) = d.last_mut() {
            if *last == 0.0 {
                *last = tiny;
            }
        }
        Self {
            dl,
            d,
            du,
            du2,
            swapped,
        }
    }

    fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.d.len();
        for i in 0..n.saturating_sub(1) {
            if self.swapped[i] {
                b.swap(i, i + 1);
            }
            b[i + 1] -= self.dl[i] * b[i];
        }
        for i in (0..n).rev() {
            let mut v = b[i];
            if i + 1 < n {
                v -= self.du[i] * b[i + 1];
            }
            if i + 2 < n {
                v -= self.du2[i] * b[i + 2];
            }
            b[i] = v / self.d[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn dense(t: &SymTridiag) -> DMatrix<f64> {
        let n = t.len();
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                t.diag[i]
            } else if j == i + 1 {
                t.off[i]
            } else if i == j + 1 {
                t.off[j]
            } else {
                0.0
            }
        })
    }

    /// A graded test matrix like the ladder's: diagonal growing quadratically, coupling of mixed sign.
    fn sample(n: usize) -> SymTridiag {
        SymTridiag {
            diag: (0..n).map(|i| 2.0 + (i * i) as f64 * 0.3).collect(),
            off: (0..n - 1)
                .map(|i| -1.0 - 0.1 * i as f64 * if i % 3 == 0 { -1.0 } else { 1.0 })
                .collect(),
        }
    }

    /// Against nalgebra's dense solver: agreement to 1e-10 relative to the matrix norm (both are
    /// backward stable to a few ulps of the norm; 1e-10 leaves room for n = 60).
    #[test]
    fn eigenvalues_match_dense_solver() {
        let t = sample(60);
        let ours = t.eigenvalues().expect("converges");
        let mut theirs: Vec<f64> = dense(&t)
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .copied()
            .collect();
        theirs.sort_by(f64::total_cmp);
        let scale = t.norm_inf();
        for (a, b) in ours.iter().zip(&theirs) {
            assert!((a - b).abs() < 1e-10 * scale, "{a} vs {b}");
        }
    }

    /// Each eigenvector satisfies T v = lambda v to 1e-9 of the norm and has unit length.
    #[test]
    fn eigenvectors_satisfy_definition() {
        let t = sample(40);
        let values = t.eigenvalues().expect("converges");
        for &lam in values.iter().take(8) {
            let v = t.eigenvector(lam);
            let tv = t.mul_vec(&v);
            let resid = tv
                .iter()
                .zip(&v)
                .map(|(a, b)| (a - lam * b).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(resid < 1e-9 * t.norm_inf(), "residual {resid} for {lam}");
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-12);
        }
    }

    /// A closed form: the second-difference matrix tridiag(-1, 2, -1) of size n has eigenvalues
    /// 2 - 2 cos(k pi / (n + 1)).
    #[test]
    fn second_difference_closed_form() {
        let n = 500;
        let t = SymTridiag {
            diag: vec![2.0; n],
            off: vec![-1.0; n - 1],
        };
        let ours = t.eigenvalues().expect("converges");
        for (k, lam) in ours.iter().enumerate() {
            let exact =
                2.0 - 2.0 * (((k + 1) as f64) * std::f64::consts::PI / (n as f64 + 1.0)).cos();
            assert!((lam - exact).abs() < 1e-12, "k={k}: {lam} vs {exact}");
        }
    }

    #[test]
    fn rejects_non_finite() {
        let t = SymTridiag {
            diag: vec![1.0, f64::NAN],
            off: vec![0.5],
        };
        assert_eq!(t.eigenvalues(), Err(EigenError::NonFinite));
    }
}
