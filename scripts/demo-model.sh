#!/usr/bin/env bash
# The FTD model the demo and the soak run on: learned by ftd-train from franck.mp4 (600 key-frames
# spread over the clip) into .cache/models/franck-demo.ftd, and reused while it is newer than the ftd-train
# that would make it. Prints the model's path on stdout (ftd-train's progress goes to stderr).
# franck alone: a model from franck + cap12 + cap13 (all a fresh machine has) learnt worse and
# transferred blotchier texture (README, "The fringe: a hair margin, and a gain of 2").
# Usage: scripts/demo-model.sh BUILD_DIR     (e.g. build/dev; needs BUILD_DIR/tools/ftd-train)
set -euo pipefail
# -h/--help prints the comment above and nothing else (no build, no install).
case "${1:-}" in -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;; esac
root=$(cd "$(dirname "$0")/.." && pwd)
[ $# -eq 1 ] || { echo "usage: scripts/demo-model.sh BUILD_DIR" >&2; exit 2; }
train="$1/tools/ftd-train"
[ -x "$train" ] || { echo "demo-model: no $train (build first: scripts/build.sh)" >&2; exit 1; }
data="${FTD_DATA_DIR:-$root/.cache/data}"
model="$root/.cache/models/franck-demo.ftd"
mkdir -p "$root/.cache/models"
if [ -f "$model" ] && [ "$model" -nt "$train" ]; then
    echo "== ftd-train: reusing $model" >&2
else
    echo "== ftd-train: learning the FTD model from franck.mp4 (600 key-frames over the clip)" >&2
    tmp="$root/.cache/models/.franck-demo.$$.ftd"
    # Written aside and renamed, so a run that is reading the cached model never sees half a file.
    "$train" --clip "$data/franck.mp4" --out "$tmp" --max-frames 600 >&2
    mv -f "$tmp" "$model"
fi
echo "$model"
