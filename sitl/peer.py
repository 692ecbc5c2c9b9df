#!/usr/bin/env python3
"""A small MAVLink autopilot peer on pymavlink, for interop tests of mavplan's uploader.

pymavlink is a third-party MAVLink stack, so framing, CRCs and message definitions are
checked by someone else's code. The peer is strict: it accepts an item only at the seq it
expects and ignores any other (as PX4 does), requests with MISSION_REQUEST_INT, re-requests
every 0.5 s (`--rerequest`), and answers downloads (each request on its own, as ArduPilot
does), MISSION_CLEAR_ALL and MAV_CMD_DO_SET_MISSION_CURRENT. It heartbeats as a generic
autopilot (sysid 1), so mavplan compares items exactly as sent; `--ardupilot` heartbeats as
ArduPilot instead (mavplan then pipelines its downloads and compares by meaning).

    python3 sitl/peer.py --port 0 [--loss 0.1 --loss-out 0.1 --seed 1] [--dump FILE]
        [--mavlink1] [--ardupilot --rerequest 1.0] [--signing-passphrase TEXT]

With --signing-passphrase it requires MAVLink 2 signing with the key SHA-256(TEXT)
(MAVProxy's convention), signs everything it sends and ignores anything else, as a
vehicle with a signing key does.

Prints "peer listening on 127.0.0.1:PORT" first. Loopback only.
"""
import argparse
import hashlib
import json
import math
import os
import random
import sys
import time

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--port", type=int, default=14560)
parser.add_argument("--loss", type=float, default=0.0, help="fraction of incoming messages dropped")
parser.add_argument("--loss-out", type=float, default=0.0, help="fraction of outgoing messages dropped")
parser.add_argument("--rerequest", type=float, default=0.5, help="seconds before re-requesting a missing item")
parser.add_argument("--ardupilot", action="store_true", help="heartbeat as ArduPilot")
parser.add_argument("--seed", type=int, default=1)
parser.add_argument("--dump", help="write the stored mission (mission.json schema) after each change")
parser.add_argument("--mavlink1", action="store_true")
parser.add_argument("--signing-passphrase", help="require signing with the key SHA-256(TEXT)")
parser.add_argument("--lifetime", type=float, default=300.0, help="exit after this many seconds")
args = parser.parse_args()
for name, value in (("--loss", args.loss), ("--loss-out", args.loss_out)):
    if not 0.0 <= value <= 1.0:
        sys.exit(f"{name} {value}: expected a fraction between 0 and 1")
if not args.mavlink1:
    os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402  (after MAVLINK20 is set)

mavlink = mavutil.mavlink
conn = mavutil.mavlink_connection(
    f"udpin:127.0.0.1:{args.port}", source_system=1, source_component=1, dialect="common"
)
if args.signing_passphrase is not None:
    # No allow_unsigned_callback: unsigned frames and bad signatures are refused.
    conn.setup_signing(hashlib.sha256(args.signing_passphrase.encode()).digest(), sign_outgoing=True)
print(f"peer listening on 127.0.0.1:{conn.port.getsockname()[1]}", flush=True)
rng = random.Random(args.seed)
_write = conn.write


def lossy_write(buf):
    """Sends `buf` unless the outgoing loss drops it."""
    if rng.random() >= args.loss_out:
        _write(buf)


conn.write = lossy_write
autopilot = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA if args.ardupilot else mavlink.MAV_AUTOPILOT_GENERIC

stored = []  # list of dicts with MISSION_ITEM_INT fields
receiving = None
last_heartbeat = 0.0
current = 0
started = time.monotonic()


def dump():
    if not args.dump:
        return
    def nan_null(v):
        return None if math.isnan(v) else v
    items = [dict(i, **{f"param{k}": nan_null(i[f"param{k}"]) for k in range(1, 5)}) for i in stored]
    tmp = args.dump + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"kind": "mission", "schema_version": 1, "items": items}, f, indent=2)
    os.replace(tmp, args.dump)


def request(seq, sysid, compid, mission_type):
    conn.mav.mission_request_int_send(sysid, compid, seq, mission_type)


while time.monotonic() - started < args.lifetime:
    now = time.monotonic()
    heard = getattr(conn, "clients", None) or getattr(conn, "last_address", None)
    if now - last_heartbeat >= 1.0 and heard:
        conn.mav.heartbeat_send(mavlink.MAV_TYPE_QUADROTOR, autopilot, 0, 0,
                                mavlink.MAV_STATE_STANDBY)
        conn.mav.mission_current_send(current)
        last_heartbeat = now
    if receiving and now - receiving["asked"] > args.rerequest:
        request(receiving["expected"], *receiving["from"], receiving["type"])
        receiving["asked"] = now
    msg = conn.recv_match(blocking=True, timeout=0.05)
    if msg is None or msg.get_type() == "BAD_DATA":
        continue
    if rng.random() < args.loss:
        continue
    t = msg.get_type()
    src = (msg.get_srcSystem(), msg.get_srcComponent())
    target = getattr(msg, "target_system", 1)
    if target not in (0, 1):
        continue
    mission_type = getattr(msg, "mission_type", 0)
    if t == "MISSION_COUNT":
        if msg.count == 0:
            stored, receiving = [], None
            conn.mav.mission_ack_send(*src, mavlink.MAV_MISSION_ACCEPTED, mission_type)
            dump()
            continue
        receiving = {"count": msg.count, "expected": 0, "items": [], "from": src,
                     "type": mission_type, "asked": now}
        request(0, *src, mission_type)
    elif t == "MISSION_ITEM_INT":
        if receiving and msg.seq == receiving["expected"]:
            receiving["items"].append({
                "seq": msg.seq, "frame": msg.frame, "command": msg.command,
                "current": msg.current, "autocontinue": msg.autocontinue,
                "param1": msg.param1, "param2": msg.param2, "param3": msg.param3,
                "param4": msg.param4, "x": msg.x, "y": msg.y, "z": msg.z,
                "mission_type": mission_type,
            })
            receiving["expected"] += 1
            if receiving["expected"] == receiving["count"]:
                stored = receiving["items"]
                receiving = None
                conn.mav.mission_ack_send(*src, mavlink.MAV_MISSION_ACCEPTED, mission_type)
                dump()
            else:
                request(receiving["expected"], *src, mission_type)
                receiving["asked"] = now
        elif not receiving and stored and msg.seq == len(stored) - 1:
            conn.mav.mission_ack_send(*src, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    elif t == "MISSION_REQUEST_LIST":
        conn.mav.mission_count_send(*src, len(stored), mission_type)
    elif t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        if msg.seq < len(stored):
            i = stored[msg.seq]
            conn.mav.mission_item_int_send(*src, i["seq"], i["frame"], i["command"], i["current"],
                                           i["autocontinue"], i["param1"], i["param2"],
                                           i["param3"], i["param4"], i["x"], i["y"], i["z"],
                                           mission_type)
        else:
            conn.mav.mission_ack_send(*src, mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
    elif t == "MISSION_CLEAR_ALL":
        stored, receiving = [], None
        conn.mav.mission_ack_send(*src, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        dump()
    elif t == "COMMAND_LONG" and msg.command == mavlink.MAV_CMD_DO_SET_MISSION_CURRENT:
        ok = 0 <= msg.param1 < len(stored)
        if ok:
            current = int(msg.param1)
        conn.mav.command_ack_send(msg.command, mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED)
        conn.mav.mission_current_send(current)
