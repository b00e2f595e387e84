#!/usr/bin/env bash
# dul against diffusers + peft on the same LibTorch and thread count, in one run: the sd15
# ControlNet + latent head at 256 px, batch 1, forward and one LoRA training step (rank 8 on the
# attention projections, AdamW), same weights and inputs. Prints each side's median and the
# ratio dul / reference (goal: at most 0.8 for both).
#   bench/reference_speed.sh [BUILD_DIR] [SECONDS]
# BUILD_DIR is a dul build against the wheel of scripts/wheel-torch.sh (default build/wheel:
# cmake --preset release -B build/wheel -DTorch_DIR="$(scripts/wheel-torch.sh)"), so that both
# sides run the same LibTorch; with another LibTorch the ratio is printed and labelled so.
# DUL_THREADS sets the threads of both (default: every core).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${1:-$here/build/wheel}
seconds=${2:-10}
threads=${DUL_THREADS:-$(nproc)}
venv=${DUL_WHEEL_VENV:-$HOME/.cache/dul/wheel-venv}
DUL_WHEEL_PACKAGES="diffusers peft safetensors" "$here/scripts/wheel-torch.sh" >/dev/null
cmake --build "$build" --target reference_speed_bench >/dev/null
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
DUL_THREADS=$threads "$build/bench/reference_speed_bench" "$dir" --seconds "$seconds"
"$venv/bin/python" -W ignore "$here/bench/reference_speed.py" "$dir" "$threads" "$seconds"
"$venv/bin/python" - "$dir" <<'PY'
import json, sys
d = sys.argv[1]
a, b = json.load(open(f"{d}/dul.json")), json.load(open(f"{d}/reference.json"))
same = a["torch"].split("+")[0] == b["torch"].split("+")[0]
print(f"LibTorch: dul {a['torch']}, reference torch {b['torch']}" + ("" if same else "  (NOT the same version: the ratio compares builds too)"))
print(f"threads: dul {a['threads']}, reference {b['threads']}; reference attention: {b['attention_processor']}")
print(f"trainable parameters: dul {a['trainable']:,}, reference {b['trainable']:,}")
for key, what in [("forward_s", "forward"), ("lora_step_s", "one LoRA training step")]:
    r = a[key] / b[key]
    print(f"{what:24s} dul {a[key]:.3f} s  diffusers+peft {b[key]:.3f} s  ratio {r:.2f}  (goal <= 0.80: {'met' if r <= 0.8 else 'not met'})")
PY
