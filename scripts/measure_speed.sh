#!/usr/bin/env bash
# Every figure of issue 15 (the speed targets), as medians, each with the command that
# measured it. Meant for a quiet machine: on a loaded one wall-clock medians say little
# (compare instruction counts under `valgrind --tool=callgrind` instead, see
# docs/architecture.md "Measured speed").
#
#   scripts/measure_speed.sh            # builds first (release), then measures
#   REPEAT=7 scripts/measure_speed.sh   # more repetitions of the short measurements
#   SKIP_SUITE=1 scripts/measure_speed.sh   # without the default suite (about a minute)
#
# Takes about 3-5 minutes on the 2-core dev machine once built (the build itself is
# reported and timed separately). Output directories go to $OUT (default: a new
# directory under /tmp), which is left for inspection.
set -euo pipefail
cd "$(dirname "$0")/.."
REPEAT=${REPEAT:-5}
OUT=${OUT:-$(mktemp -d /tmp/fieldsim-speed-XXXXXX)}
mkdir -p "$OUT"
FIELDSIM=./target/release/fieldsim
EX=./target/release/examples

say() { printf '%s\n' "$*"; }
# median of the numbers on stdin (one per line)
median() { sort -g | awk '{v[NR]=$1} END{if (NR==0) print "nan"; else if (NR%2) print v[(NR+1)/2]; else print (v[NR/2]+v[NR/2+1])/2}'; }
# runs "$@" REPEAT times; each run prints one number; prints "median (min..max, n runs)"
repeat_median() {
    local vals
    vals=$(for _ in $(seq "$REPEAT"); do "$@"; done)
    local m lo hi
    m=$(printf '%s\n' "$vals" | median)
    lo=$(printf '%s\n' "$vals" | sort -g | head -1)
    hi=$(printf '%s\n' "$vals" | sort -g | tail -1)
    printf '%s (range %s..%s over %s runs)' "$m" "$lo" "$hi" "$REPEAT"
}

say "# fieldsim speed, $(date -u '+%Y-%m-%d %H:%M UTC'), commit $(git rev-parse --short HEAD 2>/dev/null || echo '?')"
say "# $(grep -m1 'model name' /proc/cpuinfo 2>/dev/null | cut -d: -f2- | sed 's/^ //'), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null)"
say "# output directories: $OUT"
say

t0=$(date +%s)
cargo build --release --locked -q
cargo build --release --locked -q -p render --example profile_render
cargo build --release --locked -q -p localization --example profile_step
cargo bench --locked -q -p vision --bench vision --no-run 2>/dev/null
say "build: $(( $(date +%s) - t0 )) s (not part of any figure)"
t0=$(date +%s)
say

say "## 1. render one frame, light model + sensor noise (+ motion blur where named); median wall µs per frame over 2000 frames, then the median of $REPEAT such runs"
render_case() { "$EX/profile_render" "$1" 2000 | sed -E 's/.*median \/ min\): ([0-9.]+) .*/\1/'; }
for c in aibo-blur aibo aibo-flat-blur aibo-flat nao; do
    say "- $c: $(repeat_median render_case $c) µs   [$EX/profile_render $c 2000]"
done
say "  (aibo*: 208 x 160 four-legged-2007, *flat*: uniform light, else a gradient; nao: 320 x 240 spl-2020; targets <= 150 / <= 350 µs)"
say

say "## 3. segmentation of one 208 x 160 frame (classification + clean-up + statistics): criterion's median"
crit_median() {
    # criterion writes target/criterion/<id>/new/estimates.json; its median in ns
    local f
    f=$(grep -l . "target/criterion/$1/new/estimates.json" 2>/dev/null | head -1)
    [ -n "$f" ] || { echo nan; return; }
    python3 -c 'import json,sys; print(round(json.load(open(sys.argv[1]))["median"]["point_estimate"]/1000, 2))' "$f"
}
cargo bench --locked -q -p vision --bench vision -- "^segmentation 208x160" --warm-up-time 1 --measurement-time 4 >"$OUT/segmentation.txt" 2>&1 || true
seg_dir=$(ls -d target/criterion/segmentation* 2>/dev/null | head -1)
say "- segmentation: $(crit_median "$(basename "${seg_dir:-none}")") µs   [cargo bench -p vision --bench vision -- '^segmentation 208x160' --warm-up-time 1 --measurement-time 4] (target <= 40 µs)"
say

say "## 4. localizer step (predict + update with 3 exact percepts + estimate), 1000 particles; median µs per step over the steps, then the median of $REPEAT runs"
step_case() { "$EX/profile_step" "$1" "$2" | sed -E 's/.*step ([0-9.]+) \/ [0-9.]+$/\1/'; }
for l in mcl augmented-mcl sensor-resetting mcl-reinit mcl-restarts; do
    say "- $l: $(repeat_median step_case $l 3000) µs   [$EX/profile_step $l 3000] (target mcl <= 25 µs)"
done
say "- markov: $(repeat_median step_case markov 1000) µs   [$EX/profile_step markov 1000] (target <= 150 µs)"
if command -v python3 >/dev/null && python3 -c 'import numpy' 2>/dev/null; then
    say "- numpy peer of the mcl step, interleaved with the Rust one   [python3 scripts/mcl_numpy_peer.py] (target: Rust >= 8x faster):"
    python3 scripts/mcl_numpy_peer.py 2>&1 | sed 's/^/    /' || true
else
    say "- numpy peer: skipped (no numpy)"
fi
say

say "## 2. closed loop, one core: summary.json frames_per_s of nominal-four-legged-2007 (60 s, 1800 frames) with odometry; median of $REPEAT runs"
loop_case() {
    local d="$OUT/loop-$1-$RANDOM"
    "$FIELDSIM" run nominal-four-legged-2007 -d "$1" -l odometry --out "$d" >/dev/null 2>&1
    python3 -c 'import json,sys; print(round(json.load(open(sys.argv[1]))["frames_per_s"]))' \
        "$d/nominal-four-legged-2007/$1/odometry/seed-1/summary.json"
}
for d in scanlines ga-cellular; do
    say "- $d: $(repeat_median loop_case $d) frames/s   [$FIELDSIM run nominal-four-legged-2007 -d $d -l odometry --out DIR] (target >= 4000 scanlines, >= 3000 ga-cellular)"
done
say

say "## 5. default suite on every core (the main job), localizer-frames/s as compare prints it; one run"
if [ "${SKIP_SUITE:-0}" = 1 ]; then
    say "- skipped (SKIP_SUITE=1)"
else
    "$FIELDSIM" compare --out "$OUT/suite" >"$OUT/suite.txt" 2>&1 || true
    say "- $(grep -m1 'localizer-frames/s' "$OUT/suite.txt" || echo 'no summary line: see '"$OUT/suite.txt")   [$FIELDSIM compare --out DIR, i.e. the main job] (target >= 25000)"
fi
say
say "measuring: $(( $(date +%s) - t0 )) s"
