//! A small JSON Schema validator for the subset [`super::protocol::SCHEMA`] uses (`type`,
//! `const`, `enum`, `properties`, `required`, `additionalProperties: false`, `items`,
//! `prefixItems`, `minItems`/`maxItems`, `minimum`, `oneOf`, `anyOf`, `$ref` into
//! `$defs`), so tests can check every message the harness writes and every example in
//! `docs/protocol.md` against the published schema without a schema crate.

use serde_json::Value;

/// Validates `value` against the schema `root`; the first violation, with its JSON
/// pointer, on failure.
pub fn validate(root: &Value, value: &Value) -> Result<(), String> {
    check(root, root, value, "")
}

/// Validates `value` against the definition `def` of `root`'s `$defs`.
pub fn validate_def(root: &Value, def: &str, value: &Value) -> Result<(), String> {
    let schema = root
        .get("$defs")
        .and_then(|d| d.get(def))
        .ok_or_else(|| format!("no definition `{def}`"))?;
    check(root, schema, value, "")
}

fn type_ok(t: &str, v: &Value) -> bool {
    match t {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64(),
        _ => false,
    }
}

fn check(root: &Value, schema: &Value, v: &Value, at: &str) -> Result<(), String> {
    let fail = |why: String| Err(format!("{}: {why}", if at.is_empty() { "/" } else { at }));
    let Some(s) = schema.as_object() else {
        return Ok(()); // `true` or `{}`
    };
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        let name = r
            .strip_prefix("#/$defs/")
            .ok_or(format!("unsupported $ref {r}"))?;
        let target = root
            .get("$defs")
            .and_then(|d| d.get(name))
            .ok_or(format!("unknown $ref {r}"))?;
        check(root, target, v, at)?;
    }
    if let Some(t) = s.get("type") {
        let ok = match t {
            Value::String(t) => type_ok(t, v),
            Value::Array(ts) => ts.iter().filter_map(Value::as_str).any(|t| type_ok(t, v)),
            _ => true,
        };
        if !ok {
            return fail(format!("expected type {t}, got {v}"));
        }
    }
    if let Some(c) = s.get("const")
        && c != v
    {
        return fail(format!("expected {c}, got {v}"));
    }
    if let Some(Value::Array(e)) = s.get("enum")
        && !e.contains(v)
    {
        return fail(format!("{v} is not one of {}", Value::Array(e.clone())));
    }
    if let (Some(min), Some(x)) = (s.get("minimum").and_then(Value::as_f64), v.as_f64())
        && x < min
    {
        return fail(format!("{x} is below the minimum {min}"));
    }
    if let Some(Value::Array(alts)) = s.get("oneOf") {
        let n = alts
            .iter()
            .filter(|a| check(root, a, v, at).is_ok())
            .count();
        if n != 1 {
            let why: Vec<String> = alts
                .iter()
                .filter_map(|a| check(root, a, v, at).err())
                .collect();
            return fail(format!(
                "matches {n} of oneOf's alternatives, not 1 ({})",
                why.join("; ")
            ));
        }
    }
    if let Some(Value::Array(alts)) = s.get("anyOf")
        && !alts.iter().any(|a| check(root, a, v, at).is_ok())
    {
        return fail("matches none of anyOf's alternatives".to_string());
    }
    if let Some(obj) = v.as_object() {
        let props = s.get("properties").and_then(Value::as_object);
        if let Some(Value::Array(req)) = s.get("required") {
            for k in req.iter().filter_map(Value::as_str) {
                if !obj.contains_key(k) {
                    return fail(format!("missing required key `{k}`"));
                }
            }
        }
        for (k, x) in obj {
            let sub = format!("{at}/{k}");
            match props.and_then(|p| p.get(k)) {
                Some(ps) => check(root, ps, x, &sub)?,
                None => {
                    if s.get("additionalProperties") == Some(&Value::Bool(false)) {
                        return fail(format!("unexpected key `{k}`"));
                    }
                    if let Some(ap @ Value::Object(_)) = s.get("additionalProperties") {
                        check(root, ap, x, &sub)?;
                    }
                }
            }
        }
    }
    if let Some(arr) = v.as_array() {
        if let Some(n) = s.get("minItems").and_then(Value::as_u64)
            && (arr.len() as u64) < n
        {
            return fail(format!("{} items, at least {n} expected", arr.len()));
        }
        if let Some(n) = s.get("maxItems").and_then(Value::as_u64)
            && (arr.len() as u64) > n
        {
            return fail(format!("{} items, at most {n} expected", arr.len()));
        }
        let prefix = s.get("prefixItems").and_then(Value::as_array);
        for (i, x) in arr.iter().enumerate() {
            let sub = format!("{at}/{i}");
            match prefix.and_then(|p| p.get(i)) {
                Some(ps) => check(root, ps, x, &sub)?,
                None => {
                    if let Some(is) = s.get("items") {
                        check(root, is, x, &sub)?;
                    }
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_validator_catches_each_kind_of_violation() {
        let root = json!({
            "$defs": {"pose": {"type": "object", "required": ["x"], "additionalProperties": false,
                                "properties": {"x": {"type": "number"}}}},
            "oneOf": [
                {"type": "object", "required": ["type", "pose"],
                 "properties": {"type": {"const": "a"}, "pose": {"$ref": "#/$defs/pose"},
                                "n": {"type": "integer", "minimum": 0},
                                "v": {"type": "array", "items": {"type": "number"}, "maxItems": 2}}},
                {"type": "object", "required": ["type"], "properties": {"type": {"enum": ["b", "c"]}}}
            ]
        });
        assert!(
            validate(
                &root,
                &json!({"type": "a", "pose": {"x": 1.0}, "n": 2, "v": [1, 2]})
            )
            .is_ok()
        );
        assert!(validate(&root, &json!({"type": "c"})).is_ok());
        for bad in [
            json!({"type": "d"}),
            json!({"type": "a"}),
            json!({"type": "a", "pose": {"x": "1"}}),
            json!({"type": "a", "pose": {"x": 1, "y": 2}}),
            json!({"type": "a", "pose": {"x": 1}, "n": -1}),
            json!({"type": "a", "pose": {"x": 1}, "n": 1.5}),
            json!({"type": "a", "pose": {"x": 1}, "v": [1, 2, 3]}),
            json!({"type": "a", "pose": {"x": 1}, "v": ["x"]}),
        ] {
            assert!(validate(&root, &bad).is_err(), "{bad}");
        }
    }
}
