//! Dropped camera frames and percept latency (issue 11 item 3): `[sensor] drop_rate`, the
//! `drop_frames` event and `[sensor] latency_ms`, end to end through the run loop. A
//! linked-in localizer, `stamps`, reports in its estimate what its view told it (x: the
//! frame index of the capture its percepts come from, or −1 for none; y: how many
//! percepts it got), so `frames.csv` shows what reached the localizer at every frame.

use field::{ParamError, Percepts, Pose2};
use fieldsim::run::{RunOutput, RunRequest, run};
use fieldsim::scenario::{Scenario, load_str};
use localization::{Estimate, Localizer, RobotSetup};
use robot::RobotView;
use std::collections::BTreeMap;
use std::path::Path;

/// Reports the capture its percepts come from and how many it got.
struct Stamps {
    from: f64,
    count: f64,
}

impl Stamps {
    fn build(_: &RobotSetup<'_>) -> Result<Box<dyn Localizer>, ParamError> {
        Ok(Box::new(Stamps {
            from: -1.0,
            count: 0.0,
        }))
    }
}

impl Localizer for Stamps {
    fn name(&self) -> &'static str {
        "stamps"
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        self.from = view.percepts_from.map_or(-1.0, |c| c.frame_index as f64);
    }

    fn predict(&mut self, _: &Pose2) {}

    fn update(&mut self, percepts: &Percepts) {
        self.count = percepts.items.len() as f64;
    }

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: Pose2::new(self.from, self.count, 0.0),
            covariance: [[0.0; 3]; 3],
            confidence: 1.0,
        }
    }
}

/// A 30 s oracle-only walk on the 2007 field, with `extra` appended.
fn scenario(extra: &str) -> Scenario {
    let text = format!(
        "field = \"four-legged-2007\"\nduration_s = 30.0\nrender = false\n\
         [start]\nx_m = -1.5\ny_m = 0.0\n\
         [tour]\nwaypoints = [ {{ x_m = 1.2, y_m = 0.9 }}, {{ x_m = 1.5, y_m = -0.9 }}, \
         {{ x_m = -1.2, y_m = -0.9 }} ]\n{extra}"
    );
    load_str(&text, Path::new("drops.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn one(sc: &Scenario, localizer: &str, seed: u64) -> RunOutput {
    one_with(sc, localizer, seed, &BTreeMap::new())
}

fn one_with(
    sc: &Scenario,
    localizer: &str,
    seed: u64,
    overrides: &BTreeMap<String, field::Params>,
) -> RunOutput {
    fieldsim::external::register_localizer("stamps", Stamps::build).unwrap();
    let localizers = vec![localizer.to_string()];
    let req = RunRequest {
        scenario: sc,
        detector: "oracle",
        localizers: &localizers,
        seed,
        overrides,
    };
    let (_, r) = run(&req).pop().unwrap();
    r.unwrap_or_else(|e| panic!("{e}"))
}

/// One row of `frames.csv`: the columns that matter here.
struct Row {
    est_x: f64,
    est_y: f64,
    percepts: usize,
    event: String,
}

fn rows(csv: &str) -> Vec<Row> {
    csv.lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            Row {
                est_x: c[5].parse().unwrap(),
                est_y: c[6].parse().unwrap(),
                percepts: c[11].parse().unwrap(),
                event: c[12].to_string(),
            }
        })
        .collect()
}

fn dropped(rows: &[Row]) -> Vec<usize> {
    rows.iter()
        .enumerate()
        .filter(|(_, r)| r.event.split('+').any(|e| e == "frame-dropped"))
        .map(|(i, _)| i)
        .collect()
}

#[test]
fn a_drop_rate_of_one_half_drops_about_half_the_frames_the_same_ones_per_seed() {
    let sc = scenario("[sensor]\ndrop_rate = 0.5\n");
    let frames = sc.world.frames as usize;
    let mut sets = Vec::new();
    for seed in 1..=5 {
        let out = one(&sc, "stamps", seed);
        let r = rows(&out.frames_csv);
        let d = dropped(&r);
        let share = d.len() as f64 / frames as f64;
        eprintln!(
            "seed {seed}: {} of {frames} frames dropped ({share:.3})",
            d.len()
        );
        // binomial(900, 0.5): σ = 15 frames = 0.017; ±0.06 is 3.6 σ
        assert!((share - 0.5).abs() < 0.06, "seed {seed}: share {share}");
        assert_eq!(out.summary.dropped_frames as usize, d.len());
        // the localizer got nothing from a dropped frame, and its view said so
        for &i in &d {
            assert_eq!(r[i].percepts, 0, "seed {seed} frame {i}");
            assert_eq!(r[i].est_x, -1.0, "seed {seed} frame {i}");
            assert_eq!(r[i].est_y, 0.0, "seed {seed} frame {i}");
        }
        // and every other frame's percepts come from that frame
        for (i, row) in r.iter().enumerate().filter(|(i, _)| !d.contains(i)) {
            assert_eq!(row.est_x, i as f64, "seed {seed} frame {i}");
        }
        let again = one(&sc, "stamps", seed);
        assert_eq!(
            again.summary.digest, out.summary.digest,
            "seed {seed} repeats"
        );
        sets.push(d);
    }
    assert!(
        sets.windows(2).all(|w| w[0] != w[1]),
        "seeds drop different frames"
    );
}

#[test]
fn a_drop_frames_window_drops_exactly_its_frames() {
    // 2.0 s at 30 Hz is frame 60; 0.5 s is 15 frames: 60..=74
    let sc = scenario("[[events]]\nat_s = 2.0\nkind = \"drop_frames\"\nduration_s = 0.5\n");
    let out = one(&sc, "stamps", 3);
    let r = rows(&out.frames_csv);
    assert_eq!(dropped(&r), (60..75).collect::<Vec<_>>());
    assert_eq!(out.summary.dropped_frames, 15);
    assert_eq!(r[60].event, "drop_frames+frame-dropped");
    assert!(r[59].est_x == 59.0 && r[75].est_x == 75.0);
    // the oracle sees landmarks on most frames of the tour
    assert!(r[75..].iter().filter(|r| r.percepts > 0).count() > 100);
}

#[test]
fn no_drop_rate_and_a_zero_drop_rate_and_latency_give_the_same_run() {
    let a = one(&scenario(""), "mcl", 2);
    let b = one(
        &scenario("[sensor]\ndrop_rate = 0.0\nlatency_ms = 0.0\n"),
        "mcl",
        2,
    );
    assert_eq!(a.summary.digest, b.summary.digest);
    assert_eq!(a.summary.dropped_frames, 0);
    assert_eq!(a.summary.latency_frames, 0);
}

#[test]
fn latency_delays_the_percepts_by_whole_frames_stamped_with_their_capture() {
    let base = one(&scenario(""), "stamps", 4);
    let base = rows(&base.frames_csv);
    // (latency_ms, frames at 30 Hz): ceil(latency · 30 / 1000), exactly k periods = k
    for (ms, d) in [(100.0, 3usize), (1000.0 / 30.0, 1), (34.0, 2), (500.0, 15)] {
        let sc = scenario(&format!("[sensor]\nlatency_ms = {ms:?}\n"));
        assert_eq!(sc.latency_frames(), d as u64, "{ms} ms");
        let out = one(&sc, "stamps", 4);
        assert_eq!(out.summary.latency_frames, d as u64);
        let r = rows(&out.frames_csv);
        for (i, row) in r.iter().enumerate() {
            if i < d {
                assert_eq!((row.est_x, row.percepts), (-1.0, 0), "{ms} ms frame {i}");
            } else {
                // the capture d frames back, with what the detector saw then (scripted:
                // the same truth and oracle draws as without latency)
                assert_eq!(row.est_x, (i - d) as f64, "{ms} ms frame {i}");
                assert_eq!(row.percepts, base[i - d].percepts, "{ms} ms frame {i}");
            }
        }
    }
}

#[test]
fn a_dropped_frame_under_latency_leaves_a_gap_latency_frames_later() {
    let sc = scenario(
        "[sensor]\nlatency_ms = 100.0\n\
         [[events]]\nat_s = 2.0\nkind = \"drop_frames\"\nduration_s = 0.5\n",
    );
    let r = rows(&one(&sc, "stamps", 5).frames_csv);
    assert_eq!(dropped(&r), (60..75).collect::<Vec<_>>());
    for (i, row) in r.iter().enumerate().skip(3) {
        let want = if (63..78).contains(&i) {
            -1.0
        } else {
            (i - 3) as f64
        };
        assert_eq!(row.est_x, want, "frame {i}");
    }
}

#[test]
fn the_built_in_localizers_run_under_drops_and_latency() {
    let sc = scenario("[sensor]\ndrop_rate = 0.3\nlatency_ms = 200.0\n");
    for l in ["ekf", "mcl", "markov", "vision"] {
        let out = one(&sc, l, 1);
        assert!(out.summary.stats.pos_mae_m.is_finite(), "{l}");
        assert!(out.summary.dropped_frames > 0, "{l}");
    }
}

#[test]
fn the_ekf_applies_delayed_percepts_where_they_were_taken() {
    // 300 ms of percept latency (9 frames) on a walk with a sweeping head: the ekf that
    // updates a lagged copy at the capture and predicts again is nearer the run without
    // latency than the one that applies old percepts at today's pose
    let head = "[head]\npattern = \"sweep\"\nyaw_amplitude_deg = 80.0\nperiod_s = 3.0\n";
    let none = scenario(head);
    let late = scenario(&format!("{head}[sensor]\nlatency_ms = 300.0\n"));
    let mut off = field::Params::new();
    off.set("compensate_latency", field::ParamValue::Bool(false));
    let off = BTreeMap::from([("ekf".to_string(), off)]);
    let mae = |o: RunOutput| o.summary.stats.pos_mae_m;
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for seed in 1..=4 {
        let base = mae(one(&none, "ekf", seed));
        let comp = mae(one(&late, "ekf", seed));
        let plain = mae(one_with(&late, "ekf", seed, &off));
        (a, b, c) = (a + base, b + comp, c + plain);
    }
    let (base, comp, plain) = (a / 4.0, b / 4.0, c / 4.0);
    assert!(
        comp < plain,
        "compensated {comp:.4} m, as current {plain:.4} m"
    );
    assert!(
        comp - base < 0.5 * (plain - base),
        "no latency {base:.4}, compensated {comp:.4}, as current {plain:.4} m"
    );
    // without latency the compensation takes the plain path: the same run bit for bit
    let with = one(&none, "ekf", 2);
    let without = one_with(&none, "ekf", 2, &off);
    assert_eq!(with.frames_csv, without.frames_csv);
}
