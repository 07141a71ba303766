#!/usr/bin/env bash
# ftd-puppet as a user (and systemd) runs it: bad configs each give their one line and exit 2;
# a run on a looping replay of cap13 serves its routes, survives a bad SIGHUP (keeps running,
# logs why), applies a good one, and stops on SIGTERM within a second with its video finished;
# then two processes, one capturing cap13 and sending its FAPs over UDP, one rendering them.
# Usage: ftd_puppet.sh BIN_DIR DATA_DIR MODEL WORK_DIR
set -euo pipefail
bin=$(realpath "$1")/ftd-puppet; data=$(realpath "$2"); model=$(realpath "$3"); work=$(realpath -m "$4")
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
lm=/usr/share/dlib/shape_predictor_68_face_landmarks.dat

good="$work/good.json"
cat >"$good" <<JSON
{"source": {"uri": "replay:$data/cap13_edit2.mp4?loop=1&realtime=1"},
 "tracker": {"landmarks": "$lm"},
 "avatar": {"model": "$model", "target": "$data/joconde.jpg"},
 "http": {"port": 0}, "output": {"video": "$work/avatar.mp4", "fap": "$work/avatar.fap"}}
JSON

# Bad configs: FILE-CONTENT-OR-OVERRIDE | expected line
check_bad() {  # $1: extra args, $2: expected stderr line
    set +e
    out=$("$bin" --config "$good" $1 2>&1 >/dev/null); code=$?
    set -e
    [ "$code" = 2 ] || fail "$1: exit $code, wanted 2 ($out)"
    [ "$out" = "$2" ] || fail "$1: got '$out', wanted '$2'"
    echo "ok: $1 -> $2"
}
check_bad "--set tracker.redetect_every=-3" "config: tracker.redetect_every: expected an integer >= 1, got -3"
check_bad "--set tracker.redetectevery=3" "config: tracker.redetectevery: unknown key"
check_bad "--set http.port=\"80\"" "config: http.port: expected an integer in [0, 65535], got \"80\""
check_bad "--port 99999" "config: http.port: expected an integer in [0, 65535], got 99999"
check_bad "--model $work/none.ftd" "config: avatar.model: no such file: $work/none.ftd"
check_bad "--source udp:localhost:x" "config: source.uri: udp:localhost:x: expected [HOST:]PORT, got 'localhost:x'"
check_bad "--set avatar.method=liu" "config: avatar.method: expected one of ftd, geometry, got \"liu\""
set +e; out=$("$bin" --config "$work/absent.json" 2>&1); code=$?; set -e
[ "$code" = 2 ] && [[ "$out" == "config: $work/absent.json: cannot read"* ]] || fail "absent file: $code $out"
echo '{"http": {"port": 1,}}' >"$work/broken.json"
set +e; out=$("$bin" --config "$work/broken.json" 2>&1); code=$?; set -e
[ "$code" = 2 ] && [[ "$out" == "config: $work/broken.json: parse error at line 1"* ]] || fail "broken json: $code $out"
"$bin" --config "$good" --check | grep -q ": ok$" || fail "--check"
# --set repeats, and the last of the same key wins.
"$bin" --config "$good" --set http.port=1 --set http.port=0 --set tracker.redetect_every=3 --check | grep -q ": ok$" \
    || fail "repeated --set"

# A run: routes, reloads, SIGTERM.
# The log exists before the daemon starts: the URL is polled from it at once (a slow fork would
# otherwise leave sed no file to read, which ends the script under set -e).
: >"$work/log.txt"
"$bin" --config "$good" >"$work/log.txt" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
port=""
# Up to 60 s for each start (dlib's model loads first; slow under ASan or on a loaded machine).
for _ in $(seq 600); do
    port=$(sed -n 's|.*status page: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/log.txt")
    [ -n "$port" ] && break; sleep 0.1
done
[ -n "$port" ] || { cat "$work/log.txt"; fail "no status page URL logged"; }
url=http://127.0.0.1:$port
curl -sf --max-time 5 "$url/healthz" | grep -q '^ok' || fail "/healthz"
# /metrics is read whole before grep: with pipefail, grep -q quitting at its first line would fail
# curl (SIGPIPE) on a body longer than one write.
metrics=$(curl -sf --max-time 5 "$url/metrics") || fail "/metrics"
grep -q '^ftd_frames_captured_total ' <<<"$metrics" || fail "/metrics"
curl -s --max-time 5 -o /dev/null -w '%{http_code}' "$url/nope" | grep -q 404 || fail "404"
# Two viewers at once get JPEG parts.
curl -s --max-time 2 "$url/stream.mjpg" -o "$work/s1.bin" || true &
curl -s --max-time 2 "$url/stream.mjpg" -o "$work/s2.bin" || true
wait %2 2>/dev/null || true
sleep 0.2
for s in s1 s2; do
    n=$(grep -a -c 'Content-Type: image/jpeg' "$work/$s.bin" || true)
    [ "$n" -ge 3 ] || fail "viewer $s got $n JPEG parts"
done
# A bad reload keeps running; a good one applies.
cp "$good" "$work/good.bak"
sed -i 's/"port": 0}/"port": 0, "max_clients": 0}/' "$good"
kill -HUP $pid; sleep 1.5
grep -q "reload: kept the running setup: config: http.max_clients: expected an integer in \[1, 256\], got 0" "$work/log.txt" \
    || { cat "$work/log.txt"; fail "bad reload not logged"; }
curl -sf --max-time 5 "$url/healthz" >/dev/null || fail "not running after a bad reload"
cp "$work/good.bak" "$good"
kill -HUP $pid
# A reload loads dlib's model and enrols the portrait: 3-4 s on an idle machine, 14-18 s were
# measured on a shared one (load 17 on 2 cores), before and after the reload thread.
for _ in $(seq 300); do grep -q "reload: applied" "$work/log.txt" && break; sleep 0.1; done
grep -q "reload: applied" "$work/log.txt" || fail "good reload not applied"
metrics=$(curl -sf --max-time 5 "$url/metrics") || fail "/metrics"
grep -q '^ftd_config_reloads_total 1' <<<"$metrics" || fail "reload count"
# SIGTERM: stops within a second, the video and .fap finished.
sleep 1
t0=$(date +%s%N)
kill -TERM $pid
wait $pid; code=$?
t1=$(date +%s%N)
trap - EXIT
ms=$(( (t1 - t0) / 1000000 ))
cat "$work/log.txt"
[ "$code" = 0 ] || fail "exit $code after SIGTERM"
# The daemon's own stop (which it logs) is held to 1 s everywhere. The process's exit is too,
# except under ASan (the asan test preset sets FTD_SANITIZER): there the sanitizer's own work at
# exit (its leak check of the whole heap among it) added about a second (measured: the daemon
# stopped in 682 ms, the process exited after 1715 ms).
stopped=$(sed -n 's/.*stopped in \([0-9]*\) ms.*/\1/p' "$work/log.txt" | tail -1)
[ -n "$stopped" ] && [ "$stopped" -lt 1000 ] || fail "the daemon logged no stop within 1 s (${stopped:-none} ms)"
bound=1000; [ "${FTD_SANITIZER:-}" = address ] && bound=3000
[ "$ms" -lt "$bound" ] || fail "SIGTERM took $ms ms"
frames=$(ffprobe -v error -count_frames -select_streams v -show_entries stream=nb_read_frames -of csv=p=0 "$work/avatar.mp4")
[ "$frames" -gt 10 ] || fail "video has $frames frames"
head -c 200 "$work/avatar.fap" | grep -q "^2.1 ftd-puppet" || fail ".fap header"
echo "ok: SIGTERM in $ms ms, video $frames frames"

# Two devices: B renders what A captures. B listens on a free port it logs; A replays 8 s of cap13
# (a face all along) in real time and sends its FAPs to B.
"$bin" --config "$good" --source udp:127.0.0.1:0 --video "$work/rx.mp4" --fap "$work/rx.fap" \
    --set source.frame_timeout_ms=500 >"$work/rx-log.txt" 2>&1 &
rx=$!
trap 'kill $rx 2>/dev/null || true' EXIT
rport=""; rhttp=""
for _ in $(seq 600); do
    rport=$(sed -n 's|.*listening for FAP packets on udp 127.0.0.1:\([0-9]*\).*|\1|p' "$work/rx-log.txt")
    rhttp=$(sed -n 's|.*status page: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/rx-log.txt")
    [ -n "$rport" ] && [ -n "$rhttp" ] && break; sleep 0.1
done
[ -n "$rport" ] && [ -n "$rhttp" ] || { cat "$work/rx-log.txt"; fail "the renderer logged no UDP port or page"; }
"$bin" --config "$good" --source "replay:$data/cap13_edit2.mp4?realtime=1&last=199" \
    --udp "127.0.0.1:$rport" --set http.enabled=false --video "" --fap "$work/tx.fap" >"$work/tx-log.txt" 2>&1 \
    || { cat "$work/tx-log.txt"; fail "the capturing process failed"; }
# A has ended: B notices the silence (500 ms), eases to rest and keeps serving.
# (B was source_lost once already, before A started.) Then 0.5 s of ease and a few idle frames.
for _ in $(seq 50); do [ "$(grep -c -- '-> source_lost' "$work/rx-log.txt")" -ge 2 ] && break; sleep 0.1; done
sleep 1
rxm=$(curl -sf --max-time 5 "http://127.0.0.1:$rhttp/metrics") || fail "renderer /metrics"
curl -sf --max-time 5 "http://127.0.0.1:$rhttp/healthz" | grep -q '^ok' || fail "renderer /healthz"
kill -TERM $rx; wait $rx || fail "renderer exit $?"
trap - EXIT
cat "$work/rx-log.txt"
got=$(echo "$rxm" | sed -n 's/^ftd_frames_captured_total //p')
sent=$(head -1 "$work/tx.fap" | awk '{print $4 + 0}')  # every frame A output, one datagram each
echo "renderer got $got packets, the capturing process sent $sent frames"
# Enough frames for the checks below (150 of the 200 at -O2 on a quiet machine; the real tracker
# under ASan keeps up with about half the clip's 25 fps: 113 measured). Whether the live path
# keeps up is the benchmarks' and DaemonClip's question, not this one's.
[ "$sent" -ge 60 ] || fail "the capturing process sent only $sent frames"
# Loopback loses nothing (a datagram or two of slack for a busy machine).
[ "$got" -le "$sent" ] && [ "$got" -ge $((sent - 2)) ] || fail "renderer got $got of $sent packets"
grep -q "state: .* -> driving" "$work/rx-log.txt" || fail "the renderer never drove the target"
grep -q "state: driving -> source_lost" "$work/rx-log.txt" || fail "no source_lost after the sender ended"
# B drove the target while A sent, and came to rest after: the last recorded frame is all zeros.
moved=$(awk 'NR > 1 && NR % 2 == 1 { for (i = 2; i <= NF; i++) if ($i != 0) { n++; break } } END { print n + 0 }' "$work/rx.fap")
last=$(tail -1 "$work/rx.fap" | awk '{ for (i = 2; i <= NF; i++) if ($i != 0) { print "moving"; exit } print "rest" }')
[ "$moved" -ge 50 ] || fail "only $moved received frames moved the target"
[ "$last" = rest ] || fail "the target did not ease to rest after the sender ended"
echo "$rxm" | grep -q '^ftd_fap_packets_ignored_total 0' || fail "packets were refused on loopback"
rxframes=$(ffprobe -v error -count_frames -select_streams v -show_entries stream=nb_read_frames -of csv=p=0 "$work/rx.mp4")
[ "$rxframes" -ge "$sent" ] || fail "the renderer's video has $rxframes frames for $sent packets"
echo "ok: two processes, $got packets rendered into $rxframes frames"
