#!/usr/bin/env bash
# The thesis regime (docs/experiments.md, "The thesis regime"): Tables 6.10-6.12 (vision,
# markov, iqe-markov; scanlines and oracle) and 6.13-6.14 (static vs automatic filter
# calibration; vision and ekf; scanlines; on the light tours and, with
# scripts/calib_compare.sh, on Table 6.13's and 6.14's own tours) rerun in scenarios/thesis/ beside today's
# regime (the suite scenarios they are made from), SEEDS seeds each (default 10), then the
# tables with both regimes side by side, and every ordering the doc claims as a paired
# difference (scripts/paired.py, 95 % bootstrap over the seeds).
# Usage: scripts/thesis_regime.sh [OUT_DIR]   (default out/thesis-regime)
set -euo pipefail
out="${1:-out/thesis-regime}"
seeds="${SEEDS:-10}"
bin=./target/release/fieldsim
cargo build --release --locked -p fieldsim
th=scenarios/thesis
loc_thesis=("$th/thesis-exp1.toml" "$th/thesis-exp2.toml" "$th/thesis-exp3.toml" "$th/thesis-exp4.toml")
loc_today=(nominal-four-legged-2007 lighting-window-gradient kidnap-one kidnap-two)
cal_thesis=("$th/thesis-lighting-up.toml" "$th/thesis-lighting-down.toml")
cal_today=(lighting-up lighting-down)
for det in scanlines oracle; do
  "$bin" compare "${loc_thesis[@]}" -l vision -l markov -l iqe-markov -d "$det" \
    --seeds "$seeds" --out "$out/thesis/loc-$det" >/dev/null
  "$bin" compare "${loc_today[@]}" -l vision -l markov -l iqe-markov -d "$det" \
    --seeds "$seeds" --out "$out/today/loc-$det" >/dev/null
done
for mode in static auto; do
  "$bin" compare "${cal_thesis[@]}" -l vision -l ekf -d scanlines --calibration "$mode" \
    --seeds "$seeds" --out "$out/thesis/cal-$mode" >/dev/null
  "$bin" compare "${cal_today[@]}" -l vision -l ekf -d scanlines --calibration "$mode" \
    --seeds "$seeds" --out "$out/today/cal-$mode" >/dev/null
done
# Tables 6.13 and 6.14 in their own tours (the up-then-down light; three routes between
# the beacons, scored while walking), by the tables' own script in both regimes
BIN="$bin" scripts/calib_compare.sh 6.13 "$out/today/t613" > "$out/today-6.13.md"
BIN="$bin" scripts/calib_compare.sh 6.13 "$out/thesis/t613" "$th/thesis-updown.toml" > "$out/thesis-6.13.md"
BIN="$bin" scripts/calib_compare.sh 6.14 "$out/today/t614" > "$out/today-6.14.md"
BIN="$bin" scripts/calib_compare.sh 6.14 "$out/thesis/t614" "$th/thesis-routes.toml" > "$out/thesis-6.14.md"
python3 scripts/thesis_regime.py "$out"
for t in 6.13 6.14; do
  for reg in today thesis; do
    echo; echo "## Table $t, $reg regime (scripts/calib_compare.sh $t)"; cat "$out/$reg-$t.md"
  done
done
echo
echo "Paired differences (scripts/paired.py; A - B per seed, cm):"
for reg in today thesis; do
  for det in scanlines oracle; do
    d="$out/$reg/loc-$det"
    for pair in "markov vision" "iqe-markov markov" "iqe-markov vision"; do
      set -- $pair
      echo "## $reg regime, $det: $1 - $2"
      python3 scripts/paired.py "$d:$1" "$d:$2"
      echo "## $reg regime, $det: $1 - $2, heading (deg)"
      python3 scripts/paired.py "$d:$1" "$d:$2" --metric theta_mae_deg --scale 1
    done
  done
  for loc in vision ekf; do
    echo "## $reg regime, scanlines: auto - static, $loc"
    python3 scripts/paired.py "$out/$reg/cal-auto:$loc" "$out/$reg/cal-static:$loc"
  done
done
