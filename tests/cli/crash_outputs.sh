#!/usr/bin/env bash
# What kill -9 leaves of ftd-puppet's outputs: the .fap.part reads as a valid .fap of the
# frames written, and the next run removes the hidden video temporary the dead one left
# (only its own: same pattern, a process that is gone).
# Usage: crash_outputs.sh BUILD_DIR DATA_DIR MODEL WORK_DIR
set -euo pipefail
build=$(realpath "$1"); data=$(realpath "$2"); model=$(realpath "$3"); work=$(realpath -m "$4")
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; tail -20 "$work/log.txt" 2>/dev/null; exit 1; }
config=$(realpath "$(dirname "$0")/../../config/ftd-puppet.json")
run=("$build/firmware/ftd-puppet" --config "$config"
     --source "replay:$data/cap13_edit2.mp4?loop=1&realtime=1" --model "$model" --target "$data/joconde.jpg"
     --port 0 --video "$work/avatar.mp4" --fap "$work/avatar.fap")
"${run[@]}" >"$work/log.txt" 2>&1 &
pid=$!
trap 'kill -9 $pid 2>/dev/null || true' EXIT
# Up to 60 s for the start (dlib's model loads first; slow under ASan or on a loaded machine).
# Whichever state follows (waiting for a face, or driving at once).
for _ in $(seq 600); do grep -q "state: starting -> " "$work/log.txt" && break; sleep 0.1; done
grep -q "state: starting -> " "$work/log.txt" || fail "the first run did not start within 60 s"
sleep 2
kill -9 $pid; wait $pid 2>/dev/null || true
trap - EXIT
partial=$(ls -a "$work" | grep -E '^\.avatar\.partial-[0-9]+\.mp4$' || true)
[ -n "$partial" ] || fail "no video temporary left by the killed run (ls: $(ls -a "$work"))"
[ -e "$work/avatar.fap.part" ] || fail "no .fap.part left by the killed run"
out=$("$build/tools/ftd-fap" --check "$work/avatar.fap.part") || fail "the .fap.part does not read: $out"
echo "after kill -9: $partial, and $out"
[[ "$out" =~ valid\ .fap\ 2.1,\ ([0-9]+)\ frames ]] && [ "${BASH_REMATCH[1]}" -gt 10 ] || fail "$out"
"${run[@]}" --stop-after 2 >"$work/log2.txt" 2>&1 || fail "the next run failed"
[ ! -e "$work/$partial" ] || fail "the next run left $partial"
[ -s "$work/avatar.mp4" ] && "$build/tools/ftd-fap" --check "$work/avatar.fap" >/dev/null || fail "the next run's outputs"
echo "ok: the next run removed $partial and finished its own outputs"
