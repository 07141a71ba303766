#!/usr/bin/env bash
# Soak: ftd-puppet with the real synthesis (the demo's model driving the Mona Lisa) on a looping
# real-time replay of cap13 for DURATION, with mild faults by default (occasional lost frames and
# the camera unplugged for a second once a minute) so that the recovery paths run all along.
# Every INTERVAL it records the daemon's VmRSS and VmHWM (/proc/PID/status), open file
# descriptors (/proc/PID/fd), threads, /healthz, and from /metrics its counters and the
# end-to-end latency histogram, into out/soak/soak.csv; then it plots soak.png (gnuplot), prints a
# summary and judges the run (the rules: see judge() below and --help).
#
# Usage: scripts/soak.sh DURATION [options]      (scripts/soak.sh --help)
#        scripts/soak.sh --check CSV [options]   (judges a CSV already recorded; no daemon)
set -euo pipefail
# All of it one compound command: bash reads it whole before running it, so that editing or
# checking out this file during a long soak does not change the run under way.
{
root=$(cd "$(dirname "$0")/.." && pwd)

usage() {
    cat <<'EOF'
usage: scripts/soak.sh DURATION [options]
       scripts/soak.sh --check CSV [--warmup S] [bound options] [--out DIR: plot there too]

Runs ftd-puppet on a looping real-time replay of cap13 for DURATION (90s, 10m, 8h; a bare number
is seconds), sampling RSS, fds, threads, health and /metrics, and fails (exit 1) when, after the
warm-up:
  - the median RSS of the last window exceeds that of the first window by more than
    max(--rss-mb, --rss-pct of the first window),
  - the most fds or threads in the last window exceed the most in the first window (any growth),
  - the end-to-end latency p99 of the last window exceeds --p99-factor x the first window's
    p99 + --p99-slack-ms,
  - the daemon died, /healthz failed, or an interval passed with no avatar frame output,
  - the daemon did not stop cleanly on SIGTERM (when it ran here).
A window is the larger of 5 samples and a fifth of the samples after the warm-up.

options:
  --preset P          build preset: dev (default) or release
  --build-dir DIR     use the binaries in DIR as they are (no build; as CTest does)
  --model F.ftd       the model (default: scripts/demo-model.sh trains or reuses one)
  --faults SPEC       the fault spec (drivers/faults/fault_spec.hpp) added to the replay URI
                      (default: drop=0.005, and a 1 s unplug every 60 s of the run)
  --no-faults         a clean replay
  --interval S        seconds between samples (default 5; 2 for runs under 5 minutes)
  --warmup S          seconds before the judged part (default: a fifth of DURATION within
                      41..120 s, at most half of it: the first pass of the 30.6 s clip and its
                      loop back grow the heap, measured +8 MiB, before it levels off)
  --out DIR           where soak.csv, soak.png, summary.txt and daemon.log go (default out/soak)
  --rss-mb M          RSS growth bound in MiB (default 10)
  --rss-pct P         RSS growth bound in percent of the post-warm-up level (default 5)
  --p99-factor F      (default 2)
  --p99-slack-ms MS   (default 20)
  --no-plot           skip soak.png
  -h, --help          this text
EOF
}

die() { echo "soak: $*" >&2; exit 2; }

# DURATION: 90, 90s, 10m, 8h -> seconds.
seconds_of() {
    [[ "$1" =~ ^([0-9]+)(s|m|h)?$ ]] || die "DURATION: expected a number with s, m or h (90s, 10m, 8h), got '$1'"
    local n=${BASH_REMATCH[1]} u=${BASH_REMATCH[2]:-s}
    case $u in s) echo "$n" ;; m) echo $((n * 60)) ;; h) echo $((n * 3600)) ;; esac
}
number() {  # NAME VALUE: a non-negative number or die
    [[ "$2" =~ ^[0-9]+([.][0-9]+)?$ ]] || die "$1: expected a non-negative number, got '$2'"
    echo "$2"
}

# The default bounds, from runs on the project's 2-core machine shared with other builds
# (2026-12-12, the real synthesis, 25 fps, faults as by default):
#  - RSS: ~198 MiB at start, +8 MiB over the first pass of the clip and its loop back (the first
#    41 s), then within +1.8 MiB over 28 min (two steps while the machine was overloaded, flat
#    for the last 12 min). max(10 MiB, 5% ~ 10.3 MiB) passes that with a margin of five, and
#    fails a leak of one camera frame (400x300 BGR, 352 KiB) a second within 30 s.
#  - fds (9-10) and threads (10) never changed after the start: any growth is a leak (a socket
#    or a connection thread not reaped).
#  - latency p99 moved with the machine's load, not with time: from frame arrival to output
#    (before the daemon counted from the capture stamp) ~100-450 ms with spikes to 800 ms under
#    other builds, p50 15-30 ms when quiet; from the capture stamp, on a quieter machine, p50 8 ms
#    and p99 20 ms. More than 2x + 20 ms between the first and the last window is a drift; CTest
#    runs the short soak alone, with more slack (tests/CMakeLists.txt).
duration="" check_csv="" preset=dev build_dir="" model="" faults="default" interval="" warmup=""
out="$root/out/soak" out_given=0 rss_mb=10 rss_pct=5 p99_factor=2 p99_slack_ms=20 plot=1
while [ $# -gt 0 ]; do
    case $1 in
    -h | --help) usage; exit 0 ;;
    --check) [ $# -ge 2 ] || die "--check needs a CSV"; check_csv=$2; shift ;;
    --preset) [ $# -ge 2 ] || die "--preset needs dev or release"; preset=$2; shift
        [[ "$preset" = dev || "$preset" = release ]] || die "--preset: expected dev or release, got '$preset'" ;;
    --build-dir) [ $# -ge 2 ] || die "--build-dir needs a folder"; build_dir=$(realpath "$2"); shift ;;
    --model) [ $# -ge 2 ] || die "--model needs a file"; model=$(realpath "$2"); shift
        [ -f "$model" ] || die "--model: no such file: $model" ;;
    --faults) [ $# -ge 2 ] || die "--faults needs a spec"; faults=$2; shift ;;
    --no-faults) faults="" ;;
    --interval) [ $# -ge 2 ] || die "--interval needs seconds"; interval=$(number --interval "$2"); shift ;;
    --warmup) [ $# -ge 2 ] || die "--warmup needs seconds"; warmup=$(number --warmup "$2"); shift ;;
    --out) [ $# -ge 2 ] || die "--out needs a folder"; out=$(realpath -m "$2"); out_given=1; shift ;;
    --rss-mb) [ $# -ge 2 ] || die "--rss-mb needs MiB"; rss_mb=$(number --rss-mb "$2"); shift ;;
    --rss-pct) [ $# -ge 2 ] || die "--rss-pct needs a percentage"; rss_pct=$(number --rss-pct "$2"); shift ;;
    --p99-factor) [ $# -ge 2 ] || die "--p99-factor needs a number"; p99_factor=$(number --p99-factor "$2"); shift ;;
    --p99-slack-ms) [ $# -ge 2 ] || die "--p99-slack-ms needs ms"; p99_slack_ms=$(number --p99-slack-ms "$2"); shift ;;
    --no-plot) plot=0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) [ -z "$duration" ] || die "one DURATION only (got '$duration' and '$1')"; duration=$(seconds_of "$1") ;;
    esac
    shift
done

# The latency histogram's bounds (firmware/metrics.hpp Metrics::kBuckets), read from the CSV's
# header so that the analysis follows the daemon.
# judge CSV WARMUP_S: prints the summary, returns 1 when a rule is broken.
judge() {
    awk -F, -v warmup="$2" -v rss_mb="$rss_mb" -v rss_pct="$rss_pct" -v pf="$p99_factor" \
        -v ps="$p99_slack_ms" '
    # q-quantile (ms) of the latency samples between rows a and b (bucket deltas, linear inside a
    # bucket; the +Inf bucket reads as its lower bound).
    function quantile(a, b, q,    i, total, target, lo, prev, c) {
        total = cum[b, nb] - cum[a, nb]
        if (total <= 0) return -1
        target = q * total; prev = 0; lo = 0
        for (i = 1; i <= nb; i++) {
            c = cum[b, i] - cum[a, i]
            if (c >= target) {
                if (i == nb) return ub[nb - 1] * 1000
                return (lo + (ub[i] - lo) * (c > prev ? (target - prev) / (c - prev) : 1)) * 1000
            }
            prev = c; lo = ub[i]
        }
        return ub[nb - 1] * 1000
    }
    function median(col, a, b,    n, i, j, t, v) {
        n = 0
        for (i = a; i <= b; i++) v[++n] = val[i, col]
        for (i = 2; i <= n; i++) { t = v[i]; for (j = i - 1; j >= 1 && v[j] > t; j--) v[j + 1] = v[j]; v[j + 1] = t }
        return n % 2 ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2
    }
    function most(col, a, b,    i, m) { m = val[a, col]; for (i = a; i <= b; i++) if (val[i, col] > m) m = val[i, col]; return m }
    function fail(msg) { print "FAIL: " msg; failed = 1 }
    NR == 1 {
        for (i = 1; i <= NF; i++) {
            col[$i] = i
            if ($i ~ /^e2e_le_/) { nb++; bcol[nb] = i; b = substr($i, 8); ub[nb] = (b == "inf") ? 1e9 : b + 0 }
        }
        next
    }
    {
        n++
        for (i = 1; i <= NF; i++) val[n, i] = $i
        for (i = 1; i <= nb; i++) cum[n, i] = $(bcol[i])
    }
    END {
        if (n == 0) { print "FAIL: no samples"; exit 1 }
        T = col["t_s"]; R = col["rss_kb"]; H = col["hwm_kb"]; F = col["fds"]; TH = col["threads"]
        first = 0
        for (i = 1; i <= n; i++) if (val[i, T] >= warmup) { first = i; break }
        last = n
        printf "samples   %d over %.0f s (warm-up %.0f s)\n", n, val[n, T], warmup
        printf "frames    captured %d, processed %d, output %d; dropped: source %d, capture queue %d, output queue %d; bad %d, duplicates %d\n",
            val[n, col["captured"]], val[n, col["processed"]], val[n, col["output"]],
            val[n, col["source_dropped"]], val[n, col["queue_dropped"]], val[n, col["avatar_dropped"]],
            val[n, col["bad"]], val[n, col["duplicates"]]
        printf "source    losses %d, reconnects %d\n", val[n, col["source_losses"]], val[n, col["reconnects"]]
        # Liveness over the whole run: always healthy, always some output.
        for (i = 1; i <= n; i++) {
            if (val[i, col["healthy"]] != 1) { fail(sprintf("/healthz failed at %.0f s", val[i, T])); break }
        }
        for (i = 2; i <= n; i++) {
            if (val[i, col["output"]] <= val[i - 1, col["output"]]) {
                fail(sprintf("no avatar frame output between %.0f s and %.0f s", val[i - 1, T], val[i, T])); break
            }
        }
        if (first == 0 || n - first + 1 < 10) {
            printf "RSS       %.1f MiB at the end (peak %.1f MiB); fds %d, threads %d\n",
                val[n, R] / 1024, val[n, H] / 1024, val[n, F], val[n, TH]
            fail(sprintf("too few samples after the warm-up to judge growth (%d; need 10)", first ? n - first + 1 : 0))
            exit 1
        }
        w = int((n - first + 1) / 5); if (w < 5) w = 5
        a1 = first; b1 = first + w - 1; a2 = n - w + 1; b2 = n
        r1 = median(R, a1, b1); r2 = median(R, a2, b2)
        bound = rss_mb * 1024; if (r1 * rss_pct / 100 > bound) bound = r1 * rss_pct / 100
        printf "RSS       %.1f MiB after the warm-up, %.1f MiB at the end (%+.1f MiB, %+.2f MiB/h; bound %.1f MiB); peak (VmHWM) %.1f MiB\n",
            r1 / 1024, r2 / 1024, (r2 - r1) / 1024,
            (r2 - r1) / 1024 * 3600 / (val[b2, T] - val[a1, T] > 0 ? val[b2, T] - val[a1, T] : 1),
            bound / 1024, val[n, H] / 1024
        if (r2 - r1 > bound) fail(sprintf("RSS grew by %.1f MiB (> %.1f MiB)", (r2 - r1) / 1024, bound / 1024))
        f1 = most(F, a1, b1); f2 = most(F, a2, b2); t1 = most(TH, a1, b1); t2 = most(TH, a2, b2)
        printf "fds       %d after the warm-up, %d at the end (most in a window)\n", f1, f2
        printf "threads   %d after the warm-up, %d at the end (most in a window)\n", t1, t2
        if (f2 > f1) fail(sprintf("open fds grew from %d to %d", f1, f2))
        if (t2 > t1) fail(sprintf("threads grew from %d to %d", t1, t2))
        p50 = quantile(first - (first > 1), n, 0.5); p99 = quantile(first - (first > 1), n, 0.99)
        q1 = quantile(a1 - (a1 > 1), b1, 0.99); q2 = quantile(a2 - 1, b2, 0.99)
        printf "latency   end to end after the warm-up: p50 %.1f ms, p99 %.1f ms; p99 first window %.1f ms, last window %.1f ms\n",
            p50, p99, q1, q2
        if (q1 < 0 || q2 < 0) fail("no latency samples in a window")
        else if (q2 > pf * q1 + ps) fail(sprintf("latency p99 drifted from %.1f ms to %.1f ms (> %g x + %g ms)", q1, q2, pf, ps))
        exit failed
    }' "$1"
}

# plot CSV DIR WARMUP_S TITLE: DIR/soak.png (and DIR/plot.dat, its data) with gnuplot.
plot() {
    # Per-interval latency percentiles for the plot, from the histogram deltas between rows.
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { c[$i] = i; if ($i ~ /^e2e_le_/) { nb++; bc[nb] = i; b = substr($i, 8); ub[nb] = (b == "inf") ? 1e9 : b + 0 } } next }
    function q(p,    i, tot, tg, lo, prev, x) {
        tot = cur[nb] - old[nb]; if (tot <= 0) return "NaN"
        tg = p * tot; lo = 0; prev = 0
        for (i = 1; i <= nb; i++) { x = cur[i] - old[i]; if (x >= tg) return (i == nb ? ub[nb - 1] : lo + (ub[i] - lo) * (x > prev ? (tg - prev) / (x - prev) : 1)) * 1000; prev = x; lo = ub[i] }
    }
    { for (i = 1; i <= nb; i++) cur[i] = $(bc[i])
      dt = $(c["t_s"]) - t0
      if (NR > 2) printf "%s %s %s %s %s %s %s %s %s\n", $(c["t_s"]) / 60, $(c["rss_kb"]) / 1024, $(c["hwm_kb"]) / 1024, $(c["fds"]), $(c["threads"]), q(0.5), q(0.99), ($(c["output"]) - out0) / dt, ($(c["source_dropped"]) + $(c["queue_dropped"]) - drop0) / dt
      for (i = 1; i <= nb; i++) old[i] = cur[i]
      t0 = $(c["t_s"]); out0 = $(c["output"]); drop0 = $(c["source_dropped"]) + $(c["queue_dropped"]) }' "$1" >"$2/plot.dat"
    gnuplot <<EOF || echo "soak: gnuplot failed; no plot" >&2
set terminal pngcairo size 1100,900 font ",10"
set output "$2/soak.png"
set multiplot layout 4,1 title "ftd-puppet soak: $4" noenhanced
set grid
set key outside right
set rmargin 20
set xlabel "minutes"
set arrow from $3/60.0, graph 0 to $3/60.0, graph 1 nohead dt 2
set ylabel "MiB"
plot "$2/plot.dat" using 1:2 with lines lw 2 title "VmRSS", "" using 1:3 with lines title "VmHWM"
set ylabel "count"
set yrange [0:*]
plot "$2/plot.dat" using 1:4 with steps lw 2 title "open fds", "" using 1:5 with steps lw 2 title "threads"
set ylabel "ms"
plot "$2/plot.dat" using 1:6 with lines title "latency p50", "" using 1:7 with lines title "latency p99"
set ylabel "frames/s"
plot "$2/plot.dat" using 1:8 with lines lw 2 title "avatar out", "" using 1:9 with lines title "dropped"
unset multiplot
EOF
}

if [ -n "$check_csv" ]; then
    [ -z "$duration" ] || die "--check takes no DURATION"
    [ -f "$check_csv" ] || die "--check: no such file: $check_csv"
    if [ "$out_given" = 1 ] && [ "$plot" = 1 ]; then
        mkdir -p "$out"
        plot "$check_csv" "$out" "${warmup:-0}" "$(basename "$check_csv")"
    fi
    judge "$check_csv" "${warmup:-0}"
    exit $?
fi

[ -n "$duration" ] || { usage >&2; exit 2; }
[ "$duration" -ge 60 ] || die "DURATION: at least 60s (a warm-up and two windows of samples), got ${duration}s"
if [ -z "$interval" ]; then interval=5; [ "$duration" -lt 300 ] && interval=2; fi
if [ -z "$warmup" ]; then
    warmup=$((duration / 5)); [ "$warmup" -lt 41 ] && warmup=41; [ "$warmup" -gt 120 ] && warmup=120
    [ "$warmup" -gt $((duration / 2)) ] && warmup=$((duration / 2))
fi
command -v curl >/dev/null || die "curl is needed (scripts/install-deps.sh)"
[ "$plot" = 0 ] || command -v gnuplot >/dev/null || die "gnuplot is needed for the plot (scripts/install-deps.sh), or --no-plot"

if [ -z "$build_dir" ]; then
    "$root/scripts/build.sh" "$preset" >&2
    build_dir="$root/build/$preset"
fi
bin="$build_dir/firmware/ftd-puppet"
[ -x "$bin" ] || die "no $bin"
data="${FTD_DATA_DIR:-$root/.cache/data}"
clip="$data/cap13_edit2.mp4"
[ -f "$clip" ] || die "no $clip (scripts/fetch-data.sh)"
[ -n "$model" ] || model=$("$root/scripts/demo-model.sh" "$build_dir")

faults_text=${faults:-none}  # for the plot's title: the default's list of unplugs is long
if [ "$faults" = default ]; then
    # cap13 runs at 25 fps; fault frame indices count the frames pulled, so one unplug per 60 s of
    # run is one per 1500 frames (the frames missed while unplugged are not pulled: the period
    # stretches by a second or so, which does not matter).
    faults="drop=0.005"
    for ((k = 1500; k < duration * 25; k += 1500)); do faults="$faults,disconnect=$k+1s"; done
    faults_text="drop=0.005, disconnect=N+1s every 1500 frames"
fi
uri="replay:$clip?loop=1&realtime=1"
[ -z "$faults" ] || uri="$uri&faults=$faults"

mkdir -p "$out"
csv="$out/soak.csv" log="$out/daemon.log"
: >"$log"  # polled for the URL at once: it must exist before the daemon writes it
# Bucket columns: the bounds of the daemon's histogram, from a first scrape (below).
"$bin" --config "$root/config/ftd-puppet.json" --source "$uri" --model "$model" \
    --target "$data/joconde.jpg" --port 0 >"$log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true' EXIT
port=""
for _ in $(seq 300); do
    port=$(sed -n 's|.*status page: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$log")
    [ -n "$port" ] && break
    kill -0 "$pid" 2>/dev/null || { cat "$log" >&2; echo "soak: FAIL: ftd-puppet ended at start" >&2; exit 1; }
    sleep 0.1
done
[ -n "$port" ] || { cat "$log" >&2; echo "soak: FAIL: no status page URL logged" >&2; exit 1; }
url="http://127.0.0.1:$port"
echo "soak: ftd-puppet pid $pid on $url for ${duration}s (warm-up ${warmup}s, a sample every ${interval}s)"
echo "soak: source $uri" | cut -c1-300
echo "soak: writing $csv"

# The CSV fields from one /metrics body ($1): the state, the counters (0 when absent: an older
# daemon), and the end_to_end histogram (count, sum, cumulative buckets in bound order). One awk,
# so that a sample costs a few processes however loaded the machine is.
fields() {
    awk -v names="ftd_frames_captured_total ftd_frames_processed_total ftd_frames_output_total ftd_frames_source_dropped_total ftd_frames_queue_dropped_total ftd_avatar_frames_dropped_total ftd_bad_frames_total ftd_frames_duplicate_total ftd_source_losses_total ftd_source_reconnects_total ftd_output_fps" '
        BEGIN { n = split(names, name, " ") }
        /^ftd_state\{/ && $2 == 1 { split($1, q, "\""); state = q[2] }
        /^ftd_stage_seconds_bucket\{stage="end_to_end"/ { b = b "," $2 }
        $1 == "ftd_stage_seconds_count{stage=\"end_to_end\"}" { count = $2 }
        $1 == "ftd_stage_seconds_sum{stage=\"end_to_end\"}" { sum = $2 }
        { v[$1] = $2 }
        END {
            line = (state == "" ? "none" : state)
            for (i = 1; i <= n; i++) line = line "," (name[i] in v ? v[name[i]] : 0)
            print line "," count + 0 "," sum + 0 b
        }' <<<"$1"
}
m=$(curl -sf --max-time 5 "$url/metrics") || { echo "soak: FAIL: /metrics" >&2; exit 1; }
bounds=$(grep -F 'ftd_stage_seconds_bucket{stage="end_to_end"' <<<"$m" |
    sed 's/.*le="\([^"]*\)".*/\1/; s/+Inf/inf/' | sed 's/^/e2e_le_/' | paste -sd,)
[ -n "$bounds" ] || die "/metrics has no end_to_end latency histogram (an old ftd-puppet?)"
echo "t_s,rss_kb,hwm_kb,fds,threads,healthy,state,captured,processed,output,source_dropped,queue_dropped,avatar_dropped,bad,duplicates,source_losses,reconnects,fps,e2e_count,e2e_sum_s,$bounds" >"$csv"

start=$(date +%s.%N)
died=0 k=0
while :; do
    now=$(date +%s.%N)
    t=$(awk -v a="$start" -v b="$now" 'BEGIN { printf "%.1f", b - a }')
    if ! kill -0 "$pid" 2>/dev/null; then died=1; break; fi
    # /proc first, so that the scrape's own connection thread and socket are not counted. A
    # child that died stays a zombie until waited for (kill -0 still succeeds on it).
    rss="" hwm="" threads="" state=""
    read -r rss hwm threads state < <(awk '/^VmRSS:/ { r = $2 } /^VmHWM:/ { h = $2 }
        /^Threads:/ { t = $2 } /^State:/ { s = $2 } END { print r, h, t, s }' "/proc/$pid/status" 2>/dev/null) || true
    if [ -z "$rss" ] || [ "$state" = Z ]; then died=1; break; fi
    fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l)
    healthy=0
    curl -sf --max-time 5 "$url/healthz" >/dev/null && healthy=1
    m=$(curl -sf --max-time 5 "$url/metrics") || { m=""; healthy=0; }
    echo "$t,$rss,$hwm,$fds,$threads,$healthy,$(fields "$m")" >>"$csv"
    awk -v t="$t" -v d="$duration" 'BEGIN { exit !(t >= d) }' && break
    # Samples on a fixed grid (start + k * interval), however long a sample took.
    k=$((k + 1))
    sleep "$(awk -v s="$start" -v k="$k" -v i="$interval" -v now="$(date +%s.%N)" \
        'BEGIN { r = s + k * i - now; printf "%.2f", (r > 0 ? r : 0) }')"
done

stopped_ok=1
if [ "$died" = 1 ]; then
    echo "soak: FAIL: ftd-puppet died (log: $log)" >&2
    tail -20 "$log" >&2
    stopped_ok=0
else
    kill -TERM "$pid"
    code=0
    wait "$pid" || code=$?
    grep -q "stopped in" "$log" || stopped_ok=0
    [ "$code" = 0 ] || stopped_ok=0
    [ "$stopped_ok" = 1 ] || { echo "soak: FAIL: ftd-puppet did not stop cleanly (exit $code; log: $log)" >&2; tail -5 "$log" >&2; }
fi
trap - EXIT

[ "$plot" = 0 ] || plot "$csv" "$out" "$warmup" "${duration}s on a looping cap13 replay (faults: $faults_text)"

set +e
judge "$csv" "$warmup" | tee "$out/summary.txt"
verdict=${PIPESTATUS[0]}
set -e
[ "$plot" = 0 ] || echo "plot      $out/soak.png"
if [ "$verdict" != 0 ] || [ "$died" = 1 ] || [ "$stopped_ok" = 0 ]; then
    echo "soak: FAILED" | tee -a "$out/summary.txt"
    exit 1
fi
echo "soak: passed" | tee -a "$out/summary.txt"
exit 0
}
