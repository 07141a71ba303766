#!/usr/bin/env bash
# The README's first command: sets everything up (packages, the clips, the build), trains (or
# reuses a cached) FTD model from franck.mp4, and runs the device daemon ftd-puppet on a
# real-time replay of cap13 (a different person from the model's performer) driving the Mona
# Lisa. While it runs the status page is at the printed URL; it ends when the clip ends and
# leaves out/demo/avatar.mp4, avatar.fap and contact.png (the face in every 25th avatar frame).
# Usage: scripts/demo.sh [--live]     (--live loops the clip until Ctrl-C)
set -euo pipefail
# -h/--help prints the comment above and nothing else (no build, no install).
case "${1:-}" in -h|--help) sed -n '2,/^set -euo/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0 ;; esac
root=$(cd "$(dirname "$0")/.." && pwd)
live=0
[ "${1:-}" = "--live" ] && live=1
"$root/scripts/install-deps.sh"
"$root/scripts/fetch-data.sh"
"$root/scripts/build.sh" dev
bin="$root/build/dev"
data="${FTD_DATA_DIR:-$root/.cache/data}"
cd "$root"
out="$root/out/demo"
mkdir -p "$out"
model=$("$root/scripts/demo-model.sh" "$bin")

uri="replay:$data/cap13_edit2.mp4?realtime=1"
[ "$live" = 1 ] && uri="$uri&loop=1"
port=${FTD_DEMO_PORT:-8080}
echo
echo "== ftd-puppet: cap13 drives the Mona Lisa"
echo "   status page: http://127.0.0.1:$port/   (the daemon logs its state changes below)"
"$bin/firmware/ftd-puppet" --config "$root/config/ftd-puppet.json" \
    --source "$uri" --model "$model" --target "$data/joconde.jpg" --port "$port" \
    --video "$out/avatar.mp4" --fap "$out/avatar.fap"

echo
echo "== contact sheet of the avatar video (the face, once a second)"
ffmpeg -v error -y -i "$out/avatar.mp4" \
    -vf "select=not(mod(n\,25)),crop=iw*0.44:ih*0.30:iw*0.28:ih*0.10,scale=160:-2,tile=8x4:padding=2" \
    -frames:v 1 "$out/contact.png"
echo "Look at $out/contact.png and $out/avatar.mp4 (FAPs in $out/avatar.fap)."
