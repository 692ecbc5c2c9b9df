//! Plans and their `plan.json` form: the contract with the converter and with scripts.
//!
//! Owns the schema (`schema/plan.schema.json` documents it) and its parsing, with errors
//! that name the key. Must not: solve, convert or touch files.

use serde::{Deserialize, Serialize};

use crate::scenario::{Scenario, ScenarioError, ScenarioFile};
use crate::system::{self, Allocation, Energies, ShapeError, Trajectory, Violations};

/// The plan.json schema version this build writes and reads.
pub const SCHEMA_VERSION: u64 = 1;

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
    #[error("key `schema_version`: found {found}, this mavplan reads {SCHEMA_VERSION}")]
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
}

/// plan.json. Arrays are 0-based (MODEL.md): `offload_bits[k][N-1] = 0`, `uav_cpu_hz[0] = 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    pub kind: String,
    pub schema_version: u64,
    pub scenario: ScenarioFile,
    pub algorithm: String,
    pub trajectory: Vec<TimedPoint>,
    pub offload_bits: Vec<Vec<f64>>,
    pub user_cpu_hz: Vec<Vec<f64>>,
    pub uav_cpu_hz: Vec<f64>,
    pub energy_j: EnergyJ,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower_bound_j: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
    pub iterations: Vec<IterationRecord>,
    pub max_violation: f64,
    pub violations: Violations,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub baselines: Option<Baselines>,
}

impl PlanFile {
    /// A plan.json for `trajectory` and `allocation` with energies and violations computed
    /// here; the optional sections are empty, for the caller to fill.
    ///
    /// Errors: when the arrays do not have the scenario's K and N.
    pub fn new(
        s: &Scenario,
        algorithm: &str,
        trajectory: &[[f64; 2]],
        allocation: &Allocation,
    ) -> Result<Self, ShapeError> {
        let violations = system::check(s, trajectory, allocation)?;
        Ok(Self {
            kind: "plan".into(),
            schema_version: SCHEMA_VERSION,
            scenario: s.file().clone(),
            algorithm: algorithm.into(),
            trajectory: timed(s, trajectory),
            offload_bits: allocation.offload_bits.clone(),
            user_cpu_hz: allocation.user_cpu_hz.clone(),
            uav_cpu_hz: allocation.uav_cpu_hz.clone(),
            energy_j: system::energies(s, trajectory, allocation),
            lower_bound_j: None,
            gap: None,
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
        if found != SCHEMA_VERSION {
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
