#!/usr/bin/env bash
# Upload and verify missions on an ArduPilot SITL that you run yourself, on loopback.
#   ARDUPILOT_URL=udpin:127.0.0.1:14550 sitl/ardupilot.sh [MISSION_FILE...]
# ARDUPILOT_URL is required (e.g. udpin:127.0.0.1:14550 for SITL's --out 127.0.0.1:14550,
# or tcpout:127.0.0.1:5760 for its first serial port). Without files it plans the paper's
# and the field scenario's missions (missions/paper.toml, missions/field.toml, with
# `mavplan plan --mission`) and uploads their mission.json and mission.waypoints. Each is
# uploaded, downloaded back and compared by meaning; nothing is armed or flown.
set -euo pipefail
cd "$(dirname "$0")/.."
: "${ARDUPILOT_URL:?set ARDUPILOT_URL to the SITL connection string, e.g. udpin:127.0.0.1:14550}"
case "$ARDUPILOT_URL" in
    *127.0.0.1*|*localhost*|*"[::1]"*) ;;
    *) echo "ARDUPILOT_URL=$ARDUPILOT_URL is not on loopback; refusing" >&2; exit 2 ;;
esac
if [ -z "${MAVPLAN:-}" ]; then
    cargo build --quiet --release --bin mavplan
    MAVPLAN=target/release/mavplan
fi
if [ "$#" -gt 0 ]; then
    files=("$@")
else
    out=$(mktemp -d)
    trap 'rm -rf "$out"' EXIT
    files=()
    for scenario in paper field; do
        timeout 600 "$MAVPLAN" plan "missions/$scenario.toml" --out "$out/$scenario" --mission
        files+=("$out/$scenario/mission.json" "$out/$scenario/mission.waypoints")
    done
fi
status=0
for file in "${files[@]}"; do
    if [ ! -f "$file" ]; then
        echo "missing mission file $file" >&2
        status=1
        continue
    fi
    echo "== $file"
    if ! timeout 120 "$MAVPLAN" upload "$file" --url "$ARDUPILOT_URL"; then
        status=1
    fi
done
exit "$status"
