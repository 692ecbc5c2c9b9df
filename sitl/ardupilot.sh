#!/usr/bin/env bash
# Upload and verify missions on an ArduPilot SITL that you run yourself, on loopback.
#   ARDUPILOT_URL=udpin:127.0.0.1:14550 sitl/ardupilot.sh [MISSION_FILE...]
# ARDUPILOT_URL is required (e.g. udpin:127.0.0.1:14550 for SITL's --out 127.0.0.1:14550,
# or tcpout:127.0.0.1:5760 for its first serial port). Without files it uploads the
# paper's and the field scenario's missions (MISSIONS, default the two example outputs in
# missions/). Each is uploaded, downloaded back and compared by meaning; nothing is flown.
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
    read -r -a files <<< "${MISSIONS:-missions/paper.mission.json missions/field.mission.json}"
fi
status=0
for file in "${files[@]}"; do
    if [ ! -f "$file" ]; then
        echo "missing mission file $file (make it with the converter, or pass files)" >&2
        status=1
        continue
    fi
    echo "== $file"
    if ! timeout 120 "$MAVPLAN" upload "$file" --url "$ARDUPILOT_URL"; then
        status=1
    fi
done
exit "$status"
