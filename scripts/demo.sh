#!/usr/bin/env bash
# The README's main command: installs what is needed, fetches the real data, builds, and runs the
# main job. Usage: scripts/demo.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
"$root/scripts/build.sh" dev
bin="$root/build/dev"
cd "$root"
echo
echo "== ftd-fap: summary of a hand-written smile"
"$bin/tools/ftd-fap" tests/data/smile.fap
