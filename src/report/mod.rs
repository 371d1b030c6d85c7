//! `fieldsim report DIR`: one self-contained HTML page for a `compare` output directory —
//! the comparison tables, the plots ([`plot`]) and, per scenario, a sample camera frame
//! and a top-down view — written to `DIR/report.html`; the plots also go to `DIR/plots/`
//! as PNG and SVG.
//!
//! The page references nothing outside itself: images are `data:` URIs, the style sheet
//! is inline, there is no script. Everything comes from the directory (`compare.json`,
//! `compare.md`, and the first seed's `frames.csv` / `detections.csv` of each run), except
//! the sample frames and the field drawn under the trajectories, which need the scenario
//! file: the ones given, else the default suite's file of that name. The page depends
//! only on the directory's contents and the scenario files, so it is the same every time.

pub mod plot;

use crate::output::write_atomic;
use crate::scenario::Scenario;
use plot::{ErrorOverTime, EventMarker, Figure, Histogram, Series, Trajectories};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Name of the page in the compare directory.
pub const REPORT_FILE: &str = "report.html";
/// Directory (inside the compare directory) the plots are written to.
pub const PLOTS_DIR: &str = "plots";

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The directory is not one `compare` (or `merge`) wrote.
    #[error("{dir}: not a compare output directory: {why}")]
    NotACompareDir {
        /// The directory.
        dir: PathBuf,
        /// What is missing or wrong.
        why: String,
    },
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
    /// A file could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// What [`write_report`] made.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    /// The page.
    pub path: PathBuf,
    /// Its size, bytes.
    pub bytes: usize,
    /// Images embedded in it.
    pub images: usize,
    /// Plot files written beside it (PNG and SVG).
    pub plot_files: Vec<PathBuf>,
    /// What could not be shown (missing runs, scenario files, failed snapshots).
    pub notes: Vec<String>,
}

/// One row of `compare.json`, as far as the report needs it.
#[derive(Debug, Clone)]
struct RowKey {
    scenario: String,
    detector: String,
    localizer: String,
}

/// The columns of one run's `frames.csv` that the plots use.
#[derive(Debug, Clone, Default)]
struct Frames {
    t_s: Vec<f64>,
    gt: Vec<(f64, f64)>,
    est: Vec<(f64, f64)>,
    pos_err_m: Vec<f64>,
    events: Vec<EventMarker>,
}

/// Reads the rows of `compare.json`: an array of rows, or an object holding one under
/// `rows`.
fn read_rows(dir: &Path) -> Result<Vec<RowKey>, ReportError> {
    let not = |why: String| ReportError::NotACompareDir {
        dir: dir.to_path_buf(),
        why,
    };
    if !dir.is_dir() {
        return Err(not("no such directory".into()));
    }
    let p = dir.join("compare.json");
    let bytes = std::fs::read(&p).map_err(|e| {
        not(format!(
            "cannot read compare.json ({e}); run `fieldsim compare --out DIR` first"
        ))
    })?;
    let v: serde_json::Value = serde_json::from_slice(&bytes)
        .map_err(|e| not(format!("compare.json does not parse: {e}")))?;
    let rows = match &v {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("rows") {
            Some(serde_json::Value::Array(a)) => a,
            _ => return Err(not("compare.json holds no rows".into())),
        },
        _ => return Err(not("compare.json holds no rows".into())),
    };
    let mut out = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let s = |k: &str| {
            r.get(k)
                .and_then(|x| x.as_str())
                .map(str::to_string)
                .ok_or_else(|| not(format!("compare.json row {i} has no `{k}`")))
        };
        out.push(RowKey {
            scenario: s("scenario")?,
            detector: s("detector")?,
            localizer: s("localizer")?,
        });
    }
    Ok(out)
}

/// Index of each named column in a CSV header.
fn columns(header: &str, names: &[&str]) -> Option<Vec<usize>> {
    let cols: Vec<&str> = header.split(',').collect();
    names
        .iter()
        .map(|n| cols.iter().position(|c| c == n))
        .collect()
}

fn num(s: Option<&&str>) -> f64 {
    s.and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

fn read_frames(path: &Path) -> Result<Frames, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let names = [
        "t_s",
        "gt_x_m",
        "gt_y_m",
        "est_x_m",
        "est_y_m",
        "pos_err_m",
        "event",
    ];
    let c = lines
        .next()
        .and_then(|h| columns(h, &names))
        .ok_or_else(|| {
            format!(
                "{}: header lacks one of {}",
                path.display(),
                names.join(",")
            )
        })?;
    let mut f = Frames::default();
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        let t = num(v.get(c[0]));
        f.t_s.push(t);
        f.gt.push((num(v.get(c[1])), num(v.get(c[2]))));
        f.est.push((num(v.get(c[3])), num(v.get(c[4]))));
        f.pos_err_m.push(num(v.get(c[5])));
        if let Some(ev) = v.get(c[6]).filter(|e| !e.is_empty()) {
            f.events.push(EventMarker {
                t_s: t,
                name: ev.to_string(),
            });
        }
    }
    Ok(f)
}

/// `(object class, est_dist_m − true_dist_m)` of every detection with a ground truth: the
/// `hit` rows when the file has a `status` column (false positives and missed objects
/// are not distance errors), the class from the `class` column or else the first word of
/// the object's name (`goal-own`, `post-opp-left`, `beacon-left`, `ball`).
fn read_detection_errors(path: &Path) -> Result<Vec<(String, f64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let names = ["object", "est_dist_m", "true_dist_m"];
    let c = columns(header, &names).ok_or_else(|| {
        format!(
            "{}: header lacks one of {}",
            path.display(),
            names.join(",")
        )
    })?;
    let class_col = columns(header, &["class"]).map(|v| v[0]);
    let status_col = columns(header, &["status"]).map(|v| v[0]);
    let mut out = Vec::new();
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        if status_col.is_some_and(|k| v.get(k) != Some(&"hit")) {
            continue;
        }
        let (est, truth) = (num(v.get(c[1])), num(v.get(c[2])));
        if est.is_finite() && truth.is_finite() {
            let object = v.get(c[0]).copied().unwrap_or("");
            let class = match class_col.and_then(|k| v.get(k)).filter(|s| !s.is_empty()) {
                Some(cl) => cl.to_string(),
                None => object.split('-').next().unwrap_or(object).to_string(),
            };
            out.push((class, est - truth));
        }
    }
    Ok(out)
}

/// Seeds with a `summary.json` in `DIR/<scenario>/<detector>/<localizer>/`, ascending.
fn seeds_of(dir: &Path, k: &RowKey) -> Vec<u64> {
    let base = dir.join(&k.scenario).join(&k.detector).join(&k.localizer);
    let mut seeds: Vec<u64> = std::fs::read_dir(&base)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    let seed = name.strip_prefix("seed-")?.parse().ok()?;
                    e.path().join("summary.json").is_file().then_some(seed)
                })
                .collect()
        })
        .unwrap_or_default();
    seeds.sort_unstable();
    seeds
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                s.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// Text escaped for HTML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// Markdown as `compare.md` writes it (pipe tables, `- ` list items, paragraphs) as HTML.
pub fn markdown_to_html(md: &str) -> String {
    let mut out = String::new();
    let lines: Vec<&str> = md.lines().collect();
    let cells = |l: &str| -> Vec<String> {
        let t = l.trim().trim_start_matches('|').trim_end_matches('|');
        t.split('|').map(|c| c.trim().to_string()).collect()
    };
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i].trim();
        if l.starts_with('|') {
            let mut block = Vec::new();
            while i < lines.len() && lines[i].trim().starts_with('|') {
                block.push(lines[i].trim());
                i += 1;
            }
            let is_rule = |l: &str| {
                cells(l)
                    .iter()
                    .all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':')))
            };
            let aligns: Vec<&str> = match block.get(1) {
                Some(r) if is_rule(r) => cells(r)
                    .iter()
                    .map(|c| if c.ends_with(':') { "right" } else { "left" })
                    .collect(),
                _ => vec![],
            };
            out.push_str("<table>\n<thead><tr>");
            for c in cells(block[0]) {
                let _ = write!(out, "<th>{}</th>", escape(&c));
            }
            out.push_str("</tr></thead>\n<tbody>\n");
            let body = if aligns.is_empty() { 1 } else { 2 };
            for r in block.iter().skip(body) {
                out.push_str("<tr>");
                for (k, c) in cells(r).iter().enumerate() {
                    let al = aligns.get(k).copied().unwrap_or("left");
                    let _ = write!(out, "<td class=\"{al}\">{}</td>", escape(c));
                }
                out.push_str("</tr>\n");
            }
            out.push_str("</tbody>\n</table>\n");
            continue;
        }
        if l.starts_with("- ") {
            out.push_str("<ul>\n");
            while i < lines.len() {
                let Some(item) = lines[i].trim().strip_prefix("- ") else {
                    break;
                };
                let _ = writeln!(out, "<li>{}</li>", escape(item));
                i += 1;
            }
            out.push_str("</ul>\n");
            continue;
        }
        if !l.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", escape(l));
        }
        i += 1;
    }
    out
}

/// A file-name-safe form of a name.
fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn png_img(png: &[u8], kind: &str, alt: &str, class: &str) -> String {
    format!(
        "<img class=\"{class}\" data-kind=\"{kind}\" alt=\"{}\" src=\"data:image/png;base64,{}\">",
        escape(alt),
        base64(png)
    )
}

/// Unique values in first-appearance order.
fn unique<'a>(it: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut v: Vec<&str> = Vec::new();
    for x in it {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;color:#222}\
table{border-collapse:collapse;font-size:13px;margin:0.5em 0 1em}\
th,td{border:1px solid #ccc;padding:3px 6px}th{background:#f0f0f0}td.right{text-align:right}\
tbody tr:nth-child(even){background:#fafafa}figure{display:inline-block;margin:0.5em 1em 0.5em 0;vertical-align:top}\
figcaption{font-size:12px;color:#555}img.frame{image-rendering:pixelated;max-width:100%;height:auto}\
img.plot{max-width:100%}.meta{color:#666}nav a{margin-right:1em}";

/// The scenario of this name: among `given`, else the default suite's file of that name.
fn find_scenario(name: &str, given: &[Scenario], notes: &mut Vec<String>) -> Option<Scenario> {
    if let Some(s) = given.iter().find(|s| s.name == name) {
        return Some(s.clone());
    }
    let files = crate::suite::resolve(name);
    let f = files.first().filter(|f| f.is_file());
    match f.map(|f| crate::scenario::load(f)) {
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => {
            notes.push(format!("scenario `{name}`: {e}"));
            None
        }
        None => {
            notes.push(format!(
                "scenario `{name}`: no scenario file found (pass it with --scenario FILE): no sample frames, no field under the trajectories"
            ));
            None
        }
    }
}

/// Seconds into a scenario of its sample frames: the middle of the run.
fn sample_at_s(s: &Scenario) -> f64 {
    0.5 * s.world.frames as f64 / s.world.frame_rate_hz
}

type Snapshot = anyhow::Result<(u32, u32, Vec<u8>)>;

/// The sample frame of each task `(scenario index, top view?)`, rendered on all cores
/// (each a deterministic run of its own; results in task order).
fn sample_frames(
    tasks: &[(usize, bool)],
    scenarios: &[Option<Scenario>],
    localizer: &(dyn Fn(usize) -> Option<String> + Sync),
) -> Vec<Option<Snapshot>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done: std::sync::Mutex<Vec<(usize, Snapshot)>> = std::sync::Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, tasks.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(si, top)) = tasks.get(k) else {
                        break;
                    };
                    let r = match (&scenarios[si], localizer(si)) {
                        (Some(s), Some(l)) => {
                            crate::snapshot::snapshot(s, &l, 1, sample_at_s(s), top)
                        }
                        _ => Err(anyhow::anyhow!("no scenario file or no localizer")),
                    };
                    done.lock()
                        .expect("no panics holding the lock")
                        .push((k, r));
                }
            });
        }
    });
    let mut out: Vec<Option<Snapshot>> = (0..tasks.len()).map(|_| None).collect();
    for (k, r) in done.into_inner().expect("workers finished") {
        out[k] = Some(r);
    }
    out
}

/// Both formats of one figure: writes `plots/<stem>.png` and `.svg`, returns the PNG.
fn plot_files(
    dir: &Path,
    stem: &str,
    fig: &impl Figure,
    written: &mut Vec<PathBuf>,
) -> Result<Vec<u8>, ReportError> {
    let png = plot::png(fig)?;
    let svg = plot::svg(fig)?;
    for (ext, bytes) in [("png", png.as_slice()), ("svg", svg.as_bytes())] {
        let p = dir.join(PLOTS_DIR).join(format!("{stem}.{ext}"));
        write_atomic(&p, bytes).map_err(|source| ReportError::Write {
            path: p.clone(),
            source,
        })?;
        written.push(p);
    }
    Ok(png)
}

/// Makes `DIR/report.html` (and `DIR/plots/`) from a compare output directory. `given`
/// are scenarios to take the sample frames and field geometry from (by name); scenarios
/// not among them are looked up in the default suite.
pub fn write_report(dir: &Path, given: &[Scenario]) -> Result<ReportSummary, ReportError> {
    let rows = read_rows(dir)?;
    let md = std::fs::read_to_string(dir.join("compare.md")).map_err(|e| {
        ReportError::NotACompareDir {
            dir: dir.to_path_buf(),
            why: format!("cannot read compare.md ({e})"),
        }
    })?;
    let mut notes: Vec<String> = Vec::new();
    let mut plot_files_written: Vec<PathBuf> = Vec::new();
    let mut images = 0usize;
    let scenarios = unique(rows.iter().map(|r| r.scenario.as_str()));
    let detectors = unique(rows.iter().map(|r| r.detector.as_str()));

    let mut body = String::new();
    // per scenario × detector: error over time, trajectories; detections pooled per detector
    let mut detection_errors: Vec<Vec<(String, f64)>> = vec![Vec::new(); detectors.len()];
    let mut scenario_html = String::new();
    // the sample frames re-simulate half of each scenario: all of them in parallel first
    let found: Vec<Option<Scenario>> = scenarios
        .iter()
        .map(|name| find_scenario(name, given, &mut notes))
        .collect();
    let first_localizer = |name: &str| {
        rows.iter()
            .find(|r| r.scenario == name)
            .map(|r| r.localizer.clone())
    };
    let tasks: Vec<(usize, bool)> = (0..scenarios.len())
        .filter(|&i| found[i].is_some())
        .flat_map(|i| [(i, false), (i, true)])
        .collect();
    let mut frames = sample_frames(&tasks, &found, &|i| first_localizer(scenarios[i]));
    for (si, sc_name) in scenarios.iter().enumerate() {
        let sc = found[si].clone();
        let id = format!("scenario-{}", slug(sc_name));
        let _ = writeln!(
            scenario_html,
            "<section id=\"{id}\">\n<h2>Scenario {}</h2>",
            escape(sc_name)
        );
        if let Some(s) = &sc {
            let _ = writeln!(
                scenario_html,
                "<p>{} <span class=\"meta\">({}, {} control, {:.0} s)</span></p>",
                escape(&s.description),
                escape(&s.world.field.name),
                escape(s.control.name()),
                s.world.frames as f64 / s.world.frame_rate_hz
            );
        }
        let sc_rows: Vec<&RowKey> = rows.iter().filter(|r| r.scenario == *sc_name).collect();
        // sample frames: the middle of the run, estimate of the first localizer
        if let (Some(s), Some(first)) = (&sc, sc_rows.first()) {
            let at_s = sample_at_s(s);
            scenario_html.push_str("<div class=\"frames\">\n");
            for (top, kind, what) in [(false, "camera", "camera frame"), (true, "top", "top view")]
            {
                let snap = tasks
                    .iter()
                    .position(|t| *t == (si, top))
                    .and_then(|k| frames[k].take())
                    .unwrap_or_else(|| Err(anyhow::anyhow!("not rendered")));
                match snap {
                    Ok((w, h, px)) => {
                        let png = plot::encode_png(w, h, &px).map_err(|e| {
                            ReportError::Plot(plot::PlotError {
                                title: format!("{sc_name} {what}"),
                                message: e.to_string(),
                            })
                        })?;
                        let scale = if top { 1 } else { 2 };
                        let img = png_img(
                            &png,
                            kind,
                            &format!("{sc_name}: {what} at {at_s:.1} s"),
                            "frame",
                        );
                        let img = img.replacen(
                            "<img ",
                            &format!("<img width=\"{}\" height=\"{}\" ", w * scale, h * scale),
                            1,
                        );
                        images += 1;
                        let _ = writeln!(
                            scenario_html,
                            "<figure>{img}<figcaption>{} at t = {at_s:.1} s (seed 1{})</figcaption></figure>",
                            escape(what),
                            if top {
                                format!(
                                    "; black disc: truth, magenta ring: {} fed by the oracle",
                                    escape(&first.localizer)
                                )
                            } else {
                                String::new()
                            }
                        );
                    }
                    Err(e) => notes.push(format!("scenario `{sc_name}`: no {what}: {e:#}")),
                }
            }
            scenario_html.push_str("</div>\n");
        }
        for (di, det) in detectors.iter().enumerate() {
            let det_rows: Vec<&&RowKey> = sc_rows.iter().filter(|r| r.detector == *det).collect();
            if det_rows.is_empty() {
                continue;
            }
            // the first seed any localizer completed
            let seed = det_rows
                .iter()
                .filter_map(|r| seeds_of(dir, r).first().copied())
                .min();
            let Some(seed) = seed else {
                notes.push(format!(
                    "{sc_name} / {det}: no completed run directory here (failed runs, or a merged directory whose runs stay in the shard directories)"
                ));
                continue;
            };
            let mut runs: Vec<(String, Frames)> = Vec::new();
            for r in &det_rows {
                let run = crate::output::run_dir(dir, sc_name, det, &r.localizer, seed);
                if !run.join("summary.json").is_file() {
                    notes.push(format!(
                        "{sc_name} / {det} / {}: no seed {seed}",
                        r.localizer
                    ));
                    continue;
                }
                match read_frames(&run.join("frames.csv")) {
                    Ok(f) => runs.push((r.localizer.clone(), f)),
                    Err(e) => {
                        notes.push(e);
                        continue;
                    }
                }
                // one localizer's detections per scenario (scripted: they all share them)
                if runs.len() == 1 {
                    match read_detection_errors(&run.join("detections.csv")) {
                        Ok(d) => detection_errors[di].extend(d),
                        Err(e) => notes.push(e),
                    }
                }
            }
            if runs.is_empty() {
                continue;
            }
            let _ = writeln!(
                scenario_html,
                "<h3>{} detector <span class=\"meta\">(seed {seed})</span></h3>",
                escape(det)
            );
            let events = runs[0].1.events.clone();
            let err = ErrorOverTime {
                title: format!("{sc_name} / {det}: position error (seed {seed})"),
                series: runs
                    .iter()
                    .map(|(l, f)| Series {
                        name: l.clone(),
                        points: f
                            .t_s
                            .iter()
                            .copied()
                            .zip(f.pos_err_m.iter().copied())
                            .collect(),
                    })
                    .collect(),
                events,
            };
            let stem = format!("{}--{}", slug(sc_name), slug(det));
            let png = plot_files(
                dir,
                &format!("{stem}--error"),
                &err,
                &mut plot_files_written,
            )?;
            images += 1;
            let _ = writeln!(
                scenario_html,
                "<figure>{}<figcaption>position error over time; dashed: scripted events</figcaption></figure>",
                png_img(&png, "error-over-time", &err.title, "plot")
            );
            let same_truth = runs.iter().all(|(_, f)| f.gt == runs[0].1.gt);
            let truth = if same_truth {
                vec![Series {
                    name: "truth".into(),
                    points: runs[0].1.gt.clone(),
                }]
            } else {
                runs.iter()
                    .map(|(l, f)| Series {
                        name: l.clone(),
                        points: f.gt.clone(),
                    })
                    .collect()
            };
            let traj = Trajectories {
                title: format!("{sc_name} / {det}: trajectories (seed {seed})"),
                field: sc.as_ref().map(|s| s.world.field.clone()),
                truth,
                estimates: runs
                    .iter()
                    .map(|(l, f)| Series {
                        name: l.clone(),
                        points: f.est.clone(),
                    })
                    .collect(),
            };
            let png = plot_files(
                dir,
                &format!("{stem}--trajectories"),
                &traj,
                &mut plot_files_written,
            )?;
            images += 1;
            let _ = writeln!(
                scenario_html,
                "<figure>{}<figcaption>{}; dot: start</figcaption></figure>",
                png_img(&png, "trajectories", &traj.title, "plot"),
                if same_truth {
                    "black: ground truth, colours: estimates"
                } else {
                    "closed loop: each localizer walks its own path; pale: its truth, thin: its estimate"
                }
            );
        }
        scenario_html.push_str("</section>\n");
    }

    let _ = writeln!(
        body,
        "<h1>fieldsim report</h1>\n<p class=\"meta\">{} · {} rows, {} scenarios, {} detectors · fieldsim {}</p>",
        escape(
            &dir.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| dir.display().to_string())
        ),
        rows.len(),
        scenarios.len(),
        detectors.len(),
        env!("CARGO_PKG_VERSION")
    );
    body.push_str(
        "<nav><a href=\"#comparison\">comparison</a><a href=\"#detections\">detection errors</a>",
    );
    for s in &scenarios {
        let _ = write!(body, "<a href=\"#scenario-{}\">{}</a>", slug(s), escape(s));
    }
    body.push_str("</nav>\n");
    let _ = writeln!(
        body,
        "<section id=\"comparison\">\n<h2>Comparison</h2>\n{}</section>",
        markdown_to_html(&md)
    );
    body.push_str("<section id=\"detections\">\n<h2>Detection errors</h2>\n<p>Distance error (estimated − true) of every hit (a detection matched to a visible object), first seed and first localizer of each scenario, by object class; the range spans the 1st–99th percentile, values beyond are counted in the edge bins.</p>\n");
    for (di, det) in detectors.iter().enumerate() {
        let d = &detection_errors[di];
        if d.is_empty() {
            notes.push(format!("detector {det}: no detections with ground truth"));
            continue;
        }
        let classes = unique(d.iter().map(|x| x.0.as_str()));
        let groups: Vec<Series> = classes
            .iter()
            .map(|c| Series {
                name: c.to_string(),
                points: d.iter().filter(|x| x.0 == *c).map(|x| (x.1, 0.0)).collect(),
            })
            .collect();
        let n = d.len() as f64;
        let mean = d.iter().map(|x| x.1).sum::<f64>() / n;
        let sd = libm::sqrt(d.iter().map(|x| (x.1 - mean) * (x.1 - mean)).sum::<f64>() / n);
        let h = Histogram {
            title: format!(
                "{det}: distance error, {} detections (mean {mean:+.3} m, sd {sd:.3} m)",
                d.len()
            ),
            x_desc: "estimated − true distance [m]".into(),
            groups,
            bins: 40,
        };
        let png = plot_files(
            dir,
            &format!("detections--{}", slug(det)),
            &h,
            &mut plot_files_written,
        )?;
        images += 1;
        let _ = writeln!(
            body,
            "<figure>{}<figcaption>{} detector</figcaption></figure>",
            png_img(&png, "histogram", &h.title, "plot"),
            escape(det)
        );
    }
    body.push_str("</section>\n");
    body.push_str(&scenario_html);
    if !notes.is_empty() {
        body.push_str("<section id=\"notes\">\n<h2>Notes</h2>\n<ul>\n");
        for n in &notes {
            let _ = writeln!(body, "<li>{}</li>", escape(n));
        }
        body.push_str("</ul>\n</section>\n");
    }
    let title = format!(
        "fieldsim report: {}",
        dir.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    );
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(&title)
    );
    let path = dir.join(REPORT_FILE);
    write_atomic(&path, html.as_bytes()).map_err(|source| ReportError::Write {
        path: path.clone(),
        source,
    })?;
    Ok(ReportSummary {
        path,
        bytes: html.len(),
        images,
        plot_files: plot_files_written,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_test_vectors() {
        for (plain, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), enc, "{plain:?}");
        }
    }

    #[test]
    fn detection_errors_are_of_hits_only_when_the_file_has_a_status() {
        let d = std::env::temp_dir().join(format!("fieldsim-report-det-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("detections.csv");
        std::fs::write(
            &p,
            "frame,object,est_dist_m,true_dist_m,est_bearing_deg,true_bearing_deg,fitness,visible_frac,class,status\n\
             0,goal-opp,3.5,3.25,0,0,1,1,goal,hit\n\
             0,post-opp-left,2.0,4.0,0,0,1,0,post,false\n\
             0,beacon-left,,2.0,,0,,1,beacon,missed\n",
        )
        .unwrap();
        assert_eq!(
            read_detection_errors(&p).unwrap(),
            vec![("goal".into(), 0.25)]
        );
        // the contract's columns only: every row with both distances, class from the name
        std::fs::write(
            &p,
            "frame,object,est_dist_m,true_dist_m,est_bearing_deg,true_bearing_deg,fitness,visible_frac\n\
             0,post-opp-left,2.0,1.5,0,0,1,1\n0,unknown,2.0,,0,,1,1\n",
        )
        .unwrap();
        assert_eq!(
            read_detection_errors(&p).unwrap(),
            vec![("post".into(), 0.5)]
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn markdown_tables_become_html_tables_with_escaped_cells() {
        let md = "| a | b<c |\n|---|---:|\n| 1 | 2 |\n| 3 | 4 |\n\nFailed runs:\n- x / y: <boom>\n";
        let h = markdown_to_html(md);
        assert!(!h.contains('|'), "{h}");
        assert_eq!(h.matches("<tr>").count(), 3, "{h}");
        assert!(h.contains("<th>b&lt;c</th>"), "{h}");
        assert!(h.contains("<td class=\"right\">2</td>"), "{h}");
        assert!(h.contains("<li>x / y: &lt;boom&gt;</li>"), "{h}");
        assert!(h.contains("<p>Failed runs:</p>"), "{h}");
    }
}
