//! Claims c, d and e: weighting a joint limits its travel and moves the others more
//! ([`WeightedTravel`]), the more joints are weighted the closer the run stays to Run 1
//! ([`MoreWeightsCloserToRun1`]), and how travel follows the weight ratio
//! ([`WeightRatioSweep`]).

use super::common::{deg, ratios};
use crate::evidence::Evidence;
use crate::metrics;
use crate::specs::{sweep_ratios, WEIGHT_ORDER};
use anyhow::anyhow;
use serde::Serialize;

/// Claims c and d: travel per joint against Run 1.
#[derive(Clone, Debug, Serialize)]
pub struct WeightedTravel {
    /// The run.
    pub run: String,
    /// Weighted joints (1-based).
    pub weighted: Vec<usize>,
    /// Travel per joint \[deg\].
    pub travel_deg: Vec<f64>,
    /// Travel over Run 1's, per joint.
    pub ratio: Vec<f64>,
    /// Other joints (1-based) whose travel increased.
    pub increased: Vec<usize>,
    /// Other joints whose travel decreased.
    pub decreased: Vec<usize>,
    /// RMS of the joint-angle difference from Run 1 over the run and all joints \[deg\].
    pub rms_from_run1_deg: f64,
    /// The weighted joints all moved less than in Run 1.
    pub weighted_limited: bool,
    /// More than half of the other joints moved more than in Run 1.
    pub most_others_increased: bool,
}

/// Claim d, second part: the more joints are weighted, the closer to Run 1.
#[derive(Clone, Debug, Serialize)]
pub struct MoreWeighted {
    /// Number of joints with weight 100 (in the order of [`WEIGHT_ORDER`]).
    pub count: usize,
    /// The joints (1-based).
    pub joints: Vec<usize>,
    /// RMS joint-angle difference from Run 1 \[deg\].
    pub rms_from_run1_deg: f64,
    /// Largest joint-angle difference from Run 1 \[deg\].
    pub max_from_run1_deg: f64,
}

/// Claim d.
#[derive(Clone, Debug, Serialize)]
pub struct MoreWeightsCloserToRun1 {
    /// Run 3 against Run 1.
    pub run3: WeightedTravel,
    /// Run 3 is closer to Run 1 than Run 2 is (RMS joint-angle difference).
    pub run3_closer_than_run2: bool,
    /// One to seven joints weighted (extended report only).
    pub series: Vec<MoreWeighted>,
}

/// Claim e: the weight-ratio sweep.
#[derive(Clone, Debug, Serialize)]
pub struct WeightRatioSweep {
    /// Joint-6 weight ratios.
    pub ratios: Vec<f64>,
    /// Travel per joint at each ratio \[deg\] (`travel_deg[k][j]`).
    pub travel_deg: Vec<Vec<f64>>,
    /// RMS joint-angle difference from Run 1 at each ratio \[deg\].
    pub rms_from_run1_deg: Vec<f64>,
    /// Cycles with rate scaling at each ratio.
    pub rate_scaled_cycles: Vec<usize>,
    /// Share of the whole change of each joint's travel (ratio 1 to 1e4) made by ratio 100.
    pub share_of_change_at_100: Vec<f64>,
    /// RMS difference from Run 1 at ratio 10 over that at 100.
    pub rms_at_10_over_100: f64,
    /// From ratio 100 to 1e4: decrease of joint 6's travel \[deg\].
    pub j6_decrease_above_100_deg: f64,
    /// From ratio 100 to 1e4: increase of the other joints' total travel \[deg\].
    pub others_increase_above_100_deg: f64,
    /// From ratio 1 to 100: decrease of joint 6's travel \[deg\].
    pub j6_decrease_below_100_deg: f64,
    /// From ratio 1 to 100: change of the other joints' total travel \[deg\].
    pub others_change_below_100_deg: f64,
}

/// Claims c and d: the travel of `run`, whose joints `weighted` (1-based) are weighted, against
/// Run 1's `travel1` \[deg\].
pub(crate) fn weighted_travel(
    ev: &Evidence,
    run: &str,
    weighted: &[usize],
    travel1: &[f64],
) -> anyhow::Result<WeightedTravel> {
    let a = ev.arm(run)?;
    let travel = deg(&metrics::travel(&a.q));
    let ratio = ratios(&travel, travel1);
    let others: Vec<usize> = (1..=travel.len())
        .filter(|j| !weighted.contains(j))
        .collect();
    let increased: Vec<usize> = others
        .iter()
        .copied()
        .filter(|&j| ratio[j - 1] > 1.0)
        .collect();
    let decreased: Vec<usize> = others
        .iter()
        .copied()
        .filter(|&j| ratio[j - 1] < 1.0)
        .collect();
    Ok(WeightedTravel {
        run: run.to_string(),
        weighted: weighted.to_vec(),
        weighted_limited: weighted.iter().all(|&j| ratio[j - 1] < 1.0),
        most_others_increased: 2 * increased.len() > others.len(),
        rms_from_run1_deg: metrics::rms_difference(&a.q, &ev.arm("run1")?.q).to_degrees(),
        travel_deg: travel,
        ratio,
        increased,
        decreased,
    })
}

/// Claim d: Run 3 against Run 1 and Run 2 (`run2`), and the series of one to seven weighted
/// joints where its runs exist.
pub(crate) fn more_weights_closer(
    ev: &Evidence,
    run2: &WeightedTravel,
    travel1: &[f64],
) -> anyhow::Result<MoreWeightsCloserToRun1> {
    let run3 = weighted_travel(ev, "run3", &[2, 6], travel1)?;
    let mut series = Vec::new();
    let q1 = &ev.arm("run1")?.q;
    for k in 1..=WEIGHT_ORDER.len() {
        let name = match k {
            1 => "run2".to_string(),
            2 => "run3".to_string(),
            _ => format!("d_weighted_{k}"),
        };
        if !ev.has(&name) {
            continue;
        }
        let q = &ev.arm(&name)?.q;
        let mut joints = WEIGHT_ORDER[..k].to_vec();
        joints.sort_unstable();
        series.push(MoreWeighted {
            count: k,
            joints,
            rms_from_run1_deg: metrics::rms_difference(q, q1).to_degrees(),
            max_from_run1_deg: metrics::max_abs_difference(q, q1).to_degrees(),
        });
    }
    Ok(MoreWeightsCloserToRun1 {
        run3_closer_than_run2: run3.rms_from_run1_deg < run2.rms_from_run1_deg,
        run3,
        series,
    })
}

/// Claim e, when the sweep's runs exist (extended report).
pub(crate) fn weight_ratio_sweep(ev: &Evidence) -> anyhow::Result<Option<WeightRatioSweep>> {
    let ratios_all = sweep_ratios();
    let names: Vec<String> = (0..ratios_all.len())
        .map(|k| format!("e_sweep_{k:02}"))
        .collect();
    if !names.iter().all(|n| ev.has(n)) {
        return Ok(None);
    }
    let q1 = &ev.arm("run1")?.q;
    let mut travel = Vec::new();
    let mut rms = Vec::new();
    let mut scaled = Vec::new();
    for n in &names {
        let a = ev.arm(n)?;
        travel.push(deg(&metrics::travel(&a.q)));
        rms.push(metrics::rms_difference(&a.q, q1).to_degrees());
        scaled.push(a.rate_scale.iter().filter(|&&s| s < 1.0).count());
    }
    let k100 = ratios_all
        .iter()
        .position(|r| (r - 100.0).abs() < 1e-9)
        .ok_or_else(|| anyhow!("the sweep has no ratio 100"))?;
    let k10 = ratios_all
        .iter()
        .position(|r| (r - 10.0).abs() < 1e-9)
        .ok_or_else(|| anyhow!("the sweep has no ratio 10"))?;
    let last = ratios_all.len() - 1;
    let dof = travel[0].len();
    let share = (0..dof)
        .map(|j| {
            let total = travel[last][j] - travel[0][j];
            (travel[k100][j] - travel[0][j]) / total
        })
        .collect();
    let others = |k: usize| -> f64 { (0..dof).filter(|&j| j != 5).map(|j| travel[k][j]).sum() };
    Ok(Some(WeightRatioSweep {
        share_of_change_at_100: share,
        rms_at_10_over_100: rms[k10] / rms[k100],
        j6_decrease_above_100_deg: travel[k100][5] - travel[last][5],
        others_increase_above_100_deg: others(last) - others(k100),
        j6_decrease_below_100_deg: travel[0][5] - travel[k100][5],
        others_change_below_100_deg: others(k100) - others(0),
        ratios: ratios_all,
        travel_deg: travel,
        rms_from_run1_deg: rms,
        rate_scaled_cycles: scaled,
    }))
}
