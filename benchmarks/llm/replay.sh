#!/usr/bin/env bash
# Regenerate the open-model leaderboard from the committed response caches: no model, no network, bit for bit.
# Usage: benchmarks/llm/replay.sh [DB]   writes leaderboard-D-S.md/.json beside this script, one per trial set
# (D default and S structured trials, as the rows of rows.txt were recorded).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
db=$(realpath -m "${1:-$(mktemp -d)/replay.sqlite}")
sat=${SATPLANNER:-satplanner}
case $sat in */*) sat=$(cd "$(dirname "$sat")" && pwd)/$(basename "$sat") ;; esac
export SATPLANNER_DATA; SATPLANNER_DATA=$(realpath -m "${SATPLANNER_DATA:-satplanner-data}")  # the dataset stays where it was
cd "$here"  # caches named relative to here, so the rows' labels are the same on every machine
grep -v '^#' "$here/rows.txt" | awk 'NF' | awk '{print $4, $5}' | sort -u | while read -r limit structured; do
    plans=()
    while read -r name reasoner opts l s; do
        [ "$l $s" = "$limit $structured" ] && [ -f "$here/$name.sqlite" ] || continue
        plans+=(--planner "satplanner:reasoner=replay(of=$reasoner,fallback=none,llm_cache=$name.sqlite,$opts)")
    done < <(grep -v '^#' "$here/rows.txt" | awk 'NF')
    [ ${#plans[@]} -gt 0 ] || continue
    out=$here/leaderboard-$limit-$structured
    "$sat" experiment llm -q --db "$db" --limit "$limit" --structured "$structured" "${plans[@]}" \
        --markdown "$out.md" --json > "$out.json"
    echo "wrote $out.md"
done
