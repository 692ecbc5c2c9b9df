//! QGroundControl `.plan` files (JSON, `fileType: "Plan"`, version 1, mission version 2).
//!
//! Owns the plan spelling: every item as a `SimpleItem` (`command`, `frame`,
//! `autoContinue`, `doJumpId`, seven `params` with latitude/longitude as params 5/6 in
//! degrees for global frames and NaN as `null`), `plannedHomePosition`, `cruiseSpeed` and
//! `hoverSpeed`, and the `geoFence` and `rallyPoints` (version 2) sections, empty
//! without zones, which MAVSDK's importer requires (their spelling: `plan_zones.rs`). `firmwareType` decides home: ArduPilot (3) gets
//! `plannedHomePosition` as item 0 on import, as QGroundControl does on upload; anything
//! else (PX4 is 12) keeps it out of the items. Must not: open files.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::{Document, FormatError};
use crate::mission::{
    command_from_id, command_id, frame_from_id, frame_id, is_global_frame, Autopilot, Home,
    Mission, MissionItem,
};
use mavlink::dialects::common::{MavCmd, MavMissionType};

/// MAV_AUTOPILOT_ARDUPILOTMEGA, QGroundControl's `firmwareType` for ArduPilot.
pub const FIRMWARE_ARDUPILOT: u32 = 3;
/// MAV_AUTOPILOT_PX4.
pub const FIRMWARE_PX4: u32 = 12;
/// MAV_TYPE_QUADROTOR, the `vehicleType` written.
const VEHICLE_QUADROTOR: u32 = 2;

/// The plan-wide default speeds QGroundControl keeps for its time estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Speeds {
    pub cruise_mps: f64,
    pub hover_mps: f64,
}

impl Speeds {
    /// Hover speed: the mission's first DO_CHANGE_SPEED, else QGroundControl's default 5
    /// m/s; cruise speed (fixed-wing) QGroundControl's default 15 m/s.
    pub fn of(mission: &Mission) -> Self {
        let first_speed = mission
            .items()
            .iter()
            .find(|i| i.command == MavCmd::MAV_CMD_DO_CHANGE_SPEED && i.param2 > 0.0)
            .map(|i| f64::from(i.param2));
        Self {
            cruise_mps: 15.0,
            hover_mps: first_speed.unwrap_or(5.0),
        }
    }
}

fn param(v: f32) -> Value {
    if v.is_nan() {
        Value::Null
    } else {
        json!(v)
    }
}

fn coordinate(v: i32, global: bool) -> Value {
    if global {
        json!(f64::from(v) / 1e7)
    } else {
        json!(v)
    }
}

/// Writes `doc` as a `.plan`. For ArduPilot, item 0 (home) becomes
/// `plannedHomePosition` and the other items the plan's items.
pub fn write(doc: &Document, speeds: &Speeds) -> String {
    let (home, items, firmware) = match doc.autopilot {
        Autopilot::ArduPilot => (
            doc.home_or_fallback(),
            doc.mission.items().get(1..).unwrap_or(&[]),
            FIRMWARE_ARDUPILOT,
        ),
        Autopilot::Px4 => (doc.home_or_fallback(), doc.mission.items(), FIRMWARE_PX4),
    };
    let items: Vec<Value> = items
        .iter()
        .enumerate()
        .map(|(k, i)| {
            let global = is_global_frame(i.frame);
            json!({
                "autoContinue": i.autocontinue == 1,
                "command": command_id(i.command),
                "doJumpId": k + 1,
                "frame": frame_id(i.frame),
                "params": [
                    param(i.param1), param(i.param2), param(i.param3), param(i.param4),
                    coordinate(i.x, global), coordinate(i.y, global), json!(i.z),
                ],
                "type": "SimpleItem",
            })
        })
        .collect();
    let plan = json!({
        "fileType": "Plan",
        "geoFence": super::plan_zones::write_fence(&doc.zones.fence),
        "groundStation": "mavplan",
        "mission": {
            "cruiseSpeed": speeds.cruise_mps,
            "firmwareType": firmware,
            "hoverSpeed": speeds.hover_mps,
            "items": items,
            "plannedHomePosition": [
                f64::from(home.lat_e7) / 1e7,
                f64::from(home.lon_e7) / 1e7,
                home.alt_amsl_m,
            ],
            "vehicleType": VEHICLE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": super::plan_zones::write_rally(&doc.zones.rally),
        "version": 1,
    });
    super::to_pretty_json(&plan)
}

#[derive(Deserialize, Serialize)]
#[serde(rename_all = "camelCase")]
struct RawPlan {
    file_type: String,
    version: u64,
    mission: RawMission,
    geo_fence: Value,
    rally_points: Value,
}

#[derive(Deserialize, Serialize)]
#[serde(rename_all = "camelCase")]
struct RawMission {
    version: u64,
    firmware_type: u32,
    items: Vec<Value>,
    planned_home_position: [f64; 3],
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawItem {
    #[serde(rename = "type")]
    kind: String,
    command: u32,
    frame: u32,
    auto_continue: bool,
    params: [Option<f64>; 7],
}

fn check_version(key: &str, found: u64, supported: u64) -> Result<(), FormatError> {
    if found == supported {
        Ok(())
    } else {
        Err(FormatError::Key {
            key: key.into(),
            message: format!("version {found}, this mavplan reads {supported}"),
        })
    }
}

/// `value` rounded to an i32 (degrees for global frames are scaled to degE7 first).
fn to_int(key: &str, value: f64, degrees: bool) -> Result<i32, FormatError> {
    let scaled = if degrees { value * 1e7 } else { value }.round();
    if scaled.is_finite() && scaled.abs() <= f64::from(i32::MAX) {
        Ok(scaled as i32)
    } else {
        Err(FormatError::Key {
            key: key.into(),
            message: format!("{value} is out of range"),
        })
    }
}

/// Reads a `.plan`. `autopilot` overrides `firmwareType` when given.
///
/// Fails with a [`FormatError`] naming the key: malformed JSON, a missing or mistyped key,
/// a value this build cannot read, or items that break the mission invariants.
pub fn parse(text: &str, autopilot: Option<Autopilot>) -> Result<Document, FormatError> {
    let raw: RawPlan = serde_json::from_str(text)?;
    if raw.file_type != "Plan" {
        return Err(FormatError::Key {
            key: "fileType".into(),
            message: format!("found {:?}, expected \"Plan\"", raw.file_type),
        });
    }
    check_version("version", raw.version, 1)?;
    check_version("mission.version", raw.mission.version, 2)?;
    let zones = super::plan_zones::read(&raw.geo_fence, &raw.rally_points)?;
    let autopilot = autopilot.unwrap_or(if raw.mission.firmware_type == FIRMWARE_ARDUPILOT {
        Autopilot::ArduPilot
    } else {
        Autopilot::Px4
    });
    let [lat, lon, alt] = raw.mission.planned_home_position;
    let home = Home {
        lat_e7: to_int("mission.plannedHomePosition", lat, true)?,
        lon_e7: to_int("mission.plannedHomePosition", lon, true)?,
        alt_amsl_m: alt as f32,
    };
    let mut items = Vec::new();
    if autopilot == Autopilot::ArduPilot {
        items.push(home.item());
    }
    for (k, value) in raw.mission.items.into_iter().enumerate() {
        let key = format!("mission.items[{k}]");
        let raw: RawItem = serde_json::from_value(value).map_err(|e| FormatError::Key {
            key: key.clone(),
            message: e.to_string(),
        })?;
        if raw.kind != "SimpleItem" {
            return Err(FormatError::Key {
                key: format!("{key}.type"),
                message: format!(
                    "{:?} items are not supported, expected \"SimpleItem\"",
                    raw.kind
                ),
            });
        }
        let at = |source| FormatError::Item {
            location: key.clone(),
            source,
        };
        let frame = frame_from_id(raw.frame).map_err(at)?;
        let global = is_global_frame(frame);
        let f = |p: Option<f64>| p.map_or(f32::NAN, |v| v as f32);
        let xy = |i: usize| {
            to_int(
                &format!("{key}.params[{i}]"),
                raw.params[i].unwrap_or(0.0),
                global,
            )
        };
        items.push(MissionItem {
            seq: u16::try_from(items.len()).unwrap_or(u16::MAX),
            frame,
            command: command_from_id(raw.command).map_err(at)?,
            current: 0,
            autocontinue: u8::from(raw.auto_continue),
            param1: f(raw.params[0]),
            param2: f(raw.params[1]),
            param3: f(raw.params[2]),
            param4: f(raw.params[3]),
            x: xy(4)?,
            y: xy(5)?,
            z: f(raw.params[6]),
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        });
    }
    let mission = Mission::new(items).map_err(|source| FormatError::Item {
        location: "mission.items".into(),
        source,
    })?;
    Ok(Document {
        mission,
        autopilot,
        home: Some(home),
        zones,
    })
}
