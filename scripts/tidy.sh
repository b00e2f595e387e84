#!/usr/bin/env bash
# clang-tidy with the checks in .clang-tidy, file by file.
#   scripts/tidy.sh                 every source of ours (about an hour on 2 cores)
#   scripts/tidy.sh FILE.cc ...     those files
# Not run by .ci/run (its time); run it on the files a change touches. The release build's
# database lists unity batches, not files, so this configures the strict preset (one command per
# source, no precompiled header) once, without building it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
db=build/strict/compile_commands.json
[[ -f "$db" ]] || cmake --preset strict >/dev/null
tidy=$(command -v clang-tidy || true)
[[ -n "$tidy" ]] || { echo "tidy: clang-tidy is not installed (scripts/install-deps.sh)" >&2; exit 1; }
if [[ $# -gt 0 ]]; then
  files=("$@")
else
  mapfile -t files < <(git ls-files '*.cc' | grep -E '^(apps|core|datasets|geometry|priors|modules|losses|retrieval|experiments)/')
fi
status=0
for f in "${files[@]}"; do
  "$tidy" -p build/strict --quiet "$f" 2>/dev/null || status=1
done
exit $status
