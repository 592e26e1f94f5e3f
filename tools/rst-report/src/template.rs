//! A tiny template filler for `docs/reproduction.md` (and `rst-cooperative`'s
//! `docs/cooperative.md`): `{{path}}` is replaced by the value at `path` in a JSON document
//! (dotted keys, array indices as numbers). Numbers take a format after a bar: `{{path|N}}`
//! N decimals, `{{path|eN}}` scientific notation with N decimals, `{{path|sN}}` N significant
//! digits ([`significant`]). Arrays of numbers print comma-separated, strings as they are,
//! booleans as yes / no, `null` as n/a. A path that is not in the document is an error naming
//! it (every one of them).

use anyhow::bail;
use serde_json::Value;

fn lookup<'a>(root: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(root, |v, part| match v {
        Value::Object(m) => m.get(part),
        Value::Array(a) => part.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    })
}

/// `x` with `n` significant digits (`n` >= 1): plain from 0.001 to below 1e5, else
/// scientific (`1.23e-6`), so that a table column of very different magnitudes stays readable;
/// 0 as `0`.
pub fn significant(x: f64, n: usize) -> String {
    let n = n.max(1);
    if x == 0.0 {
        return "0".to_string();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{x:.*e}", n - 1);
    }
    // digits after the point for n significant digits; rounding may carry into a new digit
    let e = a.log10().floor() as i32;
    let decimals = (n as i32 - 1 - e).max(0) as usize;
    let s = format!("{x:.decimals$}");
    let rounded: f64 = s.parse().unwrap_or(x);
    let e2 = rounded.abs().log10().floor() as i32;
    if e2 > e && decimals > 0 {
        format!("{x:.*}", decimals - 1)
    } else {
        s
    }
}

fn format_number(x: f64, spec: Option<&str>) -> Option<String> {
    match spec {
        None => Some(format!("{x}")),
        Some(s) => {
            if let Some(n) = s.strip_prefix('e') {
                let n: usize = n.parse().ok()?;
                Some(format!("{x:.n$e}"))
            } else if let Some(n) = s.strip_prefix('s') {
                Some(significant(x, n.parse().ok()?))
            } else {
                let n: usize = s.parse().ok()?;
                Some(format!("{x:.n$}"))
            }
        }
    }
}

fn format_value(v: &Value, spec: Option<&str>) -> Option<String> {
    match v {
        Value::Null => Some("n/a".to_string()),
        Value::Bool(b) => Some(if *b { "yes" } else { "no" }.to_string()),
        Value::Number(n) => format_number(n.as_f64()?, spec),
        Value::String(s) => Some(s.clone()),
        Value::Array(a) => a
            .iter()
            .map(|x| format_value(x, spec))
            .collect::<Option<Vec<_>>>()
            .map(|v| v.join(", ")),
        Value::Object(_) => None,
    }
}

/// Fill `template` from `values`.
pub fn fill(template: &str, values: &Value) -> anyhow::Result<String> {
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    let mut missing = Vec::new();
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let Some(end) = after.find("}}") else {
            bail!("unclosed `{{{{` in the template");
        };
        let inner = after[..end].trim();
        let (path, spec) = match inner.split_once('|') {
            Some((p, s)) => (p.trim(), Some(s.trim())),
            None => (inner, None),
        };
        match lookup(values, path).and_then(|v| format_value(v, spec)) {
            Some(s) => out.push_str(&s),
            None => missing.push(inner.to_string()),
        }
        rest = &after[end + 2..];
    }
    out.push_str(rest);
    if !missing.is_empty() {
        bail!(
            "the template names values the report does not have (or cannot format): {}",
            missing.join(", ")
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn fills_paths_indices_and_formats() {
        let v = json!({"a": {"x": 1.23456, "list": [1.0, 2.5], "ok": true, "s": "text"}});
        let t = "x={{a.x|2}} e={{a.x|e1}} g={{a.x|s2}} l={{a.list|1}} i={{a.list.1}} \
                 ok={{a.ok}} s={{ a.s }}";
        assert_eq!(
            fill(t, &v).unwrap(),
            "x=1.23 e=1.2e0 g=1.2 l=1.0, 2.5 i=2.5 ok=yes s=text"
        );
    }

    #[test]
    fn significant_digits_plain_and_scientific() {
        assert_eq!(significant(0.191481956, 3), "0.191");
        assert_eq!(significant(12.345, 3), "12.3");
        assert_eq!(significant(9.996, 3), "10.0");
        assert_eq!(significant(312.4, 2), "312");
        assert_eq!(significant(1.0347e-6, 3), "1.03e-6");
        assert_eq!(significant(-0.0279, 2), "-0.028");
        assert_eq!(significant(0.0, 3), "0");
    }

    #[test]
    fn names_every_missing_value() {
        let v = json!({"a": 1, "o": {"x": 1}});
        let e = fill("{{b}} and {{a.c}} and {{a}} and {{o}}", &v)
            .unwrap_err()
            .to_string();
        // an object cannot be formatted
        assert!(e.contains(": b, a.c, o"), "{e}");
    }
}
