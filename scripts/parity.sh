#!/usr/bin/env bash
# Numerical parity with the Python ecosystem from PyPI: diffusers (ControlNetModel at SD-1.5's
# config, ControlNetModel.from_unet, AutoencoderKL, DDPMScheduler.add_noise), peft (LoRA forward,
# merge_and_unload against `dul export --merge-lora`), torchvision (ResNet-18, VGG-16) and
# tensorboard (EventAccumulator). dul writes random weights and inputs as safetensors, the
# references load them and compute, dul compares (tests/*/pypi_parity_test.cc, the reference side
# tests/reference/pypi_parity.py). Prints one line per compared tensor and the verdict.
#
#   scripts/parity.sh                  # against the release build of this checkout (Debian's LibTorch)
#   DUL_PRESET=debug scripts/parity.sh # another preset's build
#   DUL_PARITY_BUILD=DIR               # a configured build tree instead (e.g. build/wheel)
#
# The references live in the PyPI wheel's environment of scripts/wheel-torch.sh (made on first
# use: torch with its CUDA libraries and the packages below, 6 GB installed). Needs the network
# on the first run only. The check to run before a model or loss change is resolved
# (docs/building.md); not in CI, whose fresh machine would download it all each time.
# Exit: 0 every comparison within its tolerance, 1 a comparison failed, 2 setup failed.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
SECONDS=0
packages=${DUL_PARITY_PACKAGES:-"diffusers peft torchvision tensorboard safetensors"}
venv=${DUL_WHEEL_VENV:-$HOME/.cache/dul/wheel-venv}

DUL_WHEEL_PACKAGES="$packages" scripts/wheel-torch.sh >/dev/null || { echo "parity: the reference environment failed"; exit 2; }
py="$venv/bin/python"
"$py" -W ignore -c '
import importlib.metadata as m
names = ["torch", "torchvision", "diffusers", "peft", "tensorboard", "safetensors"]
print("parity: references " + ", ".join(f"{p} {m.version(p)}" for p in names))'

preset=${DUL_PRESET:-release}
build=${DUL_PARITY_BUILD:-$here/build/$preset}
if [[ -z "${DUL_PARITY_BUILD:-}" ]]; then
  scripts/install-deps.sh >&2
  [[ -f "$build/build.ninja" ]] || cmake --preset "$preset" >&2
fi
cmake --build "$build" --target dul modules_tests losses_tests experiments_tests >"$build/parity-build.log" 2>&1 ||
  { grep -m20 -E 'error|Error' "$build/parity-build.log"; echo "parity: build failed ($build/parity-build.log)"; exit 2; }
echo "parity: dul built in $build, LibTorch from $(sed -n 's/^Torch_DIR:[A-Z]*=//p' "$build/CMakeCache.txt")"

export DUL_REFERENCE_PYTHON=$py
export DUL_TEST_TMP=${DUL_TEST_TMP:-$build/test-tmp}
status=0
run() {  # BINARY FILTER: the tests, their parity lines and failures
  local log
  log=$(mktemp)
  if "$build/tests/$1" --gtest_filter="$2" --gtest_color=no >"$log" 2>&1; then :; else status=1; fi
  grep -E '^parity |^\[  (FAILED|SKIPPED|     OK) \]|Failure|Expected|Which is|error' "$log" || true
  rm -f "$log"
}
run modules_tests 'PypiParity.*:Parity.PromptEncoderEqualsTorchvisionResNet18:DiffusersParity.*'
run losses_tests 'Perceptual.MatchesTorchvisionVgg16'
run experiments_tests 'PypiParity.*:Torchrun.*'
if [[ $status == 0 ]]; then
  echo "parity: PASS (${SECONDS} s)"
else
  echo "parity: FAIL (${SECONDS} s)"
fi
exit $status
