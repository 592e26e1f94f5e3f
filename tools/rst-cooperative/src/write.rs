//! Writing the page: the figures, `results.json` (every number rounded to 9 significant
//! digits, so that the page does not depend on the last bits of the arithmetic) and the
//! document filled from its template.

use crate::results::Results;
use crate::series::ErrorSeries;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `x` rounded to 9 significant digits, and -0 as 0.
pub fn round_significant(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { 0.0 } else { x };
    }
    let r: f64 = format!("{x:.8e}").parse().unwrap_or(x);
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// Round every number of a JSON document with [`round_significant`] (integers stay).
pub fn round_json(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            if let Some(x) = n
                .as_f64()
                .and_then(|x| serde_json::Number::from_f64(round_significant(x)))
            {
                *n = x;
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round_json),
        serde_json::Value::Object(m) => m.values_mut().for_each(round_json),
        _ => {}
    }
}

/// The results as the page uses them: JSON, rounded.
pub fn results_json(results: &Results) -> anyhow::Result<serde_json::Value> {
    let mut value = serde_json::to_value(results)?;
    round_json(&mut value);
    Ok(value)
}

/// Write the figures and results.json into `dir` and the page `doc` from `template`; the
/// paths written.
pub fn write(
    results: &Results,
    series: &BTreeMap<String, ErrorSeries>,
    dir: &Path,
    doc: &Path,
    template: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let value = results_json(results)?;
    let text = crate::template::fill(template, &value)
        .with_context(|| format!("filling the template for {}", doc.display()))?;
    let mut written = Vec::new();
    for fig in [
        crate::figures::inter_arm_error(series)?,
        crate::figures::gain_sweep(results)?,
        crate::figures::sensed_actual(series)?,
    ] {
        written.push(crate::plots::save(&fig, dir)?);
    }
    let json = dir.join("results.json");
    std::fs::write(&json, serde_json::to_string_pretty(&value)? + "\n")
        .with_context(|| format!("writing {}", json.display()))?;
    written.push(json);
    std::fs::write(doc, text).with_context(|| format!("writing {}", doc.display()))?;
    written.push(doc.to_path_buf());
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_rounding_keeps_nine_digits_and_drops_negative_zero() {
        assert_eq!(round_significant(0.24518180164998057), 0.245181802);
        assert_eq!(round_significant(601.329426824056), 601.329427);
        assert_eq!(round_significant(-1.2345678912e-7), -1.23456789e-7);
        assert_eq!(round_significant(-0.0).to_bits(), 0.0f64.to_bits());
        assert!(round_significant(f64::NAN).is_nan());
    }
}
