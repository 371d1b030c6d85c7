//! The whole closed loop: world step (physics + render), detector, localizer, logs. With
//! `scanlines` (the main job's detector) every frame is rendered and segmented; with the
//! `oracle` the run loop skips the renderer, as batches of oracle runs do.
//! Reported per frame; frames/s = 1 / (time per frame). Deterministic input: the suite's
//! nominal four-legged scenario, seed 1, truncated to 300 frames.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fieldsim::run::{RunRequest, run};
use fieldsim::scenario::{ControlMode, load};
use std::collections::BTreeMap;
use std::path::Path;

const FRAMES: u64 = 300;

fn pipeline(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/nominal-four-legged-2007.toml");
    let mut scenario = load(&path).expect("the suite's nominal scenario loads");
    scenario.world.frames = FRAMES;
    let overrides = BTreeMap::new();
    let mut g = c.benchmark_group("pipeline");
    g.throughput(Throughput::Elements(FRAMES));
    g.sample_size(20);
    for (label, control, detector) in [
        (
            "closed-loop/odometry/scanlines (render + detect)",
            ControlMode::ClosedLoop,
            "scanlines",
        ),
        (
            "closed-loop/odometry/oracle (no render)",
            ControlMode::ClosedLoop,
            "oracle",
        ),
    ] {
        let mut sc = scenario.clone();
        sc.control = control;
        let localizers = ["odometry".to_string()];
        g.bench_function(label, |b| {
            b.iter(|| {
                let r = run(&RunRequest {
                    scenario: &sc,
                    detector,
                    localizers: &localizers,
                    seed: 1,
                    overrides: &overrides,
                });
                assert!(r[0].1.is_ok());
                r
            })
        });
    }
    g.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
