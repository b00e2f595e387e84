#!/usr/bin/env bash
# Installs every Debian package dul needs (the same names on Debian 12 and 13) to build, test and run, and nothing else.
# Idempotent and non-interactive; run as root or through sudo.
#   scripts/install-deps.sh            # build + run + test dependencies
#   DUL_DEPS_MINIMAL=1 scripts/...     # skip the Python reference packages used by parity tests
set -euo pipefail

packages=(
  # toolchain (a minimal Debian may lack these). The presets build with clang: its
  # precompiled LibTorch header cuts a torch source's compile from ~22 s (g++) to ~4 s.
  g++ clang libomp-dev cmake ninja-build git ccache pkg-config ca-certificates
  # clang's sanitizer and libFuzzer runtimes (scripts/fuzz.sh, the debug-asan preset)
  libclang-rt-dev
  # the formatter and the linter (scripts/check-format.sh, run by .ci/run; scripts/tidy.sh)
  clang-format clang-tidy
  # libraries the build links against
  libtorch-dev libopencv-dev libopencv-contrib-dev libeigen3-dev libpcl-dev libyaml-cpp-dev libfmt-dev
  libspdlog-dev libcli11-dev nlohmann-json3-dev libfaiss-dev libgtest-dev libgmock-dev
  libbenchmark-dev libgloo-dev libsqlite3-dev
  # LibTorch picks its BLAS through the system alternative: OpenBLAS is ~3.4x ATLAS here
  libopenblas0-pthread
  # stage-1 reconstruction (run as a subprocess)
  colmap
)
if [[ "${DUL_DEPS_MINIMAL:-0}" != 1 ]]; then
  # reference implementations for parity tests (torchvision ResNet-18 / VGG-16)
  packages+=(python3 python3-numpy python3-torch python3-torchvision)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  [[ "${1:-}" == --verbose ]] && echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
