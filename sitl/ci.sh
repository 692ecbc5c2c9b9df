#!/usr/bin/env bash
# What .ci/run calls for the link: installs pymavlink, builds mavplan (or uses the binary
# given as $1, as .ci/run passes its release build), and runs the interop scripts against
# the mock and the pymavlink peer on 127.0.0.1, bounded in time. Exits non-zero on any
# failure.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check pymavlink
if [ -n "${1:-}" ]; then
    MAVPLAN=$1
else
    cargo build --locked --quiet --bin mavplan
    MAVPLAN=target/debug/mavplan
fi
export MAVPLAN
timeout 600 sitl/interop.sh
