#!/usr/bin/env bash
# ftd-puppet's reload as systemd sees it: the watchdog keeps being pinged while a SIGHUP reload
# loads (it takes seconds: dlib's model, the portrait's enrolment), and a SIGTERM that comes
# during a reload stops the daemon within a second with its files finished.
# Usage: reload.sh BUILD_DIR DATA_DIR MODEL WORK_DIR
set -euo pipefail
build=$(realpath "$1"); data=$(realpath "$2"); model=$(realpath "$3"); work=$(realpath -m "$4")
bin=$build/firmware/ftd-puppet
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; cat "$work/log.txt" 2>/dev/null | tail -20; exit 1; }
cat >"$work/config.json" <<JSON
{"source": {"uri": "replay:$data/cap13_edit2.mp4?loop=1&realtime=1"},
 "avatar": {"model": "$model", "target": "$data/joconde.jpg"},
 "http": {"port": 0}, "output": {"video": "$work/avatar.mp4", "fap": "$work/avatar.fap"}}
JSON
"$build/tests/ftd_notify_sink" "$work/notify.sock" >"$work/notify.txt" &
sink=$!
trap 'kill $sink ${pid:-} 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -S "$work/notify.sock" ] && break; sleep 0.1; done
# WATCHDOG_USEC=1 s: the daemon pings every half of it.
NOTIFY_SOCKET=$work/notify.sock WATCHDOG_USEC=1000000 "$bin" --config "$work/config.json" >"$work/log.txt" 2>&1 &
pid=$!
# Up to 60 s for the start (dlib's model loads first; slow under ASan or on a loaded machine).
for _ in $(seq 600); do grep -q "READY=1" "$work/notify.txt" && break; sleep 0.1; done
grep -q "READY=1" "$work/notify.txt" || fail "no READY=1"
sleep 1.5
kill -HUP $pid
for _ in $(seq 300); do grep -q "reload: applied" "$work/log.txt" && break; sleep 0.1; done
grep -q "reload: applied" "$work/log.txt" || fail "the reload was not applied"
sleep 1
# The longest silence of the watchdog, from READY to now (the reload included).
gap=$(awk '/WATCHDOG=1/ { if (last != "" && $1 - last > max) max = $1 - last; last = $1 } END { print max + 0 }' "$work/notify.txt")
pings=$(grep -c "WATCHDOG=1" "$work/notify.txt")
reload_ms=$(awk '/RELOADING=1/ { a = $1 } /READY=1/ && a { b = $1 } END { print b - a }' "$work/notify.txt")
echo "watchdog: $pings pings, longest gap $gap ms; the reload took $reload_ms ms"
[ "$pings" -ge 4 ] || fail "only $pings watchdog pings"
[ "$gap" -lt 1000 ] || fail "the watchdog went $gap ms without a ping (WatchdogSec would restart the daemon)"

# A stop during a reload: within a second, and the outputs are whole.
kill -HUP $pid
sleep 0.3
grep -q "reload: reading" "$work/log.txt" || fail "no second reload"
t0=$(date +%s%N)
kill -TERM $pid
set +e; wait $pid; code=$?; set -e
t1=$(date +%s%N)
pid=""
ms=$(( (t1 - t0) / 1000000 ))
echo "SIGTERM during a reload: exit $code in $ms ms"
[ "$code" = 0 ] || fail "exit $code after SIGTERM"
[ "$ms" -lt 1000 ] || fail "SIGTERM during a reload took $ms ms"
grep -q "the reload in progress is abandoned" "$work/log.txt" || fail "the abandoned reload is not logged"
frames=$(ffprobe -v error -count_frames -select_streams v -show_entries stream=nb_read_frames -of csv=p=0 "$work/avatar.mp4")
[ "$frames" -gt 10 ] || fail "video has $frames frames"
"$build/tools/ftd-fap" --check "$work/avatar.fap" || fail "the .fap is not valid"
echo "ok: video $frames frames"
