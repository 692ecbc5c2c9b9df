//! Mission file formats: text in, text out, no files (the CLI does the I/O).
//!
//! Owns the spelling of missions on disk. Must not: open files, know about plans beyond
//! what an exporter is handed, or touch the network.

pub mod geojson;
pub mod mission_json;
pub mod qgc_plan;
pub mod wpl;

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
}

impl Document {
    /// An ArduPilot mission: home is its item 0 (none for an empty mission).
    pub fn ardupilot(mission: Mission) -> Self {
        let home = mission.items().first().map(Home::of_item);
        Self {
            mission,
            autopilot: Autopilot::ArduPilot,
            home,
        }
    }

    /// The home position to write where a format needs one: `home`, else item 0 for
    /// ArduPilot, else the first item with a global position at ground level (0 m AMSL
    /// unknown), else null island.
    pub fn home_or_fallback(&self) -> Home {
        Home::or_fallback(self.home, &self.mission)
    }
}

/// Reads a mission from `text`, choosing the format by the file `extension` (no dot).
/// A `.waypoints` file is read the ArduPilot way (its home row is item 0); a `.plan` file
/// as its `firmwareType` says.
pub fn import(extension: &str, text: &str) -> Result<Mission, FormatError> {
    Ok(import_document(extension, text, None)?.mission)
}

/// Reads a [`Document`] from `text` by `extension`. `autopilot`, when given, overrides what
/// the file says (a `.waypoints` file names none: its home row stays item 0 for ArduPilot
/// and is dropped for PX4).
pub fn import_document(
    extension: &str,
    text: &str,
    autopilot: Option<Autopilot>,
) -> Result<Document, FormatError> {
    match extension {
        "json" => {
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
                },
            };
            Ok(doc)
        }
        "waypoints" => wpl::parse(text, autopilot.unwrap_or_default()),
        "plan" => qgc_plan::parse(text, autopilot),
        other => Err(FormatError::Extension(other.to_string())),
    }
}

/// Writes `doc` in the format named by `extension` (no dot).
pub fn export_document(extension: &str, doc: &Document) -> Result<String, FormatError> {
    match extension {
        "json" => Ok(mission_json::write(&mission_json::MissionFile {
            mission: doc.mission.clone(),
            fidelity: None,
            // ArduPilot is the default reading; PX4 needs saying, with its home.
            options: (doc.autopilot == Autopilot::Px4).then_some(mission_json::Options {
                autopilot: Autopilot::Px4,
                home: doc.home,
                converter: None,
            }),
        })),
        "waypoints" => Ok(wpl::write(doc)),
        "plan" => Ok(qgc_plan::write(doc, &qgc_plan::Speeds::of(&doc.mission))),
        other => Err(FormatError::Extension(other.to_string())),
    }
}

/// Writes an ArduPilot-convention mission (home at seq 0) in the format of `extension`.
pub fn export(extension: &str, mission: &Mission) -> Result<String, FormatError> {
    export_document(extension, &Document::ardupilot(mission.clone()))
}
