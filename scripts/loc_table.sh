#!/usr/bin/env bash
# Tables 6.10-6.12 (Vision vs Markov vs IQE Markov, issue 14 items 5-6): one command per
# table. Runs `fieldsim compare` on the table's scenarios with `vision`, `markov` and
# `iqe-markov` (its current defaults), detectors `scanlines` (static filters: the
# committed colour tables and image-quality tree) and `oracle`, SEEDS seeds (default 10;
# each seed walks its own drawn tour of the scenario family), then prints our table
# beside the thesis's with the SD columns and the paired interval of every ordering
# (scripts/loc_table.py).
#
# Usage: scripts/loc_table.sh TABLE [OUT_DIR] [SCENARIO...]
#   TABLE     6.10 (exp. 1 and 2), 6.11 (exp. 3) or 6.12 (exp. 4)
#   OUT_DIR   default out/loc/table-TABLE
#   SCENARIO  names or files standing for the table's experiments, in order (default:
#             nominal-four-legged-2007 lighting-window-gradient | kidnap-one | kidnap-two)
# Environment: SEEDS (default 10), BIN (default ./target/release/fieldsim, built if it is
# the default), EXTRA_ARGS (more `fieldsim compare` arguments, e.g. "-p markov.heading=thesis").
set -euo pipefail
table="${1:?usage: scripts/loc_table.sh TABLE [OUT_DIR] [SCENARIO...]}"
case "$table" in
  6.10) defaults=(nominal-four-legged-2007 lighting-window-gradient) ;;
  6.11) defaults=(kidnap-one) ;;
  6.12) defaults=(kidnap-two) ;;
  *) echo "loc_table.sh: unknown table '$table' (6.10, 6.11 or 6.12)" >&2; exit 2 ;;
esac
out="${2:-out/loc/table-$table}"
shift $(( $# >= 2 ? 2 : 1 ))
if [ $# -gt 0 ]; then scenarios=("$@"); else scenarios=("${defaults[@]}"); fi
seeds="${SEEDS:-10}"
bin="${BIN:-./target/release/fieldsim}"
if [ -z "${BIN:-}" ]; then cargo build --release --locked -p fieldsim; fi
# shellcheck disable=SC2086
"$bin" compare "${scenarios[@]}" -l vision -l markov -l iqe-markov -d scanlines -d oracle \
  --calibration static --seeds "$seeds" --out "$out" ${EXTRA_ARGS:-} >/dev/null
python3 scripts/loc_table.py "$table" "$out" "${scenarios[@]}"
