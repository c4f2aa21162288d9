#!/usr/bin/env bash
# Does `baton solve --improve S` hold its budget? Runs it on every instance given (Li & Lim
# `.txt` files, PDPT `.txt` files, or `baton-scenario/1` `.json` files), with and without
# transfers, and prints per run the improver's own time (the line `baton solve` reports: from
# the improver's start to its return, the auction before it not counted) against the target
# max(1.1·S, S + 0.2 s), then a summary. A benchmark, not a test: the figures depend on the
# machine's load.
#
#   bench/budget.sh S FILE_OR_DIR...          e.g. bench/budget.sh 1 bench/data/li-lim/pdp_100
#
# BATON (default target/release/baton) is the binary; ARMS (default "on off") the transfer arms.
set -euo pipefail
budget="$1"
shift
baton="${BATON:-target/release/baton}"
arms="${ARMS:-on off}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
limit="$(awk -v s="$budget" 'BEGIN { a = 1.1 * s; b = s + 0.2; printf "%.3f", (a > b ? a : b) }')"

files=()
for arg in "$@"; do
    if [ -d "$arg" ]; then
        while IFS= read -r f; do files+=("$f"); done < <(find "$arg" -name '*.txt' -not -path '*/Results/*' -not -name 'README*' | sort)
    else
        files+=("$arg")
    fi
done

printf '%-36s %-5s %9s %9s %9s %6s %s\n' instance arm improve_s limit_s iters cut ok
n=0; over=0; worst=0
for f in "${files[@]}"; do
    name="$(basename "$f" .txt)"
    case "$f" in
        *.json) sc="$f" ;;
        *li-lim*|*/l[cr]*[0-9].txt|*/lrc*[0-9].txt) sc="$tmp/$name.json"; "$baton" import lilim "$f" --out "$sc" 2>/dev/null ;;
        *) sc="$tmp/$name.json"; "$baton" import pdpt "$f" --out "$sc" 2>/dev/null ;;
    esac
    for arm in $arms; do
        flag=""; [ "$arm" = off ] && flag="--no-transfers"
        line="$("$baton" solve "$sc" $flag --improve "$budget" --out /dev/null 2>&1 | grep 'improver' || true)"
        # The improver's time: "…, 1.000 s (best after …)" (the line may go on after it).
        secs="$(grep -oE ', [0-9.]+ s( |;|$)' <<<"$line" | head -1 | grep -oE '[0-9.]+' || true)"
        iters="$(sed -n 's/.*improver[^0-9]*\([0-9]*\) iterations.*/\1/p' <<<"$line")"
        cut="$(sed -n 's/.*(\([0-9]*\) cut short).*/\1/p' <<<"$line")"
        ok="$(awk -v t="$secs" -v l="$limit" 'BEGIN { print (t != "" && t <= l) ? "yes" : "NO" }')"
        printf '%-36s %-5s %9s %9s %9s %6s %s\n' "$name" "$arm" "${secs:-?}" "$limit" "${iters:-?}" "${cut:-?}" "$ok"
        n=$((n + 1))
        [ "$ok" = yes ] || over=$((over + 1))
        worst="$(awk -v a="$worst" -v b="${secs:-0}" 'BEGIN { print (b > a) ? b : a }')"
    done
done
echo "runs $n, over the target $over, longest improver ${worst} s (budget $budget s, target $limit s)"
