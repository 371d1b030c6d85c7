//! The robot boundary, checked on the dependency graph: no crate under `agents/` may reach
//! the world (`sim`), the renderer (`render`, `tiny-skia`), the physics (`rapier2d`,
//! `parry2d`) or the harness (the root package `fieldsim`) through its normal
//! dependencies, directly or transitively. Robot code that cannot link the world cannot
//! read ground truth, the clutter or the other robots, whatever it tries; this test makes
//! that a property of the `Cargo.toml`s rather than a convention. Dev-dependencies are
//! allowed (tests render frames to detect in). This reads the workspace's `Cargo.toml`s
//! (offline, exact for our crates); `.ci/run` also checks the resolved graph, external
//! crates included, with `cargo tree -e normal`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Packages no agent may depend on (normal dependencies, transitively).
const FORBIDDEN: &[&str] = &[
    "sim",
    "render",
    "tiny-skia",
    "rapier2d",
    "parry2d",
    "fieldsim",
];

/// The workspace's dependency graph as its `Cargo.toml`s declare it: package name →
/// (manifest directory, names of its normal dependencies). External crates are leaves:
/// only their names are known (`cargo tree` in CI sees further).
struct Graph {
    nodes: BTreeMap<String, (PathBuf, Vec<String>)>,
}

fn read_toml(path: &Path) -> toml::Table {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.parse()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

impl Graph {
    fn load() -> Graph {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let ws = read_toml(&root.join("Cargo.toml"));
        let members = ws["workspace"]["members"].as_array().unwrap();
        let mut dirs: Vec<PathBuf> = vec![root.to_path_buf()];
        dirs.extend(members.iter().map(|m| root.join(m.as_str().unwrap())));
        let mut nodes = BTreeMap::new();
        for dir in dirs {
            let manifest = read_toml(&dir.join("Cargo.toml"));
            let name = manifest["package"]["name"].as_str().unwrap().to_owned();
            // normal dependencies only: [dependencies] and [target.*.dependencies]
            let mut deps: Vec<String> = Vec::new();
            let mut add = |t: &toml::Value| {
                for (key, spec) in t.as_table().unwrap() {
                    // `alias = { package = "real", ... }` names the real package
                    let real = spec.get("package").and_then(|p| p.as_str()).unwrap_or(key);
                    deps.push(real.to_owned());
                }
            };
            if let Some(t) = manifest.get("dependencies") {
                add(t);
            }
            if let Some(targets) = manifest.get("target").and_then(|t| t.as_table()) {
                for cfg in targets.values() {
                    if let Some(t) = cfg.get("dependencies") {
                        add(t);
                    }
                }
            }
            nodes.insert(name, (dir, deps));
        }
        Graph { nodes }
    }

    /// Every package reachable from `name` through normal dependencies, each with the
    /// path by which it was first reached.
    fn reachable(&self, name: &str) -> BTreeMap<String, String> {
        let mut seen = BTreeSet::new();
        let mut found = BTreeMap::new();
        let mut stack = vec![(name.to_owned(), name.to_owned())];
        while let Some((cur, path)) = stack.pop() {
            if !seen.insert(cur.clone()) {
                continue;
            }
            let Some((_, deps)) = self.nodes.get(&cur) else {
                continue; // an external crate: a leaf here
            };
            for dep in deps {
                let via = format!("{path} -> {dep}");
                found.entry(dep.clone()).or_insert_with(|| via.clone());
                stack.push((dep.clone(), via));
            }
        }
        found
    }

    /// Violations for one package: forbidden packages it reaches, with the path.
    fn violations(&self, name: &str) -> Vec<String> {
        let reach = self.reachable(name);
        FORBIDDEN
            .iter()
            .filter_map(|f| reach.get(*f).cloned())
            .collect()
    }
}

#[test]
fn no_agent_crate_reaches_the_world_renderer_physics_or_harness() {
    let g = Graph::load();
    let agents_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("agents");
    let agents: Vec<&str> = g
        .nodes
        .iter()
        .filter(|(_, (dir, _))| dir.starts_with(&agents_dir))
        .map(|(name, _)| name.as_str())
        .collect();
    // the crates the issue names are all there (a moved directory must not empty the check)
    for must in ["localization", "vision", "behavior"] {
        assert!(
            agents.contains(&must),
            "agent crate {must} not found under agents/"
        );
    }
    let bad: Vec<String> = agents.iter().flat_map(|name| g.violations(name)).collect();
    assert!(
        bad.is_empty(),
        "robot code reaches world-side crates:\n  {}",
        bad.join("\n  ")
    );
}

#[test]
fn the_graph_walk_finds_world_crates_where_they_are_used() {
    // the check above can fail: the harness does reach the world and the renderer
    let g = Graph::load();
    let v = g.violations("fieldsim");
    assert!(v.iter().any(|p| p.ends_with("-> sim")), "{v:?}");
    assert!(v.iter().any(|p| p.ends_with("-> render")), "{v:?}");
    assert!(v.iter().any(|p| p.ends_with("-> tiny-skia")), "{v:?}");
    // and the camera model does not link the renderer
    assert!(g.violations("camera").is_empty());
}
