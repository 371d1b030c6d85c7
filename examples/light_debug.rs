//! Replays a run's own `scanlines` front end beside it and dumps chosen frames: the
//! calibrator's state (per-filter quality and source entry, the smoothed carpet key and
//! its entry, recalibration counts, local cells), the yellow and sky-blue pixel
//! statistics, the percepts, and the RGB and class images as PNG files. Used to find
//! why the window gradient's own goal was lost (docs/experiments.md, "Local light").
//!
//! ```text
//! cargo run --release --example light_debug -- SCENARIO SEED FRAMES [auto|frame|static] [OUT_DIR]
//! ```
//!
//! FRAMES: comma-separated frame numbers or ranges (`655-690,774`). The mode: `auto`
//! (default: automatic calibration with local light), `frame` (`local_light = false`) or
//! `static`. Images go to OUT_DIR (default `/tmp/light-dbg`) as
//! `SCENARIO-SEED-FRAME-{rgb,cls}.png`. With `CELLS=1` in the environment the per-cell
//! carpet keys (and, for cells with filters of their own, their table entry) are printed
//! too. Each dumped frame also says whether the replayed percepts equal the run's
//! (`mirror-same`): the replay is only evidence when they do.

use anyhow::{Context, bail};
use field::{ParamValue, Params, Percepts};
use fieldsim::run::{FrameView, RunRequest, run_with_hook};
use std::collections::BTreeMap;
use std::path::PathBuf;
use vision::{ColourClass as C, Frontend, Scanlines};

fn frames(spec: &str) -> anyhow::Result<Vec<u64>> {
    let mut v = Vec::new();
    for part in spec.split(',') {
        match part.split_once('-') {
            Some((lo, hi)) => {
                let (lo, hi): (u64, u64) = (lo.parse()?, hi.parse()?);
                if hi < lo {
                    bail!("frame range {part}: the end is before the start");
                }
                v.extend(lo..=hi);
            }
            None => v.push(part.parse().with_context(|| format!("frame `{part}`"))?),
        }
    }
    Ok(v)
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 3 {
        bail!("usage: light_debug SCENARIO SEED FRAMES [auto|frame|static] [OUT_DIR]");
    }
    let scen = &a[0];
    let seed: u64 = a[1].parse().context("SEED")?;
    let frames = frames(&a[2])?;
    let mode = a.get(3).map_or("auto", String::as_str);
    if !["auto", "frame", "static"].contains(&mode) {
        bail!("mode `{mode}`: one of auto, frame, static");
    }
    let out_dir = PathBuf::from(a.get(4).map_or("/tmp/light-dbg", String::as_str));
    std::fs::create_dir_all(&out_dir)?;
    let cells = std::env::var_os("CELLS").is_some();
    let sc = fieldsim::suite::load_all(std::slice::from_ref(scen))?.remove(0);
    let varied = sc.for_seed(seed, fieldsim::boundary::world_root(seed))?;
    let field = varied.world.field.clone();
    let mut p = Params::new();
    p.set(
        "calibration",
        ParamValue::Str(if mode == "static" { "static" } else { "auto" }.into()),
    );
    p.set("local_light", ParamValue::Bool(mode == "auto"));
    let mut overrides = BTreeMap::new();
    overrides.insert("scanlines".to_string(), p.clone());
    let mut fe = Frontend::new(&p)?;
    let mut det = Scanlines::new(&field, &Params::new())?;
    let mut out = Percepts::default();
    let names = vec!["odometry".to_string()];
    let req = RunRequest {
        scenario: &sc,
        detector: "scanlines",
        localizers: &names,
        seed,
        overrides: &overrides,
    };
    let last = frames.iter().copied().max().unwrap_or(0);
    let mut failed: Option<anyhow::Error> = None;
    let res = run_with_hook(&req, &mut |v: &FrameView<'_>| {
        let img = v.world.image();
        let cam = v.observation.camera;
        fe.run(img, &v.observation.sensor, &mut out, |seg, out| {
            det.detect_segmented(seg, &cam, out)
        });
        if frames.contains(&v.frame) {
            dump(v, &fe, &out, cells);
            let name = |k: &str| out_dir.join(format!("{scen}-{seed}-{}-{k}.png", v.frame));
            let (w, h) = (img.width, img.height);
            let pal = [
                [0, 0, 0],
                [0, 140, 0],
                [255, 255, 255],
                [255, 230, 0],
                [80, 180, 255],
                [255, 120, 0],
            ];
            let mut cls = Vec::with_capacity(3 * (w * h) as usize);
            for &k in fe.segmenter().cleaned() {
                cls.extend_from_slice(&pal[usize::from(k).min(pal.len() - 1)]);
            }
            let r = fieldsim::snapshot::write_png(&name("rgb"), w, h, &img.to_rgb8())
                .and_then(|()| fieldsim::snapshot::write_png(&name("cls"), w, h, &cls));
            if let Err(e) = r {
                failed = Some(e);
                return false;
            }
        }
        v.frame < last
    });
    if let Some(e) = failed {
        return Err(e);
    }
    for (n, r) in res {
        r.with_context(|| format!("localizer {n}"))?;
    }
    Ok(())
}

/// Prints one frame's state (module docs).
fn dump(v: &FrameView<'_>, fe: &Frontend, out: &Percepts, cells: bool) {
    println!(
        "frame {} t {:.3} truth ({:.3}, {:.3}, {:.1} deg) exposure {} ms mirror-same {}",
        v.frame,
        v.observation.t_s,
        v.truth.pose.x,
        v.truth.pose.y,
        v.truth.pose.theta.to_degrees(),
        v.observation.sensor.exposure_ms,
        out.items == v.percepts.items
    );
    let seg = fe.segmenter();
    let (sy, sb) = (seg.stats(C::Yellow), seg.stats(C::SkyBlue));
    if let Some(c) = fe.calibrator() {
        let q = |k: C| format!("{:?}/{:.3}", c.source(k), c.filter_quality(k));
        println!(
            "  source/quality yellow {} sky-blue {} green {} white {} | key {:?} entry {:?} (light, K) | {:?} | local cells {:?}",
            q(C::Yellow),
            q(C::SkyBlue),
            q(C::Green),
            q(C::White),
            c.key().map(|k| k.map(f64::round)),
            c.entry().map(|e| (e.light, e.kelvin)),
            c.counts(),
            c.local().map(|l| l.local_cells()),
        );
        if let Some(l) = c.local().filter(|_| cells) {
            let (cols, rows) = l.grid();
            for r in 0..rows {
                let mut line = String::new();
                for col in 0..cols {
                    line += &match (l.cell_key(col, r), l.cell_entry(col, r)) {
                        (None, _) => "      -      ".to_string(),
                        (Some(k), None) => format!(" {:3},{:3},{:3}   ", k[0], k[1], k[2]),
                        (Some(k), Some(e)) => {
                            format!(" {:3},{:3},{:3}e{e:2}", k[0], k[1], k[2])
                        }
                    };
                }
                println!("  cells r{r:2}{line}");
            }
        }
    }
    println!(
        "  yellow px {} (sx {:.1}, sy {:.1}) sky-blue px {} (sx {:.1}, sy {:.1})",
        sy.count, sy.sigma_x, sy.sigma_y, sb.count, sb.sigma_x, sb.sigma_y
    );
    for it in &out.items {
        println!(
            "  {:?} {:?} r {:.3} b {:.1} q {:.3}",
            it.kind,
            it.material,
            it.range_m,
            it.bearing_rad.to_degrees(),
            it.quality
        );
    }
}
