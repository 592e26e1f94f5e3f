//! Writing the page: the figures, `results.json` (every number rounded to 9 significant
//! digits, so that the page does not depend on the last bits of the arithmetic: rst-report's
//! [`rst_report::write::round_json`]) and the document filled from its template (rst-report's
//! filler, [`rst_report::template::fill`]).

use crate::results::Results;
use crate::series::ErrorSeries;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
    let value = rst_report::write::rounded_json(results)?;
    let text = rst_report::template::fill(template, &value)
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
