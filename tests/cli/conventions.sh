#!/usr/bin/env bash
# Command-line conventions of every program and script, as a user or a packager meets them:
# --version prints "PROGRAM VERSION" (one version, from CMake), -h and --help print the usage,
# "--" ends the options, an unknown option exits 2; each scripts/*.sh --help only prints help;
# `ftd-puppet --check` exits 2 on each bad setting that would stop the daemon at start, with a
# line naming the value; and under a non-terminal stderr every line of the daemon's log,
# libcamera's included, starts with its journal priority and carries no ANSI colour.
# Usage: conventions.sh BUILD_DIR VERSION SOURCE_DIR DATA_DIR MODEL WORK_DIR
set -euo pipefail
build=$(realpath "$1"); version=$2; src=$(realpath "$3"); data=$(realpath "$4"); model=$(realpath "$5")
work=$(realpath -m "$6")
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
lm=/usr/share/dlib/shape_predictor_68_face_landmarks.dat

programs=(tools/ftd-train tools/ftd-eval tools/ftd-fap tools/ftd-probe tools/ftd-track
          tools/ftd-synth tools/ftd-mean-face firmware/ftd-puppet)
for p in "${programs[@]}"; do
    exe="$build/$p"; name=$(basename "$p")
    [ -x "$exe" ] || fail "$exe not built"
    out=$("$exe" --version) || fail "$name --version: exit $?"
    [ "$out" = "$name $version" ] || fail "$name --version: got '$out', wanted '$name $version'"
    for h in -h --help; do
        out=$("$exe" $h) || fail "$name $h: exit $?"
        [[ "$out" == "usage: $name "* ]] || fail "$name $h: no usage line: ${out:0:80}"
        grep -q -- "--version" <<<"$out" || fail "$name $h does not list --version"
    done
    set +e; err=$("$exe" -x 2>&1 >/dev/null); code=$?; set -e
    [ "$code" = 2 ] && [[ "$err" == "$name: unknown option -x"* ]] || fail "$name -x: exit $code: $err"
    echo "ok: $name --version, -h, --help, -x"
done
# "--" ends the options: what follows is an operand even when it looks like an option.
cp "$src/tests/data/smile.fap" "$work/--smile.fap"
(cd "$work" && "$build/tools/ftd-fap" --check -- --smile.fap) || fail "ftd-fap -- --smile.fap"
set +e; err=$(cd "$work" && "$build/tools/ftd-fap" --check --smile.fap 2>&1); code=$?; set -e
[ "$code" = 2 ] && [[ "$err" == "ftd-fap: unknown option --smile.fap"* ]] || fail "without --: $code $err"
echo "ok: -- ends the options"

# Scripts: --help prints the help and does nothing else (no build, no install, no download).
for s in "$src"/scripts/*.sh; do
    name=$(basename "$s")
    out=$(cd "$work" && timeout 10 bash "$s" --help 2>&1) || fail "$name --help: exit $?"
    [ -n "$out" ] || fail "$name --help printed nothing"
    grep -qiE "usage|^[A-Z]" <<<"$out" || fail "$name --help: ${out:0:80}"
    grep -qE "^-- (Configuring|Build files)|^\[[0-9]+/[0-9]+\]|install-deps: " <<<"$out" && fail "$name --help did work: ${out:0:200}"
    echo "ok: $name --help"
done
[ -z "$(ls -A "$work" | grep -v -- '--smile.fap')" ] || fail "a script's --help wrote into $work: $(ls "$work")"

# ftd-puppet --check: each bad setting exits 2 and names its value.
puppet="$build/firmware/ftd-puppet"
good="$work/good.json"
cat >"$good" <<JSON
{"source": {"uri": "replay:$data/cap13_edit2.mp4?loop=1&realtime=1"},
 "tracker": {"landmarks": "$lm"},
 "avatar": {"model": "$model", "target": "$data/joconde.jpg"},
 "http": {"port": 0}}
JSON
# Each --check loads the models (seconds; CI's time counts): two problems per run, each named on
# its own line; the address forms beyond these are ListenSocket.*.
for ok in "--bind localhost --set log_level=debug" "--bind :: --set status_log_level=info"; do
    "$puppet" --config "$good" $ok --check | grep -q ": ok$" || fail "--check $ok: exit $?"
    echo "ok: --check $ok passes"
done
python3 -c 'import socket, sys, time
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen(); print(s.getsockname()[1], flush=True); time.sleep(600)' \
    >"$work/held-port" &
holder=$!
trap 'kill $holder 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -s "$work/held-port" ] && break; sleep 0.1; done
held=$(cat "$work/held-port")
# A portrait without a face: the Mona Lisa's top-left corner, sky and rocks.
ffmpeg -v error -y -i "$data/joconde.jpg" -vf "crop=120:120:0:0" "$work/noface.png"
check_bad() {  # $1: arguments, then what each line of stderr starts with (one line each)
    local args=$1; shift
    set +e
    out=$("$puppet" --config "$good" $args --check 2>&1 >/dev/null); code=$?
    set -e
    [ "$code" = 2 ] || fail "--check $args: exit $code, wanted 2 ($out)"
    for want in "$@"; do
        grep -q "^$(printf '%s' "$want" | sed 's/[][\\.*^$/]/\\&/g')" <<<"$out" \
            || fail "--check $args: got '$out', wanted a line starting '$want'"
    done
    [ "$(wc -l <<<"$out")" = "$#" ] || fail "--check $args: more lines than expected: $out"
    echo "ok: --check $args -> exit 2:"; sed 's/^/    /' <<<"$out"
}
check_bad "--bind kiosk.invalid --model $src/README.md" \
    "ftd-puppet: http.bind: kiosk.invalid: does not resolve (" \
    "ftd-puppet: avatar.model: $src/README.md: not a usable FTD model: wrong magic (not an .ftd file)"
check_bad "--port $held --target $data/franck.mp4" \
    "ftd-puppet: http: cannot listen on 127.0.0.1:$held: Address already in use" \
    "ftd-puppet: avatar.target: $data/franck.mp4: not an image whose size can be read before decoding it (PNG, JPEG, BMP, WebP, TIFF or PNM expected)"
echo short >"$work/short-token"
check_bad "--bind 192.0.2.1 --port 8080 --target $work/noface.png --set http.control_token_file=$work/short-token" \
    "ftd-puppet: http: cannot listen on 192.0.2.1:8080: Cannot assign requested address" \
    "ftd-puppet: avatar.target: $work/noface.png: no face found in the target image (120x120, detector scales 1 0.5 2); it needs a frontal face of at least about 80 px" \
    "ftd-puppet: http.control_token_file: $work/short-token: the token (its first line) must have at least 16 characters, has 5"
kill $holder 2>/dev/null || true; trap - EXIT

# The journal's priorities on every line, libcamera's included (its INFO line on starting its
# camera manager, asked for here), without colours. stderr is a file: not a terminal.
LIBCAMERA_LOG_LEVELS='*:INFO' "$puppet" --config "$good" --source libcamera:0 --stop-after 2 \
    --set log_level=debug 2>"$work/journal.txt" >/dev/null || true
cat "$work/journal.txt"
[ -s "$work/journal.txt" ] || fail "the daemon logged nothing"
bad=$(grep -vE '^<[3467]>ftd-puppet: ' "$work/journal.txt" || true)
[ -z "$bad" ] || fail "lines without a priority prefix: $bad"
grep -q $'\x1b' "$work/journal.txt" && fail "ANSI escapes in the log"
grep -qE '^<6>ftd-puppet: libcamera: Camera libcamera v[0-9]' "$work/journal.txt" || fail "libcamera's line is not in the log"
echo "ok: $(wc -l <"$work/journal.txt") log lines, each with its priority, libcamera's included"
echo "== conventions: all passed"
