#!/usr/bin/env bash
# Start the mock autopilot (ArduCopter behaviour; add --px4, --loss 0.1, ... as needed).
#   sitl/mock.sh                          # listens on udpin:127.0.0.1:14550
#   MOCK_LISTEN=udpin:127.0.0.1:0 sitl/mock.sh --loss 0.1 --seed 7
# It prints "mock autopilot listening on udpin:HOST:PORT" first, then runs until Ctrl-C.
# MAVPLAN names the binary to run (default: build and use target/release/mavplan).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${MAVPLAN:-}" ]; then
    cargo build --quiet --release --bin mavplan
    MAVPLAN=target/release/mavplan
fi
exec "$MAVPLAN" mock --listen "${MOCK_LISTEN:-udpin:127.0.0.1:14550}" "$@"
