//! `[plant]`: what the simulated blade really is, wherever it differs from what the designs believe
//! (`[blade]`). Every design is made on `[blade]` ([`crate::control::designs::DesignPlant`]); every
//! simulation, study and `export-state-space --loop frame` runs on the truth plant this section
//! makes. A key left out is the design's belief; with no `[plant]` the truth is `[blade]` itself and
//! every figure is what it was without the section.

use serde::{Deserialize, Serialize};

use super::{Scenario, ELEMENTS_RANGE};
use crate::blade::LadderModel;
use crate::sim::{Encoder, PlantEffects, PropellerMoment};
use crate::validate::{check_non_negative, check_positive, check_range, InvalidValue, Named};

/// How the truth plant's material damping acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DampingForm {
    /// The ladder's viscous law (Eq. 2.11): `d` of `damping_n_m2_s_per_rad`.
    #[default]
    Viscous,
    /// A loss factor flat over the band on the membrane's strain (`loss_factor`), in place of
    /// the viscous law.
    Structural,
}

impl Named for DampingForm {
    const NAMES: &'static [(&'static str, Self)] =
        &[("viscous", Self::Viscous), ("structural", Self::Structural)];
}

/// `[plant]`: the truth plant's differences from `[blade]` (all optional) and the effects the
/// design model leaves out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSection {
    /// Membrane elements of the truth plant (any count from 2 to 5000); the stations stay at their
    /// spans (each at the truth's rung nearest it: put them on rungs with a multiple of
    /// `blade.elements`). A whole float is taken (a sweep sets an absent key as a number).
    #[serde(
        deserialize_with = "whole_count",
        skip_serializing_if = "Option::is_none"
    )]
    pub elements: Option<usize>,
    /// The true spin rate (rpm); the designs and the maneuver keep `blade.spin_rate_rpm`, the
    /// hub's measured rate.
    pub spin_rate_rpm: Option<f64>,
    /// The true tip mass (kg).
    pub tip_mass_kg: Option<f64>,
    /// The true film density (kg/m^3).
    pub density_kg_m3: Option<f64>,
    /// The true film modulus (GPa), for the slack check.
    pub modulus_gpa: Option<f64>,
    /// The true viscous damping d (N m^2 s/rad), with `damping = "viscous"`.
    pub damping_n_m2_s_per_rad: Option<f64>,
    /// `viscous` (Eq. 2.11) or `structural` (a loss factor on the membrane's strain).
    pub damping: DampingForm,
    /// The structural form's loss factor eta (each mode's damping ratio is eta / 2 times its
    /// membrane share); 2e-5 makes a mode all membrane 0.001 %, the thesis's first mode.
    pub loss_factor: f64,
    /// `linear` (the ladder's -J Omega^2 theta) or `nonlinear` (each rung's
    /// -J Omega^2 sin(theta) cos(theta) of its absolute pitch).
    pub propeller_moment: PropellerMoment,
    /// Counts per motor revolution of the inner loop's encoder (0: the exact root angle and
    /// rate); the rate is estimated from the counts through `rate_filter_s`.
    pub encoder_counts_per_rev: u64,
    /// The time constant of the encoder's rate estimate (s): a filtered difference.
    pub rate_filter_s: f64,
    /// `[plant.camera]`: the camera as it really is on its mount, which renders the image
    /// sensor's frames; the measurement keeps `[camera]` (what the team believes, nominal or
    /// calibrated). None: the frames are rendered through `[camera]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<PlantCamera>,
}

/// `[plant.camera]`: the true mount and principal point, each left out as `[camera]` says.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PlantCamera {
    /// The true roll on the mount (deg).
    pub roll_deg: Option<f64>,
    /// The true yaw on the mount (deg).
    pub yaw_deg: Option<f64>,
    /// The true tilt (deg).
    pub tilt_deg: Option<f64>,
    /// The true principal point's offset from the camera file's (px: right, down).
    pub principal_point_offset_px: [f64; 2],
}

/// An optional count written as an integer or a whole float (`95` or `95.0`).
fn whole_count<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    let v = f64::deserialize(d)?;
    if v >= 0.0 && v.fract() == 0.0 && v <= usize::MAX as f64 {
        Ok(Some(v as usize))
    } else {
        Err(serde::de::Error::custom(format!(
            "plant.elements = {v}: allowed a whole number of elements"
        )))
    }
}

/// The loss factor a structural form takes when `[plant] loss_factor` is not given.
pub const DEFAULT_LOSS_FACTOR: f64 = 2.0e-5;

impl Default for PlantSection {
    /// An empty `[plant]`: the truth is `[blade]`.
    fn default() -> Self {
        Self {
            elements: None,
            spin_rate_rpm: None,
            tip_mass_kg: None,
            density_kg_m3: None,
            modulus_gpa: None,
            damping_n_m2_s_per_rad: None,
            damping: DampingForm::Viscous,
            loss_factor: DEFAULT_LOSS_FACTOR,
            propeller_moment: PropellerMoment::Linear,
            encoder_counts_per_rev: 0,
            rate_filter_s: 0.01,
            camera: None,
        }
    }
}

impl PlantSection {
    /// `[plant]`.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        if let Some(c) = &self.camera {
            for (key, v, lim) in [
                ("plant.camera.roll_deg", c.roll_deg, 10.0),
                ("plant.camera.yaw_deg", c.yaw_deg, 10.0),
                ("plant.camera.tilt_deg", c.tilt_deg, 45.0),
            ] {
                if let Some(v) = v {
                    crate::validate::check_range(key, v, -lim, lim, "deg")?;
                }
            }
            for (k, v) in c.principal_point_offset_px.iter().enumerate() {
                crate::validate::check_range(
                    &format!("plant.camera.principal_point_offset_px[{k}]"),
                    *v,
                    -100.0,
                    100.0,
                    "px",
                )?;
            }
        }
        if let Some(n) = self.elements {
            let (lo, hi) = ELEMENTS_RANGE;
            if n < lo || n > hi {
                return Err(InvalidValue::new(
                    "plant.elements",
                    n,
                    format!("an integer from {lo} to {hi}"),
                ));
            }
            if self.damping == DampingForm::Structural && n > MAX_STRUCTURAL_ELEMENTS {
                return Err(InvalidValue::new(
                    "plant.elements",
                    n,
                    format!(
                        "at most {MAX_STRUCTURAL_ELEMENTS} with damping = \"structural\" (its matrix is dense)"
                    ),
                ));
            }
        }
        let optional = [
            ("plant.spin_rate_rpm", self.spin_rate_rpm, true),
            ("plant.tip_mass_kg", self.tip_mass_kg, false),
            ("plant.density_kg_m3", self.density_kg_m3, true),
            ("plant.modulus_gpa", self.modulus_gpa, true),
            (
                "plant.damping_n_m2_s_per_rad",
                self.damping_n_m2_s_per_rad,
                false,
            ),
        ];
        for (key, value, positive) in optional {
            match (value, positive) {
                (Some(v), true) => check_positive(key, v)?,
                (Some(v), false) => check_non_negative(key, v)?,
                (None, _) => {}
            }
        }
        check_range("plant.loss_factor", self.loss_factor, 0.0, 1.0, "")?;
        if self.encoder_counts_per_rev > 0 {
            check_range(
                "plant.encoder_counts_per_rev",
                self.encoder_counts_per_rev as f64,
                4.0,
                (1u64 << 32) as f64,
                "counts",
            )?;
            check_positive("plant.rate_filter_s", self.rate_filter_s)?;
        }
        Ok(())
    }

    /// Whether the section changes anything.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// The largest truth plant with a structural damping matrix (dense: its eigen-decomposition).
pub const MAX_STRUCTURAL_ELEMENTS: usize = 1000;

impl Scenario {
    /// The truth plant as a scenario: `[blade]` with `[plant]`'s values in, the stations moved to
    /// the truth's rungs nearest their spans. The design side ([`Scenario::root_law`]) never reads
    /// it.
    pub fn truth_scenario(&self) -> Scenario {
        let p = &self.plant;
        let mut truth = self.clone();
        let b = &mut truth.blade;
        if let Some(v) = p.spin_rate_rpm {
            b.spin_rate_rpm = v;
        }
        if let Some(v) = p.tip_mass_kg {
            b.tip_mass_kg = v;
        }
        if let Some(v) = p.density_kg_m3 {
            b.density_kg_m3 = v;
        }
        if let Some(v) = p.modulus_gpa {
            b.modulus_gpa = v;
        }
        if let Some(v) = p.damping_n_m2_s_per_rad {
            b.damping_n_m2_s_per_rad = v;
        }
        if p.damping == DampingForm::Structural {
            b.damping_n_m2_s_per_rad = 0.0;
        }
        if let Some(n) = p.elements {
            let old = self.blade.elements as f64;
            let to_rung = |r: usize| ((r - 1) as f64 * n as f64 / old).round() as usize + 1;
            truth.sensing.station_rung = to_rung(self.sensing.station_rung).clamp(2, n + 1);
            truth.sensing.extra_station_rungs = self
                .sensing
                .extra_station_rungs
                .iter()
                .map(|&r| to_rung(r).clamp(2, n + 1))
                .collect();
            truth.blade.elements = n;
        }
        truth
    }

    /// The truth plant's membrane ladder (its structural damping in, if any), from `truth`, this
    /// scenario's [`Scenario::truth_scenario`].
    pub fn truth_ladder(&self, truth: &Scenario) -> LadderModel {
        let mut ladder = truth.ladder();
        if self.plant.damping == DampingForm::Structural {
            ladder.extra_damping = Some(ladder.structural_damping(self.plant.loss_factor));
        }
        ladder
    }

    /// What the truth plant adds to the linear loop: the propeller moment's form, the encoder, the
    /// film's modulus for the slack check.
    pub fn plant_effects(&self) -> PlantEffects {
        let p = &self.plant;
        PlantEffects {
            propeller: p.propeller_moment,
            encoder: (p.encoder_counts_per_rev > 0).then(|| Encoder {
                root_quantum_rad: 2.0 * std::f64::consts::PI
                    / (p.encoder_counts_per_rev as f64 * self.actuator.gear_ratio),
                rate_filter_s: p.rate_filter_s,
            }),
            modulus_pa: p.modulus_gpa.unwrap_or(self.blade.modulus_gpa) * 1e9,
        }
    }
}
