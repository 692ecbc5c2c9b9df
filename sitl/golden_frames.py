#!/usr/bin/env python3
"""Writes the golden MAVLink frames of tests/link_frames.rs: the bytes pymavlink frames for
the messages the link sends and reads, in MAVLink 2 and MAVLink 1, one file per frame
(tests/data/mavlink/NAME.hex, the bytes as space-separated hex on one line).

    python3 -m pip install pymavlink   # the frames were made with pymavlink 2.4.50
    python3 sitl/golden_frames.py

pymavlink's common dialect has no opaque_id (MISSION_COUNT, MISSION_ACK) nor mission_id
(MISSION_CURRENT) yet, so those fields are 0 here; MAVLink 2 drops trailing zero bytes, so
the frames are the same as with the fields present and 0. The Rust test builds the same
messages itself and needs no Python.
"""

import hashlib
import inspect
import math
import os

from pymavlink.dialects.v10 import common as m1
from pymavlink.dialects.v20 import common as m

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "data", "mavlink")

GCS = (255, 190)
VEHICLE = (1, 1)
NAN = math.nan


def messages():
    """(name, sender, sequence, message, fields): the same list as tests/link_frames.rs."""
    waypoint = dict(
        target_system=1, target_component=1, seq=3, frame=m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        command=m.MAV_CMD_NAV_WAYPOINT, current=0, autocontinue=1, param1=0.0, param2=NAN,
        param3=0.0, param4=NAN, x=-353632610, y=1491652300, z=21.5,
        mission_type=m.MAV_MISSION_TYPE_MISSION)
    speed = dict(
        target_system=1, target_component=1, seq=2, frame=m.MAV_FRAME_MISSION,
        command=m.MAV_CMD_DO_CHANGE_SPEED, current=0, autocontinue=1, param1=1.0, param2=8.5,
        param3=-1.0, param4=0.0, x=0, y=0, z=0.0, mission_type=m.MAV_MISSION_TYPE_MISSION)
    to_gcs = dict(target_system=255, target_component=190)
    to_vehicle = dict(target_system=1, target_component=1)
    mission = dict(mission_type=m.MAV_MISSION_TYPE_MISSION)
    return [
        ("heartbeat_gcs", GCS, 0, "heartbeat", dict(
            type=m.MAV_TYPE_GCS, autopilot=m.MAV_AUTOPILOT_INVALID, base_mode=0, custom_mode=0,
            system_status=m.MAV_STATE_ACTIVE, mavlink_version=3)),
        ("heartbeat_ardupilot", VEHICLE, 17, "heartbeat", dict(
            type=m.MAV_TYPE_QUADROTOR, autopilot=m.MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode=m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | m.MAV_MODE_FLAG_STABILIZE_ENABLED,
            custom_mode=0, system_status=m.MAV_STATE_STANDBY, mavlink_version=3)),
        ("mission_count", GCS, 1, "mission_count", dict(to_vehicle, count=7, **mission)),
        ("mission_count_fence", GCS, 2, "mission_count", dict(
            to_vehicle, count=300, mission_type=m.MAV_MISSION_TYPE_FENCE)),
        ("mission_request_int", VEHICLE, 18, "mission_request_int", dict(to_gcs, seq=4, **mission)),
        ("mission_request", VEHICLE, 19, "mission_request", dict(to_gcs, seq=4, **mission)),
        ("mission_item_int_waypoint", GCS, 3, "mission_item_int", waypoint),
        ("mission_item_int_do_change_speed", GCS, 4, "mission_item_int", speed),
        ("mission_ack_accepted", VEHICLE, 20, "mission_ack", dict(
            to_gcs, type=m.MAV_MISSION_ACCEPTED, **mission)),
        ("mission_ack_invalid_param1", VEHICLE, 21, "mission_ack", dict(
            to_gcs, type=m.MAV_MISSION_INVALID_PARAM1, **mission)),
        ("mission_request_list", GCS, 5, "mission_request_list", dict(to_vehicle, **mission)),
        ("mission_clear_all", GCS, 6, "mission_clear_all", dict(
            to_vehicle, mission_type=m.MAV_MISSION_TYPE_ALL)),
        ("mission_current", VEHICLE, 22, "mission_current", dict(
            seq=2, total=10, mission_state=m.MISSION_STATE_NOT_STARTED, mission_mode=0)),
        ("mission_set_current", GCS, 7, "mission_set_current", dict(to_vehicle, seq=3)),
        ("command_long_set_mission_current", GCS, 8, "command_long", dict(
            to_vehicle, command=m.MAV_CMD_DO_SET_MISSION_CURRENT, confirmation=0, param1=3.0,
            param2=0.0, param3=0.0, param4=0.0, param5=0.0, param6=0.0, param7=0.0)),
        ("command_ack", VEHICLE, 23, "command_ack", dict(
            command=m.MAV_CMD_DO_SET_MISSION_CURRENT, result=m.MAV_RESULT_ACCEPTED, progress=0,
            result_param2=0, **to_gcs)),
        ("statustext", VEHICLE, 24, "statustext", dict(
            severity=m.MAV_SEVERITY_CRITICAL, text=b"Mission upload: operation timeout", id=0,
            chunk_seq=0)),
        # The flight's request for FENCE_STATUS (162) at 1 Hz, and one that answers it.
        ("command_long_set_message_interval_fence_status", GCS, 9, "command_long", dict(
            to_vehicle, command=m.MAV_CMD_SET_MESSAGE_INTERVAL, confirmation=0, param1=162.0,
            param2=1000000.0, param3=0.0, param4=0.0, param5=0.0, param6=0.0, param7=0.0)),
        ("fence_status", VEHICLE, 25, "fence_status", dict(
            breach_status=1, breach_count=2, breach_type=m.FENCE_BREACH_BOUNDARY,
            breach_time=123456, breach_mitigation=0)),
    ]


# The MAVLink 1 frames: what a MAVLink 1 autopilot and we exchange. They are made with
# pymavlink's MAVLink 1 dialect, which has no extension fields (MAVLink 1 sends none).
V1 = ["heartbeat_gcs", "heartbeat_ardupilot", "mission_count", "mission_request",
      "mission_item_int_waypoint", "mission_ack_accepted", "mission_request_list"]


# Signed MAVLink 2 frames (name of the unsigned frame, link id, timestamp): signed with
# SIGNING_KEY, the key of the passphrase "mavplan" (SHA-256 of its bytes, as MAVProxy makes
# it). The Rust test signs the same messages at the same link id and timestamp.
SIGNING_KEY = hashlib.sha256(b"mavplan").digest()
SIGNED = [("mission_request_list", 0, 0x3a_5f12_3456),
          ("mission_item_int_waypoint", 7, 123456789)]


def frame(dialect, sender, sequence, encode, fields, signing=None):
    mav = dialect.MAVLink(None, srcSystem=sender[0], srcComponent=sender[1])
    mav.seq = sequence
    if signing is not None:
        mav.signing.secret_key = SIGNING_KEY
        mav.signing.link_id, mav.signing.timestamp = signing
        mav.signing.sign_outgoing = True
    method = getattr(mav, encode + "_encode")
    known = inspect.signature(method).parameters
    return method(**{k: v for k, v in fields.items() if k in known}).pack(mav)


def main():
    os.makedirs(OUT, exist_ok=True)
    signed = {name: (link_id, timestamp) for name, link_id, timestamp in SIGNED}
    for name, sender, sequence, encode, fields in messages():
        versions = [("v2", m, None)] + ([("v1", m1, None)] if name in V1 else [])
        if name in signed:
            versions.append(("v2_signed", m, signed[name]))
        for prefix, dialect, signing in versions:
            data = frame(dialect, sender, sequence, encode, fields, signing)
            path = os.path.join(OUT, f"{prefix}_{name}.hex")
            with open(path, "w") as f:
                f.write(" ".join(f"{b:02x}" for b in data) + "\n")


if __name__ == "__main__":
    main()
