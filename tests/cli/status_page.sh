#!/usr/bin/env bash
# The status page in headless Chromium (Debian's chromium) against a running ftd-puppet on a
# looping replay of cap13: the page loads, its script fills in the state and the counters from
# /status.json, and the browser's <img src=/stream.mjpg> keeps receiving frames (counted by the
# server while the browser is on the page). Leaves a screenshot in WORK_DIR/status_page.png.
# Then page_restart.py: the page at 800x480 and at phone width, and through a daemon restart.
# Usage: status_page.sh BIN_DIR DATA_DIR MODEL WORK_DIR
set -euo pipefail
bin=$(realpath "$1")/ftd-puppet; data=$(realpath "$2"); model=$(realpath "$3"); work=$(realpath -m "$4")
rm -rf "$work"; mkdir -p "$work"
: >"$work/log.txt"  # polled for the URL at once: it must exist before the daemon writes it
fail() { echo "FAIL: $*"; cat "$work/log.txt" 2>/dev/null | tail -20; exit 1; }
command -v chromium >/dev/null || fail "chromium is not installed (scripts/debian-packages.txt)"

"$bin" --config "$(dirname "$0")/../../config/ftd-puppet.json" \
    --set tracker.landmarks=/usr/share/dlib/shape_predictor_68_face_landmarks.dat \
    --source "replay:$data/cap13_edit2.mp4?loop=1&realtime=1" --model "$model" \
    --target "$data/joconde.jpg" --port 0 >"$work/log.txt" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
port=""
# Up to 60 s for the start (dlib's model loads first): under ASan or on a loaded machine it takes
# well over the 10 s this waited before; what is tested here comes after.
for _ in $(seq 600); do
    port=$(sed -n 's|.*status page: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/log.txt")
    [ -n "$port" ] && break; sleep 0.1
done
[ -n "$port" ] || fail "no status page URL"
url=http://127.0.0.1:$port/
# Let the visitor be calibrated so the page shows a driven avatar.
for _ in $(seq 80); do grep -q -- "-> driving" "$work/log.txt" && break; sleep 0.1; done

sent() { curl -sf --max-time 5 "${url}metrics" | sed -n 's/^ftd_stream_frames_sent_total //p'; }
chrome() {
    local profile; profile=$(mktemp -d)
    timeout 60 chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
        --disable-background-networking --disable-component-update --disable-sync \
        --user-data-dir="$profile" --window-size=1200,900 --virtual-time-budget=4000 "$@" 2>/dev/null
    rm -rf "$profile"
}
before=$(sent)
dom=$(chrome --dump-dom "$url")
after=$(sent)
echo "$dom" | grep -q '<img id="avatar"' || fail "the page did not load"
state=$(echo "$dom" | sed -n 's|.*<span id="state" class="[a-z_]*">\([a-z_]*\)</span>.*|\1|p')
case "$state" in
    waiting|calibrating|driving|face_lost) echo "ok: the page shows state '$state'" ;;
    *) fail "state on the page: '$state'" ;;
esac
output=$(echo "$dom" | sed -n 's|.*<td id="output">\([0-9]*\)</td>.*|\1|p')
[ -n "$output" ] && [ "$output" -gt 0 ] || fail "frames output on the page: '$output'"
bars=$(echo "$dom" | grep -o '</td><td><div class="bar">' | wc -l)
[ "$bars" = 31 ] || fail "$bars FAP bars, wanted 31"
# A few seconds on the page at 25 fps (two streams): 34 to 63 parts measured on a quiet machine;
# a stalled stream sends one part or none. The bound is low because Chromium's 4 s are virtual
# time, which a loaded machine (CI running tests in parallel) gives far fewer real frames in.
frames=$((after - before))
[ "$frames" -ge 3 ] || fail "the browser received $frames stream frames in 4 s of virtual time"
echo "ok: the browser received $frames MJPEG frames while on the page, $output frames output"
chrome --screenshot="$work/status_page.png" "$url" >/dev/null
[ -s "$work/status_page.png" ] || fail "no screenshot"
echo "ok: screenshot $work/status_page.png"
kill -TERM $pid; wait $pid
trap - EXIT
# The page through a daemon restart, at a kiosk panel's size and a phone's (WebDriver).
python3 "$(dirname "$0")/page_restart.py" "$(dirname "$bin")" "$data" "$model" "$work/restart"

