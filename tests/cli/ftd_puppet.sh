#!/usr/bin/env bash
# ftd-puppet as a user (and systemd) runs it: bad configs each give their one line and exit 2;
# a run on a looping replay of cap13 serves its routes, survives a bad SIGHUP (keeps running,
# logs why), applies a good one, and stops on SIGTERM within a second with its video finished.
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
check_bad "--set avatar.method=liu" "config: avatar.method: expected one of ftd, geometry, got \"liu\""
set +e; out=$("$bin" --config "$work/absent.json" 2>&1); code=$?; set -e
[ "$code" = 2 ] && [[ "$out" == "config: $work/absent.json: cannot read"* ]] || fail "absent file: $code $out"
echo '{"http": {"port": 1,}}' >"$work/broken.json"
set +e; out=$("$bin" --config "$work/broken.json" 2>&1); code=$?; set -e
[ "$code" = 2 ] && [[ "$out" == "config: $work/broken.json: parse error at line 1"* ]] || fail "broken json: $code $out"
"$bin" --config "$good" --check | grep -q ": ok$" || fail "--check"

# A run: routes, reloads, SIGTERM.
"$bin" --config "$good" >"$work/log.txt" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
port=""
for _ in $(seq 100); do
    port=$(sed -n 's|.*status page: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$work/log.txt")
    [ -n "$port" ] && break; sleep 0.1
done
[ -n "$port" ] || { cat "$work/log.txt"; fail "no status page URL logged"; }
url=http://127.0.0.1:$port
curl -sf --max-time 5 "$url/healthz" | grep -q '^ok' || fail "/healthz"
curl -sf --max-time 5 "$url/metrics" | grep -q '^ftd_frames_captured_total ' || fail "/metrics"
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
for _ in $(seq 100); do grep -q "reload: applied" "$work/log.txt" && break; sleep 0.1; done
grep -q "reload: applied" "$work/log.txt" || fail "good reload not applied"
curl -sf --max-time 5 "$url/metrics" | grep -q '^ftd_config_reloads_total 1' || fail "reload count"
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
[ "$ms" -lt 1000 ] || fail "SIGTERM took $ms ms"
frames=$(ffprobe -v error -count_frames -select_streams v -show_entries stream=nb_read_frames -of csv=p=0 "$work/avatar.mp4")
[ "$frames" -gt 10 ] || fail "video has $frames frames"
head -c 200 "$work/avatar.fap" | grep -q "^2.1 ftd-puppet" || fail ".fap header"
echo "ok: SIGTERM in $ms ms, video $frames frames"
