//! `fieldsim check --digests`: golden digests. A digest file (`baselines/digests.toml`)
//! lists sets of runs (detector × scenarios × localizers × seeds, with optional `-p`
//! parameters) and the digest every one of those runs had when the file was last updated
//! (the SHA-256 of its `frames.csv`). `check --digests` reruns every set and names each run
//! whose digest changed, is new, is no longer run, or failed; `check --digests --update`
//! rewrites the `[digests]` table, keeping everything above it (the sets and their
//! comments) byte for byte.
//!
//! A commit that only moves code keeps every digest: this check is how it proves so.
//!
//! ```toml
//! [[set]]
//! detector = "oracle"
//! scenarios = "suite"      # every scenario of the default suite, or a list of names/files
//! localizers = "all"       # every registered localizer, or a list
//! seeds = 3                # seeds 1..=3, or a list [1, 5]
//! params = ["scanlines.calibration=auto"]   # optional, as `-p`
//!
//! [digests]
//! "kidnap-one/oracle/ekf/seed-1" = "5f1c…"   # scenario/detector/localizer/seed-N
//! ```

use super::{BaselineError, Seeds, line_of};
use crate::cli::overrides::parse_params;
use crate::compare::{Batch, Progress, RunRecord, Runner, run_batch_with};
use crate::scenario::Scenario;
use field::Params;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Where `check --digests` looks without a file argument (relative to the working
/// directory; else the one this build was made from).
pub const DEFAULT_FILE: &str = "baselines/digests.toml";

/// The header line of the digests table; everything above it is the file's own text.
const TABLE: &str = "[digests]";

/// Which scenarios a set runs.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioSelection {
    /// Every scenario of the default suite (`"suite"`).
    Suite,
    /// These names or files (a relative file is relative to the digest file).
    List(Vec<String>),
}

/// Which localizers a set runs.
#[derive(Debug, Clone, PartialEq)]
pub enum LocalizerSelection {
    /// Every registered localizer (`"all"`).
    All,
    /// These localizers.
    List(Vec<String>),
}

impl LocalizerSelection {
    /// The localizer names, in order.
    pub fn names(&self) -> Vec<String> {
        match self {
            LocalizerSelection::All => localization::names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            LocalizerSelection::List(v) => v.clone(),
        }
    }
}

/// One `[[set]]` of a digest file.
#[derive(Debug, Clone, PartialEq)]
pub struct DigestSet {
    /// Detector name.
    pub detector: String,
    /// Scenarios.
    pub scenarios: ScenarioSelection,
    /// Localizers.
    pub localizers: LocalizerSelection,
    /// Seeds.
    pub seeds: Seeds,
    /// `-p NAME.KEY=VALUE` parameters of every run of the set.
    pub params: Vec<String>,
    /// 1-based line of the set's `detector` key (for errors about the set).
    pub line: usize,
}

/// A parsed digest file.
#[derive(Debug, Clone, PartialEq)]
pub struct DigestFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// The sets, in file order.
    pub sets: Vec<DigestSet>,
    /// The recorded digest of every run, by [`run_key`].
    pub digests: BTreeMap<String, String>,
    /// The file's text above the `[digests]` table (kept by `--update`).
    pub head: String,
}

/// The key of a run in the `[digests]` table: `scenario/detector/localizer/seed-N`, the
/// run directory's path below `--out`.
pub fn run_key(scenario: &str, detector: &str, localizer: &str, seed: u64) -> String {
    format!("{scenario}/{detector}/{localizer}/seed-{seed}")
}

#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrList {
    One(String),
    List(Vec<String>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    set: Vec<RawSet>,
    #[serde(default)]
    digests: BTreeMap<String, Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSet {
    detector: Spanned<String>,
    scenarios: Spanned<OneOrList>,
    localizers: Spanned<OneOrList>,
    seeds: Spanned<Seeds>,
    #[serde(default)]
    params: Option<Spanned<Vec<String>>>,
}

/// Parses a digest file's text; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<DigestFile, BaselineError> {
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
    if raw.set.is_empty() {
        return Err(err(None, None, "no [[set]] entries".into()));
    }
    // `--update` rewrites everything from the `[digests]` header on: nothing but the
    // table may follow it
    let lines: Vec<&str> = text.lines().collect();
    let head_end = lines.iter().position(|l| l.trim() == TABLE);
    if let Some(h) = head_end
        && let Some(k) = lines[h + 1..]
            .iter()
            .position(|l| l.trim_start().starts_with('['))
    {
        return Err(err(
            Some(h + k + 2),
            None,
            format!("the {TABLE} table must come last (after every [[set]])"),
        ));
    }
    let head = match head_end {
        Some(h) => lines[..h].iter().map(|l| format!("{l}\n")).collect(),
        None if text.is_empty() || text.ends_with('\n') => text.to_string(),
        None => format!("{text}\n"),
    };
    let known_localizers = localization::names();
    let mut sets = Vec::with_capacity(raw.set.len());
    for (i, s) in raw.set.into_iter().enumerate() {
        let at = |r: &std::ops::Range<usize>| Some(line_of(text, r.start));
        let key = |k: &str| Some(format!("set[{i}].{k}"));
        if let Err(e) = crate::detector::check(s.detector.get_ref()) {
            return Err(err(at(&s.detector.span()), key("detector"), e.to_string()));
        }
        let scenarios = match s.scenarios.get_ref() {
            OneOrList::One(x) if x == "suite" => ScenarioSelection::Suite,
            OneOrList::List(v) if !v.is_empty() => ScenarioSelection::List(v.clone()),
            _ => {
                return Err(err(
                    at(&s.scenarios.span()),
                    key("scenarios"),
                    "allowed \"suite\" (every scenario of the default suite) or a non-empty list of scenario names or files".into(),
                ));
            }
        };
        let localizers = match s.localizers.get_ref() {
            OneOrList::One(x) if x == "all" => LocalizerSelection::All,
            OneOrList::List(v) if !v.is_empty() => {
                if let Some(bad) = v.iter().find(|l| !known_localizers.contains(&l.as_str())) {
                    return Err(err(
                        at(&s.localizers.span()),
                        key("localizers"),
                        format!(
                            "unknown localizer `{bad}`; known: {}",
                            known_localizers.join(", ")
                        ),
                    ));
                }
                LocalizerSelection::List(v.clone())
            }
            _ => {
                return Err(err(
                    at(&s.localizers.span()),
                    key("localizers"),
                    "allowed \"all\" (every registered localizer) or a non-empty list of localizer names".into(),
                ));
            }
        };
        if let Err(message) = s.seeds.get_ref().validate() {
            return Err(err(at(&s.seeds.span()), key("seeds"), message));
        }
        let params = match &s.params {
            Some(p) => {
                if let Err(e) = parse_params(p.get_ref()) {
                    return Err(err(at(&p.span()), key("params"), e.to_string()));
                }
                p.get_ref().clone()
            }
            None => Vec::new(),
        };
        sets.push(DigestSet {
            detector: s.detector.get_ref().clone(),
            scenarios,
            localizers,
            seeds: s.seeds.into_inner(),
            params,
            line: line_of(text, s.detector.span().start),
        });
    }
    let mut digests = BTreeMap::new();
    for (k, v) in raw.digests {
        let d = v.get_ref();
        if !(d.len() == 64
            && d.bytes()
                .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase()))
        {
            return Err(err(
                Some(line_of(text, v.span().start)),
                Some(format!("digests.\"{k}\"")),
                format!("`{d}`: allowed a SHA-256 in lower-case hex (64 digits)"),
            ));
        }
        digests.insert(k, d.clone());
    }
    Ok(DigestFile {
        path: path.to_path_buf(),
        sets,
        digests,
        head,
    })
}

/// Reads and parses a digest file.
pub fn load(path: &Path) -> Result<DigestFile, BaselineError> {
    let text = super::read_text(path)?;
    parse(path, &text)
}

/// The file with `digests` as its `[digests]` table: the head kept byte for byte, then the
/// table sorted by run key.
pub fn render(f: &DigestFile, digests: &BTreeMap<String, String>) -> String {
    let mut s = f.head.clone();
    if !s.is_empty() && !s.ends_with("\n\n") {
        s.push('\n');
    }
    s.push_str(TABLE);
    s.push('\n');
    for (k, v) in digests {
        let q = |v: &str| serde_json::to_string(v).expect("a string serialises");
        let _ = writeln!(s, "{} = {}", q(k), q(v));
    }
    s
}

/// A set ready to run: its scenarios loaded, its parameters parsed and checked.
pub struct PreparedSet {
    /// The set.
    pub set: DigestSet,
    /// Its scenarios, loaded.
    pub scenarios: Vec<Scenario>,
    /// Its `params`, by component.
    pub overrides: BTreeMap<String, Params>,
}

/// Loads every set's scenarios and checks its parameters against them, and refuses a run
/// that two sets would both produce (one key, two configurations). Every error is bad
/// input, found before anything runs.
pub fn prepare(f: &DigestFile) -> Result<Vec<PreparedSet>, String> {
    let mut out = Vec::with_capacity(f.sets.len());
    let mut owner: BTreeMap<String, usize> = BTreeMap::new();
    for (i, set) in f.sets.iter().enumerate() {
        let at = format!("{}:{}: set[{i}]", f.path.display(), set.line);
        let args: Vec<String> = match &set.scenarios {
            ScenarioSelection::Suite => Vec::new(),
            ScenarioSelection::List(v) => {
                v.iter().map(|a| super::relative_to(&f.path, a)).collect()
            }
        };
        let scenarios = crate::suite::load_all(&args).map_err(|e| format!("{at}: {e}"))?;
        let overrides = parse_params(&set.params).map_err(|e| format!("{at}: {e}"))?;
        crate::scenario::check_overrides(&scenarios, &overrides)
            .map_err(|e| format!("{at}: {e}"))?;
        crate::scenario::check_frames(&scenarios, std::slice::from_ref(&set.detector))
            .map_err(|e| format!("{at}: {e}"))?;
        for sc in &scenarios {
            for l in set.localizers.names() {
                for seed in set.seeds.list() {
                    let k = run_key(&sc.name, &set.detector, &l, seed);
                    if let Some(j) = owner.insert(k.clone(), i) {
                        return Err(format!(
                            "{at}: run {k} is also in set[{j}]: a run may be in one set only"
                        ));
                    }
                }
            }
        }
        out.push(PreparedSet {
            set: set.clone(),
            scenarios,
            overrides,
        });
    }
    Ok(out)
}

/// Runs in all sets.
pub fn total_runs(sets: &[PreparedSet]) -> u64 {
    sets.iter()
        .map(|p| (p.scenarios.len() * p.set.localizers.names().len()) as u64 * p.set.seeds.len())
        .sum()
}

/// Runs every set with `runner` (nothing is written) and returns each run's digest or error message by
/// [`run_key`].
pub fn run(
    sets: &[PreparedSet],
    jobs: usize,
    progress: &Progress,
    runner: &dyn Runner,
) -> BTreeMap<String, Result<String, String>> {
    let mut out = BTreeMap::new();
    for p in sets {
        let localizers = p.set.localizers.names();
        let seeds = p.set.seeds.list();
        let records: Vec<RunRecord> = run_batch_with(
            &Batch {
                scenarios: &p.scenarios,
                detectors: std::slice::from_ref(&p.set.detector),
                localizers: &localizers,
                seeds: &seeds,
                jobs,
                out: None,
                overrides: &p.overrides,
                shard: None,
                resume: false,
                runner,
            },
            progress,
            false,
        );
        for r in records {
            out.insert(
                run_key(&r.scenario, &r.detector, &r.localizer, r.seed),
                r.result.map(|s| s.digest),
            );
        }
    }
    out
}

/// What a rerun found against the recorded digests.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DigestReport {
    /// Runs whose digest is the recorded one.
    pub unchanged: usize,
    /// Runs with another digest: key, recorded, measured.
    pub changed: Vec<(String, String, String)>,
    /// Runs without a recorded digest: key, measured.
    pub new: Vec<(String, String)>,
    /// Recorded runs that no set runs any more.
    pub missing: Vec<String>,
    /// Runs that failed: key, message.
    pub failed: Vec<(String, String)>,
}

impl DigestReport {
    /// True when every run completed with its recorded digest and every recorded run ran.
    pub fn passed(&self) -> bool {
        self.changed.is_empty()
            && self.new.is_empty()
            && self.missing.is_empty()
            && self.failed.is_empty()
    }

    /// Runs measured (completed or failed).
    pub fn runs(&self) -> usize {
        self.unchanged + self.changed.len() + self.new.len() + self.failed.len()
    }
}

/// Compares measured digests with the recorded ones.
pub fn judge(
    recorded: &BTreeMap<String, String>,
    measured: &BTreeMap<String, Result<String, String>>,
) -> DigestReport {
    let mut r = DigestReport::default();
    for (k, m) in measured {
        match (m, recorded.get(k)) {
            (Err(e), _) => r.failed.push((k.clone(), e.clone())),
            (Ok(d), Some(old)) if d == old => r.unchanged += 1,
            (Ok(d), Some(old)) => r.changed.push((k.clone(), old.clone(), d.clone())),
            (Ok(d), None) => r.new.push((k.clone(), d.clone())),
        }
    }
    r.missing = recorded
        .keys()
        .filter(|k| !measured.contains_key(*k))
        .cloned()
        .collect();
    r
}

/// The report as plain text, one line per run that is not unchanged (`CHANGED`, `NEW`,
/// `MISSING`, `FAILED`), in run-key order within each kind.
pub fn table(r: &DigestReport, file: &Path) -> String {
    let mut s = String::new();
    let short = |d: &str| d.chars().take(12).collect::<String>();
    for (k, old, new) in &r.changed {
        let _ = writeln!(s, "CHANGED  {k}  {} -> {}", short(old), short(new));
    }
    for (k, new) in &r.new {
        let _ = writeln!(
            s,
            "NEW      {k}  {} (no digest in {})",
            short(new),
            file.display()
        );
    }
    for k in &r.missing {
        let _ = writeln!(
            s,
            "MISSING  {k}  (in {}, but no set runs it)",
            file.display()
        );
    }
    for (k, e) in &r.failed {
        let _ = writeln!(s, "FAILED   {k}: {e}");
    }
    s
}

/// The digests to record after a rerun: every measured run's (none may have failed).
pub fn updated(measured: &BTreeMap<String, Result<String, String>>) -> BTreeMap<String, String> {
    measured
        .iter()
        .filter_map(|(k, m)| m.as_ref().ok().map(|d| (k.clone(), d.clone())))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "# golden digests\n\n# the oracle suite\n[[set]]\ndetector = \"oracle\"\nscenarios = \"suite\"\nlocalizers = \"all\"\nseeds = 3\n\n[[set]]\ndetector = \"scanlines\"\nscenarios = [\"nominal-spl-2008\"]\nlocalizers = [\"ekf\", \"mcl\"]\nseeds = [1, 4]\nparams = [\"scanlines.calibration=auto\"]\n\n[digests]\n\"a/oracle/ekf/seed-1\" = \"0000000000000000000000000000000000000000000000000000000000000001\"\n";

    fn d(n: u8) -> String {
        format!("{:064x}", n)
    }

    #[test]
    fn a_digest_file_round_trips_keeping_everything_above_the_table() {
        let f = parse(Path::new("d.toml"), FILE).unwrap();
        assert_eq!(f.sets.len(), 2);
        assert_eq!(f.sets[0].scenarios, ScenarioSelection::Suite);
        assert_eq!(f.sets[0].localizers, LocalizerSelection::All);
        assert_eq!(
            f.sets[0].localizers.names().len(),
            localization::names().len()
        );
        assert_eq!(f.sets[1].seeds.list(), vec![1, 4]);
        assert_eq!(f.sets[1].params, vec!["scanlines.calibration=auto"]);
        assert_eq!((f.sets[0].line, f.sets[1].line), (5, 11));
        assert_eq!(f.digests["a/oracle/ekf/seed-1"], d(1));
        assert_eq!(render(&f, &f.digests), FILE);
        let mut new = BTreeMap::new();
        new.insert("b/oracle/mcl/seed-2".to_string(), d(2));
        new.insert("a/oracle/ekf/seed-1".to_string(), d(3));
        let text = render(&f, &new);
        assert!(text.starts_with(&f.head), "{text}");
        let again = parse(Path::new("d.toml"), &text).unwrap();
        assert_eq!(again.digests, new);
        assert_eq!(again.sets, f.sets);
        // a file without a table yet gets one appended
        let bare = FILE
            .split("[digests]")
            .next()
            .unwrap()
            .trim_end()
            .to_string();
        let f = parse(Path::new("d.toml"), &bare).unwrap();
        assert!(f.digests.is_empty());
        let text = render(&f, &new);
        assert!(
            text.starts_with(&format!("{bare}\n\n[digests]\n")),
            "{text}"
        );
    }

    #[test]
    fn bad_digest_files_name_the_line_and_key() {
        let cases = [
            (FILE.replace("\"suite\"", "\"all\""), 6, "set[0].scenarios"),
            (FILE.replace("\"all\"", "\"every\""), 7, "set[0].localizers"),
            (
                FILE.replace("\"mcl\"", "\"kalmann\""),
                13,
                "set[1].localizers",
            ),
            (FILE.replace("seeds = 3", "seeds = 0"), 8, "set[0].seeds"),
            (FILE.replace("[1, 4]", "[]"), 14, "set[1].seeds"),
            (
                FILE.replace("calibration=auto", "calibration"),
                15,
                "set[1].params",
            ),
            (
                FILE.replace("\"oracle\"\nscenarios", "\"eyes\"\nscenarios"),
                5,
                "set[0].detector",
            ),
            (
                FILE.replace("0001\"", "001\""),
                18,
                "digests.\"a/oracle/ekf/seed-1\"",
            ),
        ];
        for (text, line, key) in cases {
            let e = parse(Path::new("d.toml"), &text).unwrap_err();
            assert_eq!((e.line, e.key.as_deref()), (Some(line), Some(key)), "{e}");
        }
        let e = parse(Path::new("d.toml"), &format!("{FILE}[[set]]\ndetector = \"oracle\"\nscenarios = \"suite\"\nlocalizers = \"all\"\nseeds = 1\n"))
            .unwrap_err();
        assert_eq!(e.line, Some(19), "{e}");
        assert!(e.to_string().contains("must come last"), "{e}");
        let e = parse(Path::new("d.toml"), "[digests]\n").unwrap_err();
        assert!(e.to_string().contains("no [[set]]"), "{e}");
        let e = parse(Path::new("d.toml"), &FILE.replace("seeds = 3", "seed = 3")).unwrap_err();
        assert_eq!(e.line, Some(8), "{e}");
    }

    #[test]
    fn judging_names_every_changed_new_missing_and_failed_run() {
        let mut recorded = BTreeMap::new();
        for (k, n) in [("a", 1), ("b", 2), ("c", 3), ("gone", 4)] {
            recorded.insert(k.to_string(), d(n));
        }
        let mut measured = BTreeMap::new();
        measured.insert("a".to_string(), Ok(d(1)));
        measured.insert("b".to_string(), Ok(d(9)));
        measured.insert("c".to_string(), Err("panicked: boom".to_string()));
        measured.insert("new".to_string(), Ok(d(5)));
        let r = judge(&recorded, &measured);
        assert_eq!(r.unchanged, 1);
        assert_eq!(r.changed, vec![("b".into(), d(2), d(9))]);
        assert_eq!(r.new, vec![("new".into(), d(5))]);
        assert_eq!(r.missing, vec!["gone".to_string()]);
        assert_eq!(r.failed, vec![("c".into(), "panicked: boom".into())]);
        assert_eq!(r.runs(), 4);
        assert!(!r.passed());
        let t = table(&r, Path::new("d.toml"));
        assert!(
            t.contains("CHANGED  b  000000000000 -> 000000000000"),
            "{t}"
        );
        for needle in [
            "NEW      new",
            "MISSING  gone",
            "FAILED   c: panicked: boom",
        ] {
            assert!(t.contains(needle), "{t}");
        }
        let all_same = judge(&updated(&measured), &measured);
        assert_eq!(
            all_same.failed.len(),
            1,
            "a failed run has no digest to record"
        );
        let ok: BTreeMap<_, _> = measured.into_iter().filter(|(_, m)| m.is_ok()).collect();
        assert!(judge(&updated(&ok), &ok).passed());
    }
}
