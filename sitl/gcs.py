#!/usr/bin/env python3
"""A plain pymavlink ground station, run against `mavplan mock` to check the mock's
framing and message definitions with a third-party MAVLink stack.

    python3 sitl/gcs.py --port PORT [--items 30] [--mavlink1]

Waits for the mock's HEARTBEAT, uploads the items with the classic request loop (answering
MISSION_REQUEST and MISSION_REQUEST_INT with MISSION_ITEM_INT), expects MISSION_ACK
ACCEPTED, downloads them back and checks them the way ArduPilot spells them (seq 0 is the
vehicle's home). Exits non-zero on any mismatch or after --timeout seconds.
"""
import argparse
import os
import sys
import time

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--port", type=int, required=True)
parser.add_argument("--items", type=int, default=30)
parser.add_argument("--mavlink1", action="store_true")
parser.add_argument("--timeout", type=float, default=60.0)
args = parser.parse_args()
if not args.mavlink1:
    os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink
deadline = time.monotonic() + args.timeout
conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{args.port}", source_system=255,
                                  source_component=190, dialect="common")


def fail(why):
    print(f"gcs.py: FAIL: {why}", file=sys.stderr)
    sys.exit(1)


def recv(types):
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=types, blocking=True, timeout=0.5)
        if msg is not None:
            return msg
        conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    fail(f"no {types} before the timeout")


conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
hb = recv(["HEARTBEAT"])
if hb.autopilot != mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA or hb.type != mavlink.MAV_TYPE_QUADROTOR:
    fail(f"heartbeat is not an ArduPilot copter: {hb}")
sysid, compid = hb.get_srcSystem(), hb.get_srcComponent()
if hb.get_msgbuf()[0] != (0xFE if args.mavlink1 else 0xFD):
    fail("heartbeat in the wrong MAVLink version")

items = [(seq, 6, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, -353632610 + seq * 1000, 1491652300, 20.0 + seq % 5)
         for seq in range(args.items)]
conn.mav.mission_count_send(sysid, compid, len(items), 0)
while True:
    msg = recv(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"])
    if msg.get_type() == "MISSION_ACK":
        if msg.type != mavlink.MAV_MISSION_ACCEPTED:
            fail(f"upload answered {msg.type}")
        break
    seq, frame, cmd, cur, auto, p1, p2, p3, p4, x, y, z = items[msg.seq]
    conn.mav.mission_item_int_send(sysid, compid, seq, frame, cmd, cur, auto, p1, p2, p3, p4, x, y, z, 0)

conn.mav.mission_request_list_send(sysid, compid, 0)
count = recv(["MISSION_COUNT"]).count
if count != len(items):
    fail(f"download count {count}, uploaded {len(items)}")
for seq in range(count):
    conn.mav.mission_request_int_send(sysid, compid, seq, 0)
    got = recv(["MISSION_ITEM_INT"])
    while got.seq != seq:
        got = recv(["MISSION_ITEM_INT"])
    if seq == 0:
        if got.frame != mavlink.MAV_FRAME_GLOBAL:
            fail(f"home row in frame {got.frame}, expected 0")
        continue
    want = items[seq]
    if (got.x, got.y, got.command) != (want[9], want[10], want[2]) or abs(got.z - want[11]) > 1e-3:
        fail(f"item {seq}: got {got}, sent {want}")
    if got.frame != mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT:
        fail(f"item {seq} in frame {got.frame}, ArduPilot returns 3")
conn.mav.mission_ack_send(sysid, compid, mavlink.MAV_MISSION_ACCEPTED, 0)
print(f"gcs.py: OK: {len(items)} items up and down, MAVLink {'1' if args.mavlink1 else '2'}")
