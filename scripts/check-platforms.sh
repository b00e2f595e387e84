#!/usr/bin/env bash
# Runs the README's test command from a clean clone of the committed state (HEAD) in a fresh
# Debian 12 and a fresh Debian 13 root (../shared/tools/fresh-debian-run.sh), one after the
# other (they share the cores), and prints one line per platform.
#   scripts/check-platforms.sh                  # both
#   scripts/check-platforms.sh trixie           # one: bookworm (Debian 12) or trixie (Debian 13)
# Debian 13 builds with the `strict` preset (no precompiled header, no unity batches, -Werror):
# its libstdc++ 14 includes less transitively, so a missing #include shows there first.
# DUL_CHECK_STRICT=0 builds Debian 13 with `release` instead (about half the build time).
# FRESH_BASE (default /var/tmp/dul-fresh) keeps each suite's debootstrapped base root between runs;
# the logs go to $FRESH_BASE/<suite>.log. Exit 0 when every platform passed. Needs root.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tool="$here/../shared/tools/fresh-debian-run.sh"
[[ -x "$tool" || -f "$tool" ]] || { echo "check-platforms: $tool not found"; exit 2; }
base=${FRESH_BASE:-/var/tmp/dul-fresh}
suites=("$@")
[[ ${#suites[@]} -eq 0 ]] && suites=(bookworm trixie)
status=0
for suite in "${suites[@]}"; do
  case $suite in
    bookworm) name="Debian 12"; cmd="./dul test" ;;
    trixie) name="Debian 13"; cmd="DUL_PRESET=$([[ ${DUL_CHECK_STRICT:-1} == 0 ]] && echo release || echo strict) ./dul test" ;;
    *) echo "check-platforms: unknown suite '$suite' (bookworm or trixie)"; exit 2 ;;
  esac
  mkdir -p "$base/$suite"
  log="$base/$suite.log"
  start=$SECONDS
  FRESH_BASE="$base/$suite" DEBIAN_SUITE=$suite bash "$tool" "$here" "$cmd" "$log" >/dev/null
  rc=$?
  took=$((SECONDS - start))
  torch=$(grep -m1 -o 'LibTorch [0-9.]* ([^)]*)' "$log" 2>/dev/null || echo "LibTorch ?")
  summary=$(grep -E 'tests passed, [0-9]+ tests failed out of [0-9]+' "$log" 2>/dev/null | tail -n1)
  [[ -z "$summary" ]] && summary="no test summary (see the log)"
  verdict=$([[ $rc -eq 0 ]] && echo PASS || echo "FAIL (exit $rc)")
  echo "$name ($suite), $torch: $verdict: $summary; ${took} s; log $log"
  [[ $rc -eq 0 ]] || status=1
done
exit $status
