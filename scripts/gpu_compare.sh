#!/usr/bin/env bash
# The GPU ratios of docs/method.md §9 on the adapter wgpu picks (set WGPU_ADAPTER_NAME or
# WGPU_BACKEND to choose): depthmap-exact against relief 32 + 6 and against maxmip, on the default
# scene and the rocks at 60° and 80°, each `render --compare A,depthmap-exact --frames FRAMES`
# (A and depthmap-exact alternated frame by frame), RUNS times; then the median ratio per row.
#
#   scripts/gpu_compare.sh [OUT_DIR]      (env: RUNS=3, FRAMES=30, SIZE=512x512, RENDER=path)
#
# Writes each run's compare.json under OUT_DIR (default /tmp/depthrelief-gpu-compare) and prints
# the table. Needs only the render example (built here unless RENDER names one) and the rocks
# height map of assets/.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-/tmp/depthrelief-gpu-compare}
runs=${RUNS:-3}
frames=${FRAMES:-30}
size=${SIZE:-512x512}
render=${RENDER:-target/release/examples/render}
if [ -z "${RENDER:-}" ]; then
    cargo build --release --example render
fi
rocks=(--scene plane --height assets/gray_rocks_disp_512.png)
# label|folder|flags
rows=(
    "default|default|"
    "rocks 60°|rocks60|${rocks[*]} --view 30,60"
    "rocks 80°|rocks80|${rocks[*]} --view 30,80"
)
mkdir -p "$out"
log="$out/runs.txt"
: >"$log"
for run in $(seq "$runs"); do
    for a in relief maxmip; do
        for row in "${rows[@]}"; do
            IFS='|' read -r name slug flags <<<"$row"
            dir="$out/run$run/$slug-$a"
            # shellcheck disable=SC2086 # flags are words on purpose
            line=$("$render" --compare "$a,depthmap-exact" --frames "$frames" --size "$size" \
                $flags --out "$dir" 2>&1 | grep '^compare on')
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
        name=${row%%|*}
        ratios=$(grep -F "$name|$a|" "$log" | sed -E 's/.*ratio ([0-9.]+).*/\1/' | sort -g)
        median=$(echo "$ratios" | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}')
        echo "| $name | $a | $median | $(echo $ratios) |"
    done
done
echo
grep -m1 -o 'compare on [^(]*([^)]*)' "$log" | sed 's/compare on /adapter: /'
