//! The simulated vehicle's commands (COMMAND_LONG and COMMAND_INT alike), each answered
//! with a COMMAND_ACK, and SET_MODE, which has none (position targets and the EKF origin
//! are `targets.rs`'s).
//!
//! Owns which commands and mode changes are allowed when, and what they start: arming
//! (refused until the GPS fix), modes, GUIDED and PX4 take-off, starting the mission,
//! RTL and LAND, DO_CHANGE_SPEED, message intervals, the messages sent on request.
//! Anything else is
//! MAV_RESULT_UNSUPPORTED, and the commands the configuration denies are DENIED. MAV_CMD_DO_SET_MISSION_CURRENT is the server's (it owns the
//! mission). Must not: move the vehicle itself (the tasks it sets do).

use mavlink::dialects::common::{
    MavCmd, MavResult, MavSeverity, MissionState, COMMAND_INT_DATA, COMMAND_LONG_DATA,
};
use mavlink::MessageData;

use super::{targets, Mode, SimVehicle, Task, OFFBOARD_LOSS_S, PX4_TAKEOFF_ALT_M};
use crate::mission::Autopilot;
use crate::mock::server::command_ack;
use crate::wire::protocol::Peer;

/// ARM_DISARM's param2 that forces disarming in flight.
const FORCE_DISARM: f32 = 21196.0;

/// A command as COMMAND_LONG or COMMAND_INT carries it: params 1–4, and 5–7 (x, y, z;
/// COMMAND_INT's degE7 latitude and longitude as they are).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Command {
    command: MavCmd,
    params: [f32; 4],
    x: f64,
    y: f64,
    z: f32,
}

impl Command {
    pub(super) fn long(c: &COMMAND_LONG_DATA) -> Self {
        Self {
            command: c.command,
            params: [c.param1, c.param2, c.param3, c.param4],
            x: f64::from(c.param5),
            y: f64::from(c.param6),
            z: c.param7,
        }
    }

    pub(super) fn int(c: &COMMAND_INT_DATA) -> Self {
        Self {
            command: c.command,
            params: [c.param1, c.param2, c.param3, c.param4],
            x: f64::from(c.x),
            y: f64::from(c.y),
            z: c.z,
        }
    }
}

impl SimVehicle {
    /// Runs one command from `from` and answers it.
    pub(super) fn command(&mut self, from: Peer, cmd: Command) {
        let [p1, p2, p3, _] = cmd.params;
        let result = match cmd.command {
            // The server's: it owns the mission.
            MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT => return,
            c if self.config.denied.contains(&c) => MavResult::MAV_RESULT_DENIED,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => self.arm_disarm(p1, p2),
            MavCmd::MAV_CMD_DO_SET_MODE => {
                match Mode::commanded(self.config.autopilot, p2, p3)
                    .and_then(|n| Mode::from_custom_mode(self.config.autopilot, n))
                {
                    Some(mode) => self.set_mode(mode),
                    None => MavResult::MAV_RESULT_DENIED,
                }
            }
            MavCmd::MAV_CMD_NAV_TAKEOFF => self.takeoff(cmd.z),
            MavCmd::MAV_CMD_MISSION_START => self.mission_start(p1),
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => self.set_mode(Mode::Rtl),
            MavCmd::MAV_CMD_NAV_LAND => self.set_mode(Mode::Land),
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => self.change_speed(p1, p2),
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => self.message_interval(p1, p2),
            MavCmd::MAV_CMD_REQUEST_MESSAGE if is_position_message(p1) => {
                self.send_position_now();
                MavResult::MAV_RESULT_ACCEPTED
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE if targets::is_origin_message(p1) => {
                self.request_origin(from)
            }
            MavCmd::MAV_CMD_REQUEST_MESSAGE => MavResult::MAV_RESULT_DENIED,
            MavCmd::MAV_CMD_DO_FENCE_ENABLE => self.fence_enable(p1),
            _ => MavResult::MAV_RESULT_UNSUPPORTED,
        };
        tracing::debug!(command = ?cmd.command, ?result, "command");
        self.send(Some(from), command_ack(from, cmd.command, result));
    }

    /// A refusal for now ("try again"): no GPS fix yet, or the pre-arm checks still fail.
    fn no_fix(&mut self, what: &str) -> MavResult {
        let why = if self.has_fix() {
            "Need Position Estimate"
        } else {
            "waiting for GPS 3D fix"
        };
        let text = match self.config.autopilot {
            Autopilot::ArduPilot => format!("PreArm: {what}: {why}"),
            Autopilot::Px4 => format!("{what} denied: no valid position estimate"),
        };
        self.text(MavSeverity::MAV_SEVERITY_CRITICAL, &text);
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    }

    fn arm_disarm(&mut self, p1: f32, p2: f32) -> MavResult {
        if p1 == 0.0 {
            if self.on_ground() || p2 == FORCE_DISARM {
                self.armed = false;
                self.task = Task::Ground;
                self.kin.p[2] = 0.0;
                self.kin.v = [0.0; 3];
                return MavResult::MAV_RESULT_ACCEPTED;
            }
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Disarm refused: flying");
            return MavResult::MAV_RESULT_FAILED;
        }
        if p1 != 1.0 {
            return MavResult::MAV_RESULT_DENIED;
        }
        if self.armed {
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        if !self.ready() {
            return self.no_fix("Arming");
        }
        // ArduCopter does not arm in AUTO, RTL or LAND (ARMING options aside).
        let armable = match self.config.autopilot {
            Autopilot::ArduPilot => !matches!(self.mode, Mode::Auto | Mode::Rtl | Mode::Land),
            Autopilot::Px4 => !matches!(self.mode, Mode::Rtl | Mode::Land),
        };
        if !armable {
            self.text(MavSeverity::MAV_SEVERITY_CRITICAL, "Arm: Mode not armable");
            return MavResult::MAV_RESULT_FAILED;
        }
        self.armed = true;
        // PX4 takes off as soon as it is armed in AUTO.MISSION.
        if self.mode == Mode::Auto && self.config.autopilot == Autopilot::Px4 {
            self.start_auto();
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Switches to `mode` if the autopilot allows it now, and starts what the mode does.
    pub(super) fn set_mode(&mut self, mode: Mode) -> MavResult {
        let autopilot = self.config.autopilot;
        if mode.custom_mode(autopilot).is_none() || self.config.denied_modes.contains(&mode) {
            return MavResult::MAV_RESULT_DENIED;
        }
        let refused = match autopilot {
            Autopilot::ArduPilot => MavResult::MAV_RESULT_FAILED,
            Autopilot::Px4 => MavResult::MAV_RESULT_TEMPORARILY_REJECTED,
        };
        let needs_position = !matches!(mode, Mode::Stabilize | Mode::Land);
        if needs_position && !self.ready() {
            self.no_fix("Mode change");
            return refused;
        }
        let t = self.t_s();
        // ArduPilot's seq 0 is home, not a mission item.
        let first = usize::from(autopilot == Autopilot::ArduPilot);
        let has_mission = self.mission.iter().skip(first).any(|i| !i.is_do_command());
        match mode {
            Mode::Auto if !has_mission => {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Mode change failed: no mission",
                );
                return refused;
            }
            Mode::Offboard if self.target.is_none_or(|s| t - s.at_s > OFFBOARD_LOSS_S) => {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Switching to Offboard rejected: no offboard signal",
                );
                return refused;
            }
            _ => {}
        }
        if self.mode == Mode::Auto
            && mode != Mode::Auto
            && self.mission_state == MissionState::MISSION_STATE_ACTIVE
        {
            self.mission_state = MissionState::MISSION_STATE_PAUSED;
        }
        self.mode = mode;
        let flying = !self.on_ground();
        self.task = match mode {
            _ if !self.armed => Task::Ground,
            // ArduCopter waits on the ground in AUTO for MISSION_START; PX4 takes off.
            Mode::Auto if flying || autopilot == Autopilot::Px4 => {
                self.start_auto();
                return MavResult::MAV_RESULT_ACCEPTED;
            }
            Mode::Takeoff if !flying => Task::Climb {
                alt_m: PX4_TAKEOFF_ALT_M,
                then: Mode::Loiter,
            },
            Mode::Offboard => Task::Follow,
            _ if !flying => Task::Ground,
            Mode::Rtl => Task::Rtl,
            Mode::Land => Task::Land,
            _ => Task::Hold {
                at: self.stopping_point(),
            },
        };
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Where the vehicle comes to rest braking now at the model's deceleration.
    fn stopping_point(&self) -> [f64; 3] {
        let speed = self.kin.ground_speed();
        let d = speed * speed / (2.0 * self.config.vehicle.brake_mps2);
        let mut p = self.kin.p;
        if speed > 1e-9 {
            p[0] += self.kin.v[0] / speed * d;
            p[1] += self.kin.v[1] / speed * d;
        }
        p
    }

    /// MAV_CMD_NAV_TAKEOFF: ArduCopter in GUIDED climbs to `z` above home; PX4 switches
    /// to AUTO.TAKEOFF and climbs to `z` AMSL (NaN: MIS_TAKEOFF_ALT).
    fn takeoff(&mut self, z: f32) -> MavResult {
        if !self.armed || !self.on_ground() {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Takeoff refused: not armed on the ground",
            );
            return MavResult::MAV_RESULT_FAILED;
        }
        let (alt_m, then) = match self.config.autopilot {
            Autopilot::ArduPilot if self.mode != Mode::Guided => {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Takeoff refused: not in GUIDED",
                );
                return MavResult::MAV_RESULT_FAILED;
            }
            Autopilot::ArduPilot => (f64::from(z), Mode::Guided),
            Autopilot::Px4 if z.is_nan() => (PX4_TAKEOFF_ALT_M, Mode::Loiter),
            Autopilot::Px4 => (f64::from(z) - f64::from(self.home.alt_amsl_m), Mode::Loiter),
        };
        if !(alt_m.is_finite() && alt_m > 0.0) {
            return MavResult::MAV_RESULT_DENIED;
        }
        if self.config.autopilot == Autopilot::Px4 {
            self.mode = Mode::Takeoff;
        }
        self.task = Task::Climb { alt_m, then };
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// MAV_CMD_MISSION_START: AUTO (from item `first` when given), flying the mission
    /// now, from the ground too.
    fn mission_start(&mut self, first: f32) -> MavResult {
        if first.is_finite() && first >= 1.0 && first < self.mission.len() as f32 {
            // Checked whole-ish and in range just above.
            self.current_seq = first as u16;
        }
        let result = self.set_mode(Mode::Auto);
        if result == MavResult::MAV_RESULT_ACCEPTED && self.armed && self.on_ground() {
            self.start_auto();
        }
        result
    }

    /// MAV_CMD_DO_CHANGE_SPEED with speed type `kind` (0 air, 1 ground: both the
    /// horizontal speed on a copter) and `speed_mps` (-1 no change, -2 the default).
    /// Taken in AUTO, GUIDED and RTL, as ArduCopter takes it.
    fn change_speed(&mut self, kind: f32, speed_mps: f32) -> MavResult {
        if !matches!(self.mode, Mode::Auto | Mode::Guided | Mode::Rtl) {
            return MavResult::MAV_RESULT_FAILED;
        }
        if kind != 0.0 && kind != 1.0 {
            return MavResult::MAV_RESULT_DENIED;
        }
        let speed = match speed_mps {
            -1.0 => return MavResult::MAV_RESULT_ACCEPTED,
            -2.0 => self.config.vehicle.default_speed_mps,
            s if s.is_finite() && s > 0.0 => f64::from(s).min(self.config.vehicle.max_speed_mps),
            _ => return MavResult::MAV_RESULT_DENIED,
        };
        self.speed_mps = speed;
        if let Task::Auto(flight) = &mut self.task {
            flight.command_speed(speed, self.config.speed_scale);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// MAV_CMD_SET_MESSAGE_INTERVAL for GLOBAL_POSITION_INT, BATTERY_STATUS, SYS_STATUS or
    /// (ArduPilot) FENCE_STATUS: `interval_us` µs of simulated time (0 the default, -1
    /// off). Other messages are not streamed: DENIED.
    fn message_interval(&mut self, id: f32, interval_us: f32) -> MavResult {
        let fence = self.config.autopilot == crate::mission::Autopilot::ArduPilot
            && id == mavlink::dialects::common::FENCE_STATUS_DATA::ID as f32;
        let power = [
            mavlink::dialects::common::BATTERY_STATUS_DATA::ID,
            mavlink::dialects::common::SYS_STATUS_DATA::ID,
        ]
        .iter()
        .position(|&m| m as f32 == id);
        if !is_position_message(id) && power.is_none() && !fence {
            return MavResult::MAV_RESULT_DENIED;
        }
        let interval = match interval_us {
            -1.0 => None,
            0.0 => self
                .config
                .position_interval
                .map(|d| crate::mock::sim_vehicle::ticks_of(d).max(1)),
            us if us.is_finite() && us > 0.0 => Some(
                crate::mock::sim_vehicle::ticks_of(std::time::Duration::from_secs_f64(
                    f64::from(us) / 1e6,
                ))
                .max(1),
            ),
            _ => return MavResult::MAV_RESULT_DENIED,
        };
        match power {
            Some(stream) => self.power_streams[stream] = (interval, self.ticks),
            None if fence => self.fence.stream = (interval, self.ticks),
            None => {
                self.position_interval = interval;
                self.next_position = self.ticks;
            }
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn send_position_now(&mut self) {
        let next = self.next_position;
        self.send_position();
        self.next_position = next;
    }
}

/// True when `id` (a command's float param) is GLOBAL_POSITION_INT's message id.
fn is_position_message(id: f32) -> bool {
    id == mavlink::dialects::common::GLOBAL_POSITION_INT_DATA::ID as f32
}
