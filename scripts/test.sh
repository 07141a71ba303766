#!/usr/bin/env bash
# The README's test command: installs what is needed, fetches the real data, builds, and runs the
# whole test suite. Usage: scripts/test.sh [extra ctest arguments]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
"$root/scripts/build.sh" dev
cd "$root"
ctest --preset dev -j "$(nproc)" "$@"
