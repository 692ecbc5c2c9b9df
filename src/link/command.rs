//! The flight's commands and telemetry in MAVLink's spelling: [`crate::fly::Command`] as
//! COMMAND_LONG or SET_POSITION_TARGET_GLOBAL_INT, and the messages the flight reads as
//! [`crate::fly::Telemetry`], with each autopilot's mode numbers and the battery's units
//! (mV, cA, mAh, hJ) turned into SI.
//!
//! Owns the flight's modes on the wire (through the one table of [`crate::wire::mode`]), every
//! field of the messages the flight sends, and
//! [`command_long`], the COMMAND_LONG any ground station here sends. Must not: decide when
//! anything is sent (that is [`crate::fly::flight`]) or touch sockets.

use mavlink::dialects::common::{
    MavCmd, MavMessage, MavModeFlag, MavResult, PositionTargetTypemask, BATTERY_STATUS_DATA,
    COMMAND_LONG_DATA, SET_POSITION_TARGET_GLOBAL_INT_DATA,
};

use crate::fly::energy::Report;
use crate::fly::{AckResult, Command, CommandKind, Fix, Mode, Stream, Telemetry};
use crate::geo::{deg_to_e7, e7_to_deg};
use crate::mission::{Autopilot, FRAME_RELATIVE_ALT_INT};
use crate::wire::mode::Mode as WireMode;
use crate::wire::protocol::Peer;

/// The message id SET_MESSAGE_INTERVAL names for a stream.
fn message_id(stream: Stream) -> f32 {
    match stream {
        Stream::Positions => 33.0,
        Stream::Battery => 147.0,
        Stream::System => 1.0,
    }
}

/// A BATTERY_STATUS or SYS_STATUS voltage or current field's "unknown".
const UNKNOWN_MV: u16 = u16::MAX;
const UNKNOWN_CA: i16 = -1;
const UNKNOWN_COUNT: i32 = -1;

/// The autopilot's own mode for a mode the flight asks for or reads; `None` for a number
/// the flight passes through as it is.
fn wire_mode(mode: Mode) -> Option<WireMode> {
    match mode {
        Mode::Auto => Some(WireMode::Auto),
        Mode::Guided => Some(WireMode::Guided),
        Mode::Loiter => Some(WireMode::Loiter),
        Mode::Offboard => Some(WireMode::Offboard),
        Mode::Other(_) => None,
    }
}

/// HEARTBEAT's custom_mode for `mode` on `autopilot` (ArduCopter's numbers for any
/// autopilot but PX4); `None` for a mode the autopilot lacks.
pub fn custom_mode(autopilot: Option<Autopilot>, mode: Mode) -> Option<u32> {
    let autopilot = autopilot.unwrap_or(Autopilot::ArduPilot);
    match (wire_mode(mode), mode) {
        (Some(wire), _) => wire.custom_mode(autopilot),
        (None, Mode::Other(n)) if autopilot != Autopilot::Px4 => Some(n),
        (None, _) => None,
    }
}

/// The mode HEARTBEAT's `custom_mode` names on `autopilot`.
pub fn mode_of(autopilot: Option<Autopilot>, custom_mode: u32) -> Mode {
    let autopilot = autopilot.unwrap_or(Autopilot::ArduPilot);
    match WireMode::from_custom_mode(autopilot, custom_mode) {
        Some(WireMode::Auto) => Mode::Auto,
        Some(WireMode::Guided) => Mode::Guided,
        Some(WireMode::Loiter) => Mode::Loiter,
        Some(WireMode::Offboard) => Mode::Offboard,
        _ => Mode::Other(custom_mode),
    }
}

/// A COMMAND_LONG of `command` with params 1–7 for `to`, as a ground station sends it.
pub fn command_long(to: Peer, command: MavCmd, params: [f32; 7]) -> MavMessage {
    let [param1, param2, param3, param4, param5, param6, param7] = params;
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1,
        param2,
        param3,
        param4,
        param5,
        param6,
        param7,
        command,
        target_system: to.system,
        target_component: to.component,
        confirmation: 0,
    })
}

/// `command` as the message that carries it to `target`; `None` for a mode `autopilot`
/// lacks.
pub fn message(
    command: &Command,
    autopilot: Option<Autopilot>,
    target: Peer,
) -> Option<MavMessage> {
    let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
    Some(match *command {
        Command::Stream { message, hz } => command_long(
            target,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [
                message_id(message),
                (1e6 / hz) as f32,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        ),
        Command::SetMode(mode) => {
            let (main, sub) = match autopilot {
                Some(Autopilot::Px4) => {
                    let (main, sub) = wire_mode(mode)?.px4_main_sub()?;
                    (u32::from(main), u32::from(sub))
                }
                _ => (custom_mode(autopilot, mode)?, 0),
            };
            command_long(
                target,
                MavCmd::MAV_CMD_DO_SET_MODE,
                [custom, main as f32, sub as f32, 0.0, 0.0, 0.0, 0.0],
            )
        }
        Command::Arm => command_long(
            target,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        Command::Takeoff { alt_m } => command_long(
            target,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt_m as f32],
        ),
        Command::MissionStart => command_long(target, MavCmd::MAV_CMD_MISSION_START, [0.0; 7]),
        // Ground speed (1), throttle unchanged (−1), absolute (0).
        Command::ChangeSpeed { mps } => command_long(
            target,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1.0, mps as f32, -1.0, 0.0, 0.0, 0.0, 0.0],
        ),
        Command::Setpoint(s) => {
            // Position and velocity; acceleration, yaw and yaw rate ignored (0x1C0 | 0xC00).
            let type_mask = PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AX_IGNORE
                | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AY_IGNORE
                | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_AZ_IGNORE
                | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_IGNORE
                | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
                time_boot_ms: (s.time_s * 1000.0).round().max(0.0) as u32,
                lat_int: deg_to_e7(s.lat_deg),
                lon_int: deg_to_e7(s.lon_deg),
                alt: s.alt_rel_m as f32,
                vx: s.velocity_ne_mps[0] as f32,
                vy: s.velocity_ne_mps[1] as f32,
                vz: 0.0,
                afx: 0.0,
                afy: 0.0,
                afz: 0.0,
                yaw: 0.0,
                yaw_rate: 0.0,
                type_mask,
                target_system: target.system,
                target_component: target.component,
                coordinate_frame: FRAME_RELATIVE_ALT_INT,
            })
        }
    })
}

/// The kind of our command a COMMAND_ACK answers.
fn kind_of(command: MavCmd) -> Option<CommandKind> {
    Some(match command {
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL => CommandKind::MessageInterval,
        MavCmd::MAV_CMD_DO_SET_MODE => CommandKind::SetMode,
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => CommandKind::Arm,
        MavCmd::MAV_CMD_NAV_TAKEOFF => CommandKind::Takeoff,
        MavCmd::MAV_CMD_MISSION_START => CommandKind::MissionStart,
        MavCmd::MAV_CMD_DO_CHANGE_SPEED => CommandKind::ChangeSpeed,
        _ => return None,
    })
}

/// What `msg` (from the vehicle) tells the flight, if anything.
pub fn telemetry(msg: &MavMessage, autopilot: Option<Autopilot>) -> Option<Telemetry> {
    Some(match msg {
        MavMessage::HEARTBEAT(hb) => Telemetry::Heartbeat {
            armed: hb
                .base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            mode: mode_of(autopilot, hb.custom_mode),
        },
        MavMessage::GLOBAL_POSITION_INT(p) => Telemetry::Position(Fix {
            time_s: f64::from(p.time_boot_ms) / 1000.0,
            lat_deg: e7_to_deg(p.lat),
            lon_deg: e7_to_deg(p.lon),
            alt_rel_m: f64::from(p.relative_alt) / 1000.0,
        }),
        MavMessage::MISSION_CURRENT(c) => Telemetry::MissionCurrent(c.seq),
        MavMessage::COMMAND_ACK(ack) => Telemetry::Ack {
            command: kind_of(ack.command)?,
            result: match ack.result {
                MavResult::MAV_RESULT_ACCEPTED | MavResult::MAV_RESULT_IN_PROGRESS => {
                    AckResult::Accepted
                }
                MavResult::MAV_RESULT_TEMPORARILY_REJECTED => AckResult::Refused,
                other => AckResult::Failed(other as u8),
            },
        },
        MavMessage::STATUSTEXT(t) => {
            Telemetry::Text(t.text.to_str().unwrap_or("<not UTF-8>").to_string())
        }
        MavMessage::BATTERY_STATUS(b) => Telemetry::Power(battery_report(b)),
        MavMessage::SYS_STATUS(s) => Telemetry::Power(Report::System {
            voltage_v: (s.voltage_battery != UNKNOWN_MV)
                .then(|| f64::from(s.voltage_battery) / 1e3),
            current_a: current_a(s.current_battery),
        }),
        _ => return None,
    })
}

/// A current in cA (−1: unknown), as amperes.
fn current_a(ca: i16) -> Option<f64> {
    (ca != UNKNOWN_CA).then(|| f64::from(ca) / 100.0)
}

/// BATTERY_STATUS in SI units: the pack voltage is the sum of the cells given (MAVLink puts
/// the whole pack in cell 0 when cells are not measured, and splits a pack above 65.534 V
/// over cells 0 and 1; `voltages_ext` holds cells 11–14); hJ, mAh and cA scaled.
fn battery_report(b: &BATTERY_STATUS_DATA) -> Report {
    let cells = b.voltages.iter().chain(&b.voltages_ext);
    let known: Vec<u16> = cells
        .copied()
        .filter(|&mv| mv != UNKNOWN_MV && mv != 0)
        .collect();
    let voltage_v =
        (!known.is_empty()).then(|| known.iter().map(|&mv| f64::from(mv)).sum::<f64>() / 1e3);
    let count = |n: i32| (n != UNKNOWN_COUNT).then_some(f64::from(n));
    Report::Battery {
        voltage_v,
        current_a: current_a(b.current_battery),
        consumed_mah: count(b.current_consumed),
        consumed_j: count(b.energy_consumed).map(|hj| hj * 100.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_round_trip_through_each_autopilots_numbers() {
        for autopilot in [Some(Autopilot::ArduPilot), Some(Autopilot::Px4), None] {
            for mode in [Mode::Auto, Mode::Guided, Mode::Loiter, Mode::Offboard] {
                if let Some(n) = custom_mode(autopilot, mode) {
                    assert_eq!(mode_of(autopilot, n), mode, "{autopilot:?} {mode}");
                }
            }
        }
        assert_eq!(
            custom_mode(Some(Autopilot::Px4), Mode::Auto),
            Some(0x0404_0000)
        );
        assert_eq!(mode_of(Some(Autopilot::ArduPilot), 0), Mode::Other(0));
        let target = Peer {
            system: 1,
            component: 1,
        };
        let Some(MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s)) = message(
            &Command::Setpoint(crate::fly::Setpoint {
                time_s: 12.3456,
                lat_deg: 51.8,
                lon_deg: -0.37,
                alt_rel_m: 20.0,
                velocity_ne_mps: [1.0, 2.0],
            }),
            Some(Autopilot::ArduPilot),
            target,
        ) else {
            panic!("a setpoint is SET_POSITION_TARGET_GLOBAL_INT");
        };
        assert_eq!(s.type_mask.bits(), 0x1C0 | 0xC00);
        assert_eq!((s.time_boot_ms, s.vx, s.vy), (12_346, 1.0, 2.0));
        assert!(message(
            &Command::SetMode(Mode::Guided),
            Some(Autopilot::Px4),
            target
        )
        .is_none());
    }

    #[test]
    fn battery_units_are_read_as_si() {
        let mut b = BATTERY_STATUS_DATA {
            current_consumed: 567,
            energy_consumed: 890,
            current_battery: 1234,
            ..BATTERY_STATUS_DATA::default()
        };
        b.voltages = [u16::MAX; 10];
        b.voltages[0] = 16_800;
        let whole = MavMessage::BATTERY_STATUS(b.clone());
        assert_eq!(
            telemetry(&whole, None),
            Some(Telemetry::Power(Report::Battery {
                voltage_v: Some(16.8),
                current_a: Some(12.34),
                consumed_mah: Some(567.0),
                consumed_j: Some(89_000.0),
            }))
        );
        // PX4: four cells, no energy, the current unknown.
        b.voltages[..4].fill(4_150);
        b.energy_consumed = -1;
        b.current_battery = -1;
        let Some(Telemetry::Power(Report::Battery {
            voltage_v,
            current_a,
            consumed_j,
            ..
        })) = telemetry(&MavMessage::BATTERY_STATUS(b), None)
        else {
            panic!("BATTERY_STATUS is a power report");
        };
        assert!((voltage_v.unwrap() - 16.6).abs() < 1e-9, "{voltage_v:?}");
        assert_eq!((current_a, consumed_j), (None, None));
        let sys = |mv: u16, ca: i16| {
            telemetry(
                &MavMessage::SYS_STATUS(mavlink::dialects::common::SYS_STATUS_DATA {
                    voltage_battery: mv,
                    current_battery: ca,
                    ..Default::default()
                }),
                None,
            )
        };
        assert_eq!(
            sys(15_000, 1_000),
            Some(Telemetry::Power(Report::System {
                voltage_v: Some(15.0),
                current_a: Some(10.0),
            }))
        );
        assert_eq!(
            sys(u16::MAX, -1),
            Some(Telemetry::Power(Report::System {
                voltage_v: None,
                current_a: None,
            }))
        );
    }

    #[test]
    fn the_battery_streams_name_their_messages() {
        let target = Peer {
            system: 1,
            component: 1,
        };
        for (message, id) in [
            (Stream::Positions, 33.0),
            (Stream::Battery, 147.0),
            (Stream::System, 1.0),
        ] {
            let Some(MavMessage::COMMAND_LONG(c)) =
                super::message(&Command::Stream { message, hz: 2.0 }, None, target)
            else {
                panic!("a stream request is a COMMAND_LONG");
            };
            assert_eq!(c.command, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL);
            assert_eq!((c.param1, c.param2), (id, 500_000.0));
        }
    }
}
