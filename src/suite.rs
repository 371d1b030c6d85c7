//! Finding scenarios: names, files and directories.

use crate::scenario::{Scenario, ScenarioError, load};
use std::path::{Path, PathBuf};

/// The default suite directory: `./scenarios` when it exists, else the one this build
/// was made from.
pub fn default_dir() -> PathBuf {
    let local = PathBuf::from("scenarios");
    if local.is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
    }
}

/// The scenario files an argument names: a file, every `*.toml` in a directory (sorted by
/// name; dot-files such as an editor's `.#name.toml` lock link are skipped), or a bare
/// name looked up in the default suite (`kidnap-one`).
pub fn resolve(arg: &str) -> Vec<PathBuf> {
    let p = PathBuf::from(arg);
    if p.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&p)
            .map(|rd| {
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| f.extension().is_some_and(|x| x == "toml"))
                    .filter(|f| {
                        !f.file_name()
                            .is_some_and(|n| n.to_string_lossy().starts_with('.'))
                    })
                    .collect()
            })
            .unwrap_or_default();
        files.sort();
        return files;
    }
    if p.exists() || arg.ends_with(".toml") || arg.contains('/') {
        return vec![p];
    }
    vec![default_dir().join(format!("{arg}.toml"))]
}

/// Loads every scenario the arguments name (the default suite when there are none).
/// Names must be unique: two files with one stem would share a run directory.
pub fn load_all(args: &[String]) -> Result<Vec<Scenario>, ScenarioError> {
    let files: Vec<PathBuf> = if args.is_empty() {
        resolve(&default_dir().to_string_lossy())
    } else {
        args.iter().flat_map(|a| resolve(a)).collect()
    };
    let mut out: Vec<Scenario> = Vec::with_capacity(files.len());
    for f in &files {
        let s = load(f)?;
        if let Some(prev) = out.iter().find(|o| o.name == s.name) {
            let same = |p: &Path| std::fs::canonicalize(p).ok();
            let message = if same(f).is_some() && same(f) == same(&prev.path) {
                format!(
                    "named twice (also as {}); name each scenario once",
                    prev.path.display()
                )
            } else {
                format!(
                    "scenario name `{}` is also used by {}; names must be unique",
                    s.name,
                    prev.path.display()
                )
            };
            return Err(ScenarioError {
                path: f.clone(),
                line: None,
                key: None,
                message,
            });
        }
        out.push(s);
    }
    if out.is_empty() {
        return Err(ScenarioError {
            path: args.first().map(PathBuf::from).unwrap_or_else(default_dir),
            line: None,
            key: None,
            message: "no scenario files (*.toml) found".into(),
        });
    }
    Ok(out)
}
