#!/usr/bin/env bash
# Builds the fuzz targets of tests/fuzz/ (clang, libFuzzer, ASan + UBSan) in build/fuzz and runs
# each for SECONDS (default 30) from seed corpora that the test suite writes. Exit 1 on the first
# target that crashes, leaks, times out or exceeds its memory; its reproducer is in build/fuzz/.
#   scripts/fuzz.sh                 # every target, 30 s each (CI)
#   scripts/fuzz.sh 3600 npy yaml_config
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds=${1:-30}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(safetensors npy yaml_config colmap_text colmap_binary image image_header bundle_manifest)

# The `fuzz` preset of tests/fuzz/CMakePresets.json (a project of its own: the parsers only).
(cd tests/fuzz && cmake --preset fuzz >/dev/null && cmake --build --preset fuzz)
corpus=build/fuzz/corpus
if [[ -x build/release/tests/core_tests ]]; then
  DUL_FUZZ_CORPUS="$PWD/$corpus" build/release/tests/core_tests --gtest_filter='FuzzCorpus.*' >/dev/null
else
  echo "fuzz: no release build, so no seed corpora (run ./dul build first for better coverage)"
fi
for t in "${targets[@]}"; do
  mkdir -p "$corpus/$t" "build/fuzz/found/$t"
  echo "fuzz: $t for ${seconds} s"
  if ! (cd "build/fuzz/found/$t" &&
        ASAN_OPTIONS=detect_leaks=1 ../../fuzz_"$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=1024 \
          -print_final_stats=1 "../../corpus/$t" 2>"../../fuzz_$t.log"); then
    echo "fuzz: $t FAILED; log build/fuzz/fuzz_$t.log, reproducer in build/fuzz/found/$t/" >&2
    tail -40 "build/fuzz/fuzz_$t.log" >&2
    exit 1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "build/fuzz/fuzz_$t.log" | sed "s/^/fuzz: $t /"
done
echo "fuzz: ${#targets[@]} targets, no crash"
