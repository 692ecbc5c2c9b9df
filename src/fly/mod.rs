//! Flying a plan on time: the flight sequence, time zero, pacing a mission's speed and
//! following the plan as setpoints, as a sans-IO core like the mission protocol.
//!
//! Owns the vocabulary between the flight and the link ([`Telemetry`] in, [`Command`] out,
//! both free of MAVLink's spelling), the planned path ([`path`]), the mission's agreement
//! with the plan ([`mission`]), the causal time zero ([`zero`]), the speed controller
//! ([`pace`]), the setpoint stream ([`follow`]), its drag lag ([`lag`]) and its own position loop
//! ([`pull`]), parameter reads ([`params`]), the plan
//! against the vehicle's limits ([`limits`]) and the sequence from take-off to qF
//! ([`flight`]). Must not: open sockets, read the clock, print or set a parameter; the link's
//! [`crate::link::flying`] drives it (and its tests fly it against the flying mock's
//! vehicle on simulated time).

pub mod energy;
pub mod fence;
pub mod flight;
pub mod follow;
pub mod lag;
pub mod limits;
pub mod mission;
pub mod pace;
pub mod params;
pub mod path;
pub mod pull;
pub mod zero;

#[cfg(test)]
mod tests;

use std::fmt;

/// A flight mode, as far as flying a plan cares (the link maps the autopilot's numbers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Flying the stored mission (ArduPilot AUTO, PX4 AUTO.MISSION).
    Auto,
    /// Taking position targets from the link (ArduPilot GUIDED).
    Guided,
    /// Taking setpoints from the link (PX4 OFFBOARD).
    Offboard,
    /// Holding a point (ArduPilot LOITER, PX4 AUTO.LOITER "Hold").
    Loiter,
    /// Any other mode, by the autopilot's own number.
    Other(u32),
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mode::Auto => f.write_str("AUTO"),
            Mode::Guided => f.write_str("GUIDED"),
            Mode::Offboard => f.write_str("OFFBOARD"),
            Mode::Loiter => f.write_str("LOITER"),
            Mode::Other(n) => write!(f, "custom mode {n}"),
        }
    }
}

/// One position report (GLOBAL_POSITION_INT) at the vehicle's own time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    /// The vehicle's time since boot, seconds (time_boot_ms).
    pub time_s: f64,
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude above home, metres.
    pub alt_rel_m: f64,
    /// Altitude above mean sea level, metres (with `alt_rel_m`, home's altitude).
    pub alt_amsl_m: f64,
}

/// How the vehicle answered a command (COMMAND_ACK's MAV_RESULT, as far as we act on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AckResult {
    /// Accepted (or in progress).
    Accepted,
    /// Refused for now (e.g. arming before the EKF uses GPS): worth asking again.
    Refused,
    /// Refused for good: denied, unsupported or failed, by MAV_RESULT number.
    Failed(u8),
}

/// What the flight reads from the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Telemetry {
    /// HEARTBEAT: armed or not, and the flight mode.
    Heartbeat { armed: bool, mode: Mode },
    /// GLOBAL_POSITION_INT.
    Position(Fix),
    /// GLOBAL_POSITION_INT at exactly 0°, 0°: ArduPilot's report before its EKF has a
    /// position (no GPS fix yet), which is no position at all.
    NoPosition,
    /// MISSION_CURRENT: the item being flown.
    MissionCurrent(u16),
    /// COMMAND_ACK for one of our commands.
    Ack {
        command: CommandKind,
        result: AckResult,
    },
    /// STATUSTEXT; `warning` when its severity is WARNING or worse (where a refusal's
    /// reason is: "PreArm: …", "Arming denied: …"), not INFO chatter.
    Text { text: String, warning: bool },
    /// A STATUSTEXT that reports a geofence breach (PX4's, which streams no
    /// FENCE_STATUS), with the kind it names.
    BreachText {
        kind: crate::geofence::BreachKind,
        text: String,
    },
    /// BATTERY_STATUS or SYS_STATUS, in SI units.
    Power(energy::Report),
    /// PARAM_VALUE: a parameter by name, in the vehicle's units (integers decoded as the
    /// autopilot encodes them).
    Param { name: String, value: f64 },
    /// GPS_GLOBAL_ORIGIN: the EKF origin local targets are relative to (altitude AMSL).
    Origin(crate::geo::Geodetic),
    /// FENCE_STATUS: the fence breached or not, and the breaches so far (ArduPilot).
    Fence(fence::FenceReport),
}

/// The commands the flight sends, by kind (what a COMMAND_ACK answers).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// MAV_CMD_SET_MESSAGE_INTERVAL.
    MessageInterval,
    /// MAV_CMD_DO_SET_MODE.
    SetMode,
    /// MAV_CMD_COMPONENT_ARM_DISARM.
    Arm,
    /// MAV_CMD_NAV_TAKEOFF.
    Takeoff,
    /// MAV_CMD_MISSION_START.
    MissionStart,
    /// MAV_CMD_DO_CHANGE_SPEED.
    ChangeSpeed,
    /// MAV_CMD_REQUEST_MESSAGE (for the EKF origin).
    RequestMessage,
}

/// Where a position target is: on the Earth (PX4's GLOBAL_INT) or from the EKF origin
/// (ArduCopter's MAV_FRAME_LOCAL_NED, the one frame whose acceleration it reads).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Place {
    /// Latitude and longitude in degrees, altitude above mean sea level in metres
    /// (MAV_FRAME_GLOBAL_INT: PX4 turns frame 6's altitude above home into its local
    /// frame with the wrong sign of home's height over its EKF origin, docs/fly.md).
    Global {
        lat_deg: f64,
        lon_deg: f64,
        alt_amsl_m: f64,
    },
    /// North, east, down from the EKF origin, metres.
    Local { ned_m: [f64; 3] },
}

/// A position target with velocity and acceleration feed-forward (yaw and yaw rate
/// ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// The vehicle time the target is for, seconds (time_boot_ms of the message).
    pub time_s: f64,
    /// Where.
    pub place: Place,
    /// Velocity north and east, m/s.
    pub velocity_ne_mps: [f64; 2],
    /// Acceleration north and east, m/s².
    pub acceleration_ne_mps2: [f64; 2],
}

/// A message the flight asks the vehicle to stream (SET_MESSAGE_INTERVAL).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// GLOBAL_POSITION_INT: where the vehicle is.
    Positions,
    /// BATTERY_STATUS: the battery's voltage, current and consumption.
    Battery,
    /// SYS_STATUS: the battery's voltage and current, where BATTERY_STATUS is not sent.
    System,
    /// FENCE_STATUS: the fence's breaches (ArduPilot sends it while its fence is enabled).
    FenceStatus,
}

/// What the flight sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Stream `message` at `hz`.
    Stream { message: Stream, hz: f64 },
    /// Switch to `mode`.
    SetMode(Mode),
    /// Arm the motors.
    Arm,
    /// Take off to `alt_m` above home (ArduPilot, in GUIDED).
    Takeoff { alt_m: f64 },
    /// Start the stored mission from its first item (PX4).
    MissionStart,
    /// Fly at `mps` ground speed until the next waypoint's own speed item applies.
    ChangeSpeed { mps: f64 },
    /// A position target.
    Setpoint(Setpoint),
    /// Read a parameter by name (PARAM_REQUEST_READ). There is no command that sets one.
    ReadParam { name: &'static str },
    /// Ask for the EKF origin (MAV_CMD_REQUEST_MESSAGE for GPS_GLOBAL_ORIGIN).
    RequestOrigin,
}

impl Command {
    /// The kind a COMMAND_ACK names; `None` for setpoints and parameter reads, which are
    /// not acknowledged.
    pub fn kind(&self) -> Option<CommandKind> {
        Some(match self {
            Command::Stream { .. } => CommandKind::MessageInterval,
            Command::SetMode(_) => CommandKind::SetMode,
            Command::Arm => CommandKind::Arm,
            Command::Takeoff { .. } => CommandKind::Takeoff,
            Command::MissionStart => CommandKind::MissionStart,
            Command::ChangeSpeed { .. } => CommandKind::ChangeSpeed,
            Command::RequestOrigin => CommandKind::RequestMessage,
            Command::Setpoint(_) | Command::ReadParam { .. } => return None,
        })
    }
}
