#!/usr/bin/env bash
# The GPU ratios of docs/method.md §9 on the adapter wgpu picks (its high-performance one;
# WGPU_BACKEND=vulkan|metal|dx12|gl narrows the backends): depthmap-exact against relief 32 + 6
# and against maxmip, on the default scene and the rocks at 60° and 80°, each
# `render --compare A,depthmap-exact --frames FRAMES` (A and depthmap-exact alternated frame by
# frame), RUNS times; then the median ratio per row.
#
#   scripts/gpu_compare.sh [OUT_DIR]      (env: RUNS=3, FRAMES=30, SIZE=512x512, RENDER=path)
#
# Writes each run's compare.json under OUT_DIR (default /tmp/depthrelief-gpu-compare) and prints
# the table. Needs only the render tool (built here unless RENDER names one) and the rocks
# height map of assets/. A render that fails stops the script with its own message.
set -euo pipefail
abs() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
out=$(abs "${1:-/tmp/depthrelief-gpu-compare}")
runs=${RUNS:-3}
frames=${FRAMES:-30}
size=${SIZE:-512x512}
if ! [[ "$runs" =~ ^[1-9][0-9]*$ ]]; then
    echo "gpu_compare.sh: RUNS=$runs: expected a whole number of at least 1" >&2
    exit 2
fi
if [ -n "${RENDER:-}" ]; then
    render=$(abs "$RENDER")
fi
cd "$(dirname "$0")/.."
if [ -z "${RENDER:-}" ]; then
    cargo build --release -p depthrelief-tools --bin render
    render="${CARGO_TARGET_DIR:-target}/release/render"
fi
rocks="--scene plane --height assets/gray_rocks_disp_512.png"
# label|folder|flags
rows=(
    "default|default|"
    "rocks 60°|rocks60|$rocks --view 30,60"
    "rocks 80°|rocks80|$rocks --view 30,80"
)
mkdir -p "$out"
log="$out/runs.txt"
: >"$log"
for run in $(seq "$runs"); do
    for a in relief maxmip; do
        for row in "${rows[@]}"; do
            IFS='|' read -r name slug flags <<<"$row"
            dir="$out/run$run/$slug-$a"
            mkdir -p "$dir"
            # shellcheck disable=SC2086 # flags are words on purpose
            if ! "$render" --compare "$a,depthmap-exact" --frames "$frames" --size "$size" \
                $flags --out "$dir" >"$dir/render.log" 2>&1; then
                cat "$dir/render.log" >&2
                echo "gpu_compare.sh: render failed on $name against $a (log: $dir/render.log)" >&2
                exit 1
            fi
            line=$(grep '^compare on' "$dir/render.log")
            echo "$line"
            echo "$name|$a|$line" >>"$log"
        done
    done
done
echo
echo "| view | A | ratio A / depthmap-exact (median of $runs) | all runs |"
echo "| --- | --- | --- | --- |"
for a in relief maxmip; do
    for row in "${rows[@]}"; do
        IFS='|' read -r name _ _ <<<"$row"
        ratios=$(grep -F "$name|$a|" "$log" | sed -E 's/.*ratio ([0-9.]+).*/\1/' | sort -g)
        median=$(echo "$ratios" | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}')
        echo "| $name | $a | $median | $(echo $ratios) |"
    done
done
echo
sed -nE '1s/^[^|]*\|[^|]*\|compare on (.*): [a-z-]+ [0-9.]+ ms, .*/adapter and timing: \1/p' "$log"
