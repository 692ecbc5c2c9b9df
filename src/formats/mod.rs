//! Mission file formats: text in, text out, no files (the CLI does the I/O).
//!
//! Owns the spelling of missions on disk. Must not: open files, know about plans beyond
//! what an exporter is handed, or touch the network.

pub mod mission_json;

use crate::mission::{Mission, MissionError};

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
    /// The file's extension names no format mavplan reads.
    #[error("unknown mission file extension {0:?}: expected .json, .waypoints or .plan")]
    Extension(String),
}

/// Reads a mission from `text`, choosing the format by the file `extension` (no dot).
pub fn import(extension: &str, text: &str) -> Result<Mission, FormatError> {
    match extension {
        "json" => Ok(mission_json::parse(text)?.mission),
        other => Err(FormatError::Extension(other.to_string())),
    }
}

/// Writes `mission` as text in the format the file `extension` (no dot) names.
pub fn export(extension: &str, mission: &Mission) -> Result<String, FormatError> {
    match extension {
        "json" => Ok(mission_json::write(&mission_json::MissionFile {
            mission: mission.clone(),
            fidelity: None,
            options: None,
        })),
        other => Err(FormatError::Extension(other.to_string())),
    }
}
