//! Runs `STEPS` steady-state steps (predict + update with three exact percepts +
//! estimate) of one localizer, for instruction counting under
//! `valgrind --tool=callgrind` (deterministic, unlike wall time on a shared machine).
//! The setting is the one of `benches/sampling.rs`.
//!
//! `cargo build --release -p localization --example profile_step`, then
//! `valgrind --tool=callgrind target/release/examples/profile_step markov 200`; further
//! arguments set the localizer's parameters (`profile_step markov 200 heading=thesis`),
//! except `field=NAME` (a field preset instead of `four-legged-2007`) and `known=false`
//! (percepts without their landmark's identity, so that each may be any landmark of its
//! kind and colour: on `spl-2020`'s identical white goals, the main job's case of several
//! candidates per percept), and `simd=portable|v3|v4` (the widest vector level the kernels
//! may use, [`localization::cap_vector_level`]: every level gives the same bits, so only
//! the speed differs; valgrind has no AVX-512, so under it the default runs V3).
//! Without valgrind it prints the median and minimum wall time per phase and step.
//!
//! `profile_step --setting` prints the setting as JSON (field, carpet, landmarks, start
//! pose, step, the percept rule) for `scripts/mcl_numpy_peer.py`, the numpy implementation
//! of the same MCL step that the speed table compares with.

use field::{FieldMap, ParamValue, Params, Percept, Percepts, Pose2};
use localization::{RobotSetup, build};
use std::hint::black_box;

fn percepts_at(pose: &Pose2, field: &FieldMap, known: bool) -> Percepts {
    let mut ps = Percepts::default();
    for l in field.landmarks() {
        let (r, b) = pose.range_bearing_to(l.position);
        if ps.items.len() < 3 && b.abs() < 1.2 {
            ps.items.push(Percept::of_landmark(&l, r, b, known));
        }
    }
    ps
}

/// The start pose and the step of every frame.
const START: Pose2 = Pose2 {
    x: 0.5,
    y: 0.0,
    theta: std::f64::consts::PI,
};

fn print_setting(f: &FieldMap) {
    let lm: Vec<String> = f
        .landmarks()
        .iter()
        .map(|l| format!("[{}, {}]", l.position.x, l.position.y))
        .collect();
    let h = f.carpet_half_extent();
    println!(
        "{{\"field\": \"{}\", \"carpet_half_m\": [{}, {}], \"landmarks\": [{}], \
         \"start\": [{}, {}, {}], \"step\": [0.01, 0.0, 0.002], \"warmup\": 60, \
         \"percepts\": \"the first 3 landmarks with |bearing| < 1.2 rad, exact\", \
         \"particles\": 1000}}",
        f.name,
        h.x,
        h.y,
        lm.join(", "),
        START.x,
        START.y,
        START.theta
    );
}

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "markov".to_string());
    if name == "--setting" {
        print_setting(&FieldMap::four_legged_2007());
        return;
    }
    let steps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(200);
    let mut f = FieldMap::four_legged_2007();
    let mut known = true;
    let mut params = Params::new();
    if !name.contains("markov") {
        params.set("known_start", ParamValue::Bool(true));
    }
    // further arguments: the localizer's parameters as KEY=VALUE (`heading=thesis`), and
    // the setting's `field` and `known`
    for kv in args {
        let Some((k, v)) = kv.split_once('=') else {
            eprintln!("profile_step: `{kv}` is not KEY=VALUE");
            std::process::exit(2);
        };
        match (k, v) {
            ("field", v) => {
                f = FieldMap::preset(v).unwrap_or_else(|e| {
                    eprintln!("profile_step: {e}");
                    std::process::exit(2);
                })
            }
            ("known", "true" | "false") => known = v == "true",
            ("simd", v) => localization::cap_vector_level(match v {
                "portable" => localization::VectorLevel::Portable,
                "v3" => localization::VectorLevel::V3,
                "v4" => localization::VectorLevel::V4,
                _ => {
                    eprintln!("profile_step: `simd` is portable, v3 or v4, not `{v}`");
                    std::process::exit(2);
                }
            }),
            ("known", _) => {
                eprintln!("profile_step: `known` is true or false, not `{v}`");
                std::process::exit(2);
            }
            _ => params.set(k, ParamValue::parse(v)),
        }
    }
    let lm = f.landmarks();
    let start = START;
    let ctx = RobotSetup {
        field: &f,
        landmarks: &lm,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(start),
        seed: localization::RobotSeed::from_root(1),
        params: &params,
    };
    let mut loc = build(&name, &ctx).expect("registered localizer");
    let step = Pose2::new(0.01, 0.0, 0.002);
    let mut truth = start;
    // wall time per phase and step (rough, for orientation only on a shared machine: the
    // medians and the minima, which a loaded machine disturbs least)
    let mut t: [Vec<f64>; 4] = Default::default();
    for i in 0..60 + steps {
        let next = truth.compose(&step);
        let next = if next.x.abs() > 1.5 { start } else { next };
        let odo = truth.between(&next);
        truth = next;
        let ps = percepts_at(&truth, &f, known);
        let t0 = std::time::Instant::now();
        loc.predict(&odo);
        let t1 = std::time::Instant::now();
        loc.update(&ps);
        let t2 = std::time::Instant::now();
        black_box(loc.estimate());
        let t3 = std::time::Instant::now();
        if i >= 60 {
            let us = |a: std::time::Instant, b: std::time::Instant| (b - a).as_secs_f64() * 1e6;
            t[0].push(us(t0, t1));
            t[1].push(us(t1, t2));
            t[2].push(us(t2, t3));
            t[3].push(us(t0, t3));
        }
    }
    let e = loc.estimate().pose;
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            (v[v.len() / 2], v[0])
        }
    };
    let [p, u, es, all] = t.each_mut().map(stats);
    println!(
        "{name}: {steps} steps, final estimate {:.4} {:.4} {:.4}; µs per step (median / min): \
         predict {:.1} / {:.1}, update {:.1} / {:.1}, estimate {:.1} / {:.1}, step {:.1} / {:.1}",
        e.x, e.y, e.theta, p.0, p.1, u.0, u.1, es.0, es.1, all.0, all.1
    );
}
