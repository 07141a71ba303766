#!/usr/bin/env bash
# The README's test command: installs what is needed, fetches the real data, builds, and runs the
# whole test suite. Usage: scripts/test.sh [extra ctest arguments]
set -euo pipefail
# -h/--help prints the comment above and nothing else (no build, no install).
case "${1:-}" in -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;; esac
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
"$root/scripts/build.sh" dev
cd "$root"
ctest --preset dev -j "$(nproc)" "$@"
