//! Convergence of the grid and sampling family on exact data: from the right start the
//! particle filters settle within 5 cm and the grid within 12 cm; started uniformly over
//! the carpet (global localization) they find the robot within a stated number of frames.
//! The tour starts looking at one goal only (three landmarks within 10°, a long ridge of
//! nearly equally likely poses), which is what makes plain MCL slow to find the robot: its
//! particles collapse onto the ridge after the first frame and creep along it as the
//! geometry improves (≈ 0.3 cm per frame), while `sensor-resetting` jumps there.
//! Two fields: four-legged-2007 (goals and beacons) and spl-2008 (goals and posts).

#[path = "sampling_driver.rs"]
mod driver;

use driver::{make, params, run, settled_from, tour};
use field::{FieldMap, ParamValue};

const FRAMES: usize = 600; // 20 s at 30 Hz

fn fields() -> [FieldMap; 2] {
    [FieldMap::four_legged_2007(), FieldMap::spl_2008()]
}

#[test]
fn particle_filters_from_the_right_start_stay_within_5_cm_on_average_after_frame_60() {
    let p = params(&[("known_start", ParamValue::Bool(true))]);
    for f in fields() {
        let truth = tour(&f, FRAMES);
        for name in driver::PARTICLE_FILTERS {
            let mut loc = make(name, &f, truth[0], 7, &p);
            let err = run(loc.as_mut(), &f, &truth, None);
            let mean = err[60..].iter().sum::<f64>() / (FRAMES - 60) as f64;
            let max = err[60..].iter().cloned().fold(0.0, f64::max);
            // augmented-mcl's KLD sampling runs on as few as 500 particles, so its worst
            // frame is the noisiest: 0.092 m with the old motion model (translation σ ∝ the
            // step on both axes), 0.113 m with the world's per-axis one (mean 0.047 →
            // 0.042 m); 0.099 m with issue 15's column stream, but up to 0.112 m over
            // seeds 1–4, so the bound stays
            let max_bound = if name == "augmented-mcl" { 0.12 } else { 0.10 };
            assert!(
                mean < 0.05 && max < max_bound,
                "{name} on {}: after frame 60 mean error {mean:.3} m, max {max:.3} m",
                f.name
            );
        }
    }
}

#[test]
fn grids_settle_within_12_cm() {
    for f in fields() {
        let truth = tour(&f, FRAMES);
        for name in ["markov", "iqe-markov"] {
            // the tour starts at heading 0, on the thesis form's heading lattice, which then
            // knows the heading from the first frame: below 12 cm by frame 150. The tracked
            // form (the default) has to find the heading from the bearings: on spl-2008
            // (posts, no beacons) from frame 290 (mean error after frame 150: 0.105 m), as
            // the start sees one goal only, whose three bearings nearly coincide, so that a
            // lateral offset and a heading error trade off (0.19 m and 2.1° at 4.9 m)
            for (heading, within) in [("thesis", 150), ("tracked", 330)] {
                let p = params(&[("heading", ParamValue::Str(heading.into()))]);
                let mut loc = make(name, &f, truth[0], 7, &p);
                let err = run(loc.as_mut(), &f, &truth, None);
                let from = settled_from(&err, 0.12);
                let mean = err[150..].iter().sum::<f64>() / (FRAMES - 150) as f64;
                assert!(
                    from.is_some_and(|k| k <= within),
                    "{name}, heading={heading} on {}: below 12 cm from frame {from:?}; mean \
                     after 150: {mean:.3}",
                    f.name
                );
            }
        }
    }
}

#[test]
fn particle_filters_from_a_uniform_start_settle_within_15_cm_by_frame_450() {
    let p = params(&[]);
    for f in fields() {
        let truth = tour(&f, FRAMES);
        for name in driver::PARTICLE_FILTERS {
            let mut loc = make(name, &f, truth[0], 11, &p);
            let err = run(loc.as_mut(), &f, &truth, None);
            let from = settled_from(&err, 0.15);
            assert!(
                from.is_some_and(|k| k <= 450),
                "{name} on {}: below 15 cm from frame {from:?}",
                f.name
            );
        }
    }
}
