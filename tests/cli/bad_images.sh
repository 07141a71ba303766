#!/usr/bin/env bash
# Every program that takes a picture, fed a 1x1, a 0x0 and an oversized one (a PNG whose header
# claims 20000x20000, 1.2 GB decoded): a message and status 1 or 2 (0 where nothing failed: a
# 1x1 clip has one frame without a face), never an abort or a crash. The oversized picture is
# refused from its header, with the limit and what raises it.
# Usage: bad_images.sh BIN_DIR IMAGES_DIR DATA_DIR MODEL WORK_DIR
set -u
bin=$1 images=$2 data=$3 model=$4 work=$5
rm -rf "$work" && mkdir -p "$work"
fails=0 passes=0
check() {  # check NAME STATUSES PATTERN -- COMMAND...   (STATUSES: e.g. "1" or "0|1")
    local name=$1 want=$2 pattern=$3
    shift 4
    local out status
    out=$(timeout 120 "$@" 2>&1)
    status=$?
    if ! grep -qxE -- "$want" <<<"$status" || ! grep -qE -- "$pattern" <<<"$out" ||
        grep -qE "terminate called|Assertion failed|Segmentation|core dumped" <<<"$out"; then
        echo "FAIL $name: status $status (want $want), output:"
        sed 's/^/    /' <<<"$out" | head -20
        fails=$((fails + 1))
    else
        echo "ok   $name"
        passes=$((passes + 1))
    fi
}
one=$images/1x1.png zero=$images/0x0.png big=$images/20000x20000.png
fap=$images/../smile.fap
zero_msg="0x0.png: the PNG header says 0x0 pixels: no picture"
big_msg="20000x20000 pixels \(400.0 megapixels\) is larger than the 40.0 megapixels allowed"

synth=("$bin/tools/ftd-synth" --model "$model" --faps "$fap" --out "$work/synth")
check synth-1x1 1 "ftd-synth: .*1x1.png: no face found in the target image \(1x1" -- "${synth[@]}" --target "$one"
check synth-0x0 1 "ftd-synth: --target: .*$zero_msg" -- "${synth[@]}" --target "$zero"
check synth-big 1 "ftd-synth: --target: .*$big_msg \(--max-target-megapixels raises it\)" -- "${synth[@]}" --target "$big"
# A target or a model named by a FIFO nobody writes: each read waits 5 s at most (the fixed
# stall limit of drivers/files/file_io.hpp), then fails naming it; it used to block for ever.
mkfifo "$work/silent.png" "$work/silent.ftd"
stall_msg="no data within 5000 ms \(it is a pipe or a device, not a file"
check synth-target-fifo 1 "ftd-synth: --target: .*silent.png: $stall_msg" -- "${synth[@]}" --target "$work/silent.png"
check synth-model-fifo 1 "ftd-synth: --model: .*silent.ftd: $stall_msg" -- "$bin/tools/ftd-synth" --model "$work/silent.ftd" --faps "$fap" --out "$work/synth" --target "$data/joconde.jpg"

puppet=("$bin/firmware/ftd-puppet" --config "$images/../../../config/ftd-puppet.json" --model "$model"
        --port 0 --stop-after 1)
src="replay:$one"
check puppet-target-1x1 1 "avatar.target: .*1x1.png: 1x1 pixels is too small for a portrait" -- "${puppet[@]}" --source "$src" --target "$one"
check puppet-target-0x0 1 "avatar.target: .*$zero_msg" -- "${puppet[@]}" --source "$src" --target "$zero"
check puppet-target-big 1 "avatar.target: .*$big_msg \(avatar.max_target_megapixels raises it\)" -- "${puppet[@]}" --source "$src" --target "$big"
# As the camera: a 1x1 clip plays (no face in it), the others are refused at setup.
check puppet-source-1x1 0 "stopping: the source ended" -- "${puppet[@]}" --target "$data/joconde.jpg" --source "replay:$one"
check puppet-source-0x0 1 "source: replay:.*$zero_msg" -- "${puppet[@]}" --target "$data/joconde.jpg" --source "replay:$zero"
check puppet-source-big 1 "source: replay:.*$big_msg" -- "${puppet[@]}" --target "$data/joconde.jpg" --source "replay:$big"

for tool in train eval; do
    out=(--out "$work/$tool.ftd"); [ $tool = eval ] && out=(--report "$work/eval")
    check $tool-1x1 1 "ftd-$tool: .*1x1.png: a face was found in only 0 of 1 frames" -- "$bin/tools/ftd-$tool" --clip "$one" "${out[@]}"
    check $tool-0x0 1 "ftd-$tool: replay: cannot read image: .*$zero_msg" -- "$bin/tools/ftd-$tool" --clip "$zero" "${out[@]}"
    check $tool-big 1 "ftd-$tool: replay: cannot read image: .*$big_msg" -- "$bin/tools/ftd-$tool" --clip "$big" "${out[@]}"
done

check track-1x1 0 "1 frames, face in 0" -- "$bin/tools/ftd-track" --source "$one" --out-fap "$work/t.fap"
check track-0x0 1 "ftd-track: source: .*$zero_msg" -- "$bin/tools/ftd-track" --source "$zero" --out-fap "$work/t.fap"
check track-big 1 "ftd-track: source: .*$big_msg" -- "$bin/tools/ftd-track" --source "$big" --out-fap "$work/t.fap"

check probe-1x1 0 "frames   1 captured \(BGR24 1x1\)" -- "$bin/tools/ftd-probe" --no-libcamera --capture "replay:$one"
check probe-0x0 1 "ftd-probe: .*$zero_msg" -- "$bin/tools/ftd-probe" --no-libcamera --capture "replay:$zero"
check probe-big 1 "ftd-probe: .*$big_msg" -- "$bin/tools/ftd-probe" --no-libcamera --capture "replay:$big"

# ftd-fap reads .fap text, not pictures: a picture given to it is refused as such.
for s in one zero big; do
    check fap-$s 1 "ftd-fap: .*: not a text file" -- "$bin/tools/ftd-fap" --check "${!s}"
done

echo "$passes passed, $fails failed"
[ "$fails" -eq 0 ]
