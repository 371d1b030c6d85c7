//! The parsed document with its spans: turns a dotted key path into a line, a byte range
//! into a dotted key path, and serde's messages into the file format's words.

use super::ScenarioError;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A problem found while converting, before it is given a line: the dotted key path
/// (`events[2].to.x_m`, array indices 0-based) and the message.
#[derive(Debug, Clone)]
pub(crate) struct Issue {
    pub key: String,
    pub message: String,
}

impl Issue {
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Issue {
        Issue {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// The source text, its span-preserving parse, and the file name for errors.
pub(crate) struct Doc<'a> {
    pub text: &'a str,
    pub path: &'a Path,
    pub tree: Spanned<DeTable<'a>>,
}

/// 1-based line of a byte offset.
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// 1-based line of a byte offset in raw bytes (for files that are not UTF-8).
pub(crate) fn line_of_bytes(bytes: &[u8], offset: usize) -> usize {
    let end = offset.min(bytes.len());
    bytes[..end].iter().filter(|b| **b == b'\n').count() + 1
}

/// One step of a key path.
enum Seg<'p> {
    Key(&'p str),
    Index(usize),
}

/// Splits `events[2].to.x_m` into `events`, `[2]`, `to`, `x_m`.
fn segments(path: &str) -> Vec<Seg<'_>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !name.is_empty() {
            out.push(Seg::Key(name));
        }
        while let Some(close) = rest.find(']') {
            if let Ok(i) = rest[1..close].parse() {
                out.push(Seg::Index(i));
            }
            rest = &rest[close + 1..];
        }
    }
    out
}

/// Joins a key to a path prefix.
pub(crate) fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    if inner.start == inner.end {
        outer.start <= inner.start && inner.start < outer.end.max(outer.start + 1)
    } else {
        outer.start <= inner.start && inner.end <= outer.end
    }
}

impl<'a> Doc<'a> {
    /// Parses the text; a syntax error comes back with its line.
    pub fn parse(text: &'a str, path: &'a Path) -> Result<Doc<'a>, ScenarioError> {
        match DeTable::parse(text) {
            Ok(tree) => Ok(Doc { text, path, tree }),
            Err(e) => Err(ScenarioError {
                path: path.to_path_buf(),
                line: e.span().map(|s| line_of(text, s.start)),
                key: None,
                message: format!("TOML syntax error: {}", e.message()),
            }),
        }
    }

    /// The value at a key path, if the file has it.
    pub fn value(&self, path: &str) -> Option<&Spanned<DeValue<'a>>> {
        let mut current: Option<&Spanned<DeValue<'a>>> = None;
        for seg in segments(path) {
            current = Some(match (seg, current) {
                (Seg::Key(k), None) => self.tree.get_ref().get(k)?,
                (Seg::Key(k), Some(c)) => match c.get_ref() {
                    DeValue::Table(t) => t.get(k)?,
                    _ => return None,
                },
                (Seg::Index(i), Some(c)) => match c.get_ref() {
                    DeValue::Array(a) => a.get(i)?,
                    _ => return None,
                },
                (Seg::Index(_), None) => return None,
            });
        }
        current
    }

    /// Span of the deepest prefix of `path` present in the file: the key's span for a key,
    /// the element's span for an array element.
    pub fn span_of(&self, path: &str) -> Option<Range<usize>> {
        let mut best = None;
        let mut current: Option<&DeValue<'a>> = None;
        let root: &DeTable<'a> = self.tree.get_ref();
        for seg in segments(path) {
            let table = match current {
                None => Some(root),
                Some(DeValue::Table(t)) => Some(t),
                _ => None,
            };
            match (seg, table, current) {
                (Seg::Key(k), Some(t), _) => match t.get_key_value(k) {
                    Some((key, value)) => {
                        best = Some(key.span());
                        current = Some(value.get_ref());
                    }
                    None => break,
                },
                (Seg::Index(i), _, Some(DeValue::Array(a))) => match a.get(i) {
                    Some(v) => {
                        best = Some(v.span());
                        current = Some(v.get_ref());
                    }
                    None => break,
                },
                _ => break,
            }
        }
        best
    }

    /// The dotted path of the deepest key or element whose span contains `at`.
    pub fn path_at(&self, at: &Range<usize>) -> Option<String> {
        fn visit(
            v: &DeValue<'_>,
            prefix: &str,
            depth: usize,
            at: &Range<usize>,
            best: &mut Option<(usize, usize, String)>,
        ) {
            let consider = |path: String, span: Range<usize>, best: &mut Option<_>| {
                if contains(&span, at) {
                    let width = span.end - span.start;
                    let better = match best {
                        None => true,
                        Some((d, w, _)) => depth > *d || (depth == *d && width < *w),
                    };
                    if better {
                        *best = Some((depth, width, path));
                    }
                }
            };
            match v {
                DeValue::Table(t) => {
                    for (k, child) in t.iter() {
                        let path = join(prefix, k.get_ref());
                        consider(path.clone(), k.span(), best);
                        consider(path.clone(), child.span(), best);
                        visit(child.get_ref(), &path, depth + 1, at, best);
                    }
                }
                DeValue::Array(a) => {
                    for (i, child) in a.iter().enumerate() {
                        let path = format!("{prefix}[{i}]");
                        consider(path.clone(), child.span(), best);
                        visit(child.get_ref(), &path, depth + 1, at, best);
                    }
                }
                _ => {}
            }
        }
        let mut best = None;
        for (k, child) in self.tree.get_ref().iter() {
            let key: &str = k.get_ref();
            let mut here = None;
            if contains(&k.span(), at) || contains(&child.span(), at) {
                here = Some((0, child.span().len(), key.to_string()));
            }
            visit(child.get_ref(), key, 1, at, &mut here);
            if let Some(h) = here {
                let better = match &best {
                    None => true,
                    Some((d, w, _)) => h.0 > *d || (h.0 == *d && h.1 < *w),
                };
                if better {
                    best = Some(h);
                }
            }
        }
        best.map(|b| b.2)
    }

    /// An error at a key path; the line is the key's (or its deepest present prefix's).
    pub fn error(&self, issue: Issue) -> ScenarioError {
        let line = self
            .span_of(&issue.key)
            .map(|s| line_of(self.text, s.start));
        ScenarioError {
            path: self.path.to_path_buf(),
            line,
            key: (!issue.key.is_empty()).then_some(issue.key),
            message: issue.message,
        }
    }

    /// A deserialisation error, located by its span. `fallback` is the key path to blame
    /// when the span is outside the file (a preset's value) or missing; `what` names the
    /// table for unknown-key messages (`a kidnap event`).
    pub fn de_error(&self, e: &toml::de::Error, fallback: &str, what: &str) -> ScenarioError {
        let inside = e
            .span()
            .filter(|s| s.end <= self.text.len() && !(s.start == 0 && s.end == 0));
        let mut key = inside
            .as_ref()
            .and_then(|s| self.path_at(s))
            .unwrap_or_else(|| fallback.to_string());
        let mut message = rewrite_serde_message(e.message(), what);
        // serde sees a TOML datetime as a map: say what the file has
        if self
            .value(&key)
            .is_some_and(|v| matches!(v.get_ref(), DeValue::Datetime(_)))
        {
            message = message.replacen("wrong type: table", "wrong type: datetime", 1);
        }
        // serde names the missing key only in the message: put it in the key path
        if let Some(missing) = backticked(e.message(), "missing field `") {
            key = join(&key, missing);
        }
        let line = match &inside {
            Some(s) => Some(line_of(self.text, s.start)),
            None => self.span_of(&key).map(|s| line_of(self.text, s.start)),
        };
        ScenarioError {
            path: self.path.to_path_buf(),
            line,
            key: (!key.is_empty()).then_some(key),
            message,
        }
    }
}

/// The text between `prefix` and the next backtick.
fn backticked<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = message.strip_prefix(prefix)?;
    rest.find('`').map(|i| &rest[..i])
}

/// Serde's expectation lists (`` `a`, `b` ``) as a plain list.
fn plain_list(s: &str) -> String {
    s.replace('`', "")
}

/// Rewrites serde's messages in the file format's terms.
fn rewrite_serde_message(m: &str, what: &str) -> String {
    let whatsuffix = if what.is_empty() {
        String::new()
    } else {
        format!(" in {what}")
    };
    if let Some(name) = backticked(m, "unknown field `") {
        let allowed = if let Some(i) = m.find("expected one of ") {
            plain_list(&m[i + "expected one of ".len()..])
        } else if let Some(i) = m.find("expected ") {
            plain_list(&m[i + "expected ".len()..])
        } else {
            "none".to_string()
        };
        let allowed = if allowed == "there are no fields" {
            "none".to_string()
        } else {
            allowed
        };
        // a renamed key (`field::params::RENAMED`) of this table: say its new name
        if let Some(r) = field::params::renamed(name) {
            let listed: Vec<&str> = allowed.split(", ").collect();
            if r.new.iter().all(|n| listed.contains(n)) {
                return format!(
                    "`{name}`{whatsuffix} was renamed to {}{}",
                    field::params::new_names(r),
                    r.note
                );
            }
        }
        return format!("unknown key `{name}`{whatsuffix}; allowed keys: {allowed}");
    }
    if let Some(name) = backticked(m, "unknown variant `") {
        let allowed = m
            .find("expected one of ")
            .map(|i| plain_list(&m[i + "expected one of ".len()..]))
            .or_else(|| {
                m.find("expected ")
                    .map(|i| plain_list(&m[i + "expected ".len()..]))
            })
            .unwrap_or_default()
            .replace(" or ", ", ");
        return format!("unknown value `{name}`; allowed values: {allowed}");
    }
    if let Some(name) = backticked(m, "missing field `") {
        return format!("missing required key `{name}`{whatsuffix}");
    }
    if let Some(rest) = m.strip_prefix("invalid type: ") {
        // what the file has, in its terms: a map is a table
        let rest = match rest.strip_prefix("map,") {
            Some(r) => format!("table,{r}"),
            None => rest.to_string(),
        };
        return format!("wrong type: {}", file_terms(&rest));
    }
    // an array where a table belongs (serde reads structs from sequences too)
    if m.starts_with("invalid length ") && m.contains("expected struct ") {
        return "wrong type: array, expected a table".to_string();
    }
    if let Some(rest) = m.strip_prefix("invalid value: ") {
        return format!("invalid value: {}", file_terms(rest));
    }
    m.to_string()
}

/// Serde's Rust type names (`f64`, `struct RawWaypoint`) in the file format's words.
fn file_terms(s: &str) -> String {
    let mut out = s
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected an integer")
        .replace("expected u32", "expected a non-negative integer")
        .replace("expected a boolean", "expected true or false")
        .replace("expected a map", "expected a table")
        .replace("expected a sequence", "expected an array");
    // `expected struct RawWaypoint`, `expected struct Goal`: a table
    if let Some(i) = out.find("expected struct ") {
        let end = out[i + "expected struct ".len()..]
            .find(|c: char| !c.is_alphanumeric() && c != '_')
            .map_or(out.len(), |j| i + "expected struct ".len() + j);
        out.replace_range(i..end, "expected a table");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_segments_split_keys_and_indices() {
        let s = segments("events[2].to.x_m");
        assert_eq!(s.len(), 4);
        assert!(matches!(s[1], Seg::Index(2)));
        assert!(matches!(s[3], Seg::Key("x_m")));
    }

    #[test]
    fn span_lookup_finds_keys_in_header_tables_and_arrays_of_tables() {
        let text = "a = 1\n[b]\nc = 2\n[[e]]\nx = 1\n[[e]]\nx = 2\ny = { z = 3 }\n";
        let doc = Doc::parse(text, Path::new("t.toml")).unwrap();
        let line = |k: &str| doc.span_of(k).map(|s| line_of(text, s.start));
        assert_eq!(line("b.c"), Some(3));
        assert_eq!(line("e[1].x"), Some(7));
        assert_eq!(line("e[1].y.z"), Some(8));
        assert_eq!(
            line("e[1].nope"),
            Some(6),
            "falls back to the deepest prefix"
        );
        let z = text.find("z = 3").unwrap();
        assert_eq!(doc.path_at(&(z..z + 1)).as_deref(), Some("e[1].y.z"));
    }
}
