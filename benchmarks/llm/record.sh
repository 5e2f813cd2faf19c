#!/usr/bin/env bash
# Record the open-model leaderboard's response caches (a real model answers; 2-60 s a call on one core).
# Usage: benchmarks/llm/record.sh DB [NAME...]   (NAME: a row of rows.txt; default: every row)
# Models: Qwen2.5-Coder-Instruct 0.5B (q05-) and 1.5B (q15-) GGUF files in $SATPLANNER_MODELS
# (default ~/.cache/satplanner/models). The caches land beside this script; replay.sh regenerates the
# leaderboard from them without a model.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
db=${1:?usage: record.sh DB [NAME...]}; shift
models=${SATPLANNER_MODELS:-$HOME/.cache/satplanner/models}
sat=${SATPLANNER:-satplanner}
grep -v '^#' "$here/rows.txt" | while read -r name reasoner opts limit structured; do
    [ -n "$name" ] || continue
    if [ $# -gt 0 ] && ! printf '%s\n' "$@" | grep -qx "$name"; then continue; fi
    case $name in q05-*) size=0.5b ;; q15-*) size=1.5b ;; esac
    gguf=$models/qwen2.5-coder-$size-instruct.gguf
    spec="satplanner:reasoner=$reasoner(local_model=$gguf,local_threads=1,context=8192,fallback=none,llm_cache=$here/$name.sqlite,$opts)"
    echo "== $name: $limit default + $structured structured trials: $spec ($(date -u +%H:%M), load $(cut -d' ' -f1 /proc/loadavg))"
    "$sat" experiment llm --no-bounds -q --db "$db" --limit "$limit" --structured "$structured" --planner "$spec" > /dev/null
done
