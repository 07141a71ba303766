#!/usr/bin/env bash
# ftd-train and ftd-eval as a user meets them: help, bad command lines, bad inputs, a failed
# training that must not touch a good model, and a small real run of each.
# Usage: learning_tools.sh BIN_DIR DATA_DIR WORK_DIR
set -u
bin=$1 data=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
fails=0 passes=0
check() {  # check NAME EXPECTED_STATUS PATTERN -- COMMAND...
    local name=$1 want=$2 pattern=$3
    shift 4
    local out status
    out=$("$@" 2>&1)
    status=$?
    if [ "$status" -ne "$want" ] || ! grep -qE -- "$pattern" <<<"$out"; then
        echo "FAIL $name: status $status (want $want), output:"
        sed 's/^/    /' <<<"$out" | head -20
        fails=$((fails + 1))
    else
        echo "ok   $name"
        passes=$((passes + 1))
    fi
}
train="$bin/ftd-train"
eval="$bin/ftd-eval"
clip="$data/franck.mp4"
# Key-frames of the real runs. Under ASan (the asan test preset sets FTD_SANITIZER) half as many:
# the same code paths run on 20-40 frames as on 40-80, and each frame costs several times more
# there (ftd-train on 60 frames: 6 s of CPU at -O2, 34 s under ASan, most of it dlib's detector;
# ftd-eval's block hold-out tracks as many test frames again).
n() { if [ -n "${FTD_SANITIZER:-}" ]; then echo $(($1 / 2)); else echo "$1"; fi; }

check train-help 0 "usage: ftd-train" -- "$train" --help
check train-no-args 2 "--clip and --out are required" -- "$train"
check train-unknown-option 2 "unknown option --frobnicate" -- "$train" --frobnicate
check train-bad-svr 2 "--svr: regressor 'svm' is not one of" -- "$train" --clip "$clip" --out "$work/m.ftd" --svr svm
check train-bad-variance 2 "--variance: expected a number in" -- "$train" --clip "$clip" --out "$work/m.ftd" --variance 2
check train-bad-crop 2 "--crop: expected WxH" -- "$train" --clip "$clip" --out "$work/m.ftd" --crop 200by240
check train-missing-clip 1 "no such file or folder: .*nope.mp4" -- "$train" --clip "$work/nope.mp4" --out "$work/m.ftd"
check train-missing-landmarks 1 "cannot open dlib's landmark model" -- "$train" --clip "$clip" --out "$work/m.ftd" --landmarks "$work/none.dat"
printf 'frame,2.1.x\n0,1\n' > "$work/bad.csv"
check train-bad-annotations 1 "bad.csv:1: column .* missing or repeated" -- "$train" --clip "$clip" --out "$work/m.ftd" --annotations "$work/bad.csv"

check train-real 0 "components  [0-9]+" -- "$train" --clip "$clip" --out "$work/good.ftd" --max-frames "$(n 60)" --search-seconds 1
sum_before=$(sha256sum "$work/good.ftd" | cut -d' ' -f1)
# A training that fails (no usable frames in an image that is not a clip) leaves the model alone.
cp "$data/joconde.jpg" "$work/notaclip.mp4"
check train-fails-keeps-model 1 "notaclip.mp4" -- "$train" --clip "$work/notaclip.mp4" --out "$work/good.ftd"
[ "$(sha256sum "$work/good.ftd" | cut -d' ' -f1)" = "$sum_before" ] && { echo "ok   model-untouched"; passes=$((passes + 1)); } || { echo "FAIL model-untouched"; fails=$((fails + 1)); }
ls "$work"/good.ftd.tmp.* >/dev/null 2>&1 && { echo "FAIL temporary file left"; fails=$((fails + 1)); }
check train-bad-regions 2 "--regions: expected 'global' or 'local', got 'regional'" -- "$train" --clip "$clip" --out "$work/m.ftd" --regions regional
check train-local 0 "region +mouth +[0-9]+ eigenERIs" -- "$train" --clip "$clip" --out "$work/local.ftd" --max-frames "$(n 60)" --search-seconds 1 --regions local --region-components 8
check eval-local 0 "localised model: [0-9]+ eigenERIs" -- "$eval" --clip "$clip" --report "$work/local-report" --max-frames "$(n 60)" --search-seconds 1 --compare-components 5 --sheet-rows 2 --regions local --region-components 8
[ -s "$work/local-report/regions.png" ] && { echo "ok   eval-local-wrote-regions.png"; passes=$((passes + 1)); } || { echo "FAIL eval-local-wrote-regions.png"; fails=$((fails + 1)); }
check train-json 0 '"components_for_variance"' -- "$train" --clip "$clip" --out "$work/j.ftd" --max-frames "$(n 40)" --search-seconds 1 --json

check eval-help 0 "usage: ftd-eval" -- "$eval" --help
check eval-bad-holdout 2 "--holdout: expected 'block' or 'every:N'" -- "$eval" --clip "$clip" --report "$work/r" --holdout every:x
check eval-real 0 "face PSNR  geometry" -- "$eval" --clip "$clip" --report "$work/report" --max-frames "$(n 80)" --search-seconds 1 --compare-components 5 --sheet-rows 3
for f in report.json fig5.png contact.png; do
    [ -s "$work/report/$f" ] && { echo "ok   eval-wrote-$f"; passes=$((passes + 1)); } || { echo "FAIL eval-wrote-$f"; fails=$((fails + 1)); }
done
for key in '"protocol": "block"' '"components"' '"eps-linear"' '"eps-rbf"' '"nu-linear"' '"nu-rbf"' '"ridge"' '"geometry_only"' '"oracle"' '"brow_forehead"' '"cheek_nasolabial"' '"scc_per_component"'; do
    grep -q -- "$key" "$work/report/report.json" && passes=$((passes + 1)) || { echo "FAIL report.json lacks $key"; fails=$((fails + 1)); }
done
check eval-every 0 "every:5 hold-out" -- "$eval" --clip "$clip" --report "$work/report5" --holdout every:5 --max-frames "$(n 60)" --search-seconds 1 --compare-components 3 --sheet-rows 2

echo "$passes passed, $fails failed"
[ "$fails" -eq 0 ]
