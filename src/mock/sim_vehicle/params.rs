//! The simulated vehicle's parameters: each firmware's defaults for the ones a ground
//! station reads before flying, PARAM_REQUEST_READ answered with PARAM_VALUE as each
//! autopilot spells it (ArduPilot casts integers to float; PX4 sends them byte-wise).
//!
//! Owns the table and the answers. Must not: take PARAM_SET (the mock's parameters are its
//! configuration, `mock --fly --param NAME=VALUE`; a set is not simulated and goes
//! unanswered).

use mavlink::dialects::common::{
    MavMessage, MavParamType, PARAM_REQUEST_READ_DATA, PARAM_VALUE_DATA,
};

use super::SimVehicle;
use crate::convert::vehicle::Vehicle;
use crate::convert::wpnav::Shaping;
use crate::mission::Autopilot;
use crate::wire::protocol::Peer;
use crate::wire::renamed::ARDUCOPTER_4_7;

/// One parameter: its name, type and value in the vehicle's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub kind: MavParamType,
    pub value: f64,
}

/// A name the autopilot's table lacks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name} is not a parameter of the mock's {autopilot:?} (it has {known})")]
pub struct UnknownParam {
    pub name: String,
    pub autopilot: Autopilot,
    pub known: String,
}

/// The defaults of `autopilot`'s firmware (ArduCopter 4.7, PX4 main of 2026-03) for the
/// parameters that bound its flight modes, and their fence settings: ArduCopter's
/// FENCE_ENABLE 0, FENCE_TYPE 7 (altitude, circle, polygon), FENCE_ACTION 1 (RTL), INT8;
/// PX4's GF_ACTION 1 (warn), INT32.
pub fn defaults(autopilot: Autopilot) -> Vec<Param> {
    use MavParamType::MAV_PARAM_TYPE_REAL32 as REAL32;
    use MavParamType::{
        MAV_PARAM_TYPE_INT16 as INT16, MAV_PARAM_TYPE_INT32 as INT32, MAV_PARAM_TYPE_INT8 as INT8,
    };
    let table: &[(&str, MavParamType, f64)] = match autopilot {
        Autopilot::ArduPilot => &[
            ("WPNAV_SPEED", REAL32, 1000.0),
            ("WPNAV_ACCEL", REAL32, 250.0),
            ("WPNAV_JERK", REAL32, 1.0),
            ("WPNAV_RADIUS", REAL32, 200.0),
            ("PSC_JERK_XY", REAL32, 5.0),
            ("PSC_POSXY_P", REAL32, 1.0),
            ("PSC_VELXY_P", REAL32, 2.0),
            ("PSC_VELXY_I", REAL32, 1.0),
            ("ATC_INPUT_TC", REAL32, 0.15),
            ("ANGLE_MAX", INT16, 3000.0),
            ("PSC_ANGLE_MAX", REAL32, 0.0),
            ("FENCE_ENABLE", INT8, 0.0),
            ("FENCE_TYPE", INT8, 7.0),
            ("FENCE_ACTION", INT8, 1.0),
        ],
        Autopilot::Px4 => &[
            ("MPC_XY_VEL_MAX", REAL32, 12.0),
            ("MPC_ACC_HOR", REAL32, 3.0),
            ("MPC_JERK_AUTO", REAL32, 4.0),
            ("MPC_TILTMAX_AIR", REAL32, 45.0),
            ("MC_ROLL_P", REAL32, 4.0),
            ("GF_ACTION", INT32, 1.0),
        ],
    };
    table
        .iter()
        .map(|&(name, kind, value)| Param {
            name: name.into(),
            kind,
            value,
        })
        .collect()
}

/// The value of `name` in `params`, when the table has it.
pub(super) fn value(params: &[Param], name: &str) -> Option<f64> {
    params.iter().find(|p| p.name == name).map(|p| p.value)
}

/// AUTO's waypoint limits as `autopilot`'s parameters set them, over `base` (the
/// converter's vehicle, for what no parameter names): ArduCopter WPNAV_SPEED (cm/s, the
/// speed before any change), WPNAV_ACCEL (cm/s², along the path and across it in a
/// corner), WPNAV_JERK (m/s³), WPNAV_RADIUS (cm); PX4 MPC_XY_VEL_MAX (m/s, the fastest
/// a change may ask), MPC_ACC_HOR (m/s²), MPC_JERK_AUTO (m/s³). A parameter missing from
/// the table keeps `base`'s value.
pub(super) fn waypoint_limits(
    params: &[Param],
    autopilot: Autopilot,
    base: &Vehicle,
) -> (Vehicle, Shaping) {
    let get = |name: &str, scale: f64, or: f64| value(params, name).map_or(or, |v| v * scale);
    match autopilot {
        Autopilot::ArduPilot => {
            let accel = get("WPNAV_ACCEL", 0.01, base.accel_mps2);
            let vehicle = Vehicle {
                wp_radius_m: get("WPNAV_RADIUS", 0.01, base.wp_radius_m),
                corner_accel_mps2: accel,
                accel_mps2: accel,
                brake_mps2: accel,
                jerk_mps3: get("WPNAV_JERK", 1.0, base.jerk_mps3),
                default_speed_mps: get("WPNAV_SPEED", 0.01, base.default_speed_mps),
                ..*base
            };
            (vehicle, Shaping::SCurve)
        }
        Autopilot::Px4 => {
            let accel = get("MPC_ACC_HOR", 1.0, base.accel_mps2);
            let vehicle = Vehicle {
                corner_accel_mps2: accel,
                accel_mps2: accel,
                brake_mps2: accel,
                jerk_mps3: get("MPC_JERK_AUTO", 1.0, base.jerk_mps3),
                max_speed_mps: get("MPC_XY_VEL_MAX", 1.0, base.max_speed_mps),
                ..*base
            };
            (vehicle, Shaping::Immediate)
        }
    }
}

/// Sets `name` in `params` to `value` (the mock's `--param`).
///
/// Fails when the table has no such name.
pub fn set(
    params: &mut [Param],
    autopilot: Autopilot,
    name: &str,
    value: f64,
) -> Result<(), UnknownParam> {
    let known = params
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    match params.iter_mut().find(|p| p.name == name) {
        Some(p) => {
            p.value = value;
            Ok(())
        }
        None => Err(UnknownParam {
            name: name.into(),
            autopilot,
            known,
        }),
    }
}

/// PARAM_VALUE's float for `p`: PX4 puts an integer's bytes there, ArduPilot its value.
fn encoded(p: &Param, autopilot: Autopilot) -> f32 {
    let integer = !matches!(
        p.kind,
        MavParamType::MAV_PARAM_TYPE_REAL32 | MavParamType::MAV_PARAM_TYPE_REAL64
    );
    if integer && autopilot == Autopilot::Px4 {
        // Whole by construction; the integer's bits, as PX4's param_get does.
        f32::from_bits(p.value as i32 as u32)
    } else {
        p.value as f32
    }
}

impl SimVehicle {
    /// PARAM_REQUEST_READ: by name when param_index is −1, else by index; nothing for a
    /// parameter the table lacks (as ArduPilot: no answer).
    pub(super) fn read_param(&mut self, from: Peer, r: &PARAM_REQUEST_READ_DATA) {
        let params = &self.config.params;
        let asked = r.param_id.to_str().unwrap_or("");
        // On 4.7's names: a renamed one is the old one's value in the new units.
        let rename = ARDUCOPTER_4_7
            .iter()
            .find(|n| self.config.renamed_params && (n.since == asked || n.before == asked));
        let found = match (r.param_index, rename) {
            (-1, Some(n)) if n.before == asked => None,
            (-1, Some(n)) => params.iter().position(|p| p.name == n.before),
            (-1, None) => params.iter().position(|p| p.name == asked),
            (i, _) => usize::try_from(i).ok().filter(|&i| i < params.len()),
        };
        let Some(index) = found else {
            tracing::debug!(id = ?r.param_id.to_str(), r.param_index, "no such parameter");
            return;
        };
        let renamed;
        let p = match rename {
            Some(n) if r.param_index == -1 => {
                renamed = Param {
                    name: n.since.into(),
                    kind: MavParamType::MAV_PARAM_TYPE_REAL32,
                    value: params[index].value * n.since_per_before,
                };
                &renamed
            }
            _ => &params[index],
        };
        let msg = MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: encoded(p, self.config.autopilot),
            param_count: u16::try_from(params.len()).unwrap_or(u16::MAX),
            param_index: u16::try_from(index).unwrap_or(u16::MAX),
            param_id: p.name.as_str().into(),
            param_type: p.kind,
        });
        self.send(Some(from), msg);
    }
}
