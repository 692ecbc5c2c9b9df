//! The MAVLink mission protocol's core, shared by both ends: peers, settings, events and
//! the mapping of every MAV_MISSION_RESULT to its own error.
//!
//! The protocol itself is a family of sans-IO state machines (messages and `now` in;
//! messages to send, the next deadline and a typed result out): the ground station's
//! clients in [`crate::link::client`], the autopilot's server in [`crate::mock::server`].
//! Must not: open sockets, read the clock, spawn tasks or print, or know either side.

use std::fmt;
use std::time::Duration;

use mavlink::dialects::common::{MavCmd, MavMessage, MavMissionResult, MavResult};
use mavlink::Message;

/// A MAVLink system and component: who sent a message or whom it is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Peer {
    /// System id (1 for most autopilots, 255 for ground stations).
    pub system: u8,
    /// Component id (1 for autopilots, 190 MISSIONPLANNER for us).
    pub component: u8,
}

impl Peer {
    /// The uploader's default identity: system 255, component MISSIONPLANNER (190).
    pub const GROUND_STATION: Peer = Peer {
        system: 255,
        component: 190,
    };

    /// True when `msg` is addressed to this peer (or broadcast: target id 0), or carries no
    /// target at all.
    pub fn is_addressed_by(&self, msg: &MavMessage) -> bool {
        let system_ok = msg
            .target_system_id()
            .is_none_or(|s| s == 0 || s == self.system);
        let component_ok = msg
            .target_component_id()
            .is_none_or(|c| c == 0 || c == self.component);
        system_ok && component_ok
    }
}

impl fmt::Display for Peer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.system, self.component)
    }
}

/// Timing and pipelining of a transfer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The protocol timeout: each period this long without progress costs one retry.
    pub timeout: Duration,
    /// How many timeouts in a row without progress are tolerated; one more fails.
    pub retries: u32,
    /// Items streamed unasked ahead of the autopilot's expected seq (0: answer requests only).
    pub window_items: u16,
    /// Resend after a few measured round trips instead of waiting a whole timeout.
    pub fast_resend: bool,
    /// The shortest resend interval fast resends may use.
    pub min_resend: Duration,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            timeout: Duration::from_millis(1500),
            retries: 5,
            window_items: 32,
            fast_resend: true,
            min_resend: Duration::from_millis(20),
        }
    }
}

impl Settings {
    /// The longest a transfer can go without progress before it fails: every timeout used.
    pub fn give_up_after(&self) -> Duration {
        self.timeout * (self.retries + 1)
    }
}

/// Something a transfer did that an observer (progress bar, log) may show.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// `done` of `total` items are known accepted (upload) or received (download).
    Progress { done: u16, total: u16 },
    /// A message was sent again; `resends` counts all resends of the transfer so far.
    Resent { what: &'static str, resends: u32 },
    /// The vehicle said something (STATUSTEXT), e.g. why it gave up.
    VehicleText(String),
}

/// Writes " at item N" when the item is known.
fn at_item(seq: &Option<u16>) -> String {
    seq.map_or_else(String::new, |s| format!(" at item {s}"))
}

/// Why an operation failed: one variant per MAV_MISSION_RESULT the vehicle can answer,
/// plus the failures of our own side.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtoError {
    /// MAV_MISSION_ERROR (1).
    #[error("vehicle answered MAV_MISSION_ERROR (generic error){}", at_item(.at))]
    Error { at: Option<u16> },
    /// MAV_MISSION_UNSUPPORTED_FRAME (2).
    #[error("vehicle answered MAV_MISSION_UNSUPPORTED_FRAME (coordinate frame not supported){}", at_item(.at))]
    UnsupportedFrame { at: Option<u16> },
    /// MAV_MISSION_UNSUPPORTED (3).
    #[error("vehicle answered MAV_MISSION_UNSUPPORTED (command not supported){}", at_item(.at))]
    Unsupported { at: Option<u16> },
    /// MAV_MISSION_NO_SPACE (4).
    #[error("vehicle answered MAV_MISSION_NO_SPACE (mission too large for its storage){}", at_item(.at))]
    NoSpace { at: Option<u16> },
    /// MAV_MISSION_INVALID (5).
    #[error("vehicle answered MAV_MISSION_INVALID (a parameter is invalid){}", at_item(.at))]
    Invalid { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM1 (6).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM1 (param1 invalid){}", at_item(.at))]
    InvalidParam1 { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM2 (7).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM2 (param2 invalid){}", at_item(.at))]
    InvalidParam2 { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM3 (8).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM3 (param3 invalid){}", at_item(.at))]
    InvalidParam3 { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM4 (9).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM4 (param4 invalid){}", at_item(.at))]
    InvalidParam4 { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM5_X (10).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM5_X (x / latitude invalid){}", at_item(.at))]
    InvalidX { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM6_Y (11).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM6_Y (y / longitude invalid){}", at_item(.at))]
    InvalidY { at: Option<u16> },
    /// MAV_MISSION_INVALID_PARAM7 (12).
    #[error("vehicle answered MAV_MISSION_INVALID_PARAM7 (z / altitude invalid){}", at_item(.at))]
    InvalidZ { at: Option<u16> },
    /// MAV_MISSION_INVALID_SEQUENCE (13), when it ends a transfer (during an upload it is a
    /// hint that an item came ahead of time, and the transfer goes on).
    #[error("vehicle answered MAV_MISSION_INVALID_SEQUENCE (item out of sequence){}", at_item(.at))]
    InvalidSequence { at: Option<u16> },
    /// MAV_MISSION_DENIED (14).
    #[error("vehicle answered MAV_MISSION_DENIED (not accepting mission commands from us){}", at_item(.at))]
    Denied { at: Option<u16> },
    /// MAV_MISSION_OPERATION_CANCELLED (15): the vehicle gave up or cancelled.
    #[error("vehicle answered MAV_MISSION_OPERATION_CANCELLED (it cancelled the transfer){}", at_item(.at))]
    VehicleCancelled { at: Option<u16> },
    /// No progress for every allowed timeout.
    #[error("no answer to {waiting_for} after {tries} tries over {waited_ms} ms{}",
        .vehicle_said.as_ref().map_or_else(String::new, |t| format!("; the vehicle last said {t:?}")))]
    Timeout {
        waiting_for: &'static str,
        tries: u32,
        waited_ms: u64,
        vehicle_said: Option<String>,
    },
    /// The vehicle refused a command (set-current).
    #[error("vehicle answered {command:?} with {result:?}")]
    CommandRejected { command: MavCmd, result: MavResult },
    /// We cancelled (Ctrl-C); the vehicle was told OPERATION_CANCELLED.
    #[error("cancelled; the vehicle was told MAV_MISSION_OPERATION_CANCELLED")]
    Cancelled,
    /// The mission cannot be sent as asked (checked before the first byte goes out).
    #[error("mission does not fit the link: {0}")]
    DoesNotFit(String),
}

impl ProtoError {
    /// The error for a vehicle's MAV_MISSION_RESULT, `None` for ACCEPTED.
    pub fn from_result(result: MavMissionResult, at: Option<u16>) -> Option<Self> {
        use MavMissionResult as R;
        Some(match result {
            R::MAV_MISSION_ACCEPTED => return None,
            R::MAV_MISSION_ERROR => Self::Error { at },
            R::MAV_MISSION_UNSUPPORTED_FRAME => Self::UnsupportedFrame { at },
            R::MAV_MISSION_UNSUPPORTED => Self::Unsupported { at },
            R::MAV_MISSION_NO_SPACE => Self::NoSpace { at },
            R::MAV_MISSION_INVALID => Self::Invalid { at },
            R::MAV_MISSION_INVALID_PARAM1 => Self::InvalidParam1 { at },
            R::MAV_MISSION_INVALID_PARAM2 => Self::InvalidParam2 { at },
            R::MAV_MISSION_INVALID_PARAM3 => Self::InvalidParam3 { at },
            R::MAV_MISSION_INVALID_PARAM4 => Self::InvalidParam4 { at },
            R::MAV_MISSION_INVALID_PARAM5_X => Self::InvalidX { at },
            R::MAV_MISSION_INVALID_PARAM6_Y => Self::InvalidY { at },
            R::MAV_MISSION_INVALID_PARAM7 => Self::InvalidZ { at },
            R::MAV_MISSION_INVALID_SEQUENCE => Self::InvalidSequence { at },
            R::MAV_MISSION_DENIED => Self::Denied { at },
            R::MAV_MISSION_OPERATION_CANCELLED => Self::VehicleCancelled { at },
        })
    }
}

/// The MAV_MISSION_RESULT named `text` (`MAV_MISSION_NO_SPACE`, `NO_SPACE`, `no_space`) or
/// numbered `text` (`4`).
///
/// Fails, with a message saying what was expected, when `text` names no result.
pub fn parse_mission_result(text: &str) -> Result<MavMissionResult, String> {
    use num_traits::FromPrimitive;
    let expected = "a MAV_MISSION_RESULT name (e.g. NO_SPACE, INVALID_PARAM1) or number 0..=15";
    if let Ok(n) = text.parse::<u32>() {
        return MavMissionResult::from_u32(n)
            .ok_or_else(|| format!("result code {n} is unknown: expected {expected}"));
    }
    let upper = text.to_ascii_uppercase();
    let wanted = if upper.starts_with("MAV_MISSION_") {
        upper
    } else {
        format!("MAV_MISSION_{upper}")
    };
    (0..=u32::from(u8::MAX))
        .filter_map(MavMissionResult::from_u32)
        .find(|r| format!("{r:?}") == wanted)
        .ok_or_else(|| format!("result {text:?} is unknown: expected {expected}"))
}

#[cfg(test)]
mod mapping_tests {
    use super::*;

    #[test]
    fn every_result_but_accepted_is_its_own_error() {
        use num_traits::FromPrimitive;
        let errors: Vec<_> = (0..=15)
            .map(|n| MavMissionResult::from_u32(n).unwrap())
            .filter_map(|r| ProtoError::from_result(r, Some(3)))
            .collect();
        assert_eq!(errors.len(), 15);
        for (i, a) in errors.iter().enumerate() {
            for b in &errors[i + 1..] {
                assert_ne!(std::mem::discriminant(a), std::mem::discriminant(b));
            }
            assert!(a.to_string().contains("at item 3"), "{a}");
        }
    }

    #[test]
    fn results_parse_by_name_or_number_and_bad_ones_are_named() {
        assert_eq!(
            parse_mission_result("NO_SPACE").unwrap(),
            MavMissionResult::MAV_MISSION_NO_SPACE
        );
        assert_eq!(
            parse_mission_result("mav_mission_denied").unwrap(),
            MavMissionResult::MAV_MISSION_DENIED
        );
        assert_eq!(
            parse_mission_result("6").unwrap(),
            MavMissionResult::MAV_MISSION_INVALID_PARAM1
        );
        let err = parse_mission_result("BOGUS").unwrap_err();
        assert!(err.contains("BOGUS") && err.contains("expected"), "{err}");
        assert!(parse_mission_result("99").unwrap_err().contains("99"));
    }
}
