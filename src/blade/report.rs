//! The modes report behind `heliotwist modes`: clamped- and free-root twist modes beside MacNeal.

use serde::Serialize;

use super::{macneal_twist_per_rev, BladeError, LadderModel, Mode};

/// Everything `heliotwist modes` prints, in SI units.
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// Number of elements N.
    pub elements: usize,
    /// Number of rungs N + 1.
    pub rungs: usize,
    /// Spin rate Omega (rad/s).
    pub spin_rate_rad_s: f64,
    /// Spin period 2 pi / Omega (s).
    pub spin_period_s: f64,
    /// Tip mass (kg).
    pub tip_mass_kg: f64,
    /// Material damping d (N m^2 s/rad).
    pub damping_n_m2_s_per_rad: f64,
    /// Root-clamped modes (theta_1 = 0): the zeros of theta_1 / M_root, MacNeal's boundary condition.
    pub clamped_root_modes: Vec<Mode>,
    /// Free-root modes: the poles of theta_1 / M_root.
    pub free_root_modes: Vec<Mode>,
    /// MacNeal's closed form sqrt(n(n+1)/2 + 1) per rev for odd n, as many as clamped modes listed.
    /// Exact for a blade without tip mass in the limit of many elements.
    pub macneal_per_rev: Vec<f64>,
    /// Decay time constant 1 / (zeta omega) of the first clamped mode (s); null without damping.
    pub first_clamped_time_constant_s: Option<f64>,
}

impl ModesReport {
    /// Compute the lowest `count` modes of each family.
    pub fn compute(model: &LadderModel, count: usize) -> Result<Self, BladeError> {
        let clamped = model.clamped_root_modes(count)?;
        let free = model.free_root_modes(count)?;
        let first_clamped_time_constant_s = clamped.first().and_then(|m| {
            let rate = m.damping_ratio * m.omega_rad_s;
            (rate > 0.0).then(|| 1.0 / rate)
        });
        let p = &model.params;
        Ok(Self {
            elements: p.elements,
            rungs: model.rungs(),
            spin_rate_rad_s: p.spin_rate_rad_s,
            spin_period_s: 2.0 * std::f64::consts::PI / p.spin_rate_rad_s,
            tip_mass_kg: p.tip_mass_kg,
            damping_n_m2_s_per_rad: p.damping_n_m2_s_per_rad,
            macneal_per_rev: macneal_twist_per_rev(clamped.len()),
            clamped_root_modes: clamped,
            free_root_modes: free,
            first_clamped_time_constant_s,
        })
    }

    /// A readable table.
    pub fn to_table(&self) -> String {
        let mut out = format!(
            "Membrane ladder: {} elements ({} rungs), Omega = {:.6} rad/s ({:.1} s per rev), tip mass {} kg, d = {:e} N m^2 s/rad\n\n",
            self.elements, self.rungs, self.spin_rate_rad_s, self.spin_period_s, self.tip_mass_kg, self.damping_n_m2_s_per_rad
        );
        out.push_str("mode |      clamped root (theta_1 = 0)      |       MacNeal       |          free root\n");
        out.push_str("     |     /rev         Hz      zeta (%)   |    /rev   diff (%)  |     /rev         Hz      zeta (%)\n");
        out.push_str(&"-".repeat(104));
        out.push('\n');
        let rows = self
            .clamped_root_modes
            .len()
            .max(self.free_root_modes.len());
        for i in 0..rows {
            out.push_str(&format!("{:>4} |", i + 1));
            match self.clamped_root_modes.get(i) {
                Some(m) => {
                    let mac = self.macneal_per_rev[i];
                    out.push_str(&format!(
                        " {:>8.4}  {:>10.6}  {:>10.6}   | {:>7.4}  {:>+8.3}  |",
                        m.freq_per_rev,
                        m.freq_hz,
                        100.0 * m.damping_ratio,
                        mac,
                        100.0 * (m.freq_per_rev / mac - 1.0)
                    ));
                }
                None => out.push_str(&format!("{:38}|{:21}|", "", "")),
            }
            if let Some(m) = self.free_root_modes.get(i) {
                out.push_str(&format!(
                    " {:>8.4}  {:>10.6}  {:>10.6}",
                    m.freq_per_rev,
                    m.freq_hz,
                    100.0 * m.damping_ratio
                ));
            }
            out.push('\n');
        }
        if let Some(tc) = self.first_clamped_time_constant_s {
            out.push_str(&format!(
                "\nFirst clamped mode: decay time constant 1/(zeta omega) = {:.3e} s ({:.1} days).\n",
                tc,
                tc / 86400.0
            ));
        }
        if self.tip_mass_kg > 0.0 {
            out.push_str(
                "MacNeal's closed form assumes no tip mass; the tip mass's tension raises the frequencies above it.\n",
            );
        }
        out
    }
}
