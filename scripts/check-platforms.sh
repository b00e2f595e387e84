#!/usr/bin/env bash
# Runs the README's test command from a clean clone of the committed state (HEAD) in a fresh
# Debian 12 and a fresh Debian 13 root (../shared/tools/fresh-debian-run.sh), one after the
# other (they share the cores), and prints one line per platform.
#   scripts/check-platforms.sh                  # both Debian roots
#   scripts/check-platforms.sh trixie           # one: bookworm (Debian 12) or trixie (Debian 13)
#   scripts/check-platforms.sh wheel            # the PyPI wheel's LibTorch (CUDA) on this machine
# The wheel platform is not a fresh root: the wheel and its CUDA libraries are about 3 GB, kept in
# a virtual environment between runs (scripts/wheel-torch.sh). It clones HEAD into
# $FRESH_BASE/wheel/project (kept: a rerun builds only what changed), installs the Debian packages
# (scripts/install-deps.sh), configures the release preset against the wheel (build/wheel; CMake
# prints the LibTorch and its CUDA), builds every target and runs the suite on the CPU; the CUDA
# tests skip, saying so. DUL_WHEEL_TORCH=X.Y.Z pins the wheel.
# Debian 13 builds with the `strict` preset (no precompiled header, no unity batches, -Werror):
# its libstdc++ 14 includes less transitively, so a missing #include shows there first.
# DUL_CHECK_STRICT=0 builds Debian 13 with `release` instead (about half the build time).
# FRESH_BASE (default /var/tmp/dul-fresh) keeps each suite's debootstrapped base root between runs;
# the logs go to $FRESH_BASE/<suite>.log. Exit 0 when every platform passed. Needs root.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tool="$here/../shared/tools/fresh-debian-run.sh"
base=${FRESH_BASE:-/var/tmp/dul-fresh}
suites=("$@")
[[ ${#suites[@]} -eq 0 ]] && suites=(bookworm trixie)
status=0
# One platform's line: NAME LOG RC SECONDS.
report() {
  local torch summary
  torch=$(grep -m1 -o 'LibTorch [0-9.]* ([^)]*)' "$2" 2>/dev/null || echo "LibTorch ?")
  summary=$(grep -E 'tests passed, [0-9]+ tests failed out of [0-9]+' "$2" 2>/dev/null | tail -n1)
  echo "$1, $torch: $([[ $3 -eq 0 ]] && echo PASS || echo "FAIL (exit $3)"): ${summary:-no test summary (see the log)}; $4 s; log $2"
}

# The wheel platform: prints its line, returns ctest's status.
check_wheel() {
  local dir="$base/wheel" log="$base/wheel.log" start=$SECONDS rc=0
  mkdir -p "$dir"
  if [[ -d "$dir/project/.git" ]]; then
    git -C "$dir/project" fetch -q "$here" HEAD && git -C "$dir/project" checkout -q --detach FETCH_HEAD
  else
    git clone -q "$here" "$dir/project"
  fi || { echo "PyPI wheel: FAIL (clone)"; return 1; }
  # A subshell chained with &&: `set -e` does not act inside a list that `||` tests.
  (cd "$dir/project" && DUL_DEPS_MINIMAL=0 scripts/install-deps.sh &&
    torch_dir=$(scripts/wheel-torch.sh) &&
    cmake --preset release -B build/wheel -DTorch_DIR="$torch_dir" &&
    cmake --build build/wheel &&
    ctest --test-dir build/wheel --output-on-failure -j2) >"$log" 2>&1 || rc=$?
  local cuda
  cuda=$(grep -m1 -o 'wheel-torch: torch [^,]*, CUDA [0-9.none]*' "$log" 2>/dev/null | sed 's/wheel-torch: //')
  report "PyPI wheel ($cuda)" "$log" "$rc" $((SECONDS - start))
  return $rc
}

for suite in "${suites[@]}"; do
  if [[ $suite == wheel ]]; then
    check_wheel || status=1
    continue
  fi
  case $suite in
    bookworm) name="Debian 12"; cmd="./dul test" ;;
    trixie) name="Debian 13"; cmd="DUL_PRESET=$([[ ${DUL_CHECK_STRICT:-1} == 0 ]] && echo release || echo strict) ./dul test" ;;
    *) echo "check-platforms: unknown suite '$suite' (bookworm, trixie or wheel)"; exit 2 ;;
  esac
  [[ -f "$tool" ]] || { echo "check-platforms: $tool not found"; exit 2; }
  mkdir -p "$base/$suite"
  log="$base/$suite.log"
  start=$SECONDS
  FRESH_BASE="$base/$suite" DEBIAN_SUITE=$suite bash "$tool" "$here" "$cmd" "$log" >/dev/null
  rc=$?
  report "$name ($suite)" "$log" "$rc" $((SECONDS - start))
  [[ $rc -eq 0 ]] || status=1
done
exit $status
