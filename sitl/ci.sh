#!/usr/bin/env bash
# What .ci/run calls for the link: installs pymavlink and MAVSDK, builds mavplan, and runs the
# interop scripts against the mock and the pymavlink peer on 127.0.0.1, bounded in time.
# Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check pymavlink mavsdk
# .ci/run passes the binary cargo test built; run alone, this builds a debug one.
if [ $# -ge 1 ]; then
  export MAVPLAN="$1"
else
  cargo build --locked --quiet --bin mavplan
  export MAVPLAN=target/debug/mavplan
fi
timeout 600 sitl/interop.sh
