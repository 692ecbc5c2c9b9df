//! The flight's commands and telemetry in MAVLink's spelling: [`crate::fly::Command`] as
//! COMMAND_LONG, SET_POSITION_TARGET_GLOBAL_INT, SET_POSITION_TARGET_LOCAL_NED or
//! PARAM_REQUEST_READ (never PARAM_SET), and the messages the flight reads as
//! [`crate::fly::Telemetry`], with each autopilot's mode numbers and the battery's units
//! (mV, cA, mAh, hJ) turned into SI, and PARAM_VALUE decoded as each autopilot encodes
//! integers (PX4 byte-wise).
//!
//! Owns the flight's modes on the wire (through the one table of [`crate::wire::mode`]), every
//! field of the messages the flight sends, and
//! [`command_long`], the COMMAND_LONG any ground station here sends. Must not: decide when
//! anything is sent (that is [`crate::fly::flight`]) or touch sockets.

use mavlink::dialects::common::{
    FenceBreach, MavCmd, MavMessage, MavModeFlag, MavParamType, MavResult, MavSeverity,
    BATTERY_STATUS_DATA, COMMAND_LONG_DATA, FENCE_STATUS_DATA, GPS_GLOBAL_ORIGIN_DATA,
    PARAM_REQUEST_READ_DATA, PARAM_VALUE_DATA,
};
use mavlink::MessageData;

use crate::fly::energy::Report;
use crate::fly::fence::FenceReport;
use crate::fly::{AckResult, Command, CommandKind, Fix, Mode, Stream, Telemetry};
use crate::geo::{e7_to_deg, Geodetic};
use crate::geofence::BreachKind;
use crate::mission::Autopilot;
use crate::wire::mode::Mode as WireMode;
use crate::wire::protocol::Peer;
use crate::wire::zones::px4_breach;

/// The message id SET_MESSAGE_INTERVAL names for a stream.
fn message_id(stream: Stream) -> f32 {
    match stream {
        Stream::Positions => 33.0,
        Stream::Battery => 147.0,
        Stream::System => 1.0,
        Stream::FenceStatus => FENCE_STATUS_DATA::ID as f32,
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
        Command::Setpoint(s) => super::setpoint::message(&s, target),
        Command::RequestOrigin => command_long(
            target,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [
                GPS_GLOBAL_ORIGIN_DATA::ID as f32,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        ),
        // By name: param_index −1.
        Command::ReadParam { name } => MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: target.system,
            target_component: target.component,
            param_id: name.into(),
        }),
    })
}

/// PARAM_VALUE's value in the vehicle's units. PX4 sends integer parameters byte-wise
/// (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE: the integer's bytes in the float's
/// place); ArduPilot (and any other autopilot here) casts them to float.
pub fn param_value(p: &PARAM_VALUE_DATA, autopilot: Option<Autopilot>) -> f64 {
    let bits = p.param_value.to_bits();
    if autopilot != Some(Autopilot::Px4) {
        return f64::from(p.param_value);
    }
    // The integer's own bytes, low bytes first: truncation is the decoding.
    match p.param_type {
        MavParamType::MAV_PARAM_TYPE_INT32 => f64::from(bits as i32),
        MavParamType::MAV_PARAM_TYPE_UINT32 => f64::from(bits),
        MavParamType::MAV_PARAM_TYPE_INT16 => f64::from(bits as u16 as i16),
        MavParamType::MAV_PARAM_TYPE_UINT16 => f64::from(bits as u16),
        MavParamType::MAV_PARAM_TYPE_INT8 => f64::from(bits as u8 as i8),
        MavParamType::MAV_PARAM_TYPE_UINT8 => f64::from(bits as u8),
        _ => f64::from(p.param_value),
    }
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
        MavCmd::MAV_CMD_REQUEST_MESSAGE => CommandKind::RequestMessage,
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
        MavMessage::GLOBAL_POSITION_INT(p) if p.lat == 0 && p.lon == 0 => Telemetry::NoPosition,
        MavMessage::GLOBAL_POSITION_INT(p) => Telemetry::Position(Fix {
            time_s: f64::from(p.time_boot_ms) / 1000.0,
            lat_deg: e7_to_deg(p.lat),
            lon_deg: e7_to_deg(p.lon),
            alt_rel_m: f64::from(p.relative_alt) / 1000.0,
            alt_amsl_m: f64::from(p.alt) / 1000.0,
        }),
        MavMessage::GPS_GLOBAL_ORIGIN(o) => Telemetry::Origin(Geodetic {
            lat_deg: e7_to_deg(o.latitude),
            lon_deg: e7_to_deg(o.longitude),
            alt_m: f64::from(o.altitude) / 1000.0,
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
            let text = t.text.to_str().unwrap_or("<not UTF-8>").to_string();
            match px4_breach(&text).filter(|_| autopilot == Some(Autopilot::Px4)) {
                Some(kind) => Telemetry::BreachText { kind, text },
                None => Telemetry::Text {
                    text,
                    warning: t.severity as u8 <= MavSeverity::MAV_SEVERITY_WARNING as u8,
                },
            }
        }
        MavMessage::BATTERY_STATUS(b) => Telemetry::Power(battery_report(b)),
        MavMessage::PARAM_VALUE(p) => Telemetry::Param {
            name: p.param_id.to_str().ok()?.to_string(),
            value: param_value(p, autopilot),
        },
        MavMessage::FENCE_STATUS(f) => Telemetry::Fence(FenceReport {
            breached: f.breach_status != 0,
            count: f.breach_count,
            kind: match f.breach_type {
                FenceBreach::FENCE_BREACH_NONE => None,
                FenceBreach::FENCE_BREACH_MINALT => Some(BreachKind::MinAltitude),
                FenceBreach::FENCE_BREACH_MAXALT => Some(BreachKind::MaxAltitude),
                FenceBreach::FENCE_BREACH_BOUNDARY => Some(BreachKind::Boundary),
            },
            time_s: f64::from(f.breach_time) / 1000.0,
        }),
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
/// over cells 0 and 1; `voltages_ext` holds cells 11–14); hJ, mAh and cA scaled; the mAh
/// count only where the current is measured.
fn battery_report(b: &BATTERY_STATUS_DATA) -> Report {
    let cells = b.voltages.iter().chain(&b.voltages_ext);
    let known: Vec<u16> = cells
        .copied()
        .filter(|&mv| mv != UNKNOWN_MV && mv != 0)
        .collect();
    let voltage_v =
        (!known.is_empty()).then(|| known.iter().map(|&mv| f64::from(mv)).sum::<f64>() / 1e3);
    let count = |n: i32| (n != UNKNOWN_COUNT).then_some(f64::from(n));
    let current_a = current_a(b.current_battery);
    Report::Battery {
        voltage_v,
        current_a,
        // A charge count without a measured current is no measurement: PX4 SIH sends
        // `current_consumed` = 0 with `current_battery` = −1 for its whole flight.
        consumed_mah: count(b.current_consumed).filter(|_| current_a.is_some()),
        consumed_j: count(b.energy_consumed).map(|hj| hj * 100.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refusal's reason is the vehicle's last warning, never INFO chatter that came
    /// after it (ArduCopter SITL: "arming: refused (EKF3 IMU1 origin set)").
    #[test]
    fn statustext_is_a_warning_at_warning_severity_or_worse() {
        let text = |severity, said: &str| {
            telemetry(
                &MavMessage::STATUSTEXT(mavlink::dialects::common::STATUSTEXT_DATA {
                    severity,
                    text: said.into(),
                    ..Default::default()
                }),
                Some(Autopilot::ArduPilot),
            )
        };
        assert_eq!(
            text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "PreArm: Need Position Estimate"
            ),
            Some(Telemetry::Text {
                text: "PreArm: Need Position Estimate".into(),
                warning: true
            })
        );
        for (severity, warning) in [
            (MavSeverity::MAV_SEVERITY_WARNING, true),
            (MavSeverity::MAV_SEVERITY_NOTICE, false),
            (MavSeverity::MAV_SEVERITY_INFO, false),
        ] {
            assert!(
                matches!(text(severity, "EKF3 IMU1 origin set"),
                    Some(Telemetry::Text { warning: w, .. }) if w == warning),
                "{severity:?}"
            );
        }
    }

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
        assert!(message(
            &Command::SetMode(Mode::Guided),
            Some(Autopilot::Px4),
            target
        )
        .is_none());
    }

    /// PX4's INT32 parameters byte-wise against golden values: GF_ACTION = 1 arrives as
    /// the float whose bits are 0x00000001 (1.4e-45), −2 as 0xFFFFFFFE (a NaN), 1234567 as
    /// 0x0012D687; ArduPilot's ANGLE_MAX (INT16) = 3000 arrives as 3000.0.
    #[test]
    fn px4_integer_parameters_are_decoded_byte_wise() {
        let value = |bits: u32, param_type, autopilot| {
            let msg = MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                param_value: f32::from_bits(bits),
                param_count: 1,
                param_index: 0,
                param_id: "GF_ACTION".into(),
                param_type,
            });
            match telemetry(&msg, autopilot) {
                Some(Telemetry::Param { name, value }) if name == "GF_ACTION" => value,
                other => panic!("{other:?}"),
            }
        };
        let int32 = MavParamType::MAV_PARAM_TYPE_INT32;
        let px4 = Some(Autopilot::Px4);
        assert_eq!(value(0x0000_0001, int32, px4), 1.0);
        assert_eq!(value(0xFFFF_FFFE, int32, px4), -2.0);
        assert_eq!(value(0x0012_D687, int32, px4), 1_234_567.0);
        // PX4's floats are floats: MPC_ACC_HOR = 3.0.
        let real = MavParamType::MAV_PARAM_TYPE_REAL32;
        assert_eq!(value(3.0f32.to_bits(), real, px4), 3.0);
        let ardupilot = Some(Autopilot::ArduPilot);
        let int16 = MavParamType::MAV_PARAM_TYPE_INT16;
        assert_eq!(value(3000.0f32.to_bits(), int16, ardupilot), 3000.0);
        // Read the ArduPilot way, PX4's 1 would be a vanishing float.
        assert!(value(0x0000_0001, int32, ardupilot) < 1e-40);
        // The read asks by name, index −1.
        let target = Peer {
            system: 1,
            component: 1,
        };
        let Some(MavMessage::PARAM_REQUEST_READ(r)) = message(
            &Command::ReadParam {
                name: "WPNAV_ACCEL",
            },
            ardupilot,
            target,
        ) else {
            panic!("a read is PARAM_REQUEST_READ");
        };
        assert_eq!(
            (r.param_index, r.param_id.to_str()),
            (-1, Ok("WPNAV_ACCEL"))
        );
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
        // PX4: four cells, no energy, the current unknown (as PX4 SIH sends it, with a
        // charge count of 0 that measures nothing).
        b.voltages[..4].fill(4_150);
        b.energy_consumed = -1;
        b.current_battery = -1;
        b.current_consumed = 0;
        let Some(Telemetry::Power(Report::Battery {
            voltage_v,
            current_a,
            consumed_mah,
            consumed_j,
        })) = telemetry(&MavMessage::BATTERY_STATUS(b), None)
        else {
            panic!("BATTERY_STATUS is a power report");
        };
        assert!((voltage_v.unwrap() - 16.6).abs() < 1e-9, "{voltage_v:?}");
        assert_eq!((current_a, consumed_mah, consumed_j), (None, None, None));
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

    /// MAV_CMD_SET_MESSAGE_INTERVAL (511) for FENCE_STATUS (162) at 1 Hz, field by field
    /// as MAVLink's common.xml defines it: param1 the message id, param2 the interval in
    /// µs, params 3–7 zero (param7 0: the requester's own link), addressed to the vehicle,
    /// confirmation 0; and the FENCE_STATUS that answers it read back.
    #[test]
    fn fence_status_is_asked_with_set_message_interval() {
        let target = Peer {
            system: 7,
            component: 1,
        };
        let ask = Command::Stream {
            message: Stream::FenceStatus,
            hz: 1.0,
        };
        let Some(MavMessage::COMMAND_LONG(c)) = message(&ask, Some(Autopilot::ArduPilot), target)
        else {
            panic!("a stream request is a COMMAND_LONG");
        };
        assert_eq!(c.command as u32, 511);
        assert_eq!(
            [c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7],
            [162.0, 1_000_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            (c.target_system, c.target_component, c.confirmation),
            (7, 1, 0)
        );
        let status = MavMessage::FENCE_STATUS(FENCE_STATUS_DATA {
            breach_time: 123_456,
            breach_count: 2,
            breach_status: 1,
            breach_type: FenceBreach::FENCE_BREACH_BOUNDARY,
            ..FENCE_STATUS_DATA::default()
        });
        assert_eq!(
            telemetry(&status, Some(Autopilot::ArduPilot)),
            Some(Telemetry::Fence(FenceReport {
                breached: true,
                count: 2,
                kind: Some(BreachKind::Boundary),
                time_s: 123.456,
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
