//! QGC WPL 110 `.waypoints` files in Mission Planner's layout.
//!
//! Owns the text form: a `QGC WPL 110` header, then one tab-separated row per item
//! (`seq current frame command param1 param2 param3 param4 x y z autocontinue`), LF line
//! ends, the home row first. The home row's `current` is 1, as Mission Planner and
//! QGroundControl write it: there it marks home, not the vehicle's current item, so it is
//! read back as 0. Latitude and longitude are written with exactly 7 decimals from the
//! degE7 integer, so they read back as the same integer; params and altitude in the
//! shortest form that reads back to the same `f32` bits; NaN as `NaN`, which pymavlink
//! (Python `float`), MAVSDK (`std::strtod`), Mission Planner (.NET `NaN` symbol) and Rust
//! all read. Fence and rally files are the same rows with no home row
//! ([`write_items`], [`parse_items`]). Must not: open files or decide anything about the mission beyond its spelling.

use super::{Document, FormatError};
use crate::geofence::Zones;
use crate::mission::{
    command_from_id, command_id, frame_from_id, frame_id, is_global_frame, Autopilot, Home,
    Mission, MissionItem,
};
use mavlink::dialects::common::{MavCmd, MavMissionType};

/// The header line (and the only version) this module reads and writes.
pub const HEADER: &str = "QGC WPL 110";

const COLUMNS: &str = "seq current frame command param1 param2 param3 param4 x y z autocontinue";

/// Writes `doc`: its items as rows for ArduPilot (item 0 is home), or a home row from
/// `doc.home` followed by the items renumbered from 1 for PX4. The home row says current 1.
pub fn write(doc: &Document) -> String {
    let mut text = format!("{HEADER}\n");
    let shift = match doc.autopilot {
        Autopilot::ArduPilot => 0,
        Autopilot::Px4 => {
            text.push_str(&row(0, &doc.home_or_fallback().item(), 1));
            1
        }
    };
    for item in doc.mission.items() {
        let seq = u32::from(item.seq) + shift;
        text.push_str(&row(seq, item, if seq == 0 { 1 } else { item.current }));
    }
    text
}

fn row(seq: u32, i: &MissionItem, current: u8) -> String {
    let (x, y) = if is_global_frame(i.frame) {
        (e7_text(i.x), e7_text(i.y))
    } else {
        (i.x.to_string(), i.y.to_string())
    };
    format!(
        "{seq}\t{current}\t{}\t{}\t{}\t{}\t{}\t{}\t{x}\t{y}\t{}\t{}\n",
        frame_id(i.frame),
        command_id(i.command),
        i.param1,
        i.param2,
        i.param3,
        i.param4,
        i.z,
        i.autocontinue
    )
}

/// A degE7 integer as decimal degrees with exactly 7 decimals, by integer arithmetic.
fn e7_text(e7: i32) -> String {
    let sign = if e7 < 0 { "-" } else { "" };
    let abs = e7.unsigned_abs();
    format!("{sign}{}.{:07}", abs / 10_000_000, abs % 10_000_000)
}

/// Reads a `.waypoints` file. Row 0 is home: for ArduPilot it stays item 0 (not current,
/// whatever the row's `current` says), for PX4 it becomes [`Document::home`] and the other
/// rows are renumbered from 0. Blank lines and lines starting with `#` are skipped, as
/// pymavlink does; CRLF line ends and a leading byte-order mark (Windows editors) are
/// accepted. Fails with the line that is wrong.
pub fn parse(text: &str, autopilot: Autopilot) -> Result<Document, FormatError> {
    let mut rows = rows(text, MavMissionType::MAV_MISSION_TYPE_MISSION)?;
    let mut home = None;
    if autopilot == Autopilot::Px4 && !rows.is_empty() {
        home = Some(Home::of_item(&rows.remove(0).1));
        for (_, item) in &mut rows {
            item.seq -= 1;
        }
    }
    let mission = checked(&rows)?;
    let home = home.or_else(|| mission.items().first().map(Home::of_item));
    Ok(Document {
        mission,
        autopilot,
        home,
        zones: Zones::default(),
    })
}

/// The header, then every row as an item of `mission_type`, with its line.
fn rows(
    text: &str,
    mission_type: MavMissionType,
) -> Result<Vec<(usize, MissionItem)>, FormatError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end()));
    match lines.next() {
        Some((_, HEADER)) => {}
        Some((line, found)) => {
            return Err(FormatError::Line {
                line,
                message: format!("header is {found:?}, expected {HEADER:?}"),
            })
        }
        None => {
            return Err(FormatError::Line {
                line: 1,
                message: format!("empty file, expected the header {HEADER:?}"),
            })
        }
    }
    let mut rows = Vec::new();
    for (line, text) in lines {
        if text.trim().is_empty() || text.starts_with('#') {
            continue;
        }
        let mut item = parse_row(line, text, rows.len(), mission_type)?;
        item.mission_type = mission_type;
        rows.push((line, item));
    }
    Ok(rows)
}

/// The rows' items as a mission, or the line that breaks its invariants.
fn checked(rows: &[(usize, MissionItem)]) -> Result<Mission, FormatError> {
    Mission::new(rows.iter().map(|(_, item)| *item).collect()).map_err(|source| FormatError::Item {
        location: source
            .seq()
            .and_then(|seq| rows.get(usize::from(seq)))
            .map_or("rows".into(), |(line, _)| format!("line {line}")),
        source,
    })
}

/// Writes a fence or rally mission as Mission Planner saves its fence and rally files:
/// the header, then one row per item from seq 0, no home row, `current` as the item has it.
pub fn write_items(mission: &Mission) -> String {
    let mut text = format!("{HEADER}\n");
    for item in mission.items() {
        text.push_str(&row(u32::from(item.seq), item, item.current));
    }
    text
}

/// Reads a fence or rally file ([`write_items`]'s form): every row is an item of
/// `mission_type`, row 0 included. Fails with the line that is wrong.
pub fn parse_items(text: &str, mission_type: MavMissionType) -> Result<Mission, FormatError> {
    checked(&rows(text, mission_type)?)
}

fn parse_row(
    line: usize,
    text: &str,
    index: usize,
    mission_type: MavMissionType,
) -> Result<MissionItem, FormatError> {
    let home_row = index == 0 && mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION;
    let err = |message: String| FormatError::Line { line, message };
    let fields: Vec<&str> = text.split_whitespace().collect();
    if fields.len() != 12 {
        return Err(err(format!(
            "{} columns, expected 12 ({COLUMNS})",
            fields.len()
        )));
    }
    let int = |col: usize, name: &str| -> Result<u32, FormatError> {
        fields[col].parse::<u32>().map_err(|_| {
            err(format!(
                "{name} is {:?}, expected an unsigned integer",
                fields[col]
            ))
        })
    };
    let float = |col: usize, name: &str| -> Result<f32, FormatError> {
        fields[col].parse::<f32>().map_err(|_| {
            err(format!(
                "{name} is {:?}, expected a number or NaN",
                fields[col]
            ))
        })
    };
    let flag = |col: usize, name: &str| -> Result<u8, FormatError> {
        match int(col, name)? {
            v @ (0 | 1) => Ok(v as u8),
            v => Err(err(format!("{name} is {v}, expected 0 or 1"))),
        }
    };
    let seq = int(0, "seq")?;
    let current = flag(1, "current")?;
    if seq as usize != index {
        return Err(err(format!(
            "seq is {seq}, expected {index} (rows in order from 0)"
        )));
    }
    let frame = frame_from_id(int(2, "frame")?).map_err(|e| err(e.to_string()))?;
    let command = match int(3, "command")? {
        // Mission Planner writes its home row with command 0; pymavlink reads it as 16.
        0 if home_row => MavCmd::MAV_CMD_NAV_WAYPOINT,
        id => command_from_id(id).map_err(|e| err(e.to_string()))?,
    };
    let coordinate = |col: usize, name: &str| -> Result<i32, FormatError> {
        let value: f64 = fields[col]
            .parse()
            .map_err(|_| err(format!("{name} is {:?}, expected a number", fields[col])))?;
        let scaled = if is_global_frame(frame) {
            value * 1e7
        } else {
            value
        };
        if scaled.is_finite() && scaled.abs() <= f64::from(i32::MAX) {
            Ok(scaled.round() as i32)
        } else {
            Err(err(format!("{name} is {value}, out of range")))
        }
    };
    Ok(MissionItem {
        seq: seq as u16,
        frame,
        command,
        // The home row's flag marks home for the ground stations, not a current item.
        current: if home_row { 0 } else { current },
        autocontinue: flag(11, "autocontinue")?,
        param1: float(4, "param1")?,
        param2: float(5, "param2")?,
        param3: float(6, "param3")?,
        param4: float(7, "param4")?,
        x: coordinate(8, "x (latitude)")?,
        y: coordinate(9, "y (longitude)")?,
        z: float(10, "z (altitude)")?,
        mission_type,
    })
}
