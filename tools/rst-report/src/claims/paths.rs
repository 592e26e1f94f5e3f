//! Claims a and b: the POR trajectory is the same across Runs 1 to 4 ([`SamePath`]), and only
//! the ratios of the weights A matter ([`OnlyRatiosMatter`]).

use crate::data::ArmSeries;
use crate::evidence::Evidence;
use crate::metrics;
use crate::specs::{SAME_PATH_TOLERANCE_M, SAME_RUN_TOLERANCE_RAD};
use serde::Serialize;

/// Comparison of one run's POR path with Run 1's.
#[derive(Clone, Debug, Serialize)]
pub struct PathComparison {
    /// Run name.
    pub run: String,
    /// Symmetric geometric (Hausdorff) distance of the paths \[mm\].
    pub geometric_mm: f64,
    /// Largest distance at equal times \[mm\].
    pub equal_time_mm: f64,
    /// Largest attitude difference at equal times \[deg\].
    pub attitude_deg: f64,
    /// Arrival time minus Run 1's \[s\].
    pub arrival_shift_s: f64,
}

/// Claim a: the POR trajectory is the same across Runs 1 to 4.
#[derive(Clone, Debug, Serialize)]
pub struct SamePath {
    /// Runs 2, 3, 4 against Run 1.
    pub runs: Vec<PathComparison>,
    /// Largest geometric distance over Runs 2 to 4 \[mm\].
    pub max_geometric_mm: f64,
    /// Largest equal-time distance \[mm\].
    pub max_equal_time_mm: f64,
    /// Largest equal-time attitude difference \[deg\].
    pub max_attitude_deg: f64,
    /// The tolerance for "no appreciable change" \[mm\].
    pub tolerance_mm: f64,
    /// Length of Run 1's POR path \[mm\], for scale.
    pub path_mm: f64,
    /// The claim holds (largest geometric distance below the tolerance).
    pub holds: bool,
}

/// Claim b: only ratios of A matter.
#[derive(Clone, Debug, Serialize)]
pub struct OnlyRatiosMatter {
    /// A = 1 against A = 10000: largest joint-angle difference \[deg\].
    pub unity_vs_1e4_joint_deg: f64,
    /// Largest joint-rate difference \[deg/s\].
    pub unity_vs_1e4_rate_deg_s: f64,
    /// Largest POR difference \[mm\].
    pub unity_vs_1e4_por_mm: f64,
    /// (100 on joint 6, 1 elsewhere) against (1e5, 1e3): largest joint-angle difference \[deg\].
    pub run2_vs_scaled_joint_deg: f64,
    /// Largest joint-rate difference \[deg/s\].
    pub run2_vs_scaled_rate_deg_s: f64,
    /// Largest POR difference \[mm\].
    pub run2_vs_scaled_por_mm: f64,
    /// Both pairs are the same run (below 1e-9 rad).
    pub holds: bool,
}

fn max_rotation_difference_deg(a: &ArmSeries, b: &ArmSeries) -> f64 {
    a.por_orientation
        .iter()
        .zip(&b.por_orientation)
        .map(|(x, y)| (x * y.inverse()).angle().to_degrees())
        .fold(0.0, f64::max)
}

fn compare_paths(ev: &Evidence, run: &str) -> anyhow::Result<PathComparison> {
    let (a, b) = (ev.arm("run1")?, ev.arm(run)?);
    let arrival = |n: &str| {
        ev.runs[n]
            .summary
            .arms
            .first()
            .and_then(|s| s.arrival_time_s)
            .unwrap_or(f64::NAN)
    };
    Ok(PathComparison {
        run: run.to_string(),
        geometric_mm: metrics::path_hausdorff(&a.por_position, &b.por_position) * 1e3,
        equal_time_mm: metrics::equal_time_distance(&a.por_position, &b.por_position) * 1e3,
        attitude_deg: max_rotation_difference_deg(a, b),
        arrival_shift_s: arrival(run) - arrival("run1"),
    })
}

/// Claim a: Runs 2, 3 and 4 against Run 1, whose POR path is `path_m` long \[m\].
pub(crate) fn same_path(ev: &Evidence, path_m: f64) -> anyhow::Result<SamePath> {
    let cmp: Vec<PathComparison> = ["run2", "run3", "run4"]
        .iter()
        .map(|r| compare_paths(ev, r))
        .collect::<anyhow::Result<_>>()?;
    let max_g = cmp.iter().map(|c| c.geometric_mm).fold(0.0, f64::max);
    Ok(SamePath {
        max_geometric_mm: max_g,
        max_equal_time_mm: cmp.iter().map(|c| c.equal_time_mm).fold(0.0, f64::max),
        max_attitude_deg: cmp.iter().map(|c| c.attitude_deg).fold(0.0, f64::max),
        tolerance_mm: SAME_PATH_TOLERANCE_M * 1e3,
        path_mm: path_m * 1e3,
        holds: max_g < SAME_PATH_TOLERANCE_M * 1e3,
        runs: cmp,
    })
}

/// Claim b: A = 1 against A = 1e4, and Run 2's weights against the same times 1000.
pub(crate) fn only_ratios_matter(ev: &Evidence) -> anyhow::Result<OnlyRatiosMatter> {
    let pair = |x: &str, y: &str| -> anyhow::Result<(f64, f64, f64)> {
        let (u, v) = (ev.arm(x)?, ev.arm(y)?);
        if u.len() != v.len() {
            return Ok((f64::INFINITY, f64::INFINITY, f64::INFINITY));
        }
        Ok((
            metrics::max_abs_difference(&u.q, &v.q),
            metrics::max_abs_difference(&u.qd, &v.qd),
            metrics::equal_time_distance(&u.por_position, &v.por_position),
        ))
    };
    let (bq1, bqd1, bp1) = pair("run1", "b_unity_1e4")?;
    let (bq2, bqd2, bp2) = pair("run2", "b_run2_1e5_1e3")?;
    Ok(OnlyRatiosMatter {
        unity_vs_1e4_joint_deg: bq1.to_degrees(),
        unity_vs_1e4_rate_deg_s: bqd1.to_degrees(),
        unity_vs_1e4_por_mm: bp1 * 1e3,
        run2_vs_scaled_joint_deg: bq2.to_degrees(),
        run2_vs_scaled_rate_deg_s: bqd2.to_degrees(),
        run2_vs_scaled_por_mm: bp2 * 1e3,
        holds: bq1.max(bqd1).max(bq2).max(bqd2) < SAME_RUN_TOLERANCE_RAD,
    })
}
