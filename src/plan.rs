//! Plans and their `plan.json` form: the contract with the converter and with scripts.
//!
//! Owns the schema (`schema/plan.schema.json` documents it) and its parsing, with errors
//! that name the key. Must not: solve, convert or touch files.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::airframe::{Battery, Propulsion, RotaryWing};
use crate::plane::norm;
use crate::scenario::{Scenario, ScenarioError, ScenarioFile};
use crate::system::{self, Allocation, Energies, ShapeError, Trajectory, Violations};

/// The plan.json schema version this build writes.
pub const SCHEMA_VERSION: u64 = 3;

/// The versions this build reads: 1 is 2 without `vehicle` and `dynamics` (and without
/// `[vehicle]` in the echoed scenario), so it reads as a plan for the paper's vehicle; 3 is
/// 2 with optional keys added (`battery`; the vehicle's autopilot, jerk limit and tracking
/// margin, the plan's peak jerk, `margin_cost_j`, C11; `fence`, `baselines.joint_detours`,
/// `baselines.zone_free` and the zones in the echoed scenario), so 2 reads as 3 without them.
pub const READABLE_VERSIONS: [u64; 3] = [1, 2, 3];

/// A plan.json that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// Malformed JSON, or a key missing or mistyped (serde names it and the line).
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// `kind` is not "plan".
    #[error("key `kind`: found {0:?}, expected \"plan\"")]
    Kind(String),
    /// A schema version this build cannot read.
    #[error("key `schema_version`: found {found}, this mavplan reads 1, 2 and 3")]
    Version { found: u64 },
    /// The echoed scenario is invalid.
    #[error("key `scenario`")]
    Scenario(#[from] ScenarioError),
    /// Arrays do not match the scenario's K and N.
    #[error(transparent)]
    Shape(#[from] ShapeError),
    /// The trajectory's times are not i·δ.
    #[error("key `trajectory[{index}].t_s` = {found}: expected {expected} (i·T/N)")]
    Time {
        index: usize,
        found: f64,
        expected: f64,
    },
}

/// One row of plan.json's `trajectory`: a point and its time i·δ. Only the file spells
/// times out; in memory a trajectory is a [`Trajectory`] on its clock ([`system::Timed`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimedPoint {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
}

/// Energies as plan.json spells them (joules).
pub type EnergyJ = Energies;

/// One iteration of the chosen algorithm's trace in plan.json.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IterationRecord {
    /// Objective (propulsion + UAV computing) after this iteration, joules.
    pub objective_j: f64,
    /// Wall time since the algorithm started, milliseconds.
    pub wall_ms: f64,
}

/// A baseline's summary in plan.json: its path and energies, or why it does not exist.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BaselineEntry {
    /// The baseline exists and was planned.
    Planned {
        trajectory: Vec<TimedPoint>,
        energy_j: EnergyJ,
        max_violation: f64,
    },
    /// The baseline does not exist for this scenario.
    Infeasible { infeasible: String },
}

/// The four baselines the default `plan` job runs beside the chosen algorithm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Baselines {
    pub straight: BaselineEntry,
    pub semicircle: BaselineEntry,
    pub alternating_straight: BaselineEntry,
    pub alternating_semicircle: BaselineEntry,
    /// The rotary model's joint runs from each start (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_straight: Option<BaselineEntry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_semicircle: Option<BaselineEntry>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_loop: Option<BaselineEntry>,
    /// With zones: joint from each detour start (the plan is the best of them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_detours: Option<Vec<DetourEntry>>,
    /// With zones: joint from the line on the zone-free problem (the zones' price).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_free: Option<BaselineEntry>,
}

/// A joint run from a detour start: which side of which zone, and its result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetourEntry {
    /// "left of keep_out 'NAME'", "right of …".
    pub start: String,
    /// The run.
    pub run: BaselineEntry,
}

/// The plan against the fence: the margin, its worst clearances (the checker's) and the
/// zones' price. Present when the scenario has keep-out zones or an area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceRecord {
    /// d_f, m.
    pub margin_m: f64,
    /// The least distance of a planned segment from a keep-out zone, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_clearance_m: Option<f64>,
    /// That zone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_zone: Option<String>,
    /// That segment's slot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_slot: Option<usize>,
    /// The least depth of a planned point inside the area's edges, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_area_depth_m: Option<f64>,
    /// The zone-free plan's objective (joint from the line without zones), J.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zone_free_objective_j: Option<f64>,
    /// The zones' price: this plan's objective less the zone-free one, J.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub price_j: Option<f64>,
}

impl FenceRecord {
    /// The record of `trajectory` on `s`, without the price; `None` without a fence.
    pub fn new(s: &Scenario, trajectory: &[[f64; 2]]) -> Option<Self> {
        if s.fence.is_empty() {
            return None;
        }
        let zone = system::zone_clearance(s, trajectory);
        Some(FenceRecord {
            margin_m: s.fence.margin_m,
            worst_clearance_m: zone.as_ref().map(|w| w.clearance_m),
            worst_zone: zone.as_ref().map(|w| w.of.clone()),
            worst_slot: zone.as_ref().map(|w| w.at),
            worst_area_depth_m: system::area_clearance(s, trajectory).map(|w| w.clearance_m),
            zone_free_objective_j: None,
            price_j: None,
        })
    }
}

/// The vehicle a plan was planned for, resolved: the model, every parameter with the
/// defaults filled, the derived quantities, and the dynamic limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleRecord {
    /// "paper" or "rotary".
    pub model: String,
    /// The rotary-wing parameters (rotary model only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotary_wing: Option<RotaryWing>,
    /// What they give (rotary model only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derived: Option<RotaryDerived>,
    /// a_max of C9, m/s²; absent = unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_acceleration_mps2: Option<f64>,
    /// C10 at the start.
    pub start_at_rest: bool,
    /// C10 at the end.
    pub end_at_rest: bool,
    /// The firmware whose defaults filled missing limits ("ardupilot" or "px4").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub autopilot: Option<String>,
    /// The limits that firmware filled, each with the parameter it comes from
    /// (`{"max_acceleration_mps2": "WPNAV_ACCEL = 250 cm/s²", …}`).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub autopilot_defaults: BTreeMap<String, String>,
    /// j_max of C11, m/s³; absent = unlimited.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk_mps3: Option<f64>,
    /// m, the share of Vmax, a_max and j_max the plan may use; absent = 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking_margin: Option<f64>,
}

/// The rotary-wing model's derived quantities (Zeng-Xu-Zhang 2019, eq. (12)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotaryDerived {
    /// P0, blade profile power in hover, W.
    pub blade_profile_power_w: f64,
    /// Pi, induced power in hover, W.
    pub induced_power_w: f64,
    /// U_tip = ΩR, m/s.
    pub tip_speed_mps: f64,
    /// v0, mean rotor induced velocity in hover, m/s.
    pub mean_induced_velocity_mps: f64,
    /// The speed of least power within Vmax, m/s.
    pub min_power_speed_mps: f64,
    /// That power, W.
    pub min_power_w: f64,
}

impl VehicleRecord {
    /// The record of the scenario's resolved airframe.
    pub fn new(s: &Scenario) -> Self {
        let a = s.airframe;
        let (rotary_wing, derived) = match a.propulsion {
            Propulsion::Paper => (None, None),
            Propulsion::Rotary(r) => {
                let (min_power_speed_mps, min_power_w) = r.min_power(s.max_speed_mps);
                let derived = RotaryDerived {
                    blade_profile_power_w: r.blade_profile_w(),
                    induced_power_w: r.induced_w(),
                    tip_speed_mps: r.tip_speed_mps(),
                    mean_induced_velocity_mps: r.mean_induced_velocity_mps(),
                    min_power_speed_mps,
                    min_power_w,
                };
                (Some(r), Some(derived))
            }
        };
        let written = s.file().vehicle.clone().unwrap_or_default();
        let autopilot_defaults = a
            .autopilot
            .map(|ap| {
                let [accel, jerk] = ap.defaults();
                [
                    (
                        "max_acceleration_mps2",
                        written.max_acceleration_mps2,
                        accel,
                    ),
                    ("max_jerk_mps3", written.max_jerk_mps3, jerk),
                ]
                .into_iter()
                .filter(|(_, given, _)| given.is_none())
                .map(|(key, _, d)| (key.to_string(), d.parameter.to_string()))
                .collect()
            })
            .unwrap_or_default();
        let d = a.dynamics;
        VehicleRecord {
            model: a.propulsion.name().into(),
            rotary_wing,
            derived,
            max_acceleration_mps2: d.max_acceleration_mps2,
            start_at_rest: d.start_at_rest,
            end_at_rest: d.end_at_rest,
            autopilot: a.autopilot.map(|ap| ap.name().to_string()),
            autopilot_defaults,
            max_jerk_mps3: d.max_jerk_mps3,
            tracking_margin: (d.tracking_margin != 1.0).then_some(d.tracking_margin),
        }
    }
}

/// How the plan flies: its largest speed and acceleration and its propulsion power.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsRecord {
    /// The largest `‖v[n]‖`, m/s.
    pub max_speed_mps: f64,
    /// The largest `‖v[n+1] − v[n]‖ / δ`, m/s².
    pub max_acceleration_mps2: f64,
    /// Propulsion energy / T, W.
    pub mean_power_w: f64,
    /// Propulsion energy, watt-hours.
    pub propulsion_wh: f64,
    /// The largest C11 second difference over δ², m/s³: present under a jerk limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_jerk_mps3: Option<f64>,
}

impl DynamicsRecord {
    /// The figures of `trajectory` under the scenario's model.
    pub fn new(s: &Scenario, trajectory: &[[f64; 2]]) -> Self {
        let propulsion_j = system::propulsion_j(s, trajectory);
        DynamicsRecord {
            max_speed_mps: system::velocities_mps(s, trajectory)
                .into_iter()
                .map(norm)
                .fold(0.0, f64::max),
            max_acceleration_mps2: system::max_acceleration_mps2(s, trajectory),
            mean_power_w: propulsion_j / s.duration_s,
            propulsion_wh: propulsion_j / 3600.0,
            max_jerk_mps3: s
                .airframe
                .dynamics
                .max_jerk_mps3
                .map(|_| system::max_jerk_mps3(s, trajectory)),
        }
    }
}

/// The plan's energy against its battery (plan.json `battery`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryRecord {
    /// `vehicle.battery_wh`.
    pub capacity_wh: f64,
    /// `vehicle.reserve_fraction` (default filled).
    pub reserve_fraction: f64,
    /// Propulsion + UAV computing, Wh (the radiated T·Pu is not in it).
    pub plan_wh: f64,
    /// `plan_wh / capacity_wh`; the plan fits while it is at most `1 − reserve_fraction`.
    pub share: f64,
}

impl BatteryRecord {
    /// The record of a plan of `plan_j` joules (propulsion + UAV computing) in `battery`.
    pub fn new(battery: Battery, plan_j: f64) -> Self {
        let plan_wh = plan_j / 3600.0;
        BatteryRecord {
            capacity_wh: battery.capacity_wh,
            reserve_fraction: battery.reserve_fraction,
            plan_wh,
            share: plan_wh / battery.capacity_wh,
        }
    }
}

/// plan.json. Arrays are 0-based (MODEL.md): `offload_bits[k][N-1] = 0`, `uav_cpu_hz[0] = 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    pub kind: String,
    pub schema_version: u64,
    pub scenario: ScenarioFile,
    /// The resolved vehicle; present when the scenario has a `[vehicle]` table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleRecord>,
    pub algorithm: String,
    pub trajectory: Vec<TimedPoint>,
    pub offload_bits: Vec<Vec<f64>>,
    pub user_cpu_hz: Vec<Vec<f64>>,
    pub uav_cpu_hz: Vec<f64>,
    pub energy_j: EnergyJ,
    /// The plan's speeds, accelerations and power; present with `vehicle`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<DynamicsRecord>,
    /// The plan's share of the battery; present with `vehicle.battery_wh`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub battery: Option<BatteryRecord>,
    /// Clearances and the zones' price; present when the scenario has zones or an area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fence: Option<FenceRecord>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_bound_j: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    /// The objective less that of the same scenario planned with tracking margin 1 (C11
    /// kept), J: what the margin costs. Present when the margin is below 1 and the job ran
    /// its baselines.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_cost_j: Option<f64>,
    pub iterations: Vec<IterationRecord>,
    pub max_violation: f64,
    pub violations: Violations,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baselines: Option<Baselines>,
}

impl PlanFile {
    /// A plan.json for `trajectory` and `allocation` with energies and violations computed
    /// here, and `vehicle` and `dynamics` when the scenario has a `[vehicle]` table (so a
    /// paper scenario's plan.json has only the keys of version 1); the other optional
    /// sections are empty, for the caller to fill.
    ///
    /// Errors: when the arrays do not have the scenario's K and N.
    pub fn new(
        s: &Scenario,
        algorithm: &str,
        trajectory: &[[f64; 2]],
        allocation: &Allocation,
    ) -> Result<Self, ShapeError> {
        let violations = system::check(s, trajectory, allocation)?;
        let has_vehicle = s.file().vehicle.is_some();
        let energy_j = system::energies(s, trajectory, allocation);
        Ok(Self {
            kind: "plan".into(),
            schema_version: SCHEMA_VERSION,
            scenario: s.file().clone(),
            vehicle: has_vehicle.then(|| VehicleRecord::new(s)),
            algorithm: algorithm.into(),
            trajectory: timed(s, trajectory),
            offload_bits: allocation.offload_bits.clone(),
            user_cpu_hz: allocation.user_cpu_hz.clone(),
            uav_cpu_hz: allocation.uav_cpu_hz.clone(),
            dynamics: has_vehicle.then(|| DynamicsRecord::new(s, trajectory)),
            battery: s
                .airframe
                .battery
                .map(|b| BatteryRecord::new(b, energy_j.objective)),
            fence: FenceRecord::new(s, trajectory),
            energy_j,
            lower_bound_j: None,
            gap: None,
            margin_cost_j: None,
            iterations: Vec::new(),
            max_violation: violations.max(),
            violations,
            baselines: None,
        })
    }
}

/// Timed points of a trajectory: point i at t = i·δ.
pub fn timed(s: &Scenario, trajectory: &[[f64; 2]]) -> Vec<TimedPoint> {
    trajectory
        .iter()
        .enumerate()
        .map(|(i, p)| TimedPoint {
            t_s: i as f64 * s.slot_s(),
            x_m: p[0],
            y_m: p[1],
        })
        .collect()
}

/// A parsed plan.json with its scenario validated and shapes checked.
#[derive(Debug, Clone)]
pub struct LoadedPlan {
    pub file: PlanFile,
    pub scenario: Scenario,
}

impl LoadedPlan {
    /// The trajectory as bare points.
    pub fn trajectory(&self) -> Trajectory {
        self.file
            .trajectory
            .iter()
            .map(|p| [p.x_m, p.y_m])
            .collect()
    }

    /// The allocation arrays.
    pub fn allocation(&self) -> Allocation {
        Allocation {
            offload_bits: self.file.offload_bits.clone(),
            user_cpu_hz: self.file.user_cpu_hz.clone(),
            uav_cpu_hz: self.file.uav_cpu_hz.clone(),
        }
    }
}

/// Writes a plan.json as pretty JSON ending in a newline.
pub fn write_plan_json(file: &PlanFile) -> String {
    crate::formats::to_pretty_json(file)
}

/// Reads a plan.json: kind, version, scenario, shapes and times are all checked.
///
/// Errors: a [`PlanError`] naming the first key that is malformed, missing, or
/// inconsistent with the rest.
pub fn parse_plan_json(text: &str) -> Result<LoadedPlan, PlanError> {
    let value: serde_json::Value = serde_json::from_str(text)?;
    match value.get("kind").and_then(|k| k.as_str()) {
        Some("plan") => {}
        other => return Err(PlanError::Kind(other.unwrap_or("<missing>").to_string())),
    }
    if let Some(found) = value.get("schema_version").and_then(|v| v.as_u64()) {
        if !READABLE_VERSIONS.contains(&found) {
            return Err(PlanError::Version { found });
        }
    }
    let file: PlanFile = serde_json::from_value(value)?;
    let scenario = Scenario::from_file(file.scenario.clone())?;
    let loaded = LoadedPlan { file, scenario };
    system::check_shapes(&loaded.scenario, &loaded.trajectory(), &loaded.allocation())?;
    let delta = loaded.scenario.slot_s();
    for (index, p) in loaded.file.trajectory.iter().enumerate() {
        let expected = index as f64 * delta;
        let off_s = (p.t_s - expected).abs();
        if off_s.is_nan() || off_s > 1e-9 * expected.max(1.0) {
            return Err(PlanError::Time {
                index,
                found: p.t_s,
                expected,
            });
        }
    }
    Ok(loaded)
}
