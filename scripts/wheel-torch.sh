#!/usr/bin/env bash
# The PyTorch wheel from PyPI in a virtual environment of its own, made on first use and kept
# between runs; prints the wheel's LibTorch CMake directory (for -DTorch_DIR) on stdout, and on
# stderr the torch version and the CUDA it was built with.
#   scripts/wheel-torch.sh                   # the registry's current torch
#   DUL_WHEEL_TORCH=2.16.0 scripts/...       # a version of it (pip's requirement syntax: "torch==X")
#   DUL_WHEEL_VENV=DIR                       # where the environment lives (default ~/.cache/dul/wheel-venv)
#   DUL_WHEEL_PACKAGES="diffusers peft"      # further packages into the same environment (parity.sh)
# The venv module comes from Debian's python3-venv (installed here when missing, as root or sudo).
set -euo pipefail
venv=${DUL_WHEEL_VENV:-$HOME/.cache/dul/wheel-venv}
spec=torch${DUL_WHEEL_TORCH:+==$DUL_WHEEL_TORCH}
py=${DUL_WHEEL_PYTHON:-python3}

if [[ ! -x "$venv/bin/python" ]]; then
  if ! "$py" -c 'import venv, ensurepip' 2>/dev/null; then
    sudo_cmd=(); [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
    echo "wheel-torch: installing python3-venv" >&2
    "${sudo_cmd[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends python3-venv >&2
  fi
  echo "wheel-torch: making $venv" >&2
  mkdir -p "$(dirname "$venv")"
  "$py" -m venv "$venv" >&2
fi
# Installed once; a pinned version that differs from the installed one is installed over it.
want=${DUL_WHEEL_TORCH:-}
have=$("$venv/bin/python" -c 'import torch; print(torch.__version__.split("+")[0])' 2>/dev/null || true)
if [[ -z "$have" || (-n "$want" && "$have" != "$want") ]]; then
  echo "wheel-torch: pip install $spec (about 3 GB with its CUDA libraries)" >&2
  "$venv/bin/pip" install -q --disable-pip-version-check "$spec" >&2
fi
if [[ -n "${DUL_WHEEL_PACKAGES:-}" ]]; then
  # shellcheck disable=SC2086  # a list of requirements
  "$venv/bin/pip" install -q --disable-pip-version-check $DUL_WHEEL_PACKAGES >&2
fi
info=$("$venv/bin/python" -W ignore -c '
import os, torch
print(torch.__version__, torch.version.cuda or "none", torch.compiled_with_cxx11_abi(),
      os.path.join(torch.utils.cmake_prefix_path, "Torch"))')
read -r version cuda abi torch_dir <<<"$info"
echo "wheel-torch: torch $version, CUDA $cuda, C++11 ABI $abi" >&2
# The wheel's CMake config compiles against the CUDA toolkit it finds (nvcc on PATH, else
# /usr/local/cuda) and the build runs on the CUDA libraries the wheel brings: within one major
# version CUDA's minor-version compatibility lets the two meet; across majors they do not.
nvcc_bin=$(command -v nvcc || echo /usr/local/cuda/bin/nvcc)
if [[ $cuda != none && -x $nvcc_bin ]]; then
  toolkit=$("$nvcc_bin" --version | grep -o 'release [0-9.]*' | awk '{print $2}')
  if [[ ${toolkit%%.*} == "${cuda%%.*}" ]]; then
    echo "wheel-torch: the wheel's CUDA $cuda and the toolkit's $toolkit ($nvcc_bin) share major version ${cuda%%.*}: compiled with the toolkit, run on the wheel's CUDA libraries" >&2
  else
    echo "wheel-torch: the wheel's CUDA $cuda and the toolkit's $toolkit ($nvcc_bin) differ in major version: pin a wheel built with CUDA ${toolkit%%.*} (DUL_WHEEL_TORCH=...) or put a CUDA ${cuda%%.*} toolkit first on PATH" >&2
    exit 1
  fi
fi
echo "$torch_dir"
