#!/usr/bin/env bash
# `dul eval-descriptors` as a whole process (start-up, loading the .npy files, checks, scoring,
# metrics) at University-1652's two shapes, against the floor of one bare numpy GEMM of the
# same shape (float32, numpy's BLAS), measured by this script in the same session. Prints the
# ratio and the goal of 1.5 x GEMM + 0.5 s.
#   bench/eval_descriptors_vs_gemm.sh [runs]        (default 3; the median is reported)
# The descriptors are random (seeded), written once into $TMPDIR/dul-eval-bench (about 1.5 GB).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
runs=${1:-3}
dul=build/${DUL_PRESET:-release}/apps/dul
[[ -x $dul ]] || { echo "eval_descriptors_vs_gemm: $dul not built" >&2; exit 1; }
dir=${TMPDIR:-/tmp}/dul-eval-bench
mkdir -p "$dir"
/usr/bin/python3 - "$dir" <<'EOF'
import os, sys
import numpy as np
d = sys.argv[1]
rng = np.random.default_rng(0)
def side(name, places, per, dim=4096):
    if os.path.exists(f"{d}/{name}.npy"):
        return
    labels = np.repeat(np.arange(places), per).astype(np.int64)
    x = rng.standard_normal((labels.size, dim), dtype=np.float32)
    np.save(f"{d}/{name}.npy", x)
    np.save(f"{d}/{name}_labels.npy", labels)
side("drone", 701, 54)          # 37,854 queries of the 701 test places
side("satellite", 951, 1)       # 951 satellites (250 distractor places)
side("satellite_test", 701, 1)  # the 701 test places' satellites: the satellite -> drone queries
side("drone_gallery", 951, 54)  # 51,354 drone images of the 951 places
EOF

median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }

gemm_s() {  # the median over $runs of one float32 GEMM q @ g.T, in seconds
  /usr/bin/python3 - "$dir/$1.npy" "$dir/$2.npy" "$runs" <<'EOF'
import sys, time
import numpy as np
q, g = np.load(sys.argv[1]), np.load(sys.argv[2])
t = []
for _ in range(int(sys.argv[3])):
    s = time.perf_counter(); q @ g.T; t.append(time.perf_counter() - s)
print(sorted(t)[len(t) // 2])
EOF
}

dul_s() {  # the median over $runs of the whole process, in seconds
  for _ in $(seq "$runs"); do
    s=$(date +%s.%N)
    "$dul" eval-descriptors --query "$dir/$1.npy" --query-labels "$dir/$1_labels.npy" \
      --gallery "$dir/$2.npy" --gallery-labels "$dir/$2_labels.npy" > /dev/null
    e=$(date +%s.%N)
    awk -v s="$s" -v e="$e" 'BEGIN {print e - s}'
  done | median
}

for pair in "drone satellite" "satellite_test drone_gallery"; do
  set -- $pair
  g=$(gemm_s "$1" "$2")
  t=$(dul_s "$1" "$2")
  awk -v p="$1 -> $2" -v t="$t" -v g="$g" 'BEGIN {
    goal = 1.5 * g + 0.5
    printf "%-28s dul eval-descriptors %6.2f s   numpy GEMM %6.2f s   ratio %.2f   goal <= %.2f s: %s\n",
           p, t, g, t / g, goal, (t <= goal ? "met" : "not met") }'
done
