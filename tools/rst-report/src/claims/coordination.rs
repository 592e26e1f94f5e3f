//! Claim g: Run 5's inter-arm errors against the paper's maxima ([`InterArmError`]).

use crate::evidence::Evidence;
use crate::metrics;
use crate::specs::PAPER_RUN5_MAX;
use anyhow::anyhow;
use serde::Serialize;

/// Claim g: Run 5's inter-arm errors.
#[derive(Clone, Debug, Serialize)]
pub struct InterArmError {
    /// Largest POR position error between the arms \[mm\].
    pub max_position_mm: f64,
    /// Largest attitude error \[deg\].
    pub max_attitude_deg: f64,
    /// RMS over the run \[mm\].
    pub rms_position_mm: f64,
    /// RMS over the run \[deg\].
    pub rms_attitude_deg: f64,
    /// The paper's maximum \[mm\].
    pub paper_position_mm: f64,
    /// The paper's maximum \[deg\].
    pub paper_attitude_deg: f64,
    /// The same run with ideal plants: largest position error \[mm\] (extended report).
    pub ideal_max_position_mm: Option<f64>,
    /// The same run with ideal plants: largest attitude error \[deg\], to 2 significant digits
    /// (it is floating-point noise, about 1e-8 rad, and its lower digits follow the last bits
    /// of the arithmetic).
    pub ideal_max_attitude_deg: Option<f64>,
    /// Run 1 against Run 5's arm 1: largest joint-angle difference \[deg\] (0: the same run).
    pub run1_vs_run5_arm1_deg: f64,
    /// The paper's largest position error over ours.
    pub position_ratio: f64,
    /// The ideal-plant run's largest position error in percent of ours (the part due to the
    /// discrete-time control alone).
    pub ideal_share_pct: Option<f64>,
    /// The paper's largest attitude error over ours.
    pub attitude_ratio: f64,
}

/// Claim g: the largest and RMS inter-arm errors of Run 5, and of its ideal-plant variant where
/// it exists.
pub(crate) fn inter_arm_error(ev: &Evidence) -> anyhow::Result<InterArmError> {
    let a1 = ev.arm("run1")?;
    let coord = |name: &str| -> anyhow::Result<(f64, f64, f64, f64)> {
        let c = ev.data[name]
            .coordination
            .as_ref()
            .ok_or_else(|| anyhow!("run `{name}` has no /coordination/error"))?;
        Ok((
            c.position_m.iter().copied().fold(0.0, f64::max),
            c.attitude_rad.iter().copied().fold(0.0, f64::max),
            *c.position_rms_m.last().unwrap_or(&f64::NAN),
            *c.attitude_rms_rad.last().unwrap_or(&f64::NAN),
        ))
    };
    let (gp, ga, gpr, gar) = coord("run5")?;
    let ideal = if ev.has("g_ideal_plant") {
        Some(coord("g_ideal_plant")?)
    } else {
        None
    };
    Ok(InterArmError {
        max_position_mm: gp * 1e3,
        max_attitude_deg: ga.to_degrees(),
        rms_position_mm: gpr * 1e3,
        rms_attitude_deg: gar.to_degrees(),
        paper_position_mm: PAPER_RUN5_MAX.0 * 1e3,
        paper_attitude_deg: PAPER_RUN5_MAX.1.to_degrees(),
        ideal_max_position_mm: ideal.map(|x| x.0 * 1e3),
        ideal_max_attitude_deg: ideal.map(|x| {
            let d = x.1.to_degrees();
            let s = 10f64.powi(1 - d.abs().log10().floor() as i32);
            if d > 0.0 {
                (d * s).round() / s
            } else {
                d
            }
        }),
        position_ratio: PAPER_RUN5_MAX.0 / gp,
        ideal_share_pct: ideal.map(|x| 100.0 * x.0 / gp),
        attitude_ratio: PAPER_RUN5_MAX.1 / ga,
        run1_vs_run5_arm1_deg: metrics::max_abs_difference(&a1.q, &ev.data["run5"].arms[0].q)
            .to_degrees(),
    })
}
