#!/bin/sh
# The GA experiments of docs/experiments.md (section on genetic-algorithm goal detection) (thesis Tables 6.1-6.9): every
# configuration over 10 seeds on scripts/ga_goal_approach.toml (the goal) and
# scripts/ga_ball_approach.toml (the ball rows, detector ga-ball), one job at a time (the
# machine is shared), then the tables and the paired intervals by scripts/ga_tables.py.
# Needs `cargo build --release -p fieldsim`. Output under out/ga-experiments/.
set -eu
cd "$(dirname "$0")/.."
B=./target/release/fieldsim
SC=scripts/ga_goal_approach.toml
SCB=scripts/ga_ball_approach.toml
O=out/ga-experiments
SEEDS=${SEEDS:-10}
run() { # out-dir detector params...
    dir=$1; det=$2; shift 2
    ps=""
    for kv in "$@"; do ps="$ps -p $det.$kv"; done
    # shellcheck disable=SC2086
    $B compare "${SCN:-$SC}" -d "$det" -l odometry --seeds "$SEEDS" -j 1 --out "$O/$dir" -p "$det.threshold=0" $ps >/dev/null
}
# Tables 6.1-6.3: panmictic GA with restarts, beta evolved, MW = 0.5 (thesis experiment 1)
run exp1 ga-panmictic-restarts
# Tables 6.4-6.6: the same with beta derived from the camera tilt (experiment 2)
run exp2 ga-panmictic-restarts derived_beta=true
# Tables 6.7-6.8: MW sweep (experiment 3; MW = 0.5 is exp1)
for mw in 0.0 0.25 0.75; do run "mw-$mw" ga-panmictic-restarts "mw=$mw"; done
# Table 6.9: panmictic / cellular, with and without restarts
for det in ga-panmictic ga-cellular ga-cellular-restarts; do run "t69-$det" "$det"; done
# Table 6.9 with beta derived (not in the thesis; shows whether the ordering depends on it)
for det in ga-panmictic ga-panmictic-restarts ga-cellular ga-cellular-restarts; do
    run "t69d-$det" "$det" derived_beta=true
done
# The ball rows of Tables 6.1, 6.3 (exp. 1), 6.4, 6.6 (exp. 2) and 6.7-6.8 (MW sweep):
# ga-ball is the panmictic GA with restarts with a population for the ball too
ball() { SCN=$SCB; run "$@"; SCN=; }
ball ball-exp1 ga-ball
ball ball-exp2 ga-ball derived_beta=true
for mw in 0.0 0.25 0.75; do ball "ball-mw-$mw" ga-ball "mw=$mw"; done
# Tables 6.4-6.6 with head-encoder (joint-angle) noise: the goal scenario with
# [sensor] head_encoder_sigma_deg = 1 and 2, beta evolved vs derived (not in the thesis)
for s in 1 2; do
    mkdir -p "$O"
    enc="$O/ga_goal_approach_enc$s.toml"
    { cat "$SC"; printf '\n[sensor]\nhead_encoder_sigma_deg = %s\n' "$s"; } > "$enc"
    SCN=$enc run "enc$s-evolved" ga-panmictic-restarts
    SCN=$enc run "enc$s-derived" ga-panmictic-restarts derived_beta=true
    SCN=
done

D=ga_goal_approach
T=scripts/ga_tables.py
echo "## Tables 6.1-6.3 (experiment 1) and 6.4-6.6 (experiment 2)"
python3 $T "beta evolved (exp. 1)=$O/exp1/$D/ga-panmictic-restarts/odometry" \
    "beta derived (exp. 2)=$O/exp2/$D/ga-panmictic-restarts/odometry"
python3 $T --paired "beta evolved (exp. 1)=$O/exp1/$D/ga-panmictic-restarts/odometry" \
    "beta derived (exp. 2)=$O/exp2/$D/ga-panmictic-restarts/odometry"
echo
echo "## Tables 6.7-6.8 (MW sweep), goal at 2.0-2.5 m as in the thesis"
python3 $T --near 2.0 --far 2.5 \
    "MW 0.00=$O/mw-0.0/$D/ga-panmictic-restarts/odometry" \
    "MW 0.25=$O/mw-0.25/$D/ga-panmictic-restarts/odometry" \
    "MW 0.50=$O/exp1/$D/ga-panmictic-restarts/odometry" \
    "MW 0.75=$O/mw-0.75/$D/ga-panmictic-restarts/odometry"
python3 $T --near 2.0 --far 2.5 --paired \
    "MW 0.00=$O/mw-0.0/$D/ga-panmictic-restarts/odometry" \
    "MW 0.25=$O/mw-0.25/$D/ga-panmictic-restarts/odometry" \
    "MW 0.50=$O/exp1/$D/ga-panmictic-restarts/odometry" \
    "MW 0.75=$O/mw-0.75/$D/ga-panmictic-restarts/odometry"
echo
echo "## Table 6.9, goal at 1.05-2.5 m as in the thesis"
python3 $T --near 1.05 --far 2.5 \
    "panmictic=$O/t69-ga-panmictic/$D/ga-panmictic/odometry" \
    "panmictic + restarts=$O/exp1/$D/ga-panmictic-restarts/odometry" \
    "cellular=$O/t69-ga-cellular/$D/ga-cellular/odometry" \
    "cellular + restarts=$O/t69-ga-cellular-restarts/$D/ga-cellular-restarts/odometry"
echo
echo "## Table 6.9: paired per-seed MAE differences (10 seeds, 95 % bootstrap)"
p69() { # base other... (labels of the Table 6.9 directories below)
    for l in "$@"; do
        case $l in
        p) set -- "$@" "panmictic=$O/t69$SFX-ga-panmictic/$D/ga-panmictic/odometry" ;;
        pr) set -- "$@" "panmictic + restarts=$PR" ;;
        c) set -- "$@" "cellular=$O/t69$SFX-ga-cellular/$D/ga-cellular/odometry" ;;
        cr) set -- "$@" "cellular + restarts=$O/t69$SFX-ga-cellular-restarts/$D/ga-cellular-restarts/odometry" ;;
        esac
        shift
    done
    python3 $T --near 1.05 --far 2.5 --paired "$@"
}
SFX= PR=$O/exp1/$D/ga-panmictic-restarts/odometry
p69 pr p c; p69 cr c; p69 p c
echo
echo "## Table 6.9 with beta derived (not in the thesis)"
python3 $T --near 1.05 --far 2.5 \
    "panmictic=$O/t69d-ga-panmictic/$D/ga-panmictic/odometry" \
    "panmictic + restarts=$O/t69d-ga-panmictic-restarts/$D/ga-panmictic-restarts/odometry" \
    "cellular=$O/t69d-ga-cellular/$D/ga-cellular/odometry" \
    "cellular + restarts=$O/t69d-ga-cellular-restarts/$D/ga-cellular-restarts/odometry"
echo
echo "## Table 6.9 with beta derived: paired per-seed MAE differences"
SFX=d PR=$O/t69d-ga-panmictic-restarts/$D/ga-panmictic-restarts/odometry
p69 pr p c; p69 cr c; p69 p c

DB=ga_ball_approach
echo
echo "## Ball rows of Tables 6.1, 6.3 (exp. 1) and 6.4, 6.6 (exp. 2), ball at 1.0-2.2 m"
python3 $T --object ball --near 1.0 --far 2.2 \
    "beta evolved (exp. 1)=$O/ball-exp1/$DB/ga-ball/odometry" \
    "beta derived (exp. 2)=$O/ball-exp2/$DB/ga-ball/odometry"
python3 $T --object ball --near 1.0 --far 2.2 --paired \
    "beta evolved (exp. 1)=$O/ball-exp1/$DB/ga-ball/odometry" \
    "beta derived (exp. 2)=$O/ball-exp2/$DB/ga-ball/odometry"
echo
echo "## Ball rows of Tables 6.7-6.8 (MW sweep), ball at 1.25-1.75 m as in the thesis"
python3 $T --object ball --near 1.25 --far 1.75 \
    "MW 0.00=$O/ball-mw-0.0/$DB/ga-ball/odometry" \
    "MW 0.25=$O/ball-mw-0.25/$DB/ga-ball/odometry" \
    "MW 0.50=$O/ball-exp1/$DB/ga-ball/odometry" \
    "MW 0.75=$O/ball-mw-0.75/$DB/ga-ball/odometry"
python3 $T --object ball --near 1.25 --far 1.75 --paired \
    "MW 0.00=$O/ball-mw-0.0/$DB/ga-ball/odometry" \
    "MW 0.25=$O/ball-mw-0.25/$DB/ga-ball/odometry" \
    "MW 0.50=$O/ball-exp1/$DB/ga-ball/odometry" \
    "MW 0.75=$O/ball-mw-0.75/$DB/ga-ball/odometry"
echo
echo "## Tables 6.4-6.6 with head-encoder noise (sigma 1 and 2 deg): beta evolved vs derived"
for s in 1 2; do
    E=ga_goal_approach_enc$s
    python3 $T "evolved, sigma $s deg=$O/enc$s-evolved/$E/ga-panmictic-restarts/odometry" \
        "derived, sigma $s deg=$O/enc$s-derived/$E/ga-panmictic-restarts/odometry"
    python3 $T --paired "evolved, sigma $s deg=$O/enc$s-evolved/$E/ga-panmictic-restarts/odometry" \
        "derived, sigma $s deg=$O/enc$s-derived/$E/ga-panmictic-restarts/odometry"
done
