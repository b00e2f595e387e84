#!/usr/bin/env bash
# The inpainters on the real sample places (../shared/data/university1652-4k-sample): each
# place's ten drone views rendered with --debug (COLMAP, the ground fill, the default config),
# then bench/inpaint_bench on their raw orthophotos and hole masks. Extra arguments go to
# `dul render` as overrides (e.g. render.ground_fill=false for the cloud's own holes).
#   bench/inpaint_real_places.sh [WORK] [key=value ...]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
shared=../shared/data/university1652-4k-sample
[[ -d $shared ]] || { echo "inpaint_real_places: $shared not present" >&2; exit 2; }
work=${1:-build/inpaint-real-places}; shift || true
dirs=()
for place in 00 01 02 03; do
  mkdir -p "$work/$place/views"
  for k in 0 1 2 3 4 5 6 7 8 9; do ln -sf "$(realpath "$shared/$place/0$k.jpg")" "$work/$place/views/0$k.jpg"; done
  [[ -f $work/$place/work/debug/raw.png ]] ||
    ./dul render --images "$work/$place/views" --out "$work/$place/prompt.png" --work "$work/$place/work" --debug "$@" >/dev/null
  dirs+=("$work/$place/work/debug")
done
"build/${DUL_PRESET:-release}/bench/inpaint_bench" "${dirs[@]}"
