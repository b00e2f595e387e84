#!/usr/bin/env bash
# Every benchmark of bench/, each twice in fresh processes: with dul's process settings (freed
# memory kept for reuse; the heap in huge pages and OpenBLAS's idle threads asleep after 2^12
# cycles, as the router `dul` starts dul-torch; subnormals flushed) and with glibc's, OpenBLAS's
# and the CPU's defaults (DUL_KEEP_FREED_MEMORY=0 DUL_FLUSH_DENORMALS=0, nothing else set). All
# are process-wide, so each run is its own process; every benchmark still prints its ratios
# against its own in-process baseline. OPENBLAS_CORETYPE, where the shell sets it, stands in both
# passes: model_bench's first line names the kernels that ran.
#   bench/run-all.sh                 # all of them
#   bench/run-all.sh model_bench     # some
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=build/${DUL_PRESET:-release}/bench
benches=("$@")
[[ ${#benches[@]} -gt 0 ]] || benches=(eval_bench model_bench raster_bench safetensors_bench train_bench)
for b in "${benches[@]}"; do
  [[ -x "$bin/$b" ]] || { echo "run-all: $bin/$b not built (./dul build)" >&2; exit 1; }
  for setting in "dul's settings (freed memory kept, heap huge pages, BLAS threads quiet, subnormals flushed)|GLIBC_TUNABLES=glibc.malloc.hugetlb=1 OPENBLAS_THREAD_TIMEOUT=12" \
                 "defaults (DUL_KEEP_FREED_MEMORY=0 DUL_FLUSH_DENORMALS=0)|DUL_KEEP_FREED_MEMORY=0 DUL_FLUSH_DENORMALS=0"; do
    echo "== $b, ${setting%%|*}"
    env ${setting#*|} "$bin/$b"
  done
done
