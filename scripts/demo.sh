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
echo
echo "== ftd-probe: the cameras of this machine"
"$bin/tools/ftd-probe"
echo
echo "== ftd-probe: 120 frames of franck.mp4 through the fake camera, with faults"
"$bin/tools/ftd-probe" --no-libcamera --frames 120 \
    --capture "replay:${FTD_DATA_DIR:-$root/.cache/data}/franck.mp4?faults=drop=0.05,dup@30,stall=300@60,seed=2"
