#!/usr/bin/env bash
# docs/experiments.md, "Every registered localizer on the whole suite": every registered
# localizer on every scenario of scenarios/ with `oracle` and `scanlines` (static filters,
# SEEDS seeds, default 10) and with `ga-cellular` (GA_SEEDS, default 5), then the section's
# tables (scripts/loc_suitemat.py) and what the mirror kidnap's recoveries were
# (scripts/loc_mirror_kidnap.py). `compare` resumes, so an interrupted batch continues
# when the same command is run again. About 4 320 + 1 080 runs: 11 and 6 min on 2 loaded
# cores at 6b7209c.
#
# Usage: scripts/loc_suite.sh [OUT_DIR]    (default out/loc/suite: OUT_DIR/suite, OUT_DIR/ga)
# Environment: SEEDS, GA_SEEDS, BIN (default ./target/release/fieldsim, built if it is the
# default), NICE (default 19: the batches run under `nice -n NICE`).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/loc/suite}"
bin="${BIN:-./target/release/fieldsim}"
if [ -z "${BIN:-}" ]; then cargo build --release --locked -p fieldsim; fi
locs=()
for l in odometry vision ekf ukf-mht markov iqe-markov markov-ga-grid mcl mcl-reinit \
  mcl-restarts augmented-mcl sensor-resetting; do locs+=(-l "$l"); done
n="${NICE:-19}"
nice -n "$n" "$bin" compare scenarios "${locs[@]}" -d oracle -d scanlines \
  --seeds "${SEEDS:-10}" --out "$out/suite" >/dev/null
nice -n "$n" "$bin" compare scenarios "${locs[@]}" -d ga-cellular \
  --seeds "${GA_SEEDS:-5}" --out "$out/ga" >/dev/null
python3 scripts/loc_suitemat.py "$out/suite/compare.csv" oracle scanlines
python3 scripts/loc_suitemat.py "$out/ga/compare.csv" ga-cellular
echo
python3 scripts/loc_mirror_kidnap.py "$out/suite"
echo
python3 scripts/loc_mirror_kidnap.py "$out/ga"
