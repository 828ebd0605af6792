//! The root controllers, each in its own file with its own `[controller.<kind>]` table: the
//! table's struct (its keys with units, the defaults), its validation and the [`RootLaw`] it
//! builds on the plant it is designed on ([`DesignPlant`]).
//!
//! * `smith-thesis` ([`smith_thesis`]): Smith (2015) Figs. 3.4, 3.16: a position loop and the lag
//!   outer loop.
//! * `macneal-passive`, `guerrant-pd-ff`, `blomquist-dual` ([`anchors`]): the historical designs of
//!   thesis ch. 1 (Figs. 1.3, 1.7, Eq. 1.1).
//! * `wave-absorbing` ([`wave`]): a position source whose command integrates the proximal
//!   differential twist (wave absorption).
//! * `lqg` ([`lqg_outer`]): an LQG outer loop on the inner-loop-closed model.
//! * `frame-lqg` ([`frame_lqg`]): an LQG outer loop in discrete time at the camera's frames.
//!
//! # Adding a design
//!
//! A new root controller is one file here, whose table struct implements [`Design`], and one line
//! in the `designs!` list at the end of this file; its table goes into `scenarios/default.toml`
//! (a test checks that the file parses to the defaults). The list makes the [`ControllerKind`]
//! word, the `[controller.<kind>]` table in [`DesignTables`], its validation (every table is
//! validated, the chosen one or not) and the dispatch to its law; `compare` and its robustness
//! table iterate [`ControllerKind::ALL`].

pub mod anchors;
pub mod frame_lqg;
pub mod lqg_outer;
pub mod smith_thesis;
pub mod wave;

use std::fmt::Debug;

use nalgebra::DVector;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

pub use anchors::{BlomquistTable, GuerrantTable, MacNealTable};
pub use frame_lqg::{FrameLqgTable, LinearisedAbout};
pub use lqg_outer::LqgTable;
pub use smith_thesis::{smith_thesis, SmithThesisTable};
pub use wave::{WaveAbsorbing, WaveTable};

use super::law::RootLaw;
use super::plant::InnerLoopPlant;
use crate::validate::InvalidValue;

/// What a design may ask of the plant it is made on (the scenario's `[blade]`, actuator and
/// camera): the scenario implements it.
pub trait DesignPlant {
    /// The root motor's torque per ampere, referred to the root (N m/A).
    fn root_torque_per_amp(&self) -> f64;
    /// The loop with an inner loop of gain `ki` alone, as a design plant, and the rows that pick
    /// the further stations' differential twists from its state (a frame law reads them).
    fn inner_loop_design(&self, ki: f64) -> (InnerLoopPlant, Vec<DVector<f64>>);
    /// c / L: the root's twist-wave speed over the sensing station's span (1/s).
    fn wave_rate_per_s(&self) -> f64;
    /// The camera's frame rate (Hz).
    fn camera_rate_hz(&self) -> f64;
    /// The camera's latency from exposure to the controller (s).
    fn camera_delay_s(&self) -> f64;
    /// The spin the design believes (rad/s; 0 for a blade hanging in 1 g).
    fn spin_rate_rad_s(&self) -> f64;
    /// The collective pitch the maneuver holds (rad): the command a design may be scheduled on.
    fn held_collective_rad(&self) -> f64;
}

/// A root controller's `[controller.<kind>]` table: its keys, its checks and its law.
pub trait Design: Debug + Clone + PartialEq + Default + Serialize + DeserializeOwned {
    /// Check every key; `table` is the table's dotted name (`controller.frame-lqg`), which every
    /// error's key starts with.
    fn validate(&self, table: &str) -> Result<(), InvalidValue>;

    /// The law on `plant`; a design that does not exist for these values is an error naming the
    /// key in `table` that sets it.
    fn law(&self, plant: &dyn DesignPlant, table: &str) -> Result<RootLaw, InvalidValue>;

    /// Whether the design exists on `plant` (checked for the chosen design when a scenario is
    /// validated): an error naming the key in `table` that sets it. A design that may not exist
    /// ([`Design::MAY_NOT_EXIST`]) is made; the others always exist.
    fn check_on(&self, plant: &dyn DesignPlant, table: &str) -> Result<(), InvalidValue> {
        if Self::MAY_NOT_EXIST {
            self.law(plant, table).map(|_| ())
        } else {
            Ok(())
        }
    }

    /// Switch the design's outer loop off, keeping its inner loop (`simulate --inner-only`);
    /// false if no key of the design does that.
    fn switch_outer_loop_off(&mut self) -> bool {
        false
    }

    /// The inertia of the holder a passive mechanism drives, for a design with no motor of its
    /// own at the root (kg m^2); `None` for a motor-driven design.
    fn passive_holder_inertia_kg_m2(&self) -> Option<f64> {
        None
    }

    /// The design may not exist for its table's values (an LQG's Riccati equations may have no
    /// solution), so a scenario that chooses it is validated by making it.
    const MAY_NOT_EXIST: bool = false;

    /// The design runs at the camera's frames and reads `sensing.extra_station_rungs` too.
    const READS_FRAMES: bool = false;

    /// A historical design (thesis ch. 1) that `compare` also runs under its authors' idealisation.
    const ANCHOR: bool = false;
}

/// The list of designs: `Variant, field, "word", Table, "what it is";`, in the comparison's order.
macro_rules! designs {
    ($($variant:ident, $field:ident, $word:literal, $table:ty, $doc:literal;)*) => {
        /// Which root controller, as a scenario names it (`[controller] kind`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
        #[serde(rename_all = "kebab-case")]
        pub enum ControllerKind {
            $(#[doc = $doc] $variant,)*
        }

        impl crate::validate::Named for ControllerKind {
            const NAMES: &'static [(&'static str, Self)] = &[$(($word, Self::$variant),)*];
        }

        impl ControllerKind {
            /// Every design, in the comparison's order.
            pub const ALL: &'static [Self] = &[$(Self::$variant,)*];

            /// The scenario word, which is also its table's name.
            pub fn name(&self) -> &'static str {
                match self {
                    $(Self::$variant => $word,)*
                }
            }

            /// Whether the design runs at the camera's frames and reads the further stations.
            pub fn reads_frames(&self) -> bool {
                match self {
                    $(Self::$variant => <$table as Design>::READS_FRAMES,)*
                }
            }

            /// Whether the design is a historical anchor (`compare` adds its idealised row).
            pub fn is_anchor(&self) -> bool {
                match self {
                    $(Self::$variant => <$table as Design>::ANCHOR,)*
                }
            }
        }

        /// Every design's own table, `[controller.<kind>]`; each is validated whether chosen or not.
        #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
        #[serde(default)]
        pub struct DesignTables {
            $(#[doc = concat!("`[controller.", $word, "]`")] #[serde(rename = $word)] pub $field: $table,)*
        }

        impl DesignTables {
            /// Check every design's table; the first problem found.
            pub fn validate(&self) -> Result<(), InvalidValue> {
                $(self.$field.validate(concat!("controller.", $word))?;)*
                Ok(())
            }

            /// The law of design `kind` on `plant`.
            pub fn law(&self, kind: ControllerKind, plant: &dyn DesignPlant) -> Result<RootLaw, InvalidValue> {
                match kind {
                    $(ControllerKind::$variant => self.$field.law(plant, concat!("controller.", $word)),)*
                }
            }

            /// [`Design::check_on`] of design `kind`.
            pub fn check_on(&self, kind: ControllerKind, plant: &dyn DesignPlant) -> Result<(), InvalidValue> {
                match kind {
                    $(ControllerKind::$variant => self.$field.check_on(plant, concat!("controller.", $word)),)*
                }
            }

            /// [`Design::switch_outer_loop_off`] of design `kind`.
            pub fn switch_outer_loop_off(&mut self, kind: ControllerKind) -> bool {
                match kind {
                    $(ControllerKind::$variant => self.$field.switch_outer_loop_off(),)*
                }
            }

            /// [`Design::passive_holder_inertia_kg_m2`] of design `kind`.
            pub fn passive_holder_inertia_kg_m2(&self, kind: ControllerKind) -> Option<f64> {
                match kind {
                    $(ControllerKind::$variant => self.$field.passive_holder_inertia_kg_m2(),)*
                }
            }
        }
    };
}

designs! {
    MacnealPassive, macneal_passive, "macneal-passive", MacNealTable, "MacNeal: passive spring and dashpot from a position source (thesis Fig. 1.3).";
    GuerrantPdFf, guerrant_pd_ff, "guerrant-pd-ff", GuerrantTable, "Guerrant: PD + feed-forward on a torque source (thesis Eq. 1.1).";
    BlomquistDual, blomquist_dual, "blomquist-dual", BlomquistTable, "Blomquist: two actuators in series through a spiral spring (thesis Fig. 1.7).";
    SmithThesis, smith_thesis, "smith-thesis", SmithThesisTable, "Smith (2015): position loop + lag outer loop on the proximal differential twist.";
    WaveAbsorbing, wave_absorbing, "wave-absorbing", WaveTable, "A position source that integrates the proximal differential twist (wave absorption).";
    Lqg, lqg, "lqg", LqgTable, "An LQG outer loop on the inner-loop-closed model, with the camera in the design model.";
    FrameLqg, frame_lqg, "frame-lqg", FrameLqgTable, "An LQG outer loop in discrete time at the camera's frames, latency in the model.";
}

impl Default for ControllerKind {
    /// The thesis's design.
    fn default() -> Self {
        Self::SmithThesis
    }
}

/// `format!("{table}.{key}")`: a key of a design's table.
pub(crate) fn key(table: &str, name: &str) -> String {
    format!("{table}.{name}")
}

/// The error for a design that does not exist for its weights (its Riccati equations have no
/// solution), named by the table's energy weight.
pub(crate) fn no_design(
    table: &str,
    energy_weight_per_j: f64,
    design: &str,
    e: impl std::fmt::Display,
) -> InvalidValue {
    InvalidValue::new(
        key(table, "energy_weight_per_j"),
        energy_weight_per_j,
        format!("weights for which the {design} design exists ({e})"),
    )
}
