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

import math
import os

from pymavlink.dialects.v20 import common as m

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "data", "mavlink")

GCS = (255, 190)
VEHICLE = (1, 1)
NAN = math.nan


def frame(sender, sequence, msg, v1=False):
    mav = m.MAVLink(None, srcSystem=sender[0], srcComponent=sender[1])
    mav.seq = sequence
    return msg.pack(mav, force_mavlink1=v1)


def messages():
    """(name, sender, sequence, message): the same list as tests/link_frames.rs."""
    e = m.MAVLink(None)
    waypoint = e.mission_item_int_encode(
        1, 1, 3, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_WAYPOINT,
        0, 1, 0.0, NAN, 0.0, NAN, -353632610, 1491652300, 21.5, m.MAV_MISSION_TYPE_MISSION)
    speed = e.mission_item_int_encode(
        1, 1, 2, m.MAV_FRAME_MISSION, m.MAV_CMD_DO_CHANGE_SPEED,
        0, 1, 1.0, 8.5, -1.0, 0.0, 0, 0, 0.0, m.MAV_MISSION_TYPE_MISSION)
    return [
        ("heartbeat_gcs", GCS, 0, e.heartbeat_encode(
            m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE, 3)),
        ("heartbeat_ardupilot", VEHICLE, 17, e.heartbeat_encode(
            m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_ARDUPILOTMEGA,
            m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | m.MAV_MODE_FLAG_STABILIZE_ENABLED,
            0, m.MAV_STATE_STANDBY, 3)),
        ("mission_count", GCS, 1, e.mission_count_encode(1, 1, 7, m.MAV_MISSION_TYPE_MISSION)),
        ("mission_count_fence", GCS, 2, e.mission_count_encode(1, 1, 300, m.MAV_MISSION_TYPE_FENCE)),
        ("mission_request_int", VEHICLE, 18, e.mission_request_int_encode(
            255, 190, 4, m.MAV_MISSION_TYPE_MISSION)),
        ("mission_request", VEHICLE, 19, e.mission_request_encode(
            255, 190, 4, m.MAV_MISSION_TYPE_MISSION)),
        ("mission_item_int_waypoint", GCS, 3, waypoint),
        ("mission_item_int_do_change_speed", GCS, 4, speed),
        ("mission_ack_accepted", VEHICLE, 20, e.mission_ack_encode(
            255, 190, m.MAV_MISSION_ACCEPTED, m.MAV_MISSION_TYPE_MISSION)),
        ("mission_ack_invalid_param1", VEHICLE, 21, e.mission_ack_encode(
            255, 190, m.MAV_MISSION_INVALID_PARAM1, m.MAV_MISSION_TYPE_MISSION)),
        ("mission_request_list", GCS, 5, e.mission_request_list_encode(
            1, 1, m.MAV_MISSION_TYPE_MISSION)),
        ("mission_clear_all", GCS, 6, e.mission_clear_all_encode(1, 1, m.MAV_MISSION_TYPE_ALL)),
        ("mission_current", VEHICLE, 22, e.mission_current_encode(
            2, 10, m.MISSION_STATE_NOT_STARTED, 0)),
        ("mission_set_current", GCS, 7, e.mission_set_current_encode(1, 1, 3)),
        ("command_long_set_mission_current", GCS, 8, e.command_long_encode(
            1, 1, m.MAV_CMD_DO_SET_MISSION_CURRENT, 0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
        ("command_ack", VEHICLE, 23, e.command_ack_encode(
            m.MAV_CMD_DO_SET_MISSION_CURRENT, m.MAV_RESULT_ACCEPTED, 0, 0, 255, 190)),
        ("statustext", VEHICLE, 24, e.statustext_encode(
            m.MAV_SEVERITY_CRITICAL, b"Mission upload: operation timeout", 0, 0)),
    ]


# The MAVLink 1 frames: what a MAVLink 1 autopilot and we exchange (no extensions).
V1 = ["heartbeat_gcs", "heartbeat_ardupilot", "mission_count", "mission_request",
      "mission_item_int_waypoint", "mission_ack_accepted", "mission_request_list"]


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, sender, sequence, msg in messages():
        versions = [("v2", False)] + ([("v1", True)] if name in V1 else [])
        for prefix, v1 in versions:
            data = frame(sender, sequence, msg, v1)
            path = os.path.join(OUT, f"{prefix}_{name}.hex")
            with open(path, "w") as f:
                f.write(" ".join(f"{b:02x}" for b in data) + "\n")


if __name__ == "__main__":
    main()
