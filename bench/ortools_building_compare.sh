#!/usr/bin/env bash
# Offline comparison on building scenarios: `baton solve` with and without transfers against
# OR-Tools without transfers (bench/ortools_building.py), every plan -- OR-Tools' too --
# checked by `baton check`. Not part of
# CI; docs/building.md has the numbers and how they were made.
#
#   bench/ortools_building_compare.sh BATON PYTHON OUT.csv SCENARIO.json...
#
# BATON: the baton binary; PYTHON: a python with ortools installed; ORTOOLS_SECONDS (default
# 20) is the solver's time limit per scenario; SOLVERS (default "baton ortools") picks which
# run. One CSV row per scenario and solver.
set -euo pipefail
baton=$1; python=$2; out=$3; shift 3
here=$(cd "$(dirname "$0")" && pwd)
limit=${ORTOOLS_SECONDS:-20}
solvers=${SOLVERS:-baton ortools}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "scenario,solver,items,cross_zone,delivered,cost,lateness,transfers,seconds,valid" > "$out"
field() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }
for sc in "$@"; do
  name=$(basename "$sc" .json)
  items=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['items']))" "$sc")
  for arm in with without; do
    [[ " $solvers " == *" baton "* ]] || continue
    flag=(); [ "$arm" = without ] && flag=(--no-transfers)
    start=$(date +%s.%N)
    "$baton" solve "$sc" "${flag[@]}" -o "$tmp/plan.json" 2> "$tmp/solve.txt"
    secs=$(echo "$(date +%s.%N) - $start" | bc)
    valid=true
    "$baton" check "$sc" "$tmp/plan.json" "${flag[@]}" > /dev/null || valid=false
    echo "$name,baton-$arm,$items,,$(field delivered "$tmp/solve.txt"),$(field cost "$tmp/solve.txt"),$(field lateness "$tmp/solve.txt"),$(field transfers "$tmp/solve.txt"),$secs,$valid" >> "$out"
  done
  [[ " $solvers " == *" ortools "* ]] || continue
  rm -f "$tmp/or-plan.json"
  "$python" "$here/ortools_building.py" "$sc" --time-limit "$limit" --plan "$tmp/or-plan.json" > "$tmp/or.json"
  valid=false
  [ -f "$tmp/or-plan.json" ] && "$baton" check "$sc" "$tmp/or-plan.json" --no-transfers > /dev/null && valid=true
  python3 - "$name" "$tmp/or.json" "$valid" >> "$out" <<'PY'
import json, sys
r = json.load(open(sys.argv[2]))
print(f"{sys.argv[1]},ortools,{r['items']},{r['cross_zone']},{r.get('delivered', 0)},"
      f"{r.get('cost', '')},{r.get('lateness', '')},0,{r['seconds']},{sys.argv[3]}")
PY
done
