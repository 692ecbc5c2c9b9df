//! The frame codec against golden frames made by pymavlink (`sitl/golden_frames.py`, the
//! bytes in `tests/data/mavlink/*.hex`): our encoder writes exactly those bytes, and our
//! decoder reads them back as the same sender, sequence and message. MAVLink 2 and
//! MAVLink 1, for the messages the link sends and reads, and signed MAVLink 2 frames at a
//! fixed link id and timestamp (our signature is pymavlink's, and we accept its frames). Needs no Python: regenerate the
//! files with `python3 sitl/golden_frames.py` only when the list changes.
#![allow(deprecated)] // MISSION_REQUEST and MISSION_SET_CURRENT are what autopilots use

use std::path::PathBuf;

use mavlink::dialects::common::{
    FenceBreach, MavAutopilot, MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType,
    MavModeFlag, MavResult, MavSeverity, MavState, MavType, MissionState, COMMAND_ACK_DATA,
    COMMAND_LONG_DATA, FENCE_STATUS_DATA, HEARTBEAT_DATA, MISSION_ACK_DATA, MISSION_CLEAR_ALL_DATA,
    MISSION_COUNT_DATA, MISSION_CURRENT_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_DATA,
    MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA, MISSION_SET_CURRENT_DATA, STATUSTEXT_DATA,
};
use mavlink::{MavHeader, MavlinkVersion};
use mavplan::fly::{Command, Stream};
use mavplan::link::{command, transport};
use mavplan::mission::Autopilot;
use mavplan::wire::frame::{self, Decoded};
use mavplan::wire::protocol::Peer;
use mavplan::wire::signing::{SecretKey, Signer, Verifier};

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;
const GCS: Peer = Peer::GROUND_STATION;
const VEHICLE: Peer = Peer {
    system: 1,
    component: 1,
};

/// The frames a MAVLink 1 link carries too (the rest are MAVLink 2 only here).
const IN_V1: [&str; 7] = [
    "heartbeat_gcs",
    "heartbeat_ardupilot",
    "mission_count",
    "mission_request",
    "mission_item_int_waypoint",
    "mission_ack_accepted",
    "mission_request_list",
];

/// Frames also written signed (name, link id, timestamp), as `sitl/golden_frames.py` signs
/// them with the key of the passphrase "mavplan".
const SIGNED: [(&str, u8, u64); 2] = [
    ("mission_request_list", 0, 0x3a_5f12_3456),
    ("mission_item_int_waypoint", 7, 123_456_789),
];

fn signing_key() -> SecretKey {
    SecretKey::from_passphrase("mavplan")
}

fn item(seq: u16, frame: MavFrame, command: MavCmd, params: [f32; 4]) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        x: 0,
        y: 0,
        z: 0.0,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: 0,
        autocontinue: 1,
        mission_type: MISSION,
    }
}

/// (name, sender, sequence, message): the same list as `sitl/golden_frames.py`.
fn messages() -> Vec<(&'static str, Peer, u8, MavMessage)> {
    let waypoint = MISSION_ITEM_INT_DATA {
        x: -353_632_610,
        y: 1_491_652_300,
        z: 21.5,
        ..item(
            3,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            [0.0, f32::NAN, 0.0, f32::NAN],
        )
    };
    let speed = item(
        2,
        MavFrame::MAV_FRAME_MISSION,
        MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        [1.0, 8.5, -1.0, 0.0],
    );
    let to_gcs = (GCS.system, GCS.component);
    vec![
        // Our own HEARTBEAT, as the transport sends it.
        ("heartbeat_gcs", GCS, 0, transport::gcs_heartbeat()),
        (
            "heartbeat_ardupilot",
            VEHICLE,
            17,
            MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
                base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                    | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED,
                system_status: MavState::MAV_STATE_STANDBY,
                mavlink_version: 3,
            }),
        ),
        (
            "mission_count",
            GCS,
            1,
            MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count: 7,
                target_system: 1,
                target_component: 1,
                mission_type: MISSION,
                opaque_id: 0,
            }),
        ),
        (
            "mission_count_fence",
            GCS,
            2,
            MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                count: 300,
                target_system: 1,
                target_component: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
                opaque_id: 0,
            }),
        ),
        (
            "mission_request_int",
            VEHICLE,
            18,
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq: 4,
                target_system: to_gcs.0,
                target_component: to_gcs.1,
                mission_type: MISSION,
            }),
        ),
        (
            "mission_request",
            VEHICLE,
            19,
            MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq: 4,
                target_system: to_gcs.0,
                target_component: to_gcs.1,
                mission_type: MISSION,
            }),
        ),
        (
            "mission_item_int_waypoint",
            GCS,
            3,
            MavMessage::MISSION_ITEM_INT(waypoint),
        ),
        (
            "mission_item_int_do_change_speed",
            GCS,
            4,
            MavMessage::MISSION_ITEM_INT(speed),
        ),
        (
            "mission_ack_accepted",
            VEHICLE,
            20,
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: to_gcs.0,
                target_component: to_gcs.1,
                mavtype: MavMissionResult::MAV_MISSION_ACCEPTED,
                mission_type: MISSION,
                opaque_id: 0,
            }),
        ),
        (
            "mission_ack_invalid_param1",
            VEHICLE,
            21,
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: to_gcs.0,
                target_component: to_gcs.1,
                mavtype: MavMissionResult::MAV_MISSION_INVALID_PARAM1,
                mission_type: MISSION,
                opaque_id: 0,
            }),
        ),
        (
            "mission_request_list",
            GCS,
            5,
            MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type: MISSION,
            }),
        ),
        (
            "mission_clear_all",
            GCS,
            6,
            MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
                target_system: 1,
                target_component: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_ALL,
            }),
        ),
        (
            "mission_current",
            VEHICLE,
            22,
            MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
                seq: 2,
                total: 10,
                mission_state: MissionState::MISSION_STATE_NOT_STARTED,
                ..MISSION_CURRENT_DATA::DEFAULT
            }),
        ),
        (
            "mission_set_current",
            GCS,
            7,
            MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA {
                seq: 3,
                target_system: 1,
                target_component: 1,
            }),
        ),
        (
            "command_long_set_mission_current",
            GCS,
            8,
            MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: 3.0,
                command: MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
                target_system: 1,
                target_component: 1,
                confirmation: 0,
                ..COMMAND_LONG_DATA::DEFAULT
            }),
        ),
        (
            "command_ack",
            VEHICLE,
            23,
            MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                command: MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT,
                result: MavResult::MAV_RESULT_ACCEPTED,
                progress: 0,
                result_param2: 0,
                target_system: to_gcs.0,
                target_component: to_gcs.1,
            }),
        ),
        (
            "statustext",
            VEHICLE,
            24,
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: MavSeverity::MAV_SEVERITY_CRITICAL,
                text: "Mission upload: operation timeout".into(),
                id: 0,
                chunk_seq: 0,
            }),
        ),
        (
            "command_long_set_message_interval_fence_status",
            GCS,
            9,
            // The flight's own request, as the link spells it.
            command::message(
                &Command::Stream {
                    message: Stream::FenceStatus,
                    hz: 1.0,
                },
                Some(Autopilot::ArduPilot),
                VEHICLE,
            )
            .expect("ArduPilot takes SET_MESSAGE_INTERVAL"),
        ),
        (
            "fence_status",
            VEHICLE,
            25,
            MavMessage::FENCE_STATUS(FENCE_STATUS_DATA {
                breach_status: 1,
                breach_count: 2,
                breach_type: FenceBreach::FENCE_BREACH_BOUNDARY,
                breach_time: 123_456,
                ..FENCE_STATUS_DATA::DEFAULT
            }),
        ),
    ]
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn golden(file: &str) -> Vec<u8> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/mavlink")
        .join(file);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (made by sitl/golden_frames.py)", path.display()));
    text.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).unwrap_or_else(|e| panic!("{file}: {b:?}: {e}")))
        .collect()
}

/// Equal as messages, with NaN parameters equal to NaN.
fn same(a: &MavMessage, b: &MavMessage) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[test]
fn our_frames_are_pymavlink_frames_byte_for_byte_and_read_back() {
    let mut checked = 0;
    for (name, sender, sequence, msg) in messages() {
        let mut versions = vec![("v2", MavlinkVersion::V2, None)];
        if IN_V1.contains(&name) {
            versions.push(("v1", MavlinkVersion::V1, None));
        }
        if let Some(&(_, link_id, timestamp)) = SIGNED.iter().find(|s| s.0 == name) {
            versions.push(("v2_signed", MavlinkVersion::V2, Some((link_id, timestamp))));
        }
        for (prefix, version, signing) in versions {
            let file = format!("{prefix}_{name}.hex");
            let expected = golden(&file);
            let header = MavHeader {
                system_id: u32::from(sender.system),
                component_id: sender.component,
                sequence,
            };
            let mut got = Vec::new();
            match signing {
                None => frame::encode(version, header, &msg, &mut got).unwrap(),
                Some((link_id, timestamp)) => {
                    let mut signer = Signer::new(signing_key(), link_id, 0..u64::MAX);
                    let raw = signer.sign(header, &msg, timestamp).unwrap();
                    got.extend_from_slice(raw.raw_bytes());
                    assert_eq!(
                        Verifier::new(signing_key()).check(&expected),
                        Ok(()),
                        "{file}"
                    );
                }
            }
            assert_eq!(
                hex(&got),
                hex(&expected),
                "{file}: encoded (left: got, right: expected)"
            );
            let Decoded::Frame(frame, used) = frame::decode_one(&expected, 0) else {
                panic!("{file}: pymavlink's bytes do not decode");
            };
            assert_eq!(used, expected.len(), "{file}");
            assert_eq!(
                (frame.from, frame.version, frame.sequence),
                (sender, version, sequence),
                "{file}"
            );
            // MAVLink 1 carries no extension fields: they read back as their defaults,
            // which the messages above use.
            assert!(same(&frame.msg, &msg), "{file}: {:?} vs {msg:?}", frame.msg);
            checked += 1;
        }
    }
    let files =
        std::fs::read_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/mavlink"))
            .unwrap()
            .count();
    assert_eq!(checked, files, "every golden frame is checked");
}
