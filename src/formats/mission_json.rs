//! `mission.json`: the items as MISSION_ITEM_INT fields, NaN spelled `null`.
//!
//! The converter's export, the uploader's download and the mock's dump all write this
//! schema (`schema/mission.schema.json`). Optional sections (`fidelity`, `options`) carry
//! what only a converted mission knows; a downloaded one lacks them.

use serde::{Deserialize, Serialize};

use super::FormatError;
use crate::geo::Geodetic;
use crate::mission::{
    command_from_id, command_id, frame_from_id, frame_id, mission_type_from_id, mission_type_id,
    Autopilot, Home, Mission, MissionItem,
};

/// The schema version this build writes and reads.
pub const SCHEMA_VERSION: u64 = 1;

/// A parsed mission.json: the mission and the optional sections as they were.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionFile {
    pub mission: Mission,
    /// Fidelity figures from the converter's replay.
    pub fidelity: Option<Fidelity>,
    /// Whose conventions the items follow, home, and the converter options used.
    pub options: Option<Options>,
}

/// The `options` section: how the items were made and whose conventions they follow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Options {
    /// ArduPilot (home is item 0) or PX4 (home kept out of the items).
    pub autopilot: Autopilot,
    /// Home when it is not item 0 (PX4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home: Option<Home>,
    /// The converter's settings, for a converted mission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub converter: Option<ConverterOptions>,
}

/// The converter settings a mission was made with (`mavplan mission` flags).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConverterOptions {
    /// The origin the local frame was tied to (WGS-84 degrees, metres AMSL).
    pub origin: Geodetic,
    pub altitude_m: f64,
    pub end: String,
    pub max_deviation_m: f64,
    pub max_speed_step_mps: f64,
    pub min_speed_mps: f64,
    pub max_items: usize,
    pub run_up: bool,
}

/// The `fidelity` section: the kinematic replay of the mission against the timed plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fidelity {
    /// The vehicle model replayed.
    pub vehicle: String,
    /// Largest distance between the replayed and the planned position at the same plan
    /// time, over the plan's samples (`convert::figures`).
    pub max_position_error_m: f64,
    /// Root mean square of the same.
    pub rms_position_error_m: f64,
    /// Replayed first time within 2 m of qF minus the plan's own (positive: late).
    pub arrival_error_s: f64,
    /// Largest distance of a planned point from the mission's straight legs.
    pub path_deviation_m: f64,
    /// Run-up flown before q0 so that the vehicle passes q0 at the planned speed.
    pub run_up_m: f64,
    /// What the plan asks that the vehicle cannot do, and tolerances the mission misses.
    pub warnings: Vec<String>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    kind: String,
    schema_version: u64,
    items: Vec<RawItem>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fidelity: Option<Fidelity>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    options: Option<Options>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawItem {
    seq: u16,
    frame: u32,
    command: u32,
    current: u8,
    autocontinue: u8,
    param1: Option<f32>,
    param2: Option<f32>,
    param3: Option<f32>,
    param4: Option<f32>,
    x: i32,
    y: i32,
    z: f32,
    mission_type: u32,
}

fn nan_to_none(v: f32) -> Option<f32> {
    (!v.is_nan()).then_some(v)
}

/// Writes `file` as pretty JSON (NaN params as `null`), ending in a newline.
pub fn write(file: &MissionFile) -> String {
    let raw = Raw {
        kind: "mission".into(),
        schema_version: SCHEMA_VERSION,
        items: file
            .mission
            .items()
            .iter()
            .map(|i| RawItem {
                seq: i.seq,
                frame: frame_id(i.frame).into(),
                command: command_id(i.command).into(),
                current: i.current,
                autocontinue: i.autocontinue,
                param1: nan_to_none(i.param1),
                param2: nan_to_none(i.param2),
                param3: nan_to_none(i.param3),
                param4: nan_to_none(i.param4),
                x: i.x,
                y: i.y,
                z: i.z,
                mission_type: mission_type_id(i.mission_type).into(),
            })
            .collect(),
        fidelity: file.fidelity.clone(),
        options: file.options.clone(),
    };
    super::to_pretty_json(&raw)
}

/// Reads a mission.json, checking `kind`, `schema_version` and every item.
///
/// Fails with a [`FormatError`] naming the key: malformed JSON, another `kind` or
/// `schema_version`, a missing or mistyped key, or items that break the mission invariants.
pub fn parse(text: &str) -> Result<MissionFile, FormatError> {
    let value: serde_json::Value = serde_json::from_str(text)?;
    match value.get("kind").and_then(|k| k.as_str()) {
        Some("mission") => {}
        found => {
            return Err(FormatError::Kind {
                found: found.unwrap_or("<missing>").to_string(),
                expected: "mission",
            })
        }
    }
    let raw: Raw = serde_json::from_value(value)?;
    if raw.schema_version != SCHEMA_VERSION {
        return Err(FormatError::Version {
            found: raw.schema_version,
            supported: SCHEMA_VERSION,
        });
    }
    let items = raw
        .items
        .iter()
        .enumerate()
        .map(|(index, r)| {
            let at = |source| FormatError::Item {
                location: format!("items[{index}]"),
                source,
            };
            Ok(MissionItem {
                seq: r.seq,
                frame: frame_from_id(r.frame).map_err(at)?,
                command: command_from_id(r.command).map_err(at)?,
                current: r.current,
                autocontinue: r.autocontinue,
                param1: r.param1.unwrap_or(f32::NAN),
                param2: r.param2.unwrap_or(f32::NAN),
                param3: r.param3.unwrap_or(f32::NAN),
                param4: r.param4.unwrap_or(f32::NAN),
                x: r.x,
                y: r.y,
                z: r.z,
                mission_type: mission_type_from_id(r.mission_type).map_err(at)?,
            })
        })
        .collect::<Result<Vec<_>, FormatError>>()?;
    let mission = Mission::new(items).map_err(|source| FormatError::Item {
        location: "items".into(),
        source,
    })?;
    Ok(MissionFile {
        mission,
        fidelity: raw.fidelity,
        options: raw.options,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::FRAME_RELATIVE_ALT_INT;
    use mavlink::dialects::common::{MavCmd, MavMissionType};

    fn sample() -> Mission {
        Mission::new(vec![MissionItem {
            seq: 0,
            frame: FRAME_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            current: 1,
            autocontinue: 1,
            param1: 0.0,
            param2: f32::NAN,
            param3: 0.25,
            param4: f32::NAN,
            x: -353_632_610,
            y: 1_491_652_300,
            z: 10.0,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }])
        .unwrap()
    }

    #[test]
    fn round_trip_keeps_every_field_and_nan() {
        let file = MissionFile {
            mission: sample(),
            fidelity: None,
            options: None,
        };
        let text = write(&file);
        assert!(text.contains("\"param2\": null"));
        let back = parse(&text).unwrap();
        assert!(crate::mission::same_bits(
            &back.mission.items()[0],
            &file.mission.items()[0]
        ));
    }

    #[test]
    fn wrong_kind_and_missing_key_are_named() {
        let err = parse(r#"{"kind": "plan"}"#).unwrap_err().to_string();
        assert!(err.contains("`kind`") && err.contains("plan"), "{err}");
        let err = parse(r#"{"kind": "mission", "schema_version": 1}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("items"), "{err}");
    }

    #[test]
    fn unknown_command_names_the_item() {
        let text = write(&MissionFile {
            mission: sample(),
            fidelity: None,
            options: None,
        })
        .replace("\"command\": 16", "\"command\": 9");
        let err = parse(&text).unwrap_err().to_string();
        assert!(
            err.contains("items[0]") && err.contains("MAV_CMD id 9"),
            "{err}"
        );
    }
}
