#!/usr/bin/env bash
# COLMAP's own reconstructions of the demo world against its ground truth, beside the simulated
# reconstruction the demo's stage 1 reads by default (docs/stage1.md, "The reconstruction's
# frame"): per source, the quantiles of the prompts' turn, scale and offset against the
# satellite and of the cameras' errors after the best similarity. About 3.5 minutes on 2 cores
# for the default 20 places (COLMAP at 384 px, 17 s per place, two at a time).
#   scripts/measure-colmap-frames.sh [PLACES] [OUT]
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
places=${1:-20}
out=${2:-$(mktemp -d)}
dul="$here/build/release/apps/dul"
[[ -x "$dul" ]] || (cd "$here" && cmake --build --preset release --target dul)
train=$((places * 4 / 5))
"$dul" synth --config builtin:configs/synth/demo.yaml --out "$out/world" train_places=$train test_places=$((places - train)) distractor_places=0
for source in colmap reconstructed; do
  echo "== $source"
  "$dul" render-dataset --dataset "$out/world" --out "$out/$source" --source "$source" --jobs 2 \
    --config builtin:configs/demo/train.yaml $([[ $source == colmap ]] && echo --view-size 384) | grep -v '^\['
done
echo "per-place sidecars (evaluation_only.frame_vs_truth): $out/colmap/*.json, $out/reconstructed/*.json"
