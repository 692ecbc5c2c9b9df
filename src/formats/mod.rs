//! Mission file formats: text in, text out, no files (the CLI does the I/O).
//!
//! Owns the spelling of missions on disk, and [`Format`], which a file's extension picks.
//! Must not: open files, know about plans beyond what an exporter is handed, or touch the
//! network.

pub mod geojson;
pub mod mission_json;
mod plan_zones;
pub mod qgc_plan;
pub mod wpl;

use std::path::{Path, PathBuf};

use mavlink::dialects::common::MavMissionType;

use serde::Serialize;

use crate::geofence::{Geofence, Zones, ZonesError};
use crate::mission::{Autopilot, Home, Mission, MissionError};

/// A mission file that cannot be read, with the line or key that is wrong.
#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The JSON is malformed or a key is missing or mistyped (serde names it and the line).
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// A `.json` file whose `kind` is not the one expected.
    #[error("key `kind`: found {found:?}, expected {expected:?}")]
    Kind {
        found: String,
        expected: &'static str,
    },
    /// A schema version this build cannot read.
    #[error("key `schema_version`: found {found}, this mavplan reads {supported}")]
    Version { found: u64, supported: u64 },
    /// An item that breaks the mission invariants, with where it stands in the file.
    #[error("{location}: {source}")]
    Item {
        location: String,
        #[source]
        source: MissionError,
    },
    /// A fence or rally point that the file spells but that is no fence or rally point.
    #[error("{location}: {source}")]
    Zones {
        location: String,
        #[source]
        source: ZonesError,
    },
    /// A line of a text format that is not what the format expects.
    #[error("line {line}: {message}")]
    Line { line: usize, message: String },
    /// A JSON key whose value this build cannot read (wrong version, unsupported item).
    #[error("key `{key}`: {message}")]
    Key { key: String, message: String },
    /// The file's extension names no format mavplan reads.
    #[error("unknown mission file extension {0:?}: expected .json, .waypoints or .plan")]
    Extension(String),
}

/// A mission with what the file formats carry around it: whose conventions it follows and
/// where home is. For ArduPilot, home is item 0 and `home` repeats it; for PX4 it lives
/// only here (a `.waypoints` home row, a `.plan` `plannedHomePosition`).
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    pub mission: Mission,
    pub autopilot: Autopilot,
    pub home: Option<Home>,
    /// The fence and rally points the file carries beside the mission (none by default).
    pub zones: Zones,
}

impl Document {
    /// An ArduPilot mission: home is its item 0 (none for an empty mission).
    pub fn ardupilot(mission: Mission) -> Self {
        let home = mission.items().first().map(Home::of_item);
        Self {
            mission,
            autopilot: Autopilot::ArduPilot,
            home,
            zones: Zones::default(),
        }
    }

    /// The home position to write where a format needs one: `home`, else item 0 for
    /// ArduPilot, else the first item with a global position at ground level (0 m AMSL
    /// unknown), else null island.
    pub fn home_or_fallback(&self) -> Home {
        Home::or_fallback(self.home, &self.mission)
    }
}

/// A mission file format, chosen by the file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.json`: [`mission_json`].
    MissionJson,
    /// `.waypoints`: QGC WPL 110 ([`wpl`]).
    Waypoints,
    /// `.plan`: QGroundControl ([`qgc_plan`]).
    QgcPlan,
}

impl Format {
    /// The format of a file named `path`, by its extension in any case. Fails with
    /// [`FormatError::Extension`] for another extension or none.
    pub fn of_path(path: &Path) -> Result<Self, FormatError> {
        let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        match extension.to_ascii_lowercase().as_str() {
            "json" => Ok(Self::MissionJson),
            "waypoints" => Ok(Self::Waypoints),
            "plan" => Ok(Self::QgcPlan),
            _ => Err(FormatError::Extension(extension.to_string())),
        }
    }
}

/// Reads a mission from `text` in `format`. A `.waypoints` file is read the ArduPilot way
/// (its home row is item 0); a `.plan` file as its `firmwareType` says. Fails with the line
/// or key that is wrong.
pub fn import(format: Format, text: &str) -> Result<Mission, FormatError> {
    Ok(import_document(format, text, None)?.mission)
}

/// Reads a [`Document`] from `text` in `format`. `autopilot`, when given, overrides what
/// the file says (a `.waypoints` file names none: its home row stays item 0 for ArduPilot
/// and is set apart for PX4). Fails with the line or key that is wrong.
pub fn import_document(
    format: Format,
    text: &str,
    autopilot: Option<Autopilot>,
) -> Result<Document, FormatError> {
    match format {
        Format::MissionJson => {
            let file = mission_json::parse(text)?;
            let (autopilot_in_file, home) = file
                .options
                .as_ref()
                .map_or((Autopilot::ArduPilot, None), |o| (o.autopilot, o.home));
            let doc = match autopilot.unwrap_or(autopilot_in_file) {
                Autopilot::ArduPilot => Document::ardupilot(file.mission),
                Autopilot::Px4 => Document {
                    mission: file.mission,
                    autopilot: Autopilot::Px4,
                    home,
                    zones: Zones::default(),
                },
            };
            Ok(doc)
        }
        Format::Waypoints => wpl::parse(text, autopilot.unwrap_or_default()),
        Format::QgcPlan => qgc_plan::parse(text, autopilot),
    }
}

/// Writes `doc` in `format`.
pub fn export_document(format: Format, doc: &Document) -> String {
    match format {
        Format::MissionJson => mission_json::write(&mission_json::MissionFile {
            mission: doc.mission.clone(),
            fidelity: None,
            // ArduPilot is the default reading; PX4 needs saying, with its home.
            options: (doc.autopilot == Autopilot::Px4).then_some(mission_json::Options {
                autopilot: Autopilot::Px4,
                home: doc.home,
                converter: None,
            }),
        }),
        Format::Waypoints => wpl::write(doc),
        Format::QgcPlan => qgc_plan::write(doc, &qgc_plan::Speeds::of(&doc.mission)),
    }
}

/// Writes an ArduPilot-convention mission (home at seq 0) in `format`.
pub fn export(format: Format, mission: &Mission) -> String {
    export_document(format, &Document::ardupilot(mission.clone()))
}

/// The fence file and the rally file beside a mission file: `DIR/NAME.fence.waypoints`
/// and `DIR/NAME.rally.waypoints` for `DIR/NAME.EXT`.
pub fn side_paths(path: &Path) -> (PathBuf, PathBuf) {
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("mission");
    (
        path.with_file_name(format!("{stem}.fence.waypoints")),
        path.with_file_name(format!("{stem}.rally.waypoints")),
    )
}

/// The texts of the fence file and the rally file for `zones` (Mission Planner's form:
/// [`wpl::write_items`]); `None` for the one that would be empty.
///
/// Fails only when the zones break the mission invariants (more than 65535 items).
pub fn side_files(zones: &Zones) -> Result<(Option<String>, Option<String>), ZonesError> {
    let fence = if zones.fence.is_empty() {
        None
    } else {
        Some(wpl::write_items(&zones.fence.to_mission()?))
    };
    let rally = if zones.rally.is_empty() {
        None
    } else {
        Some(wpl::write_items(&crate::geofence::rally_mission(
            &zones.rally,
        )?))
    };
    Ok((fence, rally))
}

/// Zones from the texts of a fence file and a rally file (either may be absent).
///
/// Fails with the file's line, or the item that spells no fence or rally point.
pub fn read_side_files(fence: Option<&str>, rally: Option<&str>) -> Result<Zones, FormatError> {
    let mut zones = Zones::default();
    let spelled = |what: &str| {
        let what = what.to_string();
        move |source| FormatError::Zones {
            location: what,
            source,
        }
    };
    if let Some(text) = fence {
        let m = wpl::parse_items(text, MavMissionType::MAV_MISSION_TYPE_FENCE)?;
        zones.fence = Geofence::from_items(m.items()).map_err(spelled("the fence file"))?;
    }
    if let Some(text) = rally {
        let m = wpl::parse_items(text, MavMissionType::MAV_MISSION_TYPE_RALLY)?;
        zones.rally =
            crate::geofence::rally_from_items(m.items()).map_err(spelled("the rally file"))?;
    }
    zones
        .check()
        .map_err(spelled("the fence and rally files"))?;
    Ok(zones)
}

/// `value` as pretty JSON ending in a newline: how every JSON file mavplan writes looks.
pub fn to_pretty_json<T: Serialize + ?Sized>(value: &T) -> String {
    // Plain data with string keys cannot fail to serialise (serde_json writes non-finite
    // floats as null).
    let mut text = serde_json::to_string_pretty(value).expect("plain data serialises to JSON");
    text.push('\n');
    text
}
