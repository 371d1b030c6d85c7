//! Every markdown table of the user docs (`docs/*.md`, `README.md`) is well formed: each
//! row has as many cells as its header. A regenerated column that spilled extra cells
//! into a row (93d0406 put three cells of another table into each row of the oracle
//! kidnap table of `docs/experiments.md`) renders as a shifted, misleading table; so did a
//! description written as a sixth cell of a five-column table in `docs/scenarios.md`.
//! Cells are split at `|` outside code spans and not escaped as `\|`; fenced code blocks
//! are skipped.

use std::path::{Path, PathBuf};

/// The cells of a table row `line` (leading and trailing `|` dropped).
fn cells(line: &str) -> Vec<String> {
    let s = line.trim();
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut code = false;
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => {
                cur.push(c);
                if let Some(n) = chars.next() {
                    cur.push(n);
                }
            }
            '`' => {
                code = !code;
                cur.push(c);
            }
            '|' if !code => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    // the text before the first `|` and after the last one are not cells
    if out.len() >= 2 {
        out.remove(0);
        out.pop();
    }
    out
}

/// `file:line: …` for every row of `text` whose cell count differs from its header's.
fn malformed_rows(path: &Path, text: &str) -> Vec<String> {
    let mut bad = Vec::new();
    let mut fenced = false;
    let mut header: Option<usize> = None;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            header = None;
            continue;
        }
        if fenced || !line.trim_start().starts_with('|') {
            header = None;
            continue;
        }
        let n = cells(line).len();
        match header {
            None => header = Some(n),
            Some(h) if h != n => bad.push(format!(
                "{}:{}: {n} cells under a header of {h}: {}",
                path.display(),
                i + 1,
                line.chars().take(100).collect::<String>()
            )),
            Some(_) => {}
        }
    }
    bad
}

fn docs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .map(|e| e.expect("docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    files.sort();
    files.push(root.join("README.md"));
    files
}

#[test]
fn every_docs_table_row_has_its_headers_cell_count() {
    let files = docs();
    assert!(files.len() > 5, "docs/*.md not found: {files:?}");
    let mut bad = Vec::new();
    let mut tables = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).expect("readable doc");
        tables += text
            .lines()
            .filter(|l| l.trim_start().starts_with("|---"))
            .count();
        bad.extend(malformed_rows(f, &text));
    }
    assert!(
        tables > 50,
        "only {tables} tables found: is the parser right?"
    );
    assert!(bad.is_empty(), "malformed table rows:\n{}", bad.join("\n"));
}

#[test]
fn a_row_with_a_spilled_cell_is_found_and_code_spans_and_escapes_are_not_split() {
    let p = Path::new("t.md");
    let ok = "| a | b |\n|---|---|\n| `x | y` | z \\| w |\n";
    assert!(
        malformed_rows(p, ok).is_empty(),
        "{:?}",
        malformed_rows(p, ok)
    );
    let spilled = "| a | b |\n|---|---|\n| 1 | 2 |\n| 1 | 2 | 3 |\n\n| c |\n|---|\n| 4 |\n";
    let bad = malformed_rows(p, spilled);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(
        bad[0].starts_with("t.md:4: 3 cells under a header of 2"),
        "{bad:?}"
    );
    let fenced = "```\n| a | b |\n| 1 |\n```\n";
    assert!(malformed_rows(p, fenced).is_empty());
}
