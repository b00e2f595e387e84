#!/usr/bin/env bash
# Regenerates docs/config-reference.md from the schemas compiled into dul (a test checks that
# the committed file is current).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$here/build/${DUL_PRESET:-release}/apps/dul" config --schema all --markdown > "$here/docs/config-reference.md"
