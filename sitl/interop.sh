#!/usr/bin/env bash
# Interop on 127.0.0.1 only, each step bounded in time:
#  1. mavplan against `mavplan mock` (via sitl/mock.sh), with 10% loss;
#  2. mavplan against the pymavlink autopilot peer (sitl/peer.py), clean and with loss;
#  3. a pymavlink ground station (sitl/gcs.py) against the mock, MAVLink 2 and 1;
#  4. mavplan signing against a pymavlink peer that requires it: a signed upload and
#     download pass, an unsigned one and one with another key fail;
#  5. the fence and rally points: mavplan uploads the field-zones .plan (with rally points
#     and a return point added) to the mock as ArduPilot and as PX4; pymavlink downloads
#     them back and MAVSDK imports the .plan (sitl/zones.py).
# Needs python3 with pymavlink. MAVPLAN names the binary (default: target/debug/mavplan).
set -euo pipefail
cd "$(dirname "$0")/.."
MAVPLAN=${MAVPLAN:-target/debug/mavplan}
export MAVPLAN
work=$(mktemp -d)
pids=()
cleanup() {
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
    rm -rf "$work"
}
trap cleanup EXIT

# Starts "$@" in the background, waits for its "listening on HOST:PORT" line, sets PORT.
start() {
    local log="$work/$1.log"; shift
    "$@" > "$log" 2>&1 &
    pids+=("$!")
    for _ in $(seq 100); do
        if PORT=$(grep -o 'listening on [a-z:]*127.0.0.1:[0-9]*' "$log" | grep -o '[0-9]*$'); then
            return 0
        fi
        sleep 0.1
    done
    echo "did not start: $*" >&2; cat "$log" >&2; return 1
}

python3 - "$work/mission.json" <<'PY'
import json, sys
items = [{"seq": s, "frame": 6, "command": 16, "current": 0, "autocontinue": 1,
          "param1": 0, "param2": None, "param3": 0, "param4": None,
          "x": -353632610 + s * 1000, "y": 1491652300, "z": 20 + s % 5, "mission_type": 0}
         for s in range(60)]
json.dump({"kind": "mission", "schema_version": 1, "items": items}, open(sys.argv[1], "w"))
PY

echo "== 1. mavplan -> mock (10% loss)"
MOCK_LISTEN=udpin:127.0.0.1:0 start mock sitl/mock.sh --loss 0.1 --seed 3 --dump "$work/dump.json"
timeout 60 "$MAVPLAN" upload "$work/mission.json" --url "udpout:127.0.0.1:$PORT"
timeout 60 "$MAVPLAN" download --url "udpout:127.0.0.1:$PORT" -o "$work/back.json"
cmp "$work/back.json" "$work/dump.json"

echo "== 2. mavplan -> pymavlink peer"
start peer python3 sitl/peer.py --port 0 --dump "$work/peer.json"
timeout 60 "$MAVPLAN" upload "$work/mission.json" --url "udpout:127.0.0.1:$PORT"
timeout 30 "$MAVPLAN" set-current 5 --url "udpout:127.0.0.1:$PORT"
timeout 30 "$MAVPLAN" download --url "udpout:127.0.0.1:$PORT" -o "$work/peer-back.json"
python3 - "$work/mission.json" "$work/peer.json" "$work/peer-back.json" <<'PY'
import json, sys
sent, held, back = (json.load(open(p))["items"] for p in sys.argv[1:])
assert len(sent) == len(held) == len(back), (len(sent), len(held), len(back))
for a, b, c in zip(sent, held, back):
    for k in ("seq", "frame", "command", "x", "y", "z"):
        assert a[k] == b[k] == c[k], (k, a, b, c)
print(f"peer holds the {len(sent)} items as sent")
PY
timeout 30 "$MAVPLAN" clear --url "udpout:127.0.0.1:$PORT"
start lossy-peer python3 sitl/peer.py --port 0 --loss 0.1 --seed 5
timeout 90 "$MAVPLAN" upload "$work/mission.json" --url "udpout:127.0.0.1:$PORT"

echo "== 3. pymavlink gcs -> mock"
MOCK_LISTEN=udpin:127.0.0.1:0 start mock2 sitl/mock.sh
timeout 60 python3 sitl/gcs.py --port "$PORT" --items 40
MOCK_LISTEN=udpin:127.0.0.1:0 start mock1 sitl/mock.sh --mavlink1
timeout 60 python3 sitl/gcs.py --port "$PORT" --items 40 --mavlink1
echo "== 4. signed mavplan -> pymavlink peer that requires signing"
start signed-peer python3 sitl/peer.py --port 0 --signing-passphrase "interop secret" --dump "$work/signed.json"
export MAVPLAN_STATE_DIR="$work/state"
MAVPLAN_SIGNING_PASSPHRASE="interop secret" timeout 60 "$MAVPLAN" upload "$work/mission.json" \
    --url "udpout:127.0.0.1:$PORT"
MAVPLAN_SIGNING_PASSPHRASE="interop secret" timeout 60 "$MAVPLAN" download \
    --url "udpout:127.0.0.1:$PORT" -o "$work/signed-back.json"
test -s "$work/signed.json"
if timeout 60 "$MAVPLAN" clear --url "udpout:127.0.0.1:$PORT" --timeout-ms 300 --retries 1; then
    echo "an unsigned clear was answered by a peer that requires signing" >&2; exit 1
fi
set +e
timeout 60 "$MAVPLAN" clear --url "udpout:127.0.0.1:$PORT" --signing-passphrase "other" \
    --heartbeat-wait-ms 3000 2> "$work/wrong-key.err"
code=$?
set -e
grep -q "no signed reply with this key" "$work/wrong-key.err" && [ "$code" = 1 ] \
    || { echo "a wrong key gave exit $code:" >&2; cat "$work/wrong-key.err" >&2; exit 1; }
echo "== 5. fence and rally: mavplan -> mock, read by pymavlink and MAVSDK"
python3 - missions/field-zones/mission.plan "$work/zones.plan" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["rallyPoints"]["points"] = [[51.80893, -0.37296, 15.0], [51.80905, -0.3694, 22.6]]
p["geoFence"]["breachReturn"] = [51.80893, -0.37296, 20.0]
json.dump(p, open(sys.argv[2], "w"), indent=4)
PY
for persona in "" --px4; do
    MOCK_LISTEN=udpin:127.0.0.1:0 start "zones-mock$persona" sitl/mock.sh $persona
    timeout 30 "$MAVPLAN" upload "$work/zones.plan" --url "udpout:127.0.0.1:$PORT"
    timeout 60 python3 sitl/zones.py --port "$PORT" --plan "$work/zones.plan"
done
echo "interop: all passed"
