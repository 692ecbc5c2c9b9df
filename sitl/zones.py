#!/usr/bin/env python3
"""Independent readers of what mavplan writes and uploads: the fence and rally points.

    python3 sitl/zones.py (--port PORT | --url udpin:127.0.0.1:PORT) --plan FILE.plan

1. pymavlink downloads the fence (MAV_MISSION_TYPE_FENCE) and the rally points
   (MAV_MISSION_TYPE_RALLY) from the vehicle at 127.0.0.1:PORT (`mavplan mock`, after
   `mavplan upload FILE.plan`) with the classic request loop, and checks them against the
   .plan's geoFence and rallyPoints read here with json: every polygon vertex, each
   circle's centre and radius, the return point's position, the rally points (altitude
   within 1 m: ArduPilot keeps whole metres, truncated).
2. MAVSDK (pip `mavsdk`, its C library) imports the .plan with
   mission_raw.import_qgroundcontrol_mission and must produce the same fence and rally
   items.
Exits non-zero on any mismatch or after --timeout seconds.
"""
import argparse
import json
import os
import sys
import time

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--port", type=int, help="the vehicle at udpout:127.0.0.1:PORT")
parser.add_argument("--url", help="or any pymavlink connection, e.g. udpin:127.0.0.1:PORT (a SITL)")
parser.add_argument("--plan", required=True)
parser.add_argument("--timeout", type=float, default=30.0)
args = parser.parse_args()
os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink
deadline = time.monotonic() + args.timeout


def fail(why):
    print(f"zones.py: FAIL: {why}", file=sys.stderr)
    sys.exit(1)


def e7(deg):
    return int(round(deg * 1e7))


def expected_items(plan):
    """The fence and rally items the .plan means, as (command, param1, x, y) and
    (x, y, z), in QGroundControl's order (polygons, circles, return point)."""
    g, r = plan["geoFence"], plan["rallyPoints"]
    fence = []
    for p in g["polygons"]:
        cmd = 5001 if p.get("inclusion", True) else 5002
        fence += [(cmd, len(p["polygon"]), e7(v[0]), e7(v[1])) for v in p["polygon"]]
    for c in g["circles"]:
        cmd = 5003 if c["inclusion"] else 5004
        fence.append((cmd, c["circle"]["radius"], e7(c["circle"]["center"][0]), e7(c["circle"]["center"][1])))
    if "breachReturn" in g:
        fence.append((5000, 0.0, e7(g["breachReturn"][0]), e7(g["breachReturn"][1])))
    rally = [(e7(p[0]), e7(p[1]), p[2]) for p in r["points"]]
    return fence, rally


def same_fence(want, got, who):
    if len(want) != len(got):
        fail(f"{who}: {len(got)} fence items, expected {len(want)}")
    for i, (a, b) in enumerate(zip(want, got)):
        if a[0] != b[0] or a[2:] != b[2:] or abs(a[1] - b[1]) > 0.01:
            fail(f"{who}: fence item {i} is {b}, expected {a}")


def same_rally(want, got, who):
    if len(want) != len(got):
        fail(f"{who}: {len(got)} rally points, expected {len(want)}")
    for i, (a, b) in enumerate(zip(want, got)):
        if a[:2] != b[:2] or abs(a[2] - b[2]) >= 1.0:
            fail(f"{who}: rally point {i} is {b}, expected {a}")


plan = json.load(open(args.plan))
want_fence, want_rally = expected_items(plan)
if not want_fence or not want_rally:
    fail("the .plan needs a fence and rally points for this check")

url = args.url or f"udpout:127.0.0.1:{args.port}"
conn = mavutil.mavlink_connection(url, source_system=255, source_component=190, dialect="common")


def recv(types):
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=types, blocking=True, timeout=0.5)
        if msg is not None:
            return msg
        conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    fail(f"no {types} before the timeout")


conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
hb = recv(["HEARTBEAT"])
sysid, compid = hb.get_srcSystem(), hb.get_srcComponent()


def download(mission_type):
    conn.mav.mission_request_list_send(sysid, compid, mission_type)
    count = recv(["MISSION_COUNT"])
    while count.mission_type != mission_type:
        count = recv(["MISSION_COUNT"])
    items = []
    for seq in range(count.count):
        conn.mav.mission_request_int_send(sysid, compid, seq, mission_type)
        while True:
            item = recv(["MISSION_ITEM_INT"])
            if item.seq == seq and item.mission_type == mission_type:
                break
        items.append(item)
    conn.mav.mission_ack_send(sysid, compid, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    return items


fence = download(mavlink.MAV_MISSION_TYPE_FENCE)
same_fence(want_fence, [(i.command, i.param1, i.x, i.y) for i in fence], "pymavlink download")
rally = download(mavlink.MAV_MISSION_TYPE_RALLY)
if any(i.command != 5100 for i in rally):
    fail(f"rally commands {[i.command for i in rally]}, expected 5100")
same_rally(want_rally, [(i.x, i.y, i.z) for i in rally], "pymavlink download")
print(f"pymavlink downloads the {len(fence)} fence items and {len(rally)} rally points as the .plan means")
conn.close()

try:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionRaw
except ImportError as e:
    fail(f"MAVSDK is not installed (pip install mavsdk): {e}")
sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
scheme, _, rest = url.partition(":")
sdk.add_any_connection(f"{scheme}://{rest}")
system = sdk.first_autopilot(10.0)
if system is None:
    fail("MAVSDK found no autopilot at the mock")
data = MissionRaw(system).import_qgroundcontrol_mission(args.plan)
same_fence(want_fence[: len(want_fence) - ("breachReturn" in plan["geoFence"])],
           [(i.command, i.param1, i.x, i.y) for i in data.geofence_items], "MAVSDK import")
same_rally(want_rally, [(i.x, i.y, i.z) for i in data.rally_items], "MAVSDK import")
print(f"MAVSDK {sdk.version()} imports {len(data.mission_items)} mission items, "
      f"{len(data.geofence_items)} fence items (it reads no breachReturn) and "
      f"{len(data.rally_items)} rally points as the .plan means")
