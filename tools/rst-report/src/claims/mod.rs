//! The claims: what is measured on the evidence ([`analyse`] into [`Results`]), one module per
//! claim of the paper's RESULTS section (a to h), the maneuver and the per-run metrics. Each
//! claim's type says what it checks; `results.json` keeps the paper's letters as keys.

mod common;
mod coordination;
mod linearity;
mod maneuver;
mod paths;
mod runs;
mod table1;
mod weighted;

pub use coordination::InterArmError;
pub use linearity::{pyr_history_deg, Linearity, StraightLineMotion};
pub use maneuver::{null_at, pitch_share, Maneuver};
pub use paths::{OnlyRatiosMatter, PathComparison, SamePath};
pub use runs::RunMetrics;
pub use table1::{rule_row, Table1};
pub use weighted::{MoreWeighted, MoreWeightsCloserToRun1, WeightRatioSweep, WeightedTravel};

use crate::evidence::Evidence;
use crate::metrics;
use crate::specs::PAPER_RUNS;
use anyhow::bail;
use serde::Serialize;
use std::collections::BTreeMap;

/// Everything measured.
#[derive(Clone, Debug, Serialize)]
pub struct Results {
    /// The maneuver.
    pub maneuver: Maneuver,
    /// Per-run summary metrics.
    pub runs: BTreeMap<String, RunMetrics>,
    /// Claim a.
    pub a: SamePath,
    /// Claim b.
    pub b: OnlyRatiosMatter,
    /// Claim c.
    pub c: WeightedTravel,
    /// Claim d.
    pub d: MoreWeightsCloserToRun1,
    /// Claim e (extended report).
    pub e: Option<WeightRatioSweep>,
    /// Claim f.
    pub f: Table1,
    /// Claim g.
    pub g: InterArmError,
    /// Claim h.
    pub h: StraightLineMotion,
}

/// Measure every claim on the evidence.
pub fn analyse(ev: &Evidence) -> anyhow::Result<Results> {
    for (name, _) in PAPER_RUNS {
        if !ev.has(name) {
            bail!("run `{name}` is missing");
        }
    }
    let mut runs = BTreeMap::new();
    for (name, _) in PAPER_RUNS {
        runs.insert(name.to_string(), runs::run_metrics(ev, name, 0)?);
    }
    runs.insert("run5_arm2".to_string(), runs::run_metrics(ev, "run5", 1)?);
    for name in [
        "b_unity_1e4",
        "b_run2_1e5_1e3",
        "h_rotation",
        "g_ideal_plant",
    ] {
        if ev.has(name) {
            runs.insert(name.to_string(), runs::run_metrics(ev, name, 0)?);
        }
    }
    let maneuver = maneuver::maneuver(ev)?;
    let a = paths::same_path(ev, runs["run1"].por_path_m)?;
    let b = paths::only_ratios_matter(ev)?;
    let travel1 = common::deg(&metrics::travel(&ev.arm("run1")?.q));
    let c = weighted::weighted_travel(ev, "run2", &[6], &travel1)?;
    let d = weighted::more_weights_closer(ev, &c, &travel1)?;
    Ok(Results {
        maneuver,
        runs,
        a,
        b,
        c,
        d,
        e: weighted::weight_ratio_sweep(ev)?,
        f: table1::table1(ev)?,
        g: coordination::inter_arm_error(ev)?,
        h: linearity::straight_line_motion(ev)?,
    })
}
