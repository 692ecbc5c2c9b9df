//! Mission items as MAVLink carries them (MISSION_ITEM_INT fields) and the [`Mission`]
//! invariants every exporter and uploader relies on.
//!
//! Owns: the item type, its lossless conversion to and from the mavlink crate's
//! `MISSION_ITEM_INT_DATA`, and [`Mission::new`], the single place that decides whether a
//! list of items is a mission. Must not: read files, open sockets or know about plans.

use mavlink::dialects::common::{MavCmd, MavFrame, MavMissionType, MISSION_ITEM_INT_DATA};
use num_traits::{FromPrimitive, ToPrimitive};

/// Why a list of items is not a mission, or a raw number is not a known MAVLink value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionError {
    /// Items must be numbered 0, 1, 2, … in order.
    #[error("item {index} has seq {seq}, expected {index}")]
    Sequence { index: usize, seq: u16 },
    /// At most one item may be flagged current.
    #[error("items {first} and {second} are both marked current; at most one may be")]
    TwoCurrent { first: u16, second: u16 },
    /// `current` and `autocontinue` are booleans on the wire (0 or 1).
    #[error("item {seq}: {field} is {value}, expected 0 or 1")]
    NotBoolean {
        seq: u16,
        field: &'static str,
        value: u8,
    },
    /// Every item of a mission belongs to the same mission type.
    #[error("item {seq} has mission type {found:?}, expected {expected:?} like item 0")]
    MixedTypes {
        seq: u16,
        found: MavMissionType,
        expected: MavMissionType,
    },
    /// The altitude (z) must be a finite number.
    #[error("item {seq}: z is {value}, expected a finite altitude")]
    NonFiniteZ { seq: u16, value: f32 },
    /// DO_* commands take no NaN parameters (ArduPilot rejects them).
    #[error("item {seq} ({command:?}): param{param} is NaN; DO_* commands need a number")]
    NanInDoCommand {
        seq: u16,
        command: MavCmd,
        param: usize,
    },
    /// A parameter is infinite, which MAVLink never allows.
    #[error("item {seq}: param{param} is {value}, expected a finite number or NaN")]
    InfiniteParam { seq: u16, param: usize, value: f32 },
    /// A mission has at most 65535 items (seq is a u16).
    #[error("{count} items is more than MAVLink's 65535")]
    TooMany { count: usize },
    /// A command id the common dialect does not define.
    #[error("unknown MAV_CMD id {0}")]
    UnknownCommand(u32),
    /// A frame id the common dialect does not define.
    #[error("unknown MAV_FRAME id {0}")]
    UnknownFrame(u32),
    /// A mission type id the common dialect does not define.
    #[error("unknown MAV_MISSION_TYPE id {0}")]
    UnknownMissionType(u32),
}

impl MissionError {
    /// The seq of the item the error is about, when it is about one item.
    pub fn seq(&self) -> Option<u16> {
        match self {
            MissionError::Sequence { index, .. } => u16::try_from(*index).ok(),
            MissionError::TwoCurrent { second: seq, .. }
            | MissionError::NotBoolean { seq, .. }
            | MissionError::MixedTypes { seq, .. }
            | MissionError::NonFiniteZ { seq, .. }
            | MissionError::NanInDoCommand { seq, .. }
            | MissionError::InfiniteParam { seq, .. } => Some(*seq),
            _ => None,
        }
    }
}

/// One mission item with exactly the fields of MISSION_ITEM_INT (less the target ids,
/// which belong to the link). `x`/`y` are latitude/longitude in degE7 for global frames,
/// `z` is altitude in metres in the item's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    pub seq: u16,
    pub frame: MavFrame,
    pub command: MavCmd,
    pub current: u8,
    pub autocontinue: u8,
    pub param1: f32,
    pub param2: f32,
    pub param3: f32,
    pub param4: f32,
    pub x: i32,
    pub y: i32,
    pub z: f32,
    pub mission_type: MavMissionType,
}

impl MissionItem {
    /// A MISSION-type item with autocontinue set, not current, at seq 0 (renumber later).
    pub fn mission(
        command: MavCmd,
        frame: MavFrame,
        params: [f32; 4],
        xyz: (i32, i32, f32),
    ) -> Self {
        Self {
            seq: 0,
            frame,
            command,
            current: 0,
            autocontinue: 1,
            param1: params[0],
            param2: params[1],
            param3: params[2],
            param4: params[3],
            x: xyz.0,
            y: xyz.1,
            z: xyz.2,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }
    }

    /// The four float parameters, in order param1..param4.
    pub fn params(&self) -> [f32; 4] {
        [self.param1, self.param2, self.param3, self.param4]
    }

    /// True for MAV_CMD_DO_* commands, which autopilots treat as actions, not places.
    pub fn is_do_command(&self) -> bool {
        is_do_command(self.command)
    }

    /// The item as the mavlink crate's message, addressed to `target_system:target_component`.
    pub fn to_mavlink(&self, target_system: u8, target_component: u8) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            param1: self.param1,
            param2: self.param2,
            param3: self.param3,
            param4: self.param4,
            x: self.x,
            y: self.y,
            z: self.z,
            seq: self.seq,
            command: self.command,
            target_system,
            target_component,
            frame: self.frame,
            current: self.current,
            autocontinue: self.autocontinue,
            mission_type: self.mission_type,
        }
    }

    /// The item carried by a received MISSION_ITEM_INT (target ids dropped).
    pub fn from_mavlink(msg: &MISSION_ITEM_INT_DATA) -> Self {
        Self {
            seq: msg.seq,
            frame: msg.frame,
            command: msg.command,
            current: msg.current,
            autocontinue: msg.autocontinue,
            param1: msg.param1,
            param2: msg.param2,
            param3: msg.param3,
            param4: msg.param4,
            x: msg.x,
            y: msg.y,
            z: msg.z,
            mission_type: msg.mission_type,
        }
    }
}

/// MAV_FRAME_GLOBAL_RELATIVE_ALT_INT (6): the frame QGroundControl, ArduPilot and PX4 use
/// for mission waypoints. The common dialect marks it superseded by frame 3 since 2024, but
/// in MISSION_ITEM_INT both mean degE7 x/y, and frame 6 is what autopilots and files expect.
#[allow(deprecated)]
pub const FRAME_RELATIVE_ALT_INT: MavFrame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;

/// MAV_FRAME_GLOBAL_INT (5): absolute altitude (AMSL), superseded like frame 6 but still sent.
#[allow(deprecated)]
pub const FRAME_GLOBAL_INT: MavFrame = MavFrame::MAV_FRAME_GLOBAL_INT;

/// True for MAV_CMD_DO_* commands (by their dialect name, so new DO_ ids are covered).
pub fn is_do_command(command: MavCmd) -> bool {
    format!("{command:?}").starts_with("MAV_CMD_DO_")
}

/// The MAV_CMD with numeric id `id`, or [`MissionError::UnknownCommand`].
pub fn command_from_id(id: u32) -> Result<MavCmd, MissionError> {
    MavCmd::from_u32(id).ok_or(MissionError::UnknownCommand(id))
}

/// The MAV_FRAME with numeric id `id`, or [`MissionError::UnknownFrame`].
pub fn frame_from_id(id: u32) -> Result<MavFrame, MissionError> {
    MavFrame::from_u32(id).ok_or(MissionError::UnknownFrame(id))
}

/// The MAV_MISSION_TYPE with numeric id `id`, or [`MissionError::UnknownMissionType`].
pub fn mission_type_from_id(id: u32) -> Result<MavMissionType, MissionError> {
    MavMissionType::from_u32(id).ok_or(MissionError::UnknownMissionType(id))
}

/// Numeric id of a MAV_CMD (as files spell it).
pub fn command_id(command: MavCmd) -> u16 {
    // MavCmd is repr(u32) with every id below 65536 (MISSION_ITEM_INT carries a u16).
    command.to_u16().unwrap_or(u16::MAX)
}

/// Numeric id of a MAV_FRAME (as files spell it).
pub fn frame_id(frame: MavFrame) -> u8 {
    // MavFrame ids all fit in the u8 MISSION_ITEM_INT carries.
    frame.to_u8().unwrap_or(u8::MAX)
}

/// Numeric id of a MAV_MISSION_TYPE.
pub fn mission_type_id(mission_type: MavMissionType) -> u8 {
    // MavMissionType ids all fit in a u8 (the largest is ALL = 255).
    mission_type.to_u8().unwrap_or(u8::MAX)
}

/// A validated list of items: seq 0..n in order, at most one current, one mission type,
/// finite altitudes, no infinite parameter, and no NaN in any DO_* item's parameters.
/// NaN elsewhere means "use the autopilot's default", as MAVLink allows.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    items: Vec<MissionItem>,
    mission_type: MavMissionType,
}

impl Mission {
    /// Checks `items` against the mission invariants; the first broken one is the error.
    pub fn new(items: Vec<MissionItem>) -> Result<Self, MissionError> {
        if items.len() > usize::from(u16::MAX) {
            return Err(MissionError::TooMany { count: items.len() });
        }
        let mission_type = items
            .first()
            .map_or(MavMissionType::MAV_MISSION_TYPE_MISSION, |i| i.mission_type);
        let mut current: Option<u16> = None;
        for (index, item) in items.iter().enumerate() {
            if usize::from(item.seq) != index {
                return Err(MissionError::Sequence {
                    index,
                    seq: item.seq,
                });
            }
            for (field, value) in [
                ("current", item.current),
                ("autocontinue", item.autocontinue),
            ] {
                if value > 1 {
                    return Err(MissionError::NotBoolean {
                        seq: item.seq,
                        field,
                        value,
                    });
                }
            }
            if item.current == 1 {
                if let Some(first) = current {
                    return Err(MissionError::TwoCurrent {
                        first,
                        second: item.seq,
                    });
                }
                current = Some(item.seq);
            }
            if item.mission_type != mission_type {
                return Err(MissionError::MixedTypes {
                    seq: item.seq,
                    found: item.mission_type,
                    expected: mission_type,
                });
            }
            if !item.z.is_finite() {
                return Err(MissionError::NonFiniteZ {
                    seq: item.seq,
                    value: item.z,
                });
            }
            for (i, p) in item.params().into_iter().enumerate() {
                if p.is_infinite() {
                    return Err(MissionError::InfiniteParam {
                        seq: item.seq,
                        param: i + 1,
                        value: p,
                    });
                }
                if p.is_nan() && item.is_do_command() {
                    return Err(MissionError::NanInDoCommand {
                        seq: item.seq,
                        command: item.command,
                        param: i + 1,
                    });
                }
            }
        }
        Ok(Self {
            items,
            mission_type,
        })
    }

    /// The items, seq 0 first.
    pub fn items(&self) -> &[MissionItem] {
        &self.items
    }

    /// The mission type all items share (MISSION for an empty mission).
    pub fn mission_type(&self) -> MavMissionType {
        self.mission_type
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when the mission has no items (uploading it clears the vehicle's).
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The items, giving up the invariant wrapper.
    pub fn into_items(self) -> Vec<MissionItem> {
        self.items
    }
}

/// Bitwise equality of two items, so NaN params compare equal to NaN (round-trip tests).
pub fn same_bits(a: &MissionItem, b: &MissionItem) -> bool {
    let params_equal = a
        .params()
        .iter()
        .zip(b.params().iter())
        .all(|(p, q)| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()));
    params_equal
        && a.seq == b.seq
        && a.frame == b.frame
        && a.command == b.command
        && a.current == b.current
        && a.autocontinue == b.autocontinue
        && a.x == b.x
        && a.y == b.y
        && a.z.to_bits() == b.z.to_bits()
        && a.mission_type == b.mission_type
}

/// An autopilot family, and so whose conventions a mission follows. ArduPilot keeps home
/// as item 0 (seq 0, overwritten at arming); PX4 keeps home out of the items, as
/// QGroundControl does. The link also names with it the vehicle found and the autopilot the
/// mock behaves like.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Autopilot {
    #[default]
    ArduPilot,
    Px4,
}

impl Autopilot {
    /// The name files and the command line use (`ardupilot`, `px4`).
    pub fn name(self) -> &'static str {
        match self {
            Autopilot::ArduPilot => "ardupilot",
            Autopilot::Px4 => "px4",
        }
    }
}

impl std::str::FromStr for Autopilot {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "ardupilot" => Ok(Autopilot::ArduPilot),
            "px4" => Ok(Autopilot::Px4),
            other => Err(format!(
                "unknown autopilot {other:?}: expected ardupilot or px4"
            )),
        }
    }
}

/// The launch point: latitude/longitude in degE7 and the ground altitude above mean sea
/// level. Files carry it (a `.waypoints` home row, a `.plan` `plannedHomePosition`)
/// whichever autopilot the mission is for.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Home {
    pub lat_e7: i32,
    pub lon_e7: i32,
    pub alt_amsl_m: f32,
}

impl Home {
    /// Home as ArduPilot holds it at seq 0: NAV_WAYPOINT in MAV_FRAME_GLOBAL (AMSL), zero
    /// params, the shape ArduPilot reports and MAVSDK and QGroundControl insert.
    pub fn item(&self) -> MissionItem {
        MissionItem::mission(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_GLOBAL,
            [0.0; 4],
            (self.lat_e7, self.lon_e7, self.alt_amsl_m),
        )
    }

    /// `home` if known, else the first item of `mission` with a global position, at ground
    /// level (0 m AMSL: unknown), else null island.
    pub fn or_fallback(home: Option<Home>, mission: &Mission) -> Home {
        home.or_else(|| {
            mission
                .items()
                .iter()
                .find(|i| is_global_frame(i.frame))
                .map(|i| Home {
                    alt_amsl_m: 0.0,
                    ..Home::of_item(i)
                })
        })
        .unwrap_or(Home {
            lat_e7: 0,
            lon_e7: 0,
            alt_amsl_m: 0.0,
        })
    }

    /// The home position an item stands at (an ArduPilot mission's item 0).
    pub fn of_item(item: &MissionItem) -> Self {
        Self {
            lat_e7: item.x,
            lon_e7: item.y,
            alt_amsl_m: item.z,
        }
    }
}

/// True for frames whose x/y are latitude/longitude (degE7 in MISSION_ITEM_INT).
#[allow(deprecated)]
pub fn is_global_frame(frame: MavFrame) -> bool {
    matches!(
        frame,
        MavFrame::MAV_FRAME_GLOBAL
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_INT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT
            | MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn waypoint(seq: u16) -> MissionItem {
        MissionItem {
            seq,
            frame: FRAME_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            current: 0,
            autocontinue: 1,
            param1: 0.0,
            param2: f32::NAN,
            param3: 0.0,
            param4: f32::NAN,
            x: -353_632_610,
            y: 1_491_652_300,
            z: 10.0,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }
    }

    #[test]
    fn accepts_ordered_items_with_nan_in_nav_params() {
        let m = Mission::new((0..3).map(waypoint).collect()).unwrap();
        assert_eq!(m.len(), 3);
    }

    #[test]
    fn rejects_gap_in_seq() {
        let err = Mission::new(vec![waypoint(0), waypoint(2)]).unwrap_err();
        assert_eq!(err, MissionError::Sequence { index: 1, seq: 2 });
    }

    #[test]
    fn rejects_two_current() {
        let mut items: Vec<_> = (0..3).map(waypoint).collect();
        items[0].current = 1;
        items[2].current = 1;
        let err = Mission::new(items).unwrap_err();
        assert_eq!(
            err,
            MissionError::TwoCurrent {
                first: 0,
                second: 2
            }
        );
    }

    #[test]
    fn rejects_nan_in_do_command() {
        let mut items: Vec<_> = (0..2).map(waypoint).collect();
        items[1].command = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
        items[1].frame = MavFrame::MAV_FRAME_MISSION;
        let err = Mission::new(items).unwrap_err();
        assert!(matches!(
            err,
            MissionError::NanInDoCommand {
                seq: 1,
                param: 2,
                ..
            }
        ));
    }

    #[test]
    fn rejects_non_finite_altitude_and_mixed_types() {
        let mut items: Vec<_> = (0..2).map(waypoint).collect();
        items[1].z = f32::INFINITY;
        assert!(matches!(
            Mission::new(items.clone()),
            Err(MissionError::NonFiniteZ { seq: 1, .. })
        ));
        items[1].z = 5.0;
        items[1].mission_type = MavMissionType::MAV_MISSION_TYPE_FENCE;
        assert!(matches!(
            Mission::new(items),
            Err(MissionError::MixedTypes { seq: 1, .. })
        ));
    }

    #[test]
    fn mavlink_round_trip_is_lossless() {
        let item = waypoint(7);
        let msg = item.to_mavlink(1, 1);
        assert_eq!((msg.target_system, msg.target_component), (1, 1));
        assert!(same_bits(&MissionItem::from_mavlink(&msg), &item));
    }

    #[test]
    fn ids_round_trip_and_unknown_ids_are_errors() {
        let cmd = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
        assert_eq!(command_id(cmd), 178);
        assert_eq!(command_from_id(178).unwrap(), cmd);
        assert_eq!(command_from_id(9), Err(MissionError::UnknownCommand(9)));
        assert_eq!(frame_id(FRAME_RELATIVE_ALT_INT), 6);
        assert!(frame_from_id(99).is_err());
        assert!(is_do_command(cmd));
        assert!(!is_do_command(MavCmd::MAV_CMD_NAV_WAYPOINT));
    }
}
