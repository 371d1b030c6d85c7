//! The soak run (issue 6; figures in `docs/soak.md`): one simulated hour
//! (`tests/soak/one-hour.toml`, 108 000 frames at 30 Hz) with a representative set of
//! localizers, twice.
//!
//! ```sh
//! cargo run --release --example soak                       # oracle: odometry, ekf, mcl-restarts
//! cargo run --release --example soak -- --detector scanlines --localizer odometry --minutes 10
//! ```
//!
//! Prints the resident memory (VmRSS) and its peak (VmHWM) from `/proc/self/status` after
//! the first frame and at 1, 10 and 60 minutes of simulated time (Linux; elsewhere "n/a"), checks at every frame that
//! the physics tick is the frame's (`(frame + 1) · substeps`: the capture after the frame's
//! sub-steps) and that `t_s` is derived from it (`tick · dt` bit for bit, and within 2 ulp of
//! `tick / physics rate`), and runs the whole thing a second time to compare the digests.
//! Exit status 1 when a check fails.

use fieldsim::run::{FrameView, RunRequest, run_into_with_hook};
use fieldsim::scenario::load;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// `VmRSS` and `VmHWM` of this process, kB.
fn memory_kb() -> Option<(u64, u64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| -> Option<u64> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        line[name.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

fn mb(kb: u64) -> String {
    format!("{:.1}", kb as f64 / 1024.0)
}

/// Timing checks over a run.
#[derive(Default)]
struct Clock {
    frames: u64,
    /// Frames whose tick is not `(frame + 1) · substeps`.
    tick_mismatches: u64,
    /// Frames whose `t_s` is not `tick · dt` bit for bit.
    t_mismatches: u64,
    /// Largest |t_s − tick / rate| in units of the last place of `t_s`.
    max_ulps_from_division: f64,
}

/// One checkpoint's line.
struct Checkpoint {
    minute: u64,
    frame: u64,
    tick: u64,
    t_s: f64,
    wall_s: f64,
    memory: Option<(u64, u64)>,
}

struct Outcome {
    digests: Vec<(String, Result<String, String>)>,
    /// Bytes of the logs the run streamed to disk (frames.csv, detections.csv, two TUM
    /// trajectories per localizer): they grow with the frames, the memory does not.
    log_bytes: u64,
    checkpoints: Vec<Checkpoint>,
    clock: Clock,
    wall_s: f64,
    frames: u64,
}

fn soak(
    scenario: &fieldsim::scenario::Scenario,
    detector: &str,
    localizers: &[String],
    minutes: &[u64],
) -> Outcome {
    let overrides = BTreeMap::new();
    let req = RunRequest {
        scenario,
        detector,
        localizers,
        seed: 1,
        overrides: &overrides,
    };
    let rate_hz = scenario.world.frame_rate_hz;
    let substeps = u64::from(scenario.world.substeps);
    let physics_hz = rate_hz * substeps as f64;
    let dt = scenario.world.dt_s();
    // the first frame (minute 0), then the last frame of each minute asked for
    let at_frame: Vec<(u64, u64)> = std::iter::once((0, 0))
        .chain(
            minutes
                .iter()
                .map(|&m| (m, ((m as f64 * 60.0 * rate_hz).round() as u64).max(1) - 1)),
        )
        .collect();
    let mut clock = Clock::default();
    let mut checkpoints = Vec::new();
    let t0 = Instant::now();
    let mut hook = |v: &FrameView<'_>| {
        let tick = v.world.tick();
        let t_s = v.world.t_s();
        clock.frames += 1;
        if tick != (v.frame + 1) * substeps || v.truth.tick != tick {
            clock.tick_mismatches += 1;
        }
        if t_s.to_bits() != (tick as f64 * dt).to_bits() {
            clock.t_mismatches += 1;
        }
        let ulp = if t_s == 0.0 {
            f64::MIN_POSITIVE
        } else {
            f64::from_bits(t_s.to_bits() + 1) - t_s
        };
        let off = (t_s - tick as f64 / physics_hz).abs() / ulp;
        clock.max_ulps_from_division = clock.max_ulps_from_division.max(off);
        if let Some(&(minute, _)) = at_frame.iter().find(|(_, f)| *f == v.frame) {
            checkpoints.push(Checkpoint {
                minute,
                frame: v.frame,
                tick,
                t_s,
                wall_s: t0.elapsed().as_secs_f64(),
                memory: memory_kb(),
            });
        }
        true
    };
    // the logs go to disk as the run goes, as `fieldsim run` writes them
    let out = std::env::temp_dir().join(format!("fieldsim-soak-{}", std::process::id()));
    let results = run_into_with_hook(&req, Some(&out), &mut hook);
    let wall_s = t0.elapsed().as_secs_f64();
    let mut log_bytes = 0;
    let mut frames = 0;
    let mut digests = Vec::new();
    for (name, r) in results {
        match r {
            Ok(s) => {
                let dir = fieldsim::output::run_dir(&out, &s.scenario, &s.detector, &name, s.seed);
                for f in ["frames.csv", "detections.csv", "gt.tum", "est.tum"] {
                    log_bytes += std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
                }
                frames = s.frames;
                digests.push((name, Ok(s.digest)));
            }
            Err(e) => digests.push((name, Err(e.to_string()))),
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    Outcome {
        digests,
        log_bytes,
        checkpoints,
        clock,
        wall_s,
        frames,
    }
}

fn main() -> ExitCode {
    let mut detector = "oracle".to_string();
    let mut localizers: Vec<String> = Vec::new();
    let mut minutes_total: u64 = 60;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the flag");
        match a.as_str() {
            "--detector" | "-d" => detector = value(),
            "--localizer" | "-l" => localizers.push(value()),
            "--minutes" => minutes_total = value().parse().expect("--minutes N"),
            other => {
                eprintln!(
                    "unknown argument `{other}`; usage: soak [--detector D] [--localizer L]... [--minutes N]"
                );
                return ExitCode::from(2);
            }
        }
    }
    if localizers.is_empty() {
        localizers = ["odometry", "ekf", "mcl-restarts"]
            .map(String::from)
            .to_vec();
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/soak/one-hour.toml");
    let mut scenario = match load(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let full = scenario.world.frames;
    scenario.world.frames = (minutes_total as f64 * 60.0 * scenario.world.frame_rate_hz)
        .round()
        .min(full as f64) as u64;
    let minutes: Vec<u64> = [1, 10, 60]
        .into_iter()
        .filter(|&m| m <= minutes_total)
        .collect();
    println!(
        "soak: {} ({} frames at {} Hz, {} physics sub-steps), detector {detector}, localizers {}",
        path.display(),
        scenario.world.frames,
        scenario.world.frame_rate_hz,
        scenario.world.substeps,
        localizers.join(", ")
    );
    if let Some((rss, hwm)) = memory_kb() {
        println!("before: VmRSS {} MB, VmHWM {} MB", mb(rss), mb(hwm));
    }
    let mut ok = true;
    let mut runs = Vec::new();
    for pass in 1..=2 {
        let o = soak(&scenario, &detector, &localizers, &minutes);
        println!(
            "run {pass}: {} frames in {:.1} s wall ({:.0} frames/s, {:.1} × real time)",
            o.frames,
            o.wall_s,
            o.frames as f64 / o.wall_s,
            o.frames as f64 / scenario.world.frame_rate_hz / o.wall_s
        );
        for c in &o.checkpoints {
            let mem = c
                .memory
                .map(|(rss, hwm)| format!("VmRSS {} MB, VmHWM {} MB", mb(rss), mb(hwm)))
                .unwrap_or_else(|| "memory n/a".into());
            println!(
                "  {:>2} min: frame {}, tick {}, t_s {}, wall {:.1} s: {mem}",
                c.minute, c.frame, c.tick, c.t_s, c.wall_s
            );
        }
        println!(
            "  logs streamed to disk: {} MB (frames.csv, detections.csv, gt/est TUM per localizer)",
            mb(o.log_bytes / 1024)
        );
        let k = &o.clock;
        println!(
            "  clock: {} frames checked; tick != (frame+1)·substeps: {}; t_s != tick·dt: {}; \
             max |t_s − tick/rate| = {} ulp",
            k.frames, k.tick_mismatches, k.t_mismatches, k.max_ulps_from_division
        );
        if k.tick_mismatches > 0 || k.t_mismatches > 0 || k.max_ulps_from_division > 2.0 {
            println!("  FAIL: the clock drifted");
            ok = false;
        }
        for (name, d) in &o.digests {
            match d {
                Ok(d) => println!("  {name}: digest {d}"),
                Err(e) => {
                    println!("  {name}: FAILED: {e}");
                    ok = false;
                }
            }
        }
        runs.push(o);
    }
    let same = runs[0].digests == runs[1].digests;
    println!(
        "digests of run 1 and run 2: {}",
        if same { "equal" } else { "DIFFERENT" }
    );
    if let Some((rss, hwm)) = memory_kb() {
        println!("after: VmRSS {} MB, VmHWM {} MB", mb(rss), mb(hwm));
    }
    if same && ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
