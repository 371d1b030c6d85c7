#!/usr/bin/env bash
# Every table of docs/experiments.md that has its own script, rerun in one go, each
# script's printed tables saved to OUT_DIR/<table>.txt with the time it took: Tables
# 6.10-6.12 (scripts/loc_table.sh), the light tables and 6.13-6.14
# (scripts/calib_compare.sh), the thesis regime (scripts/thesis_regime.sh) and the GA
# experiments, Tables 6.1-6.9 (scripts/ga_experiments.sh). The image-quality sweep
# (`cargo run --release --locked --example iqe_sweep`, ~7 min) is not included: pass
# IQE=1 to add it. Nor is the whole-suite table of every localizer (scripts/loc_suite.sh,
# ~17 min): pass SUITE=1 to add it.
#
# Usage: scripts/rerun_tables.sh [OUT_DIR]     (default out/tables; ~8 min on 2 quiet cores)
# SEEDS as the scripts take it (default 10). A failing script is reported and the others
# still run; the exit status is 1 when any failed.
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/tables}"
mkdir -p "$out"
cargo build --release --locked -p fieldsim || exit 1
failed=()
one() { # name command...
    local name=$1
    shift
    local t0
    t0=$(date +%s)
    if "$@" >"$out/$name.txt" 2>"$out/$name.err"; then
        printf '%-14s %4d s  %s\n' "$name" $(($(date +%s) - t0)) "$out/$name.txt"
    else
        printf '%-14s FAILED (exit %d, %s)\n' "$name" $? "$out/$name.err"
        failed+=("$name")
    fi
}
echo "# commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'), $(date -u '+%Y-%m-%d %H:%M UTC')" >"$out/COMMIT"
for t in 6.10 6.11 6.12; do one "t$t" scripts/loc_table.sh "$t" "$out/t$t"; done
for t in lighting 6.13 6.14; do one "calib-$t" scripts/calib_compare.sh "$t" "$out/calib-$t"; done
one regime scripts/thesis_regime.sh "$out/regime"
one ga sh scripts/ga_experiments.sh
if [ "${IQE:-0}" = 1 ]; then
    one iqe cargo run --release --locked -q --example iqe_sweep
fi
if [ "${SUITE:-0}" = 1 ]; then
    one suite scripts/loc_suite.sh "$out/suite"
fi
if [ ${#failed[@]} -gt 0 ]; then
    echo "failed: ${failed[*]}"
    exit 1
fi
