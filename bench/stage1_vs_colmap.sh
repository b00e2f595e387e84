#!/usr/bin/env bash
# Stage 1 on the real sample places against COLMAP's own automatic_reconstructor on the same ten
# views (sparse, CPU, one shared SIMPLE_RADIAL camera, as dul runs it), both timed in this run:
# dul's whole render (COLMAP's three steps, the ground plane, raster, ground fill, finishing)
# over COLMAP's sparse reconstruction alone, and the views each registers; then where dul's time
# went, per step, from its sidecar (features, matching, verification, mapper, and the rest:
# start-up, fusion, plane, raster, ground fill, finishing).
#   bench/stage1_vs_colmap.sh [WORK]        (default build/stage1-vs-colmap)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
shared=../shared/data/university1652-4k-sample
[[ -d $shared ]] || { echo "stage1_vs_colmap: $shared not present" >&2; exit 2; }
command -v colmap >/dev/null || { echo "stage1_vs_colmap: colmap not on PATH" >&2; exit 2; }
work=$(realpath -m "${1:-build/stage1-vs-colmap}")
# The built binary, as an installed dul runs (./dul would add its build check to every place).
dul=build/${DUL_PRESET:-release}/apps/dul
[[ -x $dul ]] || { echo "stage1_vs_colmap: $dul not built (./dul build)" >&2; exit 2; }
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
  "$dul" render --images "$work/$place/views" --out "$work/$place/prompt.png" --work "$work/$place/dul" >/dev/null 2>&1
  t1=$(date +%s.%N)
  colmap automatic_reconstructor --workspace_path "$work/$place/auto" --image_path "$work/$place/views" --use_gpu 0 \
    --dense 0 --single_camera 1 --camera_model SIMPLE_RADIAL >"$work/$place/auto.log" 2>&1
  t2=$(date +%s.%N)
  dul_views=$(python3 -c "import json; print(json.load(open('$work/$place/prompt.json'))['colmap']['registered'])")
  printf "%-6s %10.1f %10.1f %7.2fx %12s %12s\n" "$place" "$(echo "$t1 - $t0" | bc)" "$(echo "$t2 - $t1" | bc)" \
    "$(echo "($t1 - $t0) / ($t2 - $t1)" | bc -l)" "$dul_views" "$(largest "$work/$place/auto/sparse")"
  echo "$t1 - $t0" | bc > "$work/$place/wall_s"
done
echo
printf "%-6s %9s %9s %13s %7s %6s %6s\n" place features matching verification mapper rest wall
for place in 00 01 02 03; do
  python3 - "$work/$place" <<'PY'
import json, sys
d = sys.argv[1]
t = json.load(open(f"{d}/prompt.json"))["timings_s"]
wall = float(open(f"{d}/wall_s").read())
parts = [t.get(f"colmap_{k}", 0.0) for k in ("features", "matching", "verification", "mapper")]
print(f"{d.split('/')[-1]:<6} {parts[0]:9.1f} {parts[1]:9.1f} {parts[2]:13.1f} {parts[3]:7.1f} {wall - sum(parts):6.1f} {wall:6.1f}")
PY
done
