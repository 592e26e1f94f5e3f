//! Per-run summary metrics.

use super::common::deg;
use crate::evidence::Evidence;
use crate::metrics;
use anyhow::anyhow;
use serde::Serialize;

/// Per-run summary metrics (first arm; Run 5 also its second arm).
#[derive(Clone, Debug, Serialize)]
pub struct RunMetrics {
    /// Cycles recorded.
    pub cycles: usize,
    /// Sim time of the last cycle \[s\].
    pub end_s: f64,
    /// First cycle with status arrived \[s\] (from `rst-sim`'s summary).
    pub arrival_s: Option<f64>,
    /// Actual POR position error to the goal at the end \[mm\].
    pub final_position_error_mm: Option<f64>,
    /// Travel of each joint \[deg\].
    pub travel_deg: Vec<f64>,
    /// Largest |joint rate| of each joint \[deg/s\].
    pub max_rate_deg_s: Vec<f64>,
    /// Length of the POR path \[m\].
    pub por_path_m: f64,
    /// Cycles in which the resolver scaled the rates down to the rate limit.
    pub rate_scaled_cycles: usize,
    /// Stop contacts (all joints).
    pub stop_hits: u64,
}

/// The metrics of arm `arm_index` of run `name`.
pub(crate) fn run_metrics(
    ev: &Evidence,
    name: &str,
    arm_index: usize,
) -> anyhow::Result<RunMetrics> {
    let f = &ev.runs[name];
    let a = ev.data[name]
        .arms
        .get(arm_index)
        .ok_or_else(|| anyhow!("run `{name}` has no arm {arm_index}"))?;
    let s = f
        .summary
        .arms
        .get(arm_index)
        .ok_or_else(|| anyhow!("run `{name}`: no summary of arm {arm_index}"))?;
    let dof = a.dof();
    let max_rate = (0..dof)
        .map(|j| {
            a.qd.iter()
                .map(|qd| qd[j].abs())
                .fold(0.0, f64::max)
                .to_degrees()
        })
        .collect();
    Ok(RunMetrics {
        cycles: a.len(),
        end_s: *a.t_s.last().unwrap_or(&0.0),
        arrival_s: s.arrival_time_s,
        final_position_error_mm: s.final_position_error_m.map(|e| e * 1e3),
        travel_deg: deg(&metrics::travel(&a.q)),
        max_rate_deg_s: max_rate,
        por_path_m: a
            .por_position
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum(),
        rate_scaled_cycles: a.rate_scale.iter().filter(|&&s| s < 1.0).count(),
        stop_hits: s.hit_stop.iter().sum(),
    })
}
