#!/usr/bin/env bash
# dul against diffusers + peft on the same LibTorch and thread count, in one run: the sd15
# ControlNet + latent head at 256 px, batch 1, forward and one LoRA training step (rank 8 on the
# attention projections, AdamW), same weights and inputs. Prints each side's median and the
# ratio dul / reference (goal: at most 0.8 for both), over alternating rounds (DUL_BENCH_ROUNDS, 3).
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
# Alternating rounds (dul, reference, dul, reference, ...): this machine's speed drifts by 10-20%
# over minutes, which one round of each would read as a difference between them.
rounds=${DUL_BENCH_ROUNDS:-3}
for r in $(seq 1 "$rounds"); do
  DUL_THREADS=$threads "$build/bench/reference_speed_bench" "$dir" --seconds "$seconds" >/dev/null
  mv "$dir/dul.json" "$dir/dul.$r.json"
  "$venv/bin/python" -W ignore "$here/bench/reference_speed.py" "$dir" "$threads" "$seconds"
  mv "$dir/reference.json" "$dir/reference.$r.json"
done
"$venv/bin/python" - "$dir" "$rounds" <<'PY'
import json, statistics, sys
d, rounds = sys.argv[1], int(sys.argv[2])
A = [json.load(open(f"{d}/dul.{r}.json")) for r in range(1, rounds + 1)]
B = [json.load(open(f"{d}/reference.{r}.json")) for r in range(1, rounds + 1)]
a, b = A[0], B[0]
same = a["torch"].split("+")[0] == b["torch"].split("+")[0]
print(f"LibTorch: dul {a['torch']}, reference torch {b['torch']}" + ("" if same else "  (NOT the same version: the ratio compares builds too)"))
print(f"threads: dul {a['threads']}, reference {b['threads']}; reference attention: {b['attention_processor']}; {rounds} alternating rounds")
print(f"trainable parameters: dul {a['trainable']:,}, reference {b['trainable']:,}")
for key, what in [("forward_s", "forward"), ("forward_mid_s", "forward, dul mid-only"), ("lora_step_s", "one LoRA training step")]:
    ref = "forward_s" if key == "forward_mid_s" else key  # the reference has no mid-only pass
    ratios = [x[key] / y[ref] for x, y in zip(A, B)]
    r = statistics.median(ratios)
    times = ", ".join(f"{x[key]:.3f}/{y[ref]:.3f}" for x, y in zip(A, B))
    print(f"{what:24s} ratio dul / diffusers+peft {r:.2f} (median of the rounds' {', '.join(f'{q:.2f}' for q in ratios)}; "
          f"seconds per round {times})  goal <= 0.80: {'met' if r <= 0.8 else 'not met'}")
PY
