#!/usr/bin/env bash
# Tables 6.13-6.14 (static vs automatic filter calibration under changing light):
# scanlines detector, vision-only (triangulation) and EKF localizers, 10 seeds, on the three
# lighting scenarios, once with static and once with automatic calibration; then the
# goal detection rate, goal distance error and position error per mode and time window.
# Usage: scripts/calib_compare.sh [OUT_DIR]   (default out/calibration)
set -euo pipefail
out="${1:-out/calibration}"
bin=./target/release/fieldsim
cargo build --release -p fieldsim
for mode in static auto; do
  "$bin" compare lighting-up lighting-down lighting-window-gradient \
    -d scanlines -l vision -l ekf --seeds 10 --calibration "$mode" --out "$out/$mode" >/dev/null
done
python3 scripts/calib_table.py "$out"
