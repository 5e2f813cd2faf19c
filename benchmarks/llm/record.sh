#!/usr/bin/env bash
# Record the open-model leaderboard's response caches (a real model answers; 10-60 s a call on one core).
# Usage: benchmarks/llm/record.sh DB [ROW...]   ROW: q05-hybrid-choice q15-hybrid-choice q05-llm-choice ...
# Models: Qwen2.5-Coder-Instruct 0.5B and 1.5B GGUF files in $SATPLANNER_MODELS (default ~/.cache/satplanner/models).
# The caches land beside this script; benchmarks/llm/replay.sh regenerates the leaderboard from them without a model.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
db=${1:?usage: record.sh DB [ROW...]}; shift
models=${SATPLANNER_MODELS:-$HOME/.cache/satplanner/models}
sat=${SATPLANNER:-satplanner}
rows=("$@")
[ ${#rows[@]} -gt 0 ] || rows=(q05-hybrid-choice q15-hybrid-choice q05-llm-choice q05-hybrid-free q15-llm-choice q05-llm-free)
for row in "${rows[@]}"; do
    IFS=- read -r size reasoner mode <<<"$row"
    case $size in q05) gguf=$models/qwen2.5-coder-0.5b-instruct.gguf ;; q15) gguf=$models/qwen2.5-coder-1.5b-instruct.gguf ;; esac
    opts="local_model=$gguf,local_threads=1,context=8192,fallback=none,llm_cache=$here/$row.sqlite"
    case $mode in
        choice) opts="$opts,mode=choice" ;;
        free) opts="$opts,prompt=short" ;;
    esac
    limit=20; structured=20
    [ "$reasoner-$mode" = llm-free ] && { limit=5; structured=0; }  # every turn asks a several-thousand-token prompt
    echo "== $row: $reasoner($opts), $limit default + $structured structured trials"
    "$sat" experiment llm --no-bounds -q --db "$db" --limit "$limit" --structured "$structured" \
        --planner "satplanner:reasoner=$reasoner($opts)" --markdown "$here/$row.md" > /dev/null
done
