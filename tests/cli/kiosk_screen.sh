#!/usr/bin/env bash
# The kiosk's own screen, for real: ftd-puppet under Xvfb (an 800x480 X screen, as a small kiosk
# panel) with output.display on SDL's x11 driver, driven by a looping real-time replay of cap13.
#  1. A screenshot of the X screen (ffmpeg x11grab) is the avatar the daemon streams: its SSIM
#     against an avatar frame from /stream.mjpg, letter-boxed the same way, is high, and against
#     the mirrored frame (which a wrong, flipped or missing picture would be nearer) clearly lower.
#  2. The operator's controls: without the token a switch is refused (401); with it the target
#     becomes the mirrored portrait of a portraits folder and the screen shows that one;
#     recalibrate forgets the visitor, who is then driven again.
# Leaves the screenshots in WORK_DIR. Usage: kiosk_screen.sh BIN_DIR DATA_DIR MODEL WORK_DIR
set -euo pipefail
bin=$(realpath "$1")/ftd-puppet; data=$(realpath "$2"); model=$(realpath "$3"); work=$(realpath -m "$4")
rm -rf "$work"; mkdir -p "$work/portraits"
fail() { echo "FAIL: $*"; tail -20 "$work/log.txt" 2>/dev/null; exit 1; }
for c in Xvfb ffmpeg curl; do command -v $c >/dev/null || fail "$c is not installed (scripts/debian-packages.txt)"; done

cp "$data/joconde.jpg" "$work/portraits/mona.jpg"
ffmpeg -loglevel error -i "$data/joconde.jpg" -vf hflip "$work/portraits/mona-mirrored.jpg"
token=kiosk-test-token-$(date +%s%N)
echo "$token" >"$work/token"

# A free display number: the lowest without an X lock file.
n=90; while [ -e /tmp/.X$n-lock ]; do n=$((n + 1)); done
Xvfb :$n -screen 0 800x480x24 -nolisten tcp >"$work/xvfb.txt" 2>&1 &
xpid=$!
: >"$work/log.txt"
pid=""
trap 'kill $pid $xpid 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -e /tmp/.X11-unix/X$n ] && break; sleep 0.1; done
[ -e /tmp/.X11-unix/X$n ] || fail "Xvfb did not start"

DISPLAY=:$n "$bin" --config "$(dirname "$0")/../../config/ftd-puppet.json" \
    --set tracker.landmarks=/usr/share/dlib/shape_predictor_68_face_landmarks.dat \
    --set output.display=true --set output.display_driver=x11 --set output.display_banner=false \
    --set "http.control_token_file=$work/token" --set "avatar.targets_dir=$work/portraits" \
    --source "replay:$data/cap13_edit2.mp4?loop=1&realtime=1" --model "$model" \
    --target "$work/portraits/mona.jpg" --port 0 >"$work/log.txt" 2>&1 &
pid=$!
port=""
for _ in $(seq 150); do
    port=$(sed -n 's|.*status page: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/log.txt")
    [ -n "$port" ] && break; sleep 0.1
done
[ -n "$port" ] || fail "no status page URL"
grep -q "output.display: 800x480 through SDL's x11 driver" "$work/log.txt" || fail "the display did not open on the X screen"
url=http://127.0.0.1:$port

# One avatar JPEG from the stream, letter-boxed to the screen as composeScreen() does.
frame() {
    curl -s --max-time 1 "$url/stream.mjpg" >"$work/stream.bin" || true
    python3 - "$work/stream.bin" "$1" <<'PY'
import sys
b = open(sys.argv[1], 'rb').read()
# The last whole picture of the second: the first may be the one published before (the page's
# JPEGs are made only while someone watches).
e = b.rfind(b'\xff\xd9'); s = b.rfind(b'\xff\xd8', 0, e)
if s < 0 or e < 0: sys.exit('no JPEG in the stream')
open(sys.argv[2], 'wb').write(b[s:e + 2])
PY
}
shot() { DISPLAY=:$n ffmpeg -loglevel error -y -f x11grab -video_size 800x480 -i :$n -frames:v 1 "$1"; }
box='scale=800:480:force_original_aspect_ratio=decrease,pad=800:480:(ow-iw)/2:(oh-ih)/2:black'
# SSIM of picture $1 against frame $2 letter-boxed (mirrored with $3 = hflip).
ssim() {
    ffmpeg -loglevel info -i "$1" -i "$2" -lavfi "[1]${3:+$3,}$box,format=rgb24[r];[0]format=rgb24[s];[s][r]ssim" \
        -f null - 2>&1 | sed -n 's/.*SSIM.* All:\([0-9.]*\).*/\1/p'
}
for _ in $(seq 100); do grep -q -- "-> driving" "$work/log.txt" && break; sleep 0.1; done
sleep 1
frame "$work/avatar.jpg"; shot "$work/screen.png"
same=$(ssim "$work/screen.png" "$work/avatar.jpg"); flipped=$(ssim "$work/screen.png" "$work/avatar.jpg" hflip)
echo "screen vs avatar frame: SSIM $same (mirrored: $flipped)"
python3 -c "import sys; s,f=float('$same'),float('$flipped'); sys.exit(0 if s>=0.8 and s-f>=0.1 else 1)" \
    || fail "the screen does not show the avatar (SSIM $same, mirrored $flipped)"

# The operator switches the portrait: refused without the token, done with it.
code=$(curl -s -o /dev/null -w '%{http_code}' -X POST --data-binary mona-mirrored.jpg "$url/control/target")
[ "$code" = 401 ] || fail "a switch without the token answered $code, not 401"
code=$(curl -s -o "$work/switch.txt" -w '%{http_code}' -X POST -H "Authorization: Bearer $token" \
    --data-binary ../token "$url/control/target")
[ "$code" = 404 ] || fail "a path out of the portraits folder answered $code, not 404"
code=$(curl -s -o "$work/switch.txt" -w '%{http_code}' -X POST -H "Authorization: Bearer $token" \
    --data-binary mona-mirrored.jpg "$url/control/target")
[ "$code" = 202 ] || fail "the switch answered $code: $(cat "$work/switch.txt")"
for _ in $(seq 150); do grep -q "reload: applied" "$work/log.txt" && break; sleep 0.1; done
grep -q "reload: applied" "$work/log.txt" || fail "the new portrait was not applied"
curl -s "$url/status.json" | grep -q '"target":"[^"]*mona-mirrored.jpg"' || fail "status.json does not name the new target"
sleep 1
shot "$work/screen-switched.png"
# Now the screen is the mirrored portrait: nearer the old frame mirrored than as it was.
now=$(ssim "$work/screen-switched.png" "$work/avatar.jpg" hflip); old=$(ssim "$work/screen-switched.png" "$work/avatar.jpg")
echo "after the switch: SSIM to the old frame mirrored $now, as it was $old"
python3 -c "import sys; n,o=float('$now'),float('$old'); sys.exit(0 if n-o>=0.1 else 1)" \
    || fail "the screen did not change to the mirrored portrait (SSIM $now vs $old)"
# Recalibrate: the visitor is forgotten, and measured afresh (waiting, then driving again).
code=$(curl -s -o /dev/null -w '%{http_code}' -X POST -H "Authorization: Bearer $token" "$url/control/recalibrate")
[ "$code" = 202 ] || fail "recalibrate answered $code"
for _ in $(seq 100); do
    sed -n '/recalibrate: the visitor is forgotten/,$p' "$work/log.txt" | grep -q -- "-> waiting" &&
        sed -n '/recalibrate: the visitor is forgotten/,$p' "$work/log.txt" | grep -q -- "-> driving" && break
    sleep 0.1
done
sed -n '/recalibrate: the visitor is forgotten/,$p' "$work/log.txt" | grep -q -- "-> driving" ||
    fail "after recalibrate the visitor was not driven again"
echo "ok: recalibrate forgot the visitor: $(sed -n '/recalibrate: the visitor is forgotten/,$p' "$work/log.txt" | grep -o 'state: .*' | tr '\n' ' ')"
kill -TERM $pid; wait $pid || fail "ftd-puppet exited $?"
pid=""
echo "ok: the kiosk screen shows the avatar and follows the operator's switch"
