#!/usr/bin/env bash
# Static vs automatic filter calibration under changing light (Tables 6.13-6.14): the
# scanlines detector, the vision-only (frame-alone triangulation, the thesis's) and EKF
# localizers, SEEDS seeds (default 10; each seed walks its own drawn tour), once with
# static and once with automatic calibration; then the goal detection, goal distance
# error and position (and orientation) error per mode and window, with the paired
# interval auto - static of every window (scripts/calib_table.py).
#
# Usage: scripts/calib_compare.sh [TABLE] [OUT_DIR] [SCENARIO...]
#   TABLE     lighting (default: lighting-up, lighting-down, lighting-window-gradient,
#             windows before / 10 s after / after the light change),
#             6.13 (scripts/calib_updown.toml: the light up, then down, in one tour; with
#             the orientation rows) or
#             6.14 (scripts/calib_routes.toml: three walks between the beacons, the light
#             raised at the start of the second and third; scored only while walking)
#   OUT_DIR   default out/calibration[-TABLE]
#   SCENARIO  names or files instead of the table's default scenarios
# Environment: SEEDS (default 10), BIN (default ./target/release/fieldsim, built if it is
# the default), EXTRA_ARGS (more `fieldsim compare` arguments).
set -euo pipefail
table=lighting
case "${1:-}" in
  lighting|6.13|6.14) table="$1"; shift ;;
esac
case "$table" in
  lighting) defaults=(lighting-up lighting-down lighting-window-gradient); out="${1:-out/calibration}" ;;
  6.13) defaults=(scripts/calib_updown.toml); out="${1:-out/calibration-6.13}" ;;
  6.14) defaults=(scripts/calib_routes.toml); out="${1:-out/calibration-6.14}" ;;
esac
[ $# -gt 0 ] && shift
if [ $# -gt 0 ]; then scenarios=("$@"); else scenarios=("${defaults[@]}"); fi
seeds="${SEEDS:-10}"
bin="${BIN:-./target/release/fieldsim}"
if [ -z "${BIN:-}" ]; then cargo build --release --locked -p fieldsim; fi
for mode in static auto; do
  # shellcheck disable=SC2086
  "$bin" compare "${scenarios[@]}" -d scanlines -l vision -l ekf --seeds "$seeds" \
    --calibration "$mode" --out "$out/$mode" ${EXTRA_ARGS:-} >/dev/null
done
python3 scripts/calib_table.py "$out" --table "$table" "${scenarios[@]}"
