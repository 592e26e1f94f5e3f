//! Claim f: the paper's Table 1 from Run 4 (dynamic weights) against Run 1, and the rule that
//! predicts its PERFORM row.

use super::common::{deg, ratios};
use crate::evidence::Evidence;
use crate::metrics;
use crate::specs::{PAPER_DEVIATION_PCT, PAPER_PERFORM, PERFORM_THRESHOLD};
use anyhow::anyhow;
use serde::Serialize;

/// Claim f: Table 1.
#[derive(Clone, Debug, Serialize)]
pub struct Table1 {
    /// Center angles \[deg\].
    pub center_deg: Vec<f64>,
    /// Low hardstops \[deg\].
    pub low_deg: Vec<f64>,
    /// High hardstops \[deg\].
    pub high_deg: Vec<f64>,
    /// Run 4's percent deviation at 15 s.
    pub deviation_pct_15s: Vec<f64>,
    /// Run 1's travel \[deg\].
    pub travel_run1_deg: Vec<f64>,
    /// Run 4's travel \[deg\].
    pub travel_run4_deg: Vec<f64>,
    /// Run 4 over Run 1.
    pub ratio: Vec<f64>,
    /// +, 0 or - per joint.
    pub perform: Vec<String>,
    /// The threshold of "0" [percent of Run 1's travel].
    pub threshold_pct: f64,
    /// The row the paper's rule predicts from our deviations (3 farthest +, 3 nearest -).
    pub expected: Vec<String>,
    /// Joints where our row equals the paper's printed row.
    pub agree_with_paper: usize,
    /// Our row is the paper's.
    pub matches_paper: bool,
    /// The rule applied to the paper's own deviations.
    pub paper_rule: Vec<String>,
    /// Joints where the paper's row equals its own rule.
    pub paper_rule_agreement: usize,
    /// Joints where our row equals the prediction of the paper's rule.
    pub agree_with_rule: usize,
    /// Run 4's weights at 15 s, scaled to a smallest weight of 1.
    pub weights_15s: Vec<f64>,
    /// RMS of Run 4's joint-angle difference from Run 1 \[deg\].
    pub rms_from_run1_deg: f64,
    /// The table, markdown.
    pub markdown: String,
}

/// The paper's expectation for Run 4 from the joints' percent deviations: the three farthest
/// from center slowed (+), the three nearest sped up (-), the others unchanged (0).
pub fn rule_row(deviation: &[f64]) -> Vec<String> {
    let n = deviation.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| deviation[b].total_cmp(&deviation[a]));
    let mut row = vec!["0".to_string(); n];
    for (rank, &j) in order.iter().enumerate() {
        if rank < 3 {
            row[j] = "+".into();
        } else if rank + 3 >= n {
            row[j] = "-".into();
        }
    }
    row
}

/// Table 1 from Runs 1 and 4.
pub(crate) fn table1(ev: &Evidence) -> anyhow::Result<Table1> {
    let model = ev.model("run4")?;
    let joints = model.joints();
    let (a1, a4) = (ev.arm("run1")?, ev.arm("run4")?);
    let q15 = metrics::interpolate(&a4.t_s, &a4.q, 15.0)
        .ok_or_else(|| anyhow!("Run 4 ends before 15 s (at {:?} s)", a4.t_s.last()))?;
    let w15 = metrics::interpolate(&a4.t_s, &a4.weights, 15.0)
        .ok_or_else(|| anyhow!("Run 4 ends before 15 s"))?;
    // the paper's scale: smallest weight 1 (the resolver may record another normalisation)
    let w_min = w15.iter().copied().fold(f64::INFINITY, f64::min);
    let w15: Vec<f64> = w15.iter().map(|w| w / w_min).collect();
    let deviation: Vec<f64> = joints
        .iter()
        .zip(&q15)
        .map(|(j, q)| 100.0 * rst_resolve::weighting::percent_deviation(j, *q))
        .collect();
    let t1 = deg(&metrics::travel(&a1.q));
    let t4 = deg(&metrics::travel(&a4.q));
    let ratio = ratios(&t4, &t1);
    let perform: Vec<String> = ratio
        .iter()
        .map(|r| {
            if *r < 1.0 - PERFORM_THRESHOLD {
                "+"
            } else if *r > 1.0 + PERFORM_THRESHOLD {
                "-"
            } else {
                "0"
            }
            .to_string()
        })
        .collect();
    let n = joints.len();
    let expected = rule_row(&deviation);
    let paper_rule = rule_row(&PAPER_DEVIATION_PCT);
    let paper_rule_agreement = paper_rule
        .iter()
        .zip(PAPER_PERFORM)
        .filter(|(a, b)| a.as_str() == *b)
        .count();
    let agree_with_paper = perform
        .iter()
        .zip(PAPER_PERFORM)
        .filter(|(a, b)| a.as_str() == *b)
        .count();
    let agree_with_rule = perform
        .iter()
        .zip(&expected)
        .filter(|(a, b)| a == b)
        .count();
    let center_deg: Vec<f64> = joints.iter().map(|j| j.center_rad.to_degrees()).collect();
    let low_deg: Vec<f64> = joints.iter().map(|j| j.low_rad.to_degrees()).collect();
    let high_deg: Vec<f64> = joints.iter().map(|j| j.high_rad.to_degrees()).collect();
    let row = |name: &str, cells: Vec<String>| format!("| {name} | {} |\n", cells.join(" | "));
    let f = |v: &[f64], d: usize| v.iter().map(|x| format!("{x:.d$}")).collect::<Vec<_>>();
    let mut md = String::new();
    md.push_str(&row(
        "JOINT",
        (1..=n).map(|j| j.to_string()).collect::<Vec<_>>(),
    ));
    md.push_str(&format!("|---|{}\n", "---:|".repeat(n)));
    md.push_str(&row("CENTER ANGLE [deg]", f(&center_deg, 1)));
    md.push_str(&row("LOW HARDSTOP [deg]", f(&low_deg, 1)));
    md.push_str(&row("HIGH HARDSTOP [deg]", f(&high_deg, 1)));
    md.push_str(&row("% DEVIATION @ 15 s (Run 4)", f(&deviation, 0)));
    md.push_str(&row("A WEIGHT @ 15 s (Run 4, smallest 1)", f(&w15, 1)));
    md.push_str(&row("TRAVEL RUN 1 [deg]", f(&t1, 2)));
    md.push_str(&row("TRAVEL RUN 4 [deg]", f(&t4, 2)));
    md.push_str(&row("TRAVEL RUN 4 / RUN 1", f(&ratio, 3)));
    md.push_str(&row(
        &format!(
            "**+/- PERFORM** (0: within ±{:.0} %)",
            PERFORM_THRESHOLD * 100.0
        ),
        perform.iter().map(|s| format!("**{s}**")).collect(),
    ));
    md.push_str(&row("rule: 3 farthest +, 3 nearest -", expected.clone()));
    md.push_str(&row(
        "paper: % DEVIATION @ 15 s",
        f(&PAPER_DEVIATION_PCT, 0),
    ));
    md.push_str(&row(
        "paper: +/- PERFORM",
        PAPER_PERFORM.iter().map(|s| s.to_string()).collect(),
    ));
    md.push_str(&row(
        "paper: rule on its own deviations",
        paper_rule.clone(),
    ));
    Ok(Table1 {
        center_deg,
        low_deg,
        high_deg,
        deviation_pct_15s: deviation,
        travel_run1_deg: t1,
        travel_run4_deg: t4,
        ratio,
        perform,
        threshold_pct: PERFORM_THRESHOLD * 100.0,
        expected,
        agree_with_paper,
        matches_paper: agree_with_paper == n,
        paper_rule,
        paper_rule_agreement,
        agree_with_rule,
        weights_15s: w15,
        rms_from_run1_deg: metrics::rms_difference(&a4.q, &a1.q).to_degrees(),
        markdown: md,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_row_marks_the_three_farthest_and_the_three_nearest() {
        // the paper's own Table 1 deviations
        let row = rule_row(&PAPER_DEVIATION_PCT);
        assert_eq!(row, ["-", "+", "0", "-", "+", "+", "-"]);
    }
}
