//! `fieldsim check`: the CI regression gate. A baseline file (`baselines/accuracy.toml`)
//! lists cases (scenario × detector × localizer × seeds) with the metrics they guard and
//! a relative tolerance; `check` reruns them and compares each seed-mean against
//! baseline × (1 ± tolerance). Lower is better for every guarded metric; the gate is
//! two-sided: a metric better than its baseline by more than the tolerance fails too
//! (an unexplained improvement is as suspicious as a regression, and ratcheting the
//! baseline with `--update` keeps later regressions visible).

use crate::compare::{Batch, Progress, RunRecord, Runner, run_batch_with};
use crate::run::Summary;
use crate::scenario::Scenario;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use toml::Spanned;

pub mod digests;

/// The metrics a case may guard, in the order the file and the table list them.
pub const METRICS: [&str; 6] = [
    "pos_mae_m",
    "pos_rmse_m",
    "pos_p95_m",
    "theta_mae_deg",
    "lost_share",
    "recovered_after_s",
];

/// A baseline file that cannot be used: where and why.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}", self.render())]
pub struct BaselineError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Dotted key path (`case[2].tolerance`), when known.
    pub key: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl BaselineError {
    fn render(&self) -> String {
        let mut s = self.path.display().to_string();
        if let Some(l) = self.line {
            let _ = write!(s, ":{l}");
        }
        s.push_str(": ");
        if let Some(k) = &self.key {
            let _ = write!(s, "key `{k}`: ");
        }
        s.push_str(&self.message);
        s
    }
}

/// Seeds of a case: a count (seeds 1..=N) or an explicit list.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Seeds {
    /// Seeds 1..=N.
    Count(u64),
    /// These seeds.
    List(Vec<u64>),
}

impl Seeds {
    /// Checks that there is at least one seed and at most
    /// [`crate::compare::MAX_SEEDS`], without listing them: `Err` says what is allowed.
    pub fn validate(&self) -> Result<(), String> {
        if self.is_empty() {
            return Err("at least one seed is needed (a count N >= 1 or a non-empty list)".into());
        }
        crate::compare::check_seed_count(self.len()).map_err(|e| e.to_string())
    }

    /// How many seeds (without listing them).
    pub fn len(&self) -> u64 {
        match self {
            Seeds::Count(n) => *n,
            Seeds::List(v) => v.len() as u64,
        }
    }

    /// No seed at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The seeds, in order.
    pub fn list(&self) -> Vec<u64> {
        match self {
            Seeds::Count(n) => (1..=*n).collect(),
            Seeds::List(v) => v.clone(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    case: Vec<RawCase>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    scenario: Spanned<String>,
    detector: Spanned<String>,
    localizer: Spanned<String>,
    seeds: Spanned<Seeds>,
    tolerance: Spanned<f64>,
    pos_mae_m: Option<Spanned<f64>>,
    pos_rmse_m: Option<Spanned<f64>>,
    pos_p95_m: Option<Spanned<f64>>,
    theta_mae_deg: Option<Spanned<f64>>,
    lost_share: Option<Spanned<f64>>,
    recovered_after_s: Option<Spanned<f64>>,
}

/// One case of a baseline file.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Scenario name or file.
    pub scenario: String,
    /// Detector name.
    pub detector: String,
    /// Localizer name.
    pub localizer: String,
    /// Seeds.
    pub seeds: Seeds,
    /// Relative tolerance (0.10: 10 % worse than the baseline is still fine).
    pub tolerance: f64,
    /// Guarded metrics and their baseline values, in [`METRICS`] order.
    pub metrics: Vec<(&'static str, f64)>,
    /// Comment and blank lines just before the case's `[[case]]` header in the file.
    pub comments: Vec<String>,
}

/// A parsed baseline file.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// Where it was read from.
    pub path: PathBuf,
    /// The cases, in file order.
    pub cases: Vec<Case>,
    /// Comment lines after the last case's values (kept by `--update`).
    pub trailer: Vec<String>,
}

pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// Comment blocks before each `[[case]]` header, and the comments after the last one.
fn comment_blocks(text: &str) -> (Vec<Vec<String>>, Vec<String>) {
    let mut blocks = Vec::new();
    let mut pending: Vec<String> = Vec::new();
    for line in text.lines() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            pending.push(line.trim_end().to_string());
        } else if t.starts_with("[[case]]") {
            blocks.push(std::mem::take(&mut pending));
        } else {
            pending.clear();
        }
    }
    (blocks, pending)
}

/// Parses a baseline file's text; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<Baseline, BaselineError> {
    let err = |line: Option<usize>, key: Option<String>, message: String| BaselineError {
        path: path.to_path_buf(),
        line,
        key,
        message,
    };
    let raw: RawFile = toml::from_str(text).map_err(|e| {
        err(
            e.span().map(|s| line_of(text, s.start)),
            None,
            e.message().trim().to_string(),
        )
    })?;
    if raw.case.is_empty() {
        return Err(err(None, None, "no [[case]] entries".into()));
    }
    let (mut blocks, trailer) = comment_blocks(text);
    blocks.resize(raw.case.len(), Vec::new());
    let known_localizers = localization::names();
    let mut cases = Vec::with_capacity(raw.case.len());
    for (i, (c, comments)) in raw.case.into_iter().zip(blocks).enumerate() {
        let at = |s: &std::ops::Range<usize>| Some(line_of(text, s.start));
        let key = |k: &str| Some(format!("case[{i}].{k}"));
        if !known_localizers.contains(&c.localizer.get_ref().as_str()) {
            return Err(err(
                at(&c.localizer.span()),
                key("localizer"),
                format!(
                    "unknown localizer `{}`; known: {}",
                    c.localizer.get_ref(),
                    known_localizers.join(", ")
                ),
            ));
        }
        if let Err(e) = crate::detector::check(c.detector.get_ref()) {
            return Err(err(at(&c.detector.span()), key("detector"), e.to_string()));
        }
        if let Err(message) = c.seeds.get_ref().validate() {
            return Err(err(at(&c.seeds.span()), key("seeds"), message));
        }
        let tol = *c.tolerance.get_ref();
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(err(
                at(&c.tolerance.span()),
                key("tolerance"),
                format!("{tol}: allowed a finite relative tolerance >= 0, e.g. 0.10"),
            ));
        }
        let mut metrics = Vec::new();
        for (name, v) in METRICS.iter().zip([
            &c.pos_mae_m,
            &c.pos_rmse_m,
            &c.pos_p95_m,
            &c.theta_mae_deg,
            &c.lost_share,
            &c.recovered_after_s,
        ]) {
            if let Some(v) = v {
                let x = *v.get_ref();
                if !(x.is_finite() && x >= 0.0) {
                    return Err(err(
                        at(&v.span()),
                        key(name),
                        format!("{x}: allowed a finite value >= 0"),
                    ));
                }
                metrics.push((*name, x));
            }
        }
        if metrics.is_empty() {
            return Err(err(
                at(&c.scenario.span()),
                Some(format!("case[{i}]")),
                format!("guards no metric; add any of {}", METRICS.join(", ")),
            ));
        }
        cases.push(Case {
            scenario: c.scenario.into_inner(),
            detector: c.detector.into_inner(),
            localizer: c.localizer.into_inner(),
            seeds: c.seeds.into_inner(),
            tolerance: tol,
            metrics,
            comments,
        });
    }
    Ok(Baseline {
        path: path.to_path_buf(),
        cases,
        trailer,
    })
}

/// Reads a baseline or digest file.
pub(crate) fn read_text(path: &Path) -> Result<String, BaselineError> {
    let err = |message: String| BaselineError {
        path: path.to_path_buf(),
        line: None,
        key: None,
        message,
    };
    let bytes = crate::input::read_regular(path, crate::input::MAX_INPUT_BYTES)
        .map_err(|e| err(e.to_string()))?;
    String::from_utf8(bytes).map_err(|_| err("is not UTF-8 text".into()))
}

/// Reads and parses a baseline file.
pub fn load(path: &Path) -> Result<Baseline, BaselineError> {
    let text = read_text(path)?;
    parse(path, &text)
}

/// A scenario argument of a baseline or digest file as `compare` takes it: a relative
/// file path (ending in `.toml` or containing `/`) is relative to the file's directory; a
/// name is looked up in the default suite.
pub fn relative_to(file: &Path, scenario: &str) -> String {
    let p = Path::new(scenario);
    if (scenario.ends_with(".toml") || scenario.contains('/')) && p.is_relative() {
        let base = file.parent().unwrap_or(Path::new("."));
        base.join(p).to_string_lossy().into_owned()
    } else {
        scenario.to_string()
    }
}

/// The rounding step of the values in a baseline file (values are printed to six decimals).
pub const VALUE_STEP: f64 = 1e-6;

/// A value in a baseline file: rounded up to 6 decimals, printed shortest.
fn fmt_value(v: f64) -> String {
    let r = libm::ceil(v * 1e6) / 1e6;
    let s = format!("{r}");
    if s.contains('.') || s.contains('e') {
        s
    } else {
        format!("{s}.0")
    }
}

/// The file in canonical form: header comments, then each case with its comments.
pub fn render(b: &Baseline) -> String {
    let mut s = String::new();
    for (i, c) in b.cases.iter().enumerate() {
        for l in &c.comments {
            s.push_str(l);
            s.push('\n');
        }
        if i > 0 && c.comments.is_empty() {
            s.push('\n');
        }
        let q = |v: &str| serde_json::to_string(v).expect("a string serialises");
        let _ = writeln!(s, "[[case]]");
        let _ = writeln!(s, "scenario = {}", q(&c.scenario));
        let _ = writeln!(s, "detector = {}", q(&c.detector));
        let _ = writeln!(s, "localizer = {}", q(&c.localizer));
        match &c.seeds {
            Seeds::Count(n) => {
                let _ = writeln!(s, "seeds = {n}");
            }
            Seeds::List(v) => {
                let items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                let _ = writeln!(s, "seeds = [{}]", items.join(", "));
            }
        }
        let _ = writeln!(s, "tolerance = {}", fmt_value(c.tolerance));
        for (m, v) in &c.metrics {
            let _ = writeln!(s, "{m} = {}", fmt_value(*v));
        }
    }
    for l in &b.trailer {
        s.push_str(l);
        s.push('\n');
    }
    s
}

/// How a measured value compares with its baseline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Judgement {
    /// Within the tolerance on both sides.
    Ok,
    /// Worse than baseline × (1 + tolerance), or no value.
    Regressed,
    /// Better than baseline × (1 − tolerance): ratchet the baseline with `--update`.
    Better,
}

impl Judgement {
    /// The judgement of `measured` against `[lowest, allowed]` (NaN: regressed).
    pub fn of(measured: f64, lowest: f64, allowed: f64) -> Judgement {
        if measured.is_nan() || measured > allowed {
            Judgement::Regressed
        } else if measured < lowest {
            Judgement::Better
        } else {
            Judgement::Ok
        }
    }

    /// The word in the table.
    pub fn word(self) -> &'static str {
        match self {
            Judgement::Ok => "OK",
            Judgement::Regressed => "REGRESSED",
            Judgement::Better => "BETTER",
        }
    }
}

/// Outcome of one guarded metric.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// Case label `scenario / detector / localizer`.
    pub case: String,
    /// Metric name.
    pub metric: &'static str,
    /// Baseline value.
    pub baseline: f64,
    /// baseline × (1 + tolerance): the most a measurement may be.
    pub allowed: f64,
    /// baseline × (1 − tolerance) − [`VALUE_STEP`]: the least a measurement may be.
    pub lowest: f64,
    /// Seed-mean of the fresh run (infinite: a kidnap never recovered; NaN: no value,
    /// e.g. a failed run or a scenario without kidnaps).
    pub measured: f64,
    /// `lowest <= measured <= allowed`: OK, else regressed or better.
    pub judgement: Judgement,
}

impl Verdict {
    /// Within the tolerance on both sides.
    pub fn ok(&self) -> bool {
        self.judgement == Judgement::Ok
    }
}

/// The seed-mean of `metric` over the summaries (see [`Verdict::measured`]).
pub fn measure(metric: &str, runs: &[&Summary]) -> f64 {
    if runs.is_empty() {
        return f64::NAN;
    }
    let mean =
        |f: &dyn Fn(&Summary) -> f64| runs.iter().map(|s| f(s)).sum::<f64>() / runs.len() as f64;
    match metric {
        "pos_mae_m" => mean(&|s| s.stats.pos_mae_m),
        "pos_rmse_m" => mean(&|s| s.stats.pos_rmse_m),
        "pos_p95_m" => mean(&|s| s.stats.pos_p95_m),
        "theta_mae_deg" => mean(&|s| s.stats.theta_mae_deg),
        "lost_share" => mean(&|s| s.stats.lost_share),
        "recovered_after_s" => {
            let all: Vec<Option<f64>> = runs
                .iter()
                .flat_map(|s| s.kidnaps.iter())
                // a kidnap onto the estimate tests no recovery (as in `compare`)
                .filter(|k| k.displaced)
                .map(|k| k.recovered_after_s)
                .collect();
            if all.is_empty() {
                f64::NAN
            } else if all.iter().any(|k| k.is_none()) {
                f64::INFINITY
            } else {
                all.iter().flatten().sum::<f64>() / all.len() as f64
            }
        }
        _ => f64::NAN,
    }
}

/// The result of rerunning a baseline's cases.
#[derive(Debug, Clone)]
pub struct CheckResult {
    /// One verdict per guarded metric, in case order.
    pub verdicts: Vec<Verdict>,
    /// Failed runs: `case: message`.
    pub failures: Vec<String>,
    /// Fresh seed-mean of every guarded metric, per case (for `--update`).
    pub measured: Vec<Vec<(&'static str, f64)>>,
}

impl CheckResult {
    /// True when no metric regressed or improved beyond its tolerance and no run failed.
    pub fn passed(&self) -> bool {
        self.failures.is_empty() && self.verdicts.iter().all(Verdict::ok)
    }

    /// Verdicts with this judgement.
    pub fn count(&self, j: Judgement) -> usize {
        self.verdicts.iter().filter(|v| v.judgement == j).count()
    }
}

fn label(c: &Case) -> String {
    format!("{} / {} / {}", c.scenario, c.detector, c.localizer)
}

/// Reruns every case (cases of one scenario, detector and seed set share a batch, so a
/// scripted scenario's stream is rendered once for all their localizers) and judges
/// each guarded metric. `scenarios` holds the loaded scenario of each case; `runner` runs
/// the jobs ([`crate::compare::Simulator`] but in tests).
pub fn check(
    b: &Baseline,
    scenarios: &[Scenario],
    jobs: usize,
    runner: &dyn Runner,
) -> CheckResult {
    // group cases by (scenario, detector, seeds), keeping first-appearance order
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, c) in b.cases.iter().enumerate() {
        let found = groups.iter_mut().find(|(first, _)| {
            let f = &b.cases[*first];
            f.scenario == c.scenario && f.detector == c.detector && f.seeds == c.seeds
        });
        match found {
            Some((_, members)) => {
                if !members.iter().any(|m| b.cases[*m].localizer == c.localizer) {
                    members.push(i);
                }
            }
            None => groups.push((i, vec![i])),
        }
    }
    let overrides = BTreeMap::new();
    let mut records: Vec<RunRecord> = Vec::new();
    let total = groups
        .iter()
        .map(|(first, members)| members.len() as u64 * b.cases[*first].seeds.len())
        .sum();
    let progress = Progress::stderr(total);
    for (first, members) in &groups {
        let c = &b.cases[*first];
        let localizers: Vec<String> = members
            .iter()
            .map(|m| b.cases[*m].localizer.clone())
            .collect();
        let seeds = c.seeds.list();
        records.extend(run_batch_with(
            &Batch {
                scenarios: std::slice::from_ref(&scenarios[*first]),
                detectors: std::slice::from_ref(&c.detector),
                localizers: &localizers,
                seeds: &seeds,
                jobs,
                out: None,
                overrides: &overrides,
                shard: None,
                resume: false,
                runner,
            },
            &progress,
            false,
        ));
    }
    progress.finish();
    let mut verdicts = Vec::new();
    let mut failures = Vec::new();
    let mut measured_all = Vec::new();
    for (i, c) in b.cases.iter().enumerate() {
        let name = &scenarios[i].name;
        let seeds = c.seeds.list();
        let mine: Vec<&RunRecord> = records
            .iter()
            .filter(|r| {
                r.scenario == *name
                    && r.detector == c.detector
                    && r.localizer == c.localizer
                    && seeds.contains(&r.seed)
            })
            .collect();
        for r in &mine {
            if let Err(e) = &r.result {
                failures.push(format!("{} seed {}: {e}", label(c), r.seed));
            }
        }
        let ok: Vec<&Summary> = mine.iter().filter_map(|r| r.result.as_ref().ok()).collect();
        let ok = if ok.len() == seeds.len() {
            ok
        } else {
            Vec::new()
        };
        let mut measured = Vec::new();
        for &(metric, baseline) in &c.metrics {
            let m = measure(metric, &ok);
            let allowed = baseline * (1.0 + c.tolerance);
            // values are written rounded up to 6 decimals (`fmt_value`): a measurement
            // equal to the one recorded may be up to one step below the written value
            let lowest = baseline * (1.0 - c.tolerance) - VALUE_STEP;
            verdicts.push(Verdict {
                case: label(c),
                metric,
                baseline,
                allowed,
                lowest,
                measured: m,
                judgement: Judgement::of(m, lowest, allowed),
            });
            measured.push((metric, m));
        }
        measured_all.push(measured);
    }
    CheckResult {
        verdicts,
        failures,
        measured: measured_all,
    }
}

/// The verdicts as a plain-text table.
pub fn table(r: &CheckResult) -> String {
    let fmt = |v: f64| {
        if v.is_nan() {
            "–".to_string()
        } else if v.is_infinite() {
            "never".to_string()
        } else {
            format!("{v:.4}")
        }
    };
    let w = r
        .verdicts
        .iter()
        .map(|v| v.case.chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    let mut s = format!(
        "{:<w$}  {:<17}  {:>10}  {:>21}  {:>10}  result\n",
        "case", "metric", "baseline", "allowed", "measured"
    );
    for v in &r.verdicts {
        let range = format!("{} – {}", fmt(v.lowest.max(0.0)), fmt(v.allowed));
        let _ = writeln!(
            s,
            "{:<w$}  {:<17}  {:>10}  {:>21}  {:>10}  {}",
            v.case,
            v.metric,
            fmt(v.baseline),
            range,
            fmt(v.measured),
            v.judgement.word()
        );
    }
    for f in &r.failures {
        let _ = writeln!(s, "FAILED RUN: {f}");
    }
    s
}

/// The baseline with its values replaced by the fresh measurements. A metric without a
/// finite measurement (a kidnap never recovered, no kidnaps) is dropped from its case;
/// the names of the dropped ones are returned.
pub fn updated(b: &Baseline, r: &CheckResult) -> (Baseline, Vec<String>) {
    let mut out = b.clone();
    let mut dropped = Vec::new();
    for (c, m) in out.cases.iter_mut().zip(&r.measured) {
        let lbl = label(c);
        c.metrics = m
            .iter()
            .filter(|(name, v)| {
                let keep = v.is_finite();
                if !keep {
                    dropped.push(format!("{lbl}: {name}"));
                }
                keep
            })
            .copied()
            .collect();
    }
    (out, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{ErrorStats, KidnapRecovery};

    const GOOD: &str = "# header\n\n[[case]]\nscenario = \"kidnap-one\"\ndetector = \"oracle\"\nlocalizer = \"ekf\"\nseeds = [3, 5]\ntolerance = 0.1\npos_mae_m = 0.2\n\n# second\n[[case]]\nscenario = \"kidnap-one\"\ndetector = \"oracle\"\nlocalizer = \"markov\"\nseeds = 2\ntolerance = 0.05\ntheta_mae_deg = 3.5\nrecovered_after_s = 1.25\n";

    #[test]
    fn a_baseline_round_trips_through_its_canonical_form() {
        let b = parse(Path::new("a.toml"), GOOD).unwrap();
        assert_eq!(b.cases.len(), 2);
        assert_eq!(b.cases[0].seeds.list(), vec![3, 5]);
        assert_eq!(b.cases[1].seeds.list(), vec![1, 2]);
        assert_eq!(
            b.cases[1].metrics,
            vec![("theta_mae_deg", 3.5), ("recovered_after_s", 1.25)]
        );
        let text = render(&b);
        assert!(text.starts_with("# header\n"), "{text}");
        assert!(text.contains("# second\n[[case]]"), "{text}");
        let again = parse(Path::new("a.toml"), &text).unwrap();
        assert_eq!(again.cases, b.cases);
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_line_and_key() {
        let bad = GOOD.replace("pos_mae_m = 0.2", "pos_mae = 0.2");
        let e = parse(Path::new("a.toml"), &bad).unwrap_err();
        assert_eq!(e.line, Some(9), "{e}");
        assert!(e.to_string().contains("pos_mae"), "{e}");
        let bad = GOOD.replace("tolerance = 0.05", "tolerance = -1.0");
        let e = parse(Path::new("a.toml"), &bad).unwrap_err();
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(17), Some("case[1].tolerance"))
        );
        let bad = GOOD.replace("\"markov\"", "\"kalmann\"");
        let e = parse(Path::new("a.toml"), &bad).unwrap_err();
        assert!(
            e.to_string().contains("a.toml:15: key `case[1].localizer`"),
            "{e}"
        );
    }

    fn summary(mae: f64, kidnaps: &[Option<f64>]) -> Summary {
        Summary {
            scenario: "s".into(),
            localizer: "l".into(),
            detector: "oracle".into(),
            seed: 1,
            control: "scripted".into(),
            frames: 1,
            stats: ErrorStats {
                pos_mae_m: mae,
                pos_std_m: 0.0,
                pos_rmse_m: 0.0,
                pos_p95_m: 0.0,
                theta_mae_deg: 0.0,
                theta_std_deg: 0.0,
                lost_share: 0.0,
                mirror_share: 0.0,
            },
            kidnaps: kidnaps
                .iter()
                .map(|k| KidnapRecovery {
                    at_s: 1.0,
                    recovered_after_s: *k,
                    displaced: true,
                })
                .collect(),
            penalty_returns: Vec::new(),
            vary: None,
            symmetric_field: true,
            detections: Default::default(),
            dropped_frames: 0,
            latency_frames: 0,
            resets: 0,
            false_resets: None,
            frames_per_s: 1.0,
            real_time_factor: 1.0,
            digest: String::new(),
            config_hash: String::new(),
            fieldsim_version: String::new(),
        }
    }

    #[test]
    fn the_gate_is_two_sided() {
        let (lo, hi) = (0.9, 1.1);
        assert_eq!(Judgement::of(1.0, lo, hi), Judgement::Ok);
        assert_eq!(Judgement::of(1.1, lo, hi), Judgement::Ok);
        assert_eq!(Judgement::of(0.9, lo, hi), Judgement::Ok);
        assert_eq!(Judgement::of(1.2, lo, hi), Judgement::Regressed);
        assert_eq!(Judgement::of(0.5, lo, hi), Judgement::Better);
        assert_eq!(Judgement::of(f64::NAN, lo, hi), Judgement::Regressed);
        assert_eq!(Judgement::of(f64::INFINITY, lo, hi), Judgement::Regressed);
        // a baseline of 0 allows exactly 0
        assert_eq!(Judgement::of(0.0, 0.0, 0.0), Judgement::Ok);
        assert_eq!(Judgement::of(1e-9, 0.0, 0.0), Judgement::Regressed);
    }

    #[test]
    fn measured_values_are_seed_means_and_a_lost_kidnap_fails() {
        let a = summary(0.1, &[Some(1.0)]);
        let b = summary(0.3, &[Some(2.0), Some(3.0)]);
        assert!((measure("pos_mae_m", &[&a, &b]) - 0.2).abs() < 1e-12);
        assert!((measure("recovered_after_s", &[&a, &b]) - 2.0).abs() < 1e-12);
        let c = summary(0.3, &[None]);
        assert_eq!(measure("recovered_after_s", &[&a, &c]), f64::INFINITY);
        assert!(measure("recovered_after_s", &[&summary(0.1, &[])]).is_nan());
        assert!(measure("pos_mae_m", &[]).is_nan());
    }
}
