#!/usr/bin/env bash
# Start-up through the router `dul` (which runs dul-lite, without LibTorch, for the commands
# that need no tensors) against `dul-torch` (which loads LibTorch) on the same command lines,
# and /bin/true as the floor of starting any process. The last row is a command the router
# hands to dul-torch: what routing costs. Prints the median wall time of each and the ratio.
#   bench/startup.sh [runs]        (default 5)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
runs=${1:-5}
bin=build/${DUL_PRESET:-release}/apps
[[ -x $bin/dul && -x $bin/dul-torch ]] || { echo "startup: $bin/dul and $bin/dul-torch not built" >&2; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 - "$tmp/w.safetensors" <<'PY'
import json, struct, sys
h = json.dumps({"a.weight": {"dtype": "F32", "shape": [2, 3], "data_offsets": [0, 24]}}).encode()
open(sys.argv[1], "wb").write(struct.pack("<Q", len(h)) + h + bytes(24))
PY
mkdir -p "$tmp/u/train/drone/0001" "$tmp/u/train/satellite/0001" "$tmp/u/test"

median_s() {  # median wall seconds over $runs of the command line "$@"
  for _ in $(seq "$runs"); do
    local t0 t1; t0=$(date +%s%N); "$@" >/dev/null 2>&1 || true; t1=$(date +%s%N)
    echo $(( (t1 - t0) / 1000 ))
  done | sort -n | awk '{a[NR]=$1} END {printf "%.3f", ((NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2) / 1e6}'
}

printf '%-40s %9s %9s %7s\n' command "dul (s)" "torch (s)" ratio
floor=$(median_s /bin/true)
for args in "--help" "plugins" "config builtin:configs/demo/train.yaml" "config --schema all" \
            "data check --root $tmp/u --quick" "weights inspect $tmp/w.safetensors" "train --help (handed on)"; do
  args=${args% (handed on)}
  # shellcheck disable=SC2086
  f=$(median_s "$bin/dul" $args); t=$(median_s "$bin/dul-torch" $args)
  printf '%-40s %9s %9s %7s\n' "${args%% $tmp*}" "$f" "$t" "$(awk -v f="$f" -v t="$t" 'BEGIN {printf "%.1fx", t / f}')"
done
echo "floor: /bin/true $floor s; goal: every command dul-lite runs under 0.3 s"
