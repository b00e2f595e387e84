#!/usr/bin/env bash
# The GPU check, for a machine with an NVIDIA GPU and a CUDA LibTorch: builds dul and the CUDA
# suite (tests/gpu/gpu_check_test.cc) against that LibTorch in build/gpu/, then runs it:
#   - one fp16 (with the dynamic loss scaler) and one bf16 training step of the tiny preset;
#   - the sd15 preset through the trainer at 256 px, batch 2: a step in fp32, fp16 and bf16
#     autocast, with step time and peak memory;
#   - NCCL with one rank (all-reduce, barrier);
#   - sd15 ControlNet + latent head + pixel decoder, forward and forward+backward at 256 px:
#     step time and the caching allocator's peak memory;
#   - the tiny model's query latent on CPU and CUDA, TF32 off: max |diff| <= 1e-4 of max |out|.
# The measured numbers land in build/gpu/gpu-check.jsonl and are printed at the end.
#
#   scripts/gpu-check.sh          # LibTorch from $Torch_DIR, else from python3's torch package
#   scripts/gpu-check.sh --cpu    # the same suite on the CPU (how the check is tested without a GPU)
#   DUL_GPU_BUILD_ONLY=1 scripts/gpu-check.sh   # configure and build only (compile and link here)
# Needs the non-torch libraries of scripts/install-deps.sh (OpenCV, PCL, yaml-cpp, fmt, spdlog,
# CLI11, nlohmann-json, GoogleTest) and, for a CUDA LibTorch, the CUDA toolkit that its CMake
# config looks for. Built for the 10-minute limit: no benchmarks, unity batches, all cores.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
device=cuda
[[ "${1:-}" == --cpu ]] && device=cpu
build=${DUL_GPU_BUILD:-$here/build/gpu}
SECONDS=0
mkdir -p "$build"

torch_dir=${Torch_DIR:-}
# The python3 on PATH first (a GPU machine's PyTorch), then the PyPI wheel's environment of
# scripts/wheel-torch.sh (how this check is compiled and linked on a machine without a GPU), then
# Debian's (whose torch has no CMake files).
for py in $(command -v python3 || true) "${DUL_WHEEL_VENV:-$HOME/.cache/dul/wheel-venv}/bin/python" /usr/bin/python3; do
  [[ -n "$torch_dir" || ! -x "$py" ]] && continue
  d=$("$py" -c 'import torch, os; print(os.path.join(torch.utils.cmake_prefix_path, "Torch"))' 2>/dev/null || true)
  [[ -n "$d" && -f "$d/TorchConfig.cmake" ]] && torch_dir=$d
done
if [[ -z "$torch_dir" ]]; then
  for d in /usr/lib/x86_64-linux-gnu/cmake/Torch /usr/local/libtorch/share/cmake/Torch; do
    [[ -f "$d/TorchConfig.cmake" ]] && { torch_dir=$d; break; }
  done
fi
[[ -n "$torch_dir" ]] || { echo "gpu-check: no LibTorch found (set Torch_DIR to <libtorch>/share/cmake/Torch)"; exit 2; }
echo "gpu-check: LibTorch config $torch_dir"
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader || true

cxx=$(command -v clang++ || command -v g++ || command -v c++ || true)
cc=$(command -v clang || command -v gcc || command -v cc || true)
[[ -n "$cxx" ]] || { echo "gpu-check: no C++ compiler"; exit 2; }
gen=()
command -v ninja >/dev/null && gen=(-G Ninja)
jobs=$(nproc)
cmake -S "$here" -B "$build" "${gen[@]}" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_C_COMPILER="$cc" \
  -DTorch_DIR="$torch_dir" -DDUL_BUILD_BENCH=OFF -DDUL_BUILD_TESTS=ON >"$build/configure.log" 2>&1 ||
  { tail -n 30 "$build/configure.log"; echo "gpu-check: configure failed (full log $build/configure.log)"; exit 1; }
grep -m1 'LibTorch ' "$build/configure.log" || true
cmake --build "$build" --target dul gpu_tests -j "$jobs" >"$build/build.log" 2>&1 ||
  { grep -m20 -E 'error|Error' "$build/build.log"; echo "gpu-check: build failed (full log $build/build.log)"; exit 1; }
echo "gpu-check: configured and built in ${SECONDS} s"
[[ "${DUL_GPU_BUILD_ONLY:-0}" == 1 ]] && exit 0

out="$build/gpu-check.jsonl"
rm -f "$out"
set +e
DUL_GPU_CHECK_DEVICE=$device DUL_GPU_CHECK_OUT="$out" DUL_TEST_TMP="$build/test-tmp" \
  "$build/tests/gpu_tests" --gtest_color=no
rc=$?
set -e
echo "gpu-check: results ($out):"
cat "$out" 2>/dev/null || true
echo "gpu-check: exit $rc after ${SECONDS} s in all"
exit $rc
