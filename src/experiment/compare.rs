//! `heliotwist compare`: every root controller on one plant. Each design runs the scenario's blade,
//! actuator, sensor and compensation with `[controller] kind` switched, under the thesis's viscous
//! friction and under LuGre stiction; the maneuver is MacNeal's collective (the settling time is
//! measured on it) and the free decay is released from a static tip twist, its modes identified by
//! ERA. `--robustness` repeats the free decay over the blade, sensing and camera changes of the
//! robustness table.

use serde::Serialize;

pub use super::settling::{settling_time_s, static_tip_per_root_pitch};
use super::simulate::{simulate, simulate_with_law, SensorChoice, SimulationRun};
use super::ExperimentError;
use crate::actuator::StictionKind;
use crate::control::designs::ControllerKind;
use crate::control::ManeuverKind;
use crate::scenario::{FreeDecayStart, Scenario};
use crate::sim::Record;

/// One controller x friction row.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    /// Controller name.
    pub controller: String,
    /// Friction law (`saturated-viscous` or `lugre`).
    pub friction: String,
    /// Sensor.
    pub sensor: String,
    /// Whether every run stayed bounded and the linearised loop is stable.
    pub stable: bool,
    /// First mode's damping ratio (ERA on the free decay); null when unstable or not identified.
    pub first_mode_damping_ratio: Option<f64>,
    /// Second mode's.
    pub second_mode_damping_ratio: Option<f64>,
    /// Third mode's.
    pub third_mode_damping_ratio: Option<f64>,
    /// The tip twist after the collective maneuver stays within 5 % of its final value (its mean
    /// over the last revolution) from this time on (revolutions from the maneuver's start); null
    /// when it does not settle in the run or the root never reached the pitch.
    pub settling_time_revs: Option<f64>,
    /// Amplitude of theta_ref - theta_1 over the last ramp time of the maneuver (rad).
    pub root_tracking_error_rad: f64,
    /// Largest torque on the blade at the root (N m).
    pub peak_root_torque_nm: f64,
    /// Mean electrical power drawn (W).
    pub avg_power_drawn_w: f64,
    /// Why a run is not stable.
    pub warnings: Vec<String>,
}

/// The two friction laws of the comparison.
pub const FRICTIONS: [StictionKind; 2] = [StictionKind::Off, StictionKind::Lugre];

/// The friction label of the idealised rows.
pub const IDEALISED: &str = "none (idealised)";

/// MacNeal's, Guerrant's and Blomquist's designs: the anchors, which also get their authors'
/// idealised row.
pub fn is_anchor(kind: ControllerKind) -> bool {
    kind.is_anchor()
}

/// The anchors' own idealisation: no friction of any kind, no armature or holder inertia (an ideal
/// torque or position source, thesis ch. 1).
pub fn idealised(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    s.actuator.stiction = StictionKind::Off;
    s.actuator.kinetic_friction_limit_root_nm = 1e-12;
    s.actuator.viscous_friction_motor_nm_s_per_rad = 0.0;
    s.actuator.rotor_inertia_kg_m2 = 1e-15;
    s.controller.designs.macneal_passive.holder_inertia_kg_m2 = 1e-9;
    s
}

/// The comparison's scenario for one design and friction law: the collective maneuver, a tip-twist
/// free decay, the rest as given.
pub fn case(base: &Scenario, kind: ControllerKind, friction: StictionKind) -> Scenario {
    let mut s = base.clone();
    s.controller.kind = kind;
    s.actuator.stiction = friction;
    s.maneuver.kind = ManeuverKind::Collective;
    s.simulation.free_decay_start = FreeDecayStart::TipTwist;
    // Guerrant's Table 1.3 gains for the collective: K_p = K_ff = 2.62e-5 N m/rad, K_d = 9e-4.
    s.controller.designs.guerrant_pd_ff.kp_nm_per_rad = GUERRANT_COLLECTIVE_NM_PER_RAD;
    s.controller.designs.guerrant_pd_ff.kff_nm_per_rad = GUERRANT_COLLECTIVE_NM_PER_RAD;
    s
}

/// Thesis Table 1.3: Guerrant's K_p and K_ff for the collective maneuver (N m/rad).
pub const GUERRANT_COLLECTIVE_NM_PER_RAD: f64 = 2.62e-5;

/// One row from a run of `scenario` (the collective: its report holds the settling after the
/// ramp to the held pitch).
fn row(scenario: &Scenario, run: &SimulationRun) -> CompareRow {
    let r = &run.report;
    CompareRow {
        controller: scenario.controller.kind.name().to_string(),
        friction: r.friction_model.clone(),
        sensor: r.sensor.clone(),
        stable: r.stable,
        first_mode_damping_ratio: r.first_mode_damping_ratio,
        second_mode_damping_ratio: r.second_mode_damping_ratio,
        third_mode_damping_ratio: r.third_mode_damping_ratio,
        settling_time_revs: r.settling_time_revs,
        root_tracking_error_rad: r.summary.root_tracking_error_rad,
        peak_root_torque_nm: r.summary.peak_root_torque_nm,
        avg_power_drawn_w: r.summary.avg_power_drawn_w,
        warnings: r.warnings.clone(),
    }
}

/// What [`compare`] returns.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// One row per design x friction law (and the anchors' idealised rows).
    pub rows: Vec<CompareRow>,
    /// Each row's maneuver record, labelled `controller (friction)`, for the plot.
    pub tips: Vec<(String, Record)>,
}

/// The comparison: one row per design x friction law, with the tip twist of each run (for the
/// plot). `progress` is called after each row with (done, total).
pub fn compare(
    base: &Scenario,
    choice: SensorChoice,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Comparison, ExperimentError> {
    let mut rows = Vec::new();
    let mut tips = Vec::new();
    let total = ControllerKind::ALL.len() * FRICTIONS.len();
    let anchors = ControllerKind::ALL
        .iter()
        .filter(|k| is_anchor(**k))
        .count();
    let total = total + anchors;
    for &kind in ControllerKind::ALL {
        let mut cases: Vec<(Scenario, Option<&str>)> = FRICTIONS
            .iter()
            .map(|f| (case(base, kind, *f), None))
            .collect();
        if is_anchor(kind) {
            cases.push((
                idealised(&case(base, kind, StictionKind::Off)),
                Some(IDEALISED),
            ));
        }
        for (s, label) in cases {
            s.validate().map_err(crate::scenario::ScenarioError::from)?;
            let run = simulate(&s, choice, None, &mut |_| {})?;
            let mut r = row(&s, &run);
            if let Some(l) = label {
                r.friction = l.to_string();
            }
            tips.push((
                format!("{} ({})", r.controller, r.friction),
                run.records.maneuver,
            ));
            rows.push(r);
            progress(rows.len(), total);
        }
    }
    Ok(Comparison { rows, tips })
}

/// A readable table of rows.
pub fn to_table(rows: &[CompareRow]) -> String {
    let pct = |z: Option<f64>| z.map_or("n/a".to_string(), |z| format!("{:.4}", 100.0 * z));
    let mut out = format!(
        "{:<16} {:<18} {:<7} {:>6} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10} {:>9}\n",
        "controller",
        "friction",
        "sensor",
        "stable",
        "zeta1 %",
        "zeta2 %",
        "zeta3 %",
        "settle rv",
        "track rad",
        "torque Nm",
        "power W"
    );
    for r in rows {
        out += &format!(
            "{:<16} {:<18} {:<7} {:>6} {:>9} {:>9} {:>9} {:>9} {:>10.3e} {:>10.3e} {:>9.4}\n",
            r.controller,
            r.friction,
            r.sensor,
            r.stable,
            pct(r.first_mode_damping_ratio),
            pct(r.second_mode_damping_ratio),
            pct(r.third_mode_damping_ratio),
            r.settling_time_revs
                .map_or("none".to_string(), |t| format!("{t:.2}")),
            r.root_tracking_error_rad,
            r.peak_root_torque_nm,
            r.avg_power_drawn_w
        );
    }
    out
}

/// One robustness change: its name and how it edits the scenario.
pub struct Perturbation {
    /// Table label, e.g. `blade.damping_n_m2_s_per_rad = 2e-7`.
    pub label: String,
    /// A plant change (the design stays the nominal one: its law is kept); false for a design
    /// choice (the sensing rung), for which the design is made anew.
    pub plant: bool,
    /// A plant change known in flight (spin rate, tip mass): a scheduled design (`frame-lqg`) is
    /// made anew on it, the others keep their nominal law.
    pub known_in_flight: bool,
    /// The edit.
    pub apply: Box<dyn Fn(&mut Scenario) + Sync>,
}

/// The robustness table's changes (the ranges, ends and middle).
pub fn perturbations() -> Vec<Perturbation> {
    let mut v: Vec<Perturbation> = Vec::new();
    let mut add = |label: String, f: Box<dyn Fn(&mut Scenario) + Sync>| {
        let plant = !label.starts_with("sensing.station_rung");
        let known_in_flight =
            label.starts_with("blade.spin_rate_rpm") || label.starts_with("blade.tip_mass_kg");
        v.push(Perturbation {
            label,
            plant,
            known_in_flight,
            apply: f,
        })
    };
    add("nominal".into(), Box::new(|_| {}));
    for d in [2e-7, 2e-5] {
        add(
            format!("blade.damping_n_m2_s_per_rad = {d:e}"),
            Box::new(move |s| s.blade.damping_n_m2_s_per_rad = d),
        );
    }
    for m in [0.0, 0.2] {
        add(
            format!("blade.tip_mass_kg = {m}"),
            Box::new(move |s| s.blade.tip_mass_kg = m),
        );
    }
    for f in [0.8, 1.2] {
        add(
            format!("blade.spin_rate_rpm x {f}"),
            Box::new(move |s| s.blade.spin_rate_rpm *= f),
        );
    }
    for r in [3usize, 10] {
        add(
            format!("sensing.station_rung = {r}"),
            Box::new(move |s| s.sensing.station_rung = r),
        );
    }
    for d in [0.0, 0.5, 1.0, 1.5, 2.0] {
        add(
            format!("sensing.delay_s = {d}"),
            Box::new(move |s| s.sensing.delay_s = d),
        );
    }
    for p in [0.0, 0.3] {
        add(
            format!("faults.loss_probability = {p}"),
            Box::new(move |s| s.faults.loss_probability = p),
        );
    }
    add(
        "faults.timestamp_jitter_s = 0.1".into(),
        Box::new(|s| s.faults.timestamp_jitter_s = 0.1),
    );
    add(
        "faults: a 60 s outage mid-maneuver".into(),
        Box::new(|s| {
            s.faults.outage_start_s = 0.5 * s.simulation.duration_s;
            s.faults.outage_length_s = 60.0;
        }),
    );
    for f in [0.5, 2.0] {
        add(
            format!("controller.observer_model_scale x {f}"),
            Box::new(move |s| s.controller.observer_model_scale *= f),
        );
    }
    type Edit = fn(&mut Scenario, f64);
    let lugre: [(&str, Edit); 5] = [
        ("actuator.kinetic_friction_limit_root_nm", |s, f| {
            s.actuator.kinetic_friction_limit_root_nm *= f
        }),
        ("actuator.static_friction_root_nm", |s, f| {
            s.actuator.static_friction_root_nm *= f
        }),
        ("actuator.stribeck_velocity_rad_s", |s, f| {
            s.actuator.stribeck_velocity_rad_s *= f
        }),
        ("actuator.bristle_stiffness_nm_per_rad", |s, f| {
            s.actuator.bristle_stiffness_nm_per_rad *= f
        }),
        ("actuator.bristle_damping_nm_s_per_rad", |s, f| {
            s.actuator.bristle_damping_nm_s_per_rad *= f
        }),
    ];
    for (key, edit) in lugre {
        for f in [0.5, 2.0] {
            add(
                format!("{key} x {f}"),
                Box::new(move |s| {
                    edit(s, f);
                    // Breakaway stays at or above the kinetic level.
                    s.actuator.static_friction_root_nm = s
                        .actuator
                        .static_friction_root_nm
                        .max(s.actuator.kinetic_friction_limit_root_nm);
                }),
            );
        }
    }
    v
}

/// One robustness cell.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessRow {
    /// Controller.
    pub controller: String,
    /// The change.
    pub change: String,
    /// Stable.
    pub stable: bool,
    /// First-mode damping ratio (ERA), null when unstable.
    pub first_mode_damping_ratio: Option<f64>,
    /// Modes 1-3 (ERA), null when unstable or not identified.
    pub mode_damping_ratios: Vec<Option<f64>>,
    /// The held pitch's settling time (revolutions), null if never.
    pub settling_time_revs: Option<f64>,
    /// Frames the innovation gate rejected.
    pub frames_gated: usize,
    /// Why the run is not stable.
    pub warnings: Vec<String>,
}

impl RobustnessRow {
    /// The cell of `kind` under `change`, from its run.
    fn new(kind: ControllerKind, change: String, run: &SimulationRun) -> Self {
        Self {
            controller: kind.name().to_string(),
            change,
            stable: run.report.stable,
            first_mode_damping_ratio: run.report.first_mode_damping_ratio,
            mode_damping_ratios: run
                .report
                .mode_damping_ratios
                .iter()
                .take(3)
                .copied()
                .collect(),
            settling_time_revs: run.report.settling_time_revs,
            frames_gated: run.report.sensor_stats.frames_gated,
            warnings: run.report.warnings.clone(),
        }
    }

    /// A design's worst case over its rows: stable only if every row is, each mode's least
    /// damping (null if any row lacks it), the longest settling (null if any never settles).
    pub fn worst_case(rows: &[RobustnessRow]) -> Option<Self> {
        let first = rows.first()?;
        let stable = rows.iter().all(|r| r.stable);
        let least = |f: &dyn Fn(&RobustnessRow) -> Option<f64>| -> Option<f64> {
            rows.iter()
                .map(|r| f(r).filter(|_| r.stable))
                .try_fold(f64::INFINITY, |acc, v| v.map(|v| acc.min(v)))
        };
        let modes = (0..3)
            .map(|i| least(&|r| r.mode_damping_ratios.get(i).copied().flatten()))
            .collect();
        let settling = rows
            .iter()
            .map(|r| r.settling_time_revs.filter(|_| r.stable))
            .try_fold(0.0f64, |acc, v| v.map(|v| acc.max(v)));
        Some(Self {
            controller: first.controller.clone(),
            change: "worst case".into(),
            stable,
            first_mode_damping_ratio: least(&|r| r.first_mode_damping_ratio),
            mode_damping_ratios: modes,
            settling_time_revs: settling,
            frames_gated: rows.iter().map(|r| r.frames_gated).max().unwrap_or(0),
            warnings: rows
                .iter()
                .filter(|r| !r.stable)
                .map(|r| format!("unstable under {}", r.change))
                .collect(),
        })
    }
}

/// First-mode damping of every design under every change, with the scenario's friction and
/// `choice` (frame loss is the image sensor's `--drop-frames`). Plant changes run the nominal
/// design's law unchanged (a design that scales itself with the blade, as the wave law does with
/// c / L, is held at its nominal gains); a new sensing rung is a new design.
pub fn robustness(
    base: &Scenario,
    choice: SensorChoice,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<RobustnessRow>, ExperimentError> {
    robustness_of(base, ControllerKind::ALL, choice, progress)
}

/// [`robustness`] for the designs `kinds` only.
pub fn robustness_of(
    base: &Scenario,
    kinds: &[ControllerKind],
    choice: SensorChoice,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<RobustnessRow>, ExperimentError> {
    let changes = perturbations();
    let total = kinds.len() * changes.len();
    let mut out = Vec::new();
    for &kind in kinds {
        let nominal = case(base, kind, base.actuator.stiction);
        nominal
            .validate()
            .map_err(crate::scenario::ScenarioError::from)?;
        let law = nominal.root_law();
        let first_row = out.len();
        for p in &changes {
            let mut s = nominal.clone();
            (p.apply)(&mut s);
            s.validate().map_err(crate::scenario::ScenarioError::from)?;
            // A plant change runs the nominal design's law unchanged; a scheduled design is made
            // anew on what is known in flight.
            let scheduled = p.known_in_flight && kind == ControllerKind::FrameLqg;
            let keep = p.plant && !scheduled;
            let run = simulate_with_law(&s, keep.then_some(&law), choice, None, &mut |_| {})?;
            let label = if scheduled {
                format!("{} (scheduled)", p.label)
            } else {
                p.label.clone()
            };
            out.push(RobustnessRow::new(kind, label, &run));
            progress(out.len(), total);
        }
        if let SensorChoice::Image { seed, .. } = choice {
            // Frame loss, for the camera only.
            for drop_probability in [0.1, 0.2] {
                let run = simulate(
                    &nominal,
                    SensorChoice::Image {
                        seed,
                        drop_probability,
                    },
                    None,
                    &mut |_| {},
                )?;
                out.push(RobustnessRow::new(
                    kind,
                    format!("--drop-frames {drop_probability}"),
                    &run,
                ));
            }
        }
        if let Some(worst) = RobustnessRow::worst_case(&out[first_row..]) {
            out.push(worst);
        }
    }
    Ok(out)
}
