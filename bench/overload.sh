#!/usr/bin/env bash
# Overload on the office floor (docs/server.md, "Admission"): `baton serve` on
# examples/office-map.json and office-fleet.json at 10× real time, `baton fleet-sim` driving its
# four robots, and four clients posting random soft or hard requests back to back for SECONDS
# wall seconds — far more than four robots can carry. Prints the answers (accepted, refused as
# saturated, other rejections, no answer), whether the server still answers `/stats` at the end,
# the slowest op the engine logged, the robots' reports it refused, and items lost. A benchmark,
# not a test: the figures depend on the machine.
#
#   bench/overload.sh [SECONDS] [-- SERVE_ARGS...]     e.g. bench/overload.sh 150 -- --max-waiting none
#
# FAULTS (default none) is passed to fleet-sim --faults; PORT (default 9390) is the port used.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_RUN=${1:-150}
shift || true
[ "${1:-}" = "--" ] && shift
PORT=${PORT:-9390}
BATON=${BATON:-${CARGO_TARGET_DIR:-target}/release/baton}
[ -n "${BATON_SKIP_BUILD:-}" ] || cargo build --release -q -p baton-cli
W=$(mktemp -d)
pids=()
cleanup() { kill "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$W"; }
trap cleanup EXIT
"$BATON" serve --map examples/office-map.json --fleet examples/office-fleet.json \
  --data "$W/data" --addr "127.0.0.1:$PORT" --speedup 10 "$@" > "$W/serve.log" 2>&1 &
server=$!
pids+=("$server")
for _ in $(seq 100); do grep -q listening "$W/serve.log" && break; sleep 0.1; done
grep -q listening "$W/serve.log" || { cat "$W/serve.log"; exit 1; }
"$BATON" fleet-sim --server "http://127.0.0.1:$PORT" --token-file "$W/data/robot-tokens.json" \
  --faults "${FAULTS:-}" > "$W/fleet.log" 2>&1 &
pids+=("$!")
for c in 1 2 3 4; do
  python3 bench/overload_client.py "$W/data" "$PORT" "$W/answers$c.jsonl" "c$c" &
  pids+=("$!")
done
sleep "$SECONDS_RUN"
kill "${pids[@]:2}" 2>/dev/null || true
op=$(cat "$W/data/operator-token")
if curl -s --max-time 5 -H "Authorization: Bearer $op" "http://127.0.0.1:$PORT/api/v1/stats" > "$W/stats.json"; then
  answering="yes"
else
  answering="NO (no answer to /stats within 5 s: the engine is held)"
fi
cat "$W"/answers*.jsonl > "$W/all.jsonl" 2>/dev/null || true
python3 - "$W" "$answering" "$SECONDS_RUN" <<'PY'
import json, re, sys
w, answering, secs = sys.argv[1], sys.argv[2], sys.argv[3]
acc = sat = rej = limited = other = none = 0
for line in open(f"{w}/all.jsonl"):
    a = json.loads(line)
    if a["status"] == 201: acc += 1
    elif a["status"] == 200 and "saturated" in a["resp"]: sat += 1
    elif a["status"] == 200: rej += 1
    elif a["status"] == 429: limited += 1
    elif a["status"] == -1: none += 1
    else: other += 1
slow = [float(m.group(1)) for m in re.finditer(r"slow op: \w+ took (\d+) ms", open(f"{w}/serve.log").read())]
refused = sum(1 for l in open(f"{w}/fleet.log") if re.search(r"\b4\d\d\b", l))
print(f"{secs} s: accepted {acc}, refused as saturated {sat}, rejected otherwise {rej}, "
      f"429 rate-limited {limited}, other answers {other}, no answer within 10 s {none}")
print(f"server answers /stats at the end: {answering}")
print(f"ops over 100 ms: {len(slow)}" + (f", slowest {max(slow):.0f} ms" if slow else ""))
print(f"robot reports refused: {refused}")
try:
    s = json.load(open(f"{w}/stats.json"))
    print(f"stats: live {s['live']}, delivered {s['delivered']}, lost {s['lost']}, dead robots {s['robots_dead']}")
except Exception:
    print("stats: none")
PY
