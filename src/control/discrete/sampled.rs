//! A frame law's loop at its update instants, and the sine maneuver's forced response of its
//! model (the module doc of [`super`]).

use nalgebra::{Complex, DMatrix, DVector};

use super::margins::CommandLoop;
use super::{frame_model, DiscreteLaw};
use crate::control::plant::InnerLoopPlant;
use crate::control::{ManeuverKind, Reference};

/// The loop's linear model at the update instants: `z_{k+1} = A z_k + b_bias beta` with
/// `z = [x, w (the true plant and its frame chain), xi_hat (the estimator's prior)]`, the
/// estimator on its steady-state gain, the measurement biased by a constant `beta`.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLoop {
    /// The period of the updates (s).
    pub period_s: f64,
    /// The transition.
    pub a: DMatrix<f64>,
    /// Input column of a constant measurement bias.
    pub b_bias: DVector<f64>,
    /// The true plant's states (2 (N + 1)), first in z.
    pub plant_states: usize,
    /// The same loop cut at the plant's input: the margins at the actuator command.
    pub command: CommandLoop,
}

impl DiscreteLaw {
    /// A sine maneuver's steady forced response of the model per unit amplitude, with the input
    /// sampled mid-interval: `(e^{j w T} I - F)^-1 g e^{j w T / 2}`; None for a held pitch (or a
    /// resonance of the model, where it has none).
    pub fn forced_phasor(&self, reference: &Reference) -> Option<DVector<Complex<f64>>> {
        if reference.kind == ManeuverKind::Collective || reference.omega_rad_s == 0.0 {
            return None;
        }
        let n = self.f.nrows();
        let wt = reference.omega_rad_s * self.period_s;
        let m = DMatrix::<Complex<f64>>::identity(n, n) * Complex::from_polar(1.0, wt)
            - self.f.map(|v| Complex::new(v, 0.0));
        // The reference's own column (with a roll-off, it is not the command's).
        let g = self.g_ref.as_ref().unwrap_or(&self.g);
        let rhs = g.map(|v| Complex::from_polar(v, 0.5 * wt));
        m.lu()
            .solve(&rhs)
            .filter(|x| x.iter().all(|z| z.is_finite()))
    }

    /// The sampled loop of this law on `truth` read at `truth_outputs` (the stations' rows on
    /// its state, the law's order; the plant the law runs on, perhaps not the one it was
    /// designed on) with a camera of latency `truth_delay_s`.
    pub fn sampled_loop(
        &self,
        truth: &InnerLoopPlant,
        truth_outputs: &[DVector<f64>],
        truth_delay_s: f64,
    ) -> SampledLoop {
        // The same roll-off on the truth's input, as the simulation runs it.
        let filtered;
        let padded: Vec<DVector<f64>>;
        let (truth, truth_outputs) = match &self.command_filter {
            Some(cf) => {
                filtered = cf.augment(truth).0;
                padded = truth_outputs.iter().map(|c| cf.pad(c)).collect();
                (&filtered, padded.as_slice())
            }
            None => (truth, truth_outputs),
        };
        let (ft, gt, ht, _) =
            frame_model(truth, truth_outputs, self.period_s, truth_delay_s, false);
        let (nt, ne) = (ft.nrows(), self.f.nrows());
        let m = &self.gain_steady;
        // u_k = -k . (xi_hat + M (y - H xi_hat)), y = H_t z_t + beta 1.
        let imh = DMatrix::<f64>::identity(ne, ne) - m * &self.h;
        let km: DVector<f64> = m.transpose() * &self.k; // k' M, per station
        let u_z: DVector<f64> = -(ht.transpose() * &km); // dU / dz_t
        let u_e: DVector<f64> = -(imh.transpose() * &self.k); // dU / dxi_hat
        let u_b = -km.sum();
        let ones = DVector::from_element(m.ncols(), 1.0);
        let mut a = DMatrix::zeros(nt + ne, nt + ne);
        a.view_mut((0, 0), (nt, nt))
            .copy_from(&(&ft + &gt * u_z.transpose()));
        a.view_mut((0, nt), (nt, ne))
            .copy_from(&(&gt * u_e.transpose()));
        let fm = &self.f * m;
        a.view_mut((nt, 0), (ne, nt))
            .copy_from(&(&fm * &ht + &self.g * u_z.transpose()));
        a.view_mut((nt, nt), (ne, ne))
            .copy_from(&(&self.f * &imh + &self.g * u_e.transpose()));
        let mut b_bias = DVector::zeros(nt + ne);
        b_bias.rows_mut(0, nt).copy_from(&(&gt * u_b));
        b_bias
            .rows_mut(nt, ne)
            .copy_from(&(&fm * ones + &self.g * u_b));
        // Cut at the plant's input: the loop above is this one closed with u = w.
        let mut open = a.clone();
        open.view_mut((0, 0), (nt, nt)).copy_from(&ft);
        open.view_mut((0, nt), (nt, ne)).fill(0.0);
        let mut b = DVector::zeros(nt + ne);
        b.rows_mut(0, nt).copy_from(&gt);
        let mut c = DVector::zeros(nt + ne);
        c.rows_mut(0, nt).copy_from(&u_z);
        c.rows_mut(nt, ne).copy_from(&u_e);
        SampledLoop {
            period_s: self.period_s,
            a,
            b_bias,
            plant_states: truth.a.nrows(),
            command: CommandLoop {
                a: open,
                b,
                c,
                period_s: self.period_s,
            },
        }
    }
}

impl SampledLoop {
    /// The eigenvalues z of the transition.
    pub fn eigenvalues_z(&self) -> Vec<Complex<f64>> {
        self.a.complex_eigenvalues().iter().copied().collect()
    }

    /// The equivalent continuous eigenvalues `ln(z) / T` (rad/s), sorted by imaginary part; an
    /// eigenvalue at z = 0 (a pure delay) has none and is left out.
    pub fn equivalent_eigenvalues(&self) -> Vec<Complex<f64>> {
        let mut s: Vec<Complex<f64>> = self
            .eigenvalues_z()
            .into_iter()
            .filter(|z| z.norm() > 1e-12)
            .map(|z| z.ln() / self.period_s)
            .collect();
        s.sort_by(|a, b| a.im.total_cmp(&b.im).then(a.re.total_cmp(&b.re)));
        s
    }

    /// The spectral radius (the loop is stable when it is below 1).
    pub fn spectral_radius(&self) -> f64 {
        self.eigenvalues_z()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }

    /// The root's static angle per unit of a constant measurement bias (rad/rad): the fixed
    /// point of `z = A z + b_bias`; None when `I - A` is singular.
    pub fn root_offset_per_bias(&self) -> Option<f64> {
        let n = self.a.nrows();
        let lu = (DMatrix::<f64>::identity(n, n) - &self.a).lu();
        lu.solve(&self.b_bias)
            .map(|z| z[0])
            .filter(|v| v.is_finite())
    }
}
