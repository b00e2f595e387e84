#!/usr/bin/env bash
# Stage 1 on the real sample places against COLMAP's own automatic_reconstructor on the same ten
# views (sparse, CPU, one shared SIMPLE_RADIAL camera, as dul runs it), both timed in this run:
# dul's whole render (COLMAP's three steps, the ground plane, raster, ground fill, finishing)
# over COLMAP's sparse reconstruction alone, and the views each registers.
#   bench/stage1_vs_colmap.sh [WORK]        (default build/stage1-vs-colmap)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
shared=../shared/data/university1652-4k-sample
[[ -d $shared ]] || { echo "stage1_vs_colmap: $shared not present" >&2; exit 2; }
command -v colmap >/dev/null || { echo "stage1_vs_colmap: colmap not on PATH" >&2; exit 2; }
work=$(realpath -m "${1:-build/stage1-vs-colmap}")
export QT_QPA_PLATFORM=offscreen
largest() {  # the registered views of the largest model under $1
  local best=0 n
  for m in "$1"/*/; do
    [[ -d $m ]] || continue
    n=$(colmap model_analyzer --path "$m" 2>&1 | awk '/Registered images/ {print $NF}')
    (( n > best )) && best=$n
  done
  echo "$best"
}
printf "%-6s %10s %10s %8s %12s %12s\n" place "dul (s)" "colmap (s)" ratio "dul views" "colmap views"
for place in 00 01 02 03; do
  rm -rf "$work/$place"; mkdir -p "$work/$place/views" "$work/$place/auto"
  for k in 0 1 2 3 4 5 6 7 8 9; do ln -sf "$(realpath "$shared/$place/0$k.jpg")" "$work/$place/views/0$k.jpg"; done
  t0=$(date +%s.%N)
  ./dul render --images "$work/$place/views" --out "$work/$place/prompt.png" --work "$work/$place/dul" >/dev/null 2>&1
  t1=$(date +%s.%N)
  colmap automatic_reconstructor --workspace_path "$work/$place/auto" --image_path "$work/$place/views" --use_gpu 0 \
    --dense 0 --single_camera 1 --camera_model SIMPLE_RADIAL >"$work/$place/auto.log" 2>&1
  t2=$(date +%s.%N)
  dul_views=$(python3 -c "import json; print(json.load(open('$work/$place/prompt.json'))['colmap']['registered'])")
  printf "%-6s %10.1f %10.1f %7.2fx %12s %12s\n" "$place" "$(echo "$t1 - $t0" | bc)" "$(echo "$t2 - $t1" | bc)" \
    "$(echo "($t1 - $t0) / ($t2 - $t1)" | bc -l)" "$dul_views" "$(largest "$work/$place/auto/sparse")"
done
