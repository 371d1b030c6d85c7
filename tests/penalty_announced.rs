//! A penalty the robot is told of (`announced = true`, as the SPL GameController tells
//! a robot it is penalized and unpenalized, never where it is put down): the localizers
//! restart on the touchline spots the rules allow, and recover from the return faster
//! than from the same return unannounced. Scored as `summary.json`'s `penalty_returns`,
//! the kidnap recovery's definition.

use fieldsim::run::{RunOutput, RunRequest, run};
use fieldsim::scenario::{Scenario, load_str};
use std::collections::BTreeMap;
use std::path::Path;

/// `penalty-spl-2020` with the oracle (no rendering: the test is about the localizers'
/// use of the announcement, not about the detector), its `[vary]` family included.
fn penalty_scenario(announced: bool) -> Scenario {
    let text = format!(
        r#"field = "spl-2020"
robot = "nao-v6"
duration_s = 40.0
render = false
[start]
x_m = -3.5
y_m = 0.0
[tour]
waypoints = [
    {{ x_m = 2.5, y_m = 2.0 }},
    {{ x_m = 3.0, y_m = -2.0, theta_deg = 180.0 }},
    {{ x_m = -2.5, y_m = -2.0 }},
    {{ x_m = -3.0, y_m = 2.0, theta_deg = 0.0 }},
]
[head]
pattern = "sweep"
yaw_amplitude_deg = 80.0
period_s = 5.0
[ball]
x_m = 0.0
y_m = 0.0
[[events]]
at_s = 12.0
kind = "penalty"
duration_s = 10.0
announced = {announced}
[vary]
start_radius_m = 0.25
start_theta_deg = [-30, 30]
waypoint_jitter_m = 0.15
event_jitter_s = 2.0
"#
    );
    load_str(&text, Path::new("penalty-announced.toml")).unwrap_or_else(|e| panic!("{e}"))
}

const LOCALIZERS: [&str; 2] = ["mcl-restarts", "markov"];
const SEEDS: std::ops::RangeInclusive<u64> = 1..=6;

/// Each localizer's runs over [`SEEDS`], in [`LOCALIZERS`] order.
fn runs(announced: bool) -> Vec<Vec<RunOutput>> {
    let sc = penalty_scenario(announced);
    let localizers: Vec<String> = LOCALIZERS.iter().map(|s| s.to_string()).collect();
    let overrides = BTreeMap::new();
    let mut out = vec![Vec::new(); LOCALIZERS.len()];
    for seed in SEEDS {
        let req = RunRequest {
            scenario: &sc,
            detector: "oracle",
            localizers: &localizers,
            seed,
            overrides: &overrides,
        };
        for (i, (name, r)) in run(&req).into_iter().enumerate() {
            out[i].push(r.unwrap_or_else(|e| panic!("{name} seed {seed}: {e}")));
        }
    }
    out
}

/// The recovery time after the return, the rest of the run when never recovered.
fn recovery(o: &RunOutput) -> f64 {
    let s = &o.summary;
    assert_eq!(
        s.penalty_returns.len(),
        1,
        "one return: {:?}",
        s.penalty_returns
    );
    let r = s.penalty_returns[0];
    r.recovered_after_s.unwrap_or(40.0 - r.at_s)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

#[test]
fn told_of_the_penalty_mcl_restarts_and_markov_recover_faster_from_the_return() {
    let told = runs(true);
    let untold = runs(false);
    for (i, name) in LOCALIZERS.iter().enumerate() {
        let raw = |runs: &[RunOutput]| -> Vec<Option<f64>> {
            runs.iter()
                .map(|o| o.summary.penalty_returns[0].recovered_after_s)
                .collect()
        };
        eprintln!(
            "{name}: recovered_after_s announced {:?}, unannounced {:?} (None: never)",
            raw(&told[i]),
            raw(&untold[i])
        );
        let a: Vec<f64> = told[i].iter().map(recovery).collect();
        let b: Vec<f64> = untold[i].iter().map(recovery).collect();
        eprintln!(
            "{name}: recovery after the return, announced {a:.3?} (median {:.3} s), \
             unannounced {b:.3?} (median {:.3} s)",
            median(a.clone()),
            median(b.clone())
        );
        for (x, y) in told[i].iter().zip(&untold[i]) {
            let (sx, sy) = (&x.summary, &y.summary);
            assert!(sx.kidnaps.is_empty() && sx.false_resets.is_none(), "{name}");
            // the same return (same seed: same tour, same return frame) in both ...
            let at = sx.penalty_returns[0].at_s;
            assert_eq!(at, sy.penalty_returns[0].at_s);
            // ... 10 s after the penalty (at 12 s ± 2 s)
            assert!((19.9..=24.1).contains(&at), "{name}: return at {at}");
            // and the announcement changes nothing before the return frame
            let back = x
                .frames_csv
                .lines()
                .position(|l| l.contains("penalty-return"))
                .unwrap();
            fn before(o: &RunOutput, n: usize) -> Vec<&str> {
                o.frames_csv.lines().take(n).collect()
            }
            assert_eq!(before(x, back), before(y, back), "{name}");
            assert_ne!(
                sx.digest, sy.digest,
                "{name}: the announcement changes the run"
            );
        }
        assert!(
            median(a.clone()) < median(b.clone()),
            "{name}: announced {a:?} vs unannounced {b:?}"
        );
        assert!(
            a.iter().zip(&b).filter(|(x, y)| x <= y).count() >= 5,
            "{name}: announced {a:?} vs unannounced {b:?}"
        );
    }
}
