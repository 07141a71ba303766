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
out="$root/out"
mkdir -p "$out" "$root/.cache/models"
model="$root/.cache/models/franck.ftd"

echo
echo "== ftd-probe: the cameras of this machine"
"$bin/tools/ftd-probe"
echo
echo "== ftd-probe: 120 frames of franck.mp4 through the fake camera, with faults"
"$bin/tools/ftd-probe" --no-libcamera --frames 120 \
    --capture "replay:${FTD_DATA_DIR:-$root/.cache/data}/franck.mp4?faults=drop=0.05,dup@30,stall=300@60,seed=2"
echo
if [ -f "$model" ] && [ "$model" -nt "$bin/tools/ftd-train" ]; then
    echo "== ftd-train: reusing $model"
else
    echo "== ftd-train: learning the FTD model from franck.mp4"
    "$bin/tools/ftd-train" --clip .cache/data/franck.mp4 --out "$model"
fi

echo
echo "== ftd-eval: held-out evaluation on franck.mp4 (block protocol)"
"$bin/tools/ftd-eval" --clip .cache/data/franck.mp4 --max-frames 600 --report "$out/eval-franck"
echo
echo "Look at $out/eval-franck/contact.png (real | geometry-only | FTD | oracle) and fig5.png."
