#!/usr/bin/env bash
# The server load benchmark (docs/server.md): a `baton serve`-equivalent server with a real
# SQLite store, 80 simulated robots driving the paper's 30×30 grid over HTTP at 1000× real time,
# and 16 clients posting requests at up to 120/s while the live set stays near 240. Loopback only,
# bounded: 10 s warm-up + 30 s measured, at most 20 000 requests. Extra arguments are passed on
# (e.g. --sync normal, --no-transfers, --rate 60, --seconds 10).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p baton-cli
exec "${CARGO_TARGET_DIR:-target}/release/baton" fleet-sim --load "$@"
