//! The modes report behind `heliotwist modes`: clamped- and free-root twist modes beside MacNeal.

use serde::Serialize;

use super::hanging::HangingRibbon;
use super::{macneal_twist_per_rev, BladeError, LadderModel, Mode, Tension};

/// Everything `heliotwist modes` prints, in SI units.
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// Number of elements N.
    pub elements: usize,
    /// Number of rungs N + 1.
    pub rungs: usize,
    /// What tensions the membrane (the spin, or gravity on a hanging blade).
    pub tension: Tension,
    /// Spin rate Omega (rad/s); 0 for a hanging blade.
    pub spin_rate_rad_s: f64,
    /// Spin period 2 pi / Omega (s); null for a hanging blade.
    pub spin_period_s: Option<f64>,
    /// Tip mass (kg).
    pub tip_mass_kg: f64,
    /// Material damping d (N m^2 s/rad).
    pub damping_n_m2_s_per_rad: f64,
    /// Root-clamped modes (theta_1 = 0): the zeros of theta_1 / M_root, MacNeal's boundary condition.
    pub clamped_root_modes: Vec<Mode>,
    /// Free-root modes: the poles of theta_1 / M_root.
    pub free_root_modes: Vec<Mode>,
    /// MacNeal's closed form sqrt(n(n+1)/2 + 1) per rev for odd n, as many as clamped modes listed.
    /// Exact for a blade without tip mass in the limit of many elements. Empty for a hanging blade.
    pub macneal_per_rev: Vec<f64>,
    /// A hanging blade whose point masses all sit at the tip: the closed form of the uniform
    /// ribbon with that tip weight (Hz, [`super::hanging`]), as many as clamped modes listed; empty
    /// in flight or with a point mass inboard of the tip (no closed form).
    pub hanging_closed_form_hz: Vec<f64>,
    /// The hanging blade's first flap (sideways, pendulum) frequency (Hz), a string's: the flap of
    /// a membrane without bending stiffness obeys the twist's equation with every mass's radius of
    /// gyration `c / sqrt(12)` (the film's own), so it is the first clamped mode of that ladder
    /// ([`flap_twin`]). A twist mode meets it when the twist inertia is the film's. Null in flight.
    pub hanging_first_flap_hz: Option<f64>,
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
        let spinning = p.tension == Tension::Centrifugal;
        let hanging = hanging_ribbon(model);
        let two_pi = 2.0 * std::f64::consts::PI;
        let hanging_closed_form_hz = hanging
            .filter(|(_, all_at_tip)| *all_at_tip)
            .map(|(ribbon, _)| {
                ribbon
                    .twist_omegas_rad_s(clamped.len())
                    .iter()
                    .map(|w| w / two_pi)
                    .collect()
            })
            .unwrap_or_default();
        let hanging_first_flap_hz = match hanging {
            Some(_) => flap_twin(model)
                .clamped_root_modes(1)?
                .first()
                .map(|m| m.freq_hz),
            None => None,
        };
        Ok(Self {
            elements: p.elements,
            rungs: model.rungs(),
            tension: p.tension,
            spin_rate_rad_s: if spinning { p.spin_rate_rad_s } else { 0.0 },
            spin_period_s: spinning.then(|| two_pi / p.spin_rate_rad_s),
            tip_mass_kg: p.tip_mass_kg,
            damping_n_m2_s_per_rad: p.damping_n_m2_s_per_rad,
            macneal_per_rev: if spinning {
                macneal_twist_per_rev(clamped.len())
            } else {
                Vec::new()
            },
            hanging_closed_form_hz,
            hanging_first_flap_hz,
            clamped_root_modes: clamped,
            free_root_modes: free,
            first_clamped_time_constant_s,
        })
    }

    /// A readable table.
    pub fn to_table(&self) -> String {
        if let Tension::Gravity { g_m_s2 } = self.tension {
            return self.hanging_table(g_m_s2);
        }
        let mut out = format!(
            "Membrane ladder: {} elements ({} rungs), Omega = {:.6} rad/s ({:.1} s per rev), tip mass {} kg, d = {:e} N m^2 s/rad\n\n",
            self.elements, self.rungs, self.spin_rate_rad_s, self.spin_period_s.unwrap_or(f64::NAN), self.tip_mass_kg, self.damping_n_m2_s_per_rad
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
                        m.freq_per_rev.unwrap_or(f64::NAN),
                        m.freq_hz,
                        100.0 * m.damping_ratio,
                        mac,
                        100.0 * (m.freq_per_rev.unwrap_or(f64::NAN) / mac - 1.0)
                    ));
                }
                None => out.push_str(&format!("{:38}|{:21}|", "", "")),
            }
            if let Some(m) = self.free_root_modes.get(i) {
                out.push_str(&format!(
                    " {:>8.4}  {:>10.6}  {:>10.6}",
                    m.freq_per_rev.unwrap_or(f64::NAN),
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

    /// The table of a hanging blade: Hz, beside the closed form where there is one.
    fn hanging_table(&self, g_m_s2: f64) -> String {
        let mut out = format!(
            "Hanging membrane ladder: {} elements ({} rungs), g = {} m/s^2, tip mass {} kg, d = {:e} N m^2 s/rad\n\n",
            self.elements, self.rungs, g_m_s2, self.tip_mass_kg, self.damping_n_m2_s_per_rad
        );
        out.push_str(
            "mode |   clamped root (theta_1 = 0)   |  closed form (ribbon)  |      free root\n",
        );
        out.push_str("     |       Hz        zeta (%)       |       Hz    diff (%)   |       Hz        zeta (%)\n");
        out.push_str(&"-".repeat(96));
        out.push('\n');
        let rows = self
            .clamped_root_modes
            .len()
            .max(self.free_root_modes.len());
        for i in 0..rows {
            out.push_str(&format!("{:>4} |", i + 1));
            match self.clamped_root_modes.get(i) {
                Some(m) => out.push_str(&format!(
                    " {:>11.6}  {:>12.6}       |",
                    m.freq_hz,
                    100.0 * m.damping_ratio
                )),
                None => out.push_str(&format!("{:32}|", "")),
            }
            match (
                self.hanging_closed_form_hz.get(i),
                self.clamped_root_modes.get(i),
            ) {
                (Some(f), Some(m)) => out.push_str(&format!(
                    " {:>10.6}  {:>+8.3}   |",
                    f,
                    100.0 * (m.freq_hz / f - 1.0)
                )),
                _ => out.push_str(&format!("{:24}|", "   (none)")),
            }
            if let Some(m) = self.free_root_modes.get(i) {
                out.push_str(&format!(
                    " {:>11.6}  {:>12.6}",
                    m.freq_hz,
                    100.0 * m.damping_ratio
                ));
            }
            out.push('\n');
        }
        if self.hanging_closed_form_hz.is_empty() {
            out.push_str("\nNo closed form: a point mass sits inboard of the tip (the closed form is the uniform ribbon with a tip weight).\n");
        }
        if let Some(f) = self.hanging_first_flap_hz {
            out.push_str(&format!(
                "The blade's first flap (pendulum) mode, the same ladder with every mass at the film's radius of gyration c/sqrt(12): {f:.4} Hz.\n"
            ));
        }
        out
    }
}

/// The ladder whose twist modes are the hanging blade's flap modes: every point mass, and the tip
/// mass, with the film's radius of gyration `c / sqrt(12)` (the flap's inertia per unit stiffness is
/// its mass per unit tension, the twist's `m r^2` per `F c^2 / 12`).
pub fn flap_twin(model: &LadderModel) -> LadderModel {
    let mut p = model.params.clone();
    let r = p.chord_m / 12f64.sqrt();
    for m in &mut p.point_masses {
        m.gyration_radius_m = r;
    }
    if p.tip_mass_kg > 0.0 {
        p.point_masses.push(super::PointMass {
            span_m: p.span_m,
            mass_kg: p.tip_mass_kg,
            gyration_radius_m: r,
        });
        p.tip_mass_kg = 0.0;
    }
    LadderModel::new(&p)
}

/// The uniform ribbon with a tip weight a hanging ladder is, and whether every point mass sits at its
/// tip (so the closed form is the ladder's own continuum); None in flight.
fn hanging_ribbon(model: &LadderModel) -> Option<(HangingRibbon, bool)> {
    let p = &model.params;
    let Tension::Gravity { g_m_s2 } = p.tension else {
        return None;
    };
    let at_tip = |x: f64| (x - p.span_m).abs() <= 1e-9 * p.span_m;
    let tip: Vec<_> = p.point_masses.iter().filter(|m| at_tip(m.span_m)).collect();
    let all_at_tip = tip.len() == p.point_masses.len();
    Some((
        HangingRibbon {
            span_m: p.span_m,
            chord_m: p.chord_m,
            line_density_kg_m: p.line_density_kg_m(),
            tip_mass_kg: p.tip_mass_kg + tip.iter().map(|m| m.mass_kg).sum::<f64>(),
            tip_inertia_kg_m2: tip.iter().map(|m| m.twist_inertia_kg_m2()).sum(),
            g_m_s2,
        },
        all_at_tip,
    ))
}
