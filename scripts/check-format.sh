#!/usr/bin/env bash
# The tree against .clang-format: lists every file clang-format would change and exits 1 if any.
#   scripts/check-format.sh          check (what .ci/run runs)
#   scripts/check-format.sh --fix    format those files in place
# The tree is formatted with clang-format 14 (Debian 12's, what CI runs). Another major version
# formats some constructs differently, so there the check reports that it was skipped and exits 0
# (Debian 13 ships 19); --fix refuses it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
want=14
fmt=$(command -v clang-format-$want || command -v clang-format || true)
[[ -n "$fmt" ]] || { echo "check-format: clang-format is not installed (scripts/install-deps.sh)" >&2; exit 1; }
major=$("$fmt" --version | sed -n 's/.*version \([0-9]*\).*/\1/p')
if [[ "$major" != "$want" ]]; then
  [[ "${1:-}" == --fix ]] && { echo "check-format: --fix needs clang-format $want, found $major" >&2; exit 1; }
  echo "check-format: skipped (clang-format $major; the tree is formatted with $want)"
  exit 0
fi
mapfile -t files < <(git ls-files '*.cc' '*.h' | grep -v '^third_party/')
if [[ "${1:-}" == --fix ]]; then
  "$fmt" -i "${files[@]}"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [[ ${#bad[@]} -gt 0 ]]; then
  printf 'check-format: not formatted (scripts/check-format.sh --fix):\n' >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "check-format: ${#files[@]} files formatted"
