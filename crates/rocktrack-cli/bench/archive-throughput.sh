#!/usr/bin/env bash
# Archive throughput (issue 20): frames per second of `rocktrack track --manifest --shard i/W`
# run as W concurrent worker processes (one thread each), for W = 1, 2, 4 and each pipeline,
# on a generated archive. Not a test: it prints a Markdown table for docs/scale-out.md.
#
#   crates/rocktrack-cli/bench/archive-throughput.sh [SCRATCH]
#
# ROCKTRACK_BIN picks the binary (default: target/release/rocktrack; build it with
# `cargo build --release -p rocktrack-cli`). SEQUENCES (default 8) and FRAMES (default 12)
# size the archive: SEEKER-like 512x384 sequences, FRAMES frames each. Each cell is the best
# of REPEATS (default 2) runs into a fresh output folder: wall-clock seconds and frames per
# second, and the CPU seconds of all workers (user + system, from /usr/bin/time), whose
# frames per CPU-second is what the cost model in docs/scale-out.md uses (it depends far less
# on what else the machine runs than wall time does).
set -euo pipefail
here="$(cd "$(dirname "$0")/../../.." && pwd)"
bin="${ROCKTRACK_BIN:-$here/target/release/rocktrack}"
scratch="${1:-$here/target/archive-throughput}"
sequences="${SEQUENCES:-8}"
frames="${FRAMES:-12}"
repeats="${REPEATS:-2}"
[ -x "$bin" ] || { echo "no rocktrack binary at $bin (set ROCKTRACK_BIN)" >&2; exit 2; }
rm -rf "$scratch"
mkdir -p "$scratch/archive"
for k in $(seq 1 "$sequences"); do
    "$bin" --quiet synth --preset seeker --frames "$frames" --seed "$k" -o "$scratch/archive/sol$k/drive"
done
"$bin" --quiet manifest "$scratch/archive" -o "$scratch/manifest.jsonl"
total=$((sequences * frames))
cores=$(nproc)
echo "archive: $sequences sequences x $frames frames = $total frames, 512x384 colour; $cores cores; $("$bin" --version)"
echo
echo "| pipeline | workers | wall s | frames/s | CPU s | frames per CPU-second |"
echo "| --- | ---: | ---: | ---: | ---: | ---: |"
for pipeline in saliency shape fused; do
    for workers in 1 2 4; do
        best=""
        best_cpu=""
        for _ in $(seq 1 "$repeats"); do
            out="$scratch/out-$pipeline-$workers"
            rm -rf "$out"
            start=$(date +%s.%N)
            pids=()
            for i in $(seq 0 $((workers - 1))); do
                /usr/bin/time -f "%U %S" -o "$scratch/cpu-$i" \
                    "$bin" --quiet --threads 1 track --pipeline "$pipeline" --manifest "$scratch/manifest.jsonl" \
                    --shard "$i/$workers" "$scratch/archive" -o "$out" &
                pids+=($!)
            done
            for p in "${pids[@]}"; do wait "$p"; done
            end=$(date +%s.%N)
            t=$(echo "$end - $start" | bc -l)
            cpu=$(cat "$scratch"/cpu-* | awk '{ s += $1 + $2 } END { print s }')
            rm -f "$scratch"/cpu-*
            if [ -z "$best" ] || [ "$(echo "$t < $best" | bc -l)" = 1 ]; then best=$t; fi
            if [ -z "$best_cpu" ] || [ "$(echo "$cpu < $best_cpu" | bc -l)" = 1 ]; then best_cpu=$cpu; fi
        done
        printf "| %s | %d | %.2f | %.1f | %.2f | %.1f |\n" "$pipeline" "$workers" "$best" \
            "$(echo "$total / $best" | bc -l)" "$best_cpu" "$(echo "$total / $best_cpu" | bc -l)"
    done
done
