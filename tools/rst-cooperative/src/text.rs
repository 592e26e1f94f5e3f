//! The page's sentences that state a comparison, each built from the numbers it compares:
//! "N times smaller" from the ratio, "smaller" or "larger" from its sign, "meets" from the
//! threshold, "the smallest gain that ..." from the sweep. The template holds the explanations.

use crate::results::{
    Errors, PlantResult, Results, Setup, SweepRow, REQUIRED_FACTOR, ROUNDING_RAD,
};
use anyhow::anyhow;
use rst_report::template::significant;
use serde::Serialize;

/// `a` against `b` as "N times smaller than" (a < b) or "N times larger than", N to 3
/// significant digits; "the same as" within 0.5 %.
pub fn times(a: f64, b: f64) -> String {
    if !(a > 0.0 && b > 0.0) {
        return if a == b {
            "the same as".into()
        } else if a < b {
            "infinitely smaller than".into()
        } else {
            "infinitely larger than".into()
        };
    }
    let r = b / a;
    if (r - 1.0).abs() < 0.005 {
        "the same as".into()
    } else if r > 1.0 {
        format!("{} times smaller than", significant(r, 3))
    } else {
        format!("{} times larger than", significant(1.0 / r, 3))
    }
}

/// `a` against `b` as "N % above" or "N % below" (N to 2 significant digits).
pub fn percent(a: f64, b: f64) -> String {
    let p = (a / b - 1.0) * 100.0;
    if p >= 0.0 {
        format!("{} % above", significant(p, 2))
    } else {
        format!("{} % below", significant(-p, 2))
    }
}

/// "meets" or "does not meet".
fn meets(ok: bool) -> &'static str {
    if ok {
        "meets"
    } else {
        "does not meet"
    }
}

/// A list of gains: "0.5, 1 and 2 /s".
pub fn gains_list(k: &[f64]) -> String {
    let s: Vec<String> = k.iter().map(|k| format!("{k}")).collect();
    match s.len() {
        0 => "none".into(),
        1 => format!("{} /s", s[0]),
        n => format!("{} and {} /s", s[..n - 1].join(", "), s[n - 1]),
    }
}

/// Sentences about one plant.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PlantText {
    /// The closed loop's largest position error against the open loop's.
    pub max_position: String,
    /// The same for the RMS.
    pub rms_position: String,
    /// The closed loop's largest attitude error against the open loop's, or that both are
    /// at the rounding level.
    pub max_attitude: String,
    /// The open loop's attitude error is rounding (below [`ROUNDING_RAD`]).
    pub attitude_is_rounding: bool,
    /// The closed loop keeps both errors the factor below the open loop's
    /// (an attitude at the rounding level cannot be bettered, and is not asked to be).
    pub meets_factor: bool,
    /// "meets" / "does not meet".
    pub meets: String,
    /// The object (closed) and both arms (open) arrived within the command's tolerances.
    pub both_within_tolerance: bool,
    /// The sensed relative grasp error (closed loop) against the actual one, RMS.
    pub sensed_rms: String,
    /// The same at the last cycle.
    pub sensed_last: String,
}

fn rounding_deg() -> f64 {
    ROUNDING_RAD.to_degrees()
}

/// The sentences of one plant.
pub fn plant_text(r: &PlantResult, _setup: &Setup) -> PlantText {
    let (o, c) = (&r.open.errors, &r.closed.errors);
    let attitude_is_rounding = o.max_attitude_deg < rounding_deg();
    let position_ok = r.ratio.max_position >= REQUIRED_FACTOR;
    let attitude_ok = if attitude_is_rounding {
        c.max_attitude_deg < rounding_deg()
    } else {
        r.ratio.max_attitude >= REQUIRED_FACTOR
    };
    let meets_factor = position_ok && attitude_ok;
    PlantText {
        max_position: times(c.max_position_mm, o.max_position_mm),
        rms_position: times(c.rms_position_mm, o.rms_position_mm),
        max_attitude: if attitude_is_rounding && c.max_attitude_deg < rounding_deg() {
            "at the rounding level in both runs".into()
        } else {
            times(c.max_attitude_deg, o.max_attitude_deg)
        },
        attitude_is_rounding,
        meets_factor,
        meets: meets(meets_factor).into(),
        both_within_tolerance: r.open.arrival.within_tolerance && r.closed.arrival.within_tolerance,
        sensed_rms: times(r.closed.sensed.rms_position_mm, c.rms_position_mm),
        sensed_last: times(r.closed.last.sensed_position_mm, r.closed.last.position_mm),
    }
}

/// Sentences about all plants.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PageText {
    /// The attitude on the ideal and the lag-only plants, open against closed loop.
    pub exact_attitude: String,
    /// Arrival of all eight recorded runs: "at 16.72 s in every run" or the range.
    pub arrival: String,
    /// Every run of the sweep arrived within the tolerances.
    pub sweep_all_within_tolerance: bool,
    /// How many sweep runs arrived within the tolerances, of how many.
    pub sweep_within_tolerance: String,
    /// The full plant's open-loop error against the lag-only plant's.
    pub full_open_vs_lag_open: String,
    /// How much the noise moves Run 5's PORs apart: "hardly" (the full plant's open-loop
    /// error within 20 % of the lag-only plant's) or "noticeably".
    pub full_noise_effect: String,
    /// How much of what the closed loop sees is sensor error: "most" (its sensed RMS at
    /// least twice the actual RMS) or "part".
    pub full_sensed_share: String,
    /// The full plant's sensed RMS (closed loop) against the open loop's largest error.
    pub full_sensed_rms_vs_open_max: String,
    /// The sentence on the full plant's best attitude gain.
    pub full_attitude_best: String,
    /// The bias plant's open-loop error at the end against the closed loop's.
    pub bias_open_last_vs_closed_last: String,
    /// The ideal plant's open-loop error as a share of the full plant's \[%\].
    pub ideal_share_pct: f64,
    /// K times the ideal plant's largest error from 2 /s on: smallest and largest \[mm/s\].
    pub ideal_k_times_error_mm_s: (f64, f64),
    /// The same for the lag-only plant \[mm/s\].
    pub lag_k_times_error_mm_s: (f64, f64),
    /// The gains meeting the factor on both exact-sensing plants.
    pub gains_meeting_factor: String,
    /// The gains keeping the full plant's largest error below its open loop's.
    pub gains_below_open_on_full: String,
    /// Why the scenario's gain, from the two lists.
    pub chosen_gain: String,
    /// The full plant's best gain against the open loop.
    pub full_best_vs_open: String,
    /// The full plant's largest gain of the sweep against its best.
    pub full_top_vs_best: String,
    /// The full plant's largest gain of the sweep against the open loop.
    pub full_top_vs_open: String,
    /// The full plant's best gain by RMS position error.
    pub full_best_rms_gain_per_s: f64,
    /// Its RMS \[mm\].
    pub full_best_rms_mm: f64,
    /// The full plant at K = 0 against the open loop, position.
    pub full_k0_vs_open: String,
    /// Fraction of white sensor noise a correction of `K dt` per cycle passes into the
    /// actual error (first-order model), at the scenario's gain.
    pub noise_fraction_chosen: f64,
    /// The same at the sweep's largest gain.
    pub noise_fraction_top: f64,
    /// The sweep's largest gain \[1/s\].
    pub top_gain_per_s: f64,
    /// The bias plant's best gain by largest position error \[1/s\].
    pub bias_best_gain_per_s: f64,
    /// Smallest and largest of the bias plant's largest position error over the gains
    /// above 0 \[mm\].
    pub bias_positive_gains_mm: (f64, f64),
    /// The bias plant's closed loop's settling time, [`crate::results::SETTLE_TIME_CONSTANTS`]
    /// time constants `1/K` \[s\].
    pub bias_settle_s: f64,
    /// That number of time constants.
    pub settle_time_constants: f64,
    /// From then on, the largest difference between the bias plant's sensed position error
    /// and the lag-only plant's actual one \[mm\].
    pub bias_sensed_minus_lag_mm: f64,
    /// That against the lag-only plant's largest error.
    pub bias_sensed_vs_lag: String,
    /// The open loop on the full plant against the paper's Run 5, position.
    pub paper_open_position: String,
    /// The closed loop on the full plant against the paper's, position.
    pub paper_closed_position: String,
    /// The open loop on the full plant against the paper's, attitude.
    pub paper_open_attitude: String,
    /// The full plant's open loop against docs/reproduction.md's Run 5.
    pub reproduction: String,
}

fn plant<'a>(r: &'a Results, key: &str) -> anyhow::Result<&'a PlantResult> {
    r.plants
        .get(key)
        .ok_or_else(|| anyhow!("no results of plant `{key}`"))
}

fn best_by(rows: &[SweepRow], f: impl Fn(&Errors) -> f64) -> Option<&SweepRow> {
    rows.iter()
        .filter(|r| r.arrival.within_tolerance)
        .min_by(|a, b| f(&a.errors).total_cmp(&f(&b.errors)))
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

/// The first-order model of a correction `u = K e_sensed` at period `dt`:
/// `e(k+1) = e(k) - K dt (e(k) + n(k))` passes a white sensor noise `n` into the actual error
/// `e` with a standard deviation of `sqrt(K dt / (2 - K dt))` times the noise's.
pub fn noise_fraction(k_per_s: f64, dt_s: f64) -> f64 {
    let a = k_per_s * dt_s;
    (a / (2.0 - a)).sqrt()
}

/// The sentences about all plants; `bias_settle` is (settle time \[s\], largest difference
/// \[mm\]) from the recordings.
pub fn page_text(r: &Results, setup: &Setup, bias_settle: (f64, f64)) -> anyhow::Result<PageText> {
    let (ideal, lag, full, bias) = (
        plant(r, "ideal")?,
        plant(r, "lag")?,
        plant(r, "full")?,
        plant(r, "bias")?,
    );
    let all: Vec<&PlantResult> = r.plants.values().collect();
    let arrivals: Vec<Option<f64>> = all
        .iter()
        .flat_map(|p| [p.open.arrival.arrival_s, p.closed.arrival.arrival_s])
        .collect();
    let arrival = match arrivals.iter().copied().collect::<Option<Vec<f64>>>() {
        Some(t) => {
            let (lo, hi) = range(t.into_iter());
            if lo == hi {
                format!(
                    "All {} recorded runs arrive at the same time, {} s",
                    arrivals.len(),
                    significant(lo, 4)
                )
            } else {
                format!(
                    "The recorded runs arrive from {} s to {} s",
                    significant(lo, 4),
                    significant(hi, 4)
                )
            }
        }
        None => "Not every recorded run arrives".into(),
    };
    let sweep_total: usize = all.iter().map(|p| p.sweep.len()).sum();
    let sweep_ok: usize = all
        .iter()
        .map(|p| {
            p.sweep
                .iter()
                .filter(|s| s.arrival.within_tolerance)
                .count()
        })
        .sum();
    // the drift the proportional correction leaves: K e stays nearly constant
    let k_times = |p: &PlantResult| {
        range(
            p.sweep
                .iter()
                .filter(|s| s.gain_per_s >= 2.0)
                .map(|s| s.gain_per_s * s.errors.max_position_mm),
        )
    };
    let factor_at = |p: &PlantResult, s: &SweepRow| {
        p.open.errors.max_position_mm / s.errors.max_position_mm >= REQUIRED_FACTOR
    };
    let meeting: Vec<f64> = ideal
        .sweep
        .iter()
        .zip(&lag.sweep)
        .filter(|(a, b)| factor_at(ideal, a) && factor_at(lag, b))
        .map(|(a, _)| a.gain_per_s)
        .collect();
    let below_open: Vec<f64> = full
        .sweep
        .iter()
        .filter(|s| s.errors.max_position_mm < full.open.errors.max_position_mm)
        .map(|s| s.gain_per_s)
        .collect();
    let k = r.chosen_gain_per_s;
    let first = |v: &[f64]| v.first().copied();
    let last = |v: &[f64]| v.last().copied();
    let meeting_part = if first(&meeting) == Some(k) {
        "the smallest gain of the sweep that keeps the factor of 10 on the ideal and the \
         lag-only plant"
    } else if meeting.contains(&k) {
        "a gain of the sweep that keeps the factor of 10 on the ideal and the lag-only plant \
         (not the smallest)"
    } else {
        "not a gain that keeps the factor of 10 on the ideal and the lag-only plant"
    };
    let below_part = if last(&below_open) == Some(k) {
        "the largest that keeps the full plant's largest error below the open loop's"
    } else if below_open.contains(&k) {
        "one that keeps the full plant's largest error below the open loop's (not the largest)"
    } else {
        "not one that keeps the full plant's largest error below the open loop's"
    };
    let both: Vec<f64> = meeting
        .iter()
        .copied()
        .filter(|g| below_open.contains(g))
        .collect();
    let serves = match (both.contains(&k), both.len()) {
        (true, 1) => format!("{k} /s is the only gain of the sweep that serves both"),
        (true, _) => format!(
            "{k} /s is one of the gains of the sweep that serve both ({})",
            gains_list(&both)
        ),
        (false, 0) => "no gain of the sweep serves both".to_string(),
        (false, _) => format!(
            "the gains of the sweep that serve both are {}",
            gains_list(&both)
        ),
    };
    let ideal_top = ideal
        .sweep
        .iter()
        .map(|s| s.gain_per_s)
        .fold(f64::NEG_INFINITY, f64::max);
    let ideal_best = if ideal.best_gain_per_s == ideal_top {
        format!("the largest of the sweep, {} /s", ideal.best_gain_per_s)
    } else {
        format!("{} /s", ideal.best_gain_per_s)
    };
    let chosen_gain = format!(
        "{k} /s is {meeting_part}, and {below_part}. The ideal plant's error is smallest at \
         {ideal_best}, the full plant's at {} /s; {serves}",
        full.best_gain_per_s
    );
    let best = best_by(&full.sweep, |e| e.max_position_mm)
        .ok_or_else(|| anyhow!("no gain arrives on the full plant"))?;
    let top = full
        .sweep
        .iter()
        .max_by(|a, b| a.gain_per_s.total_cmp(&b.gain_per_s))
        .ok_or_else(|| anyhow!("an empty sweep"))?;
    let best_rms = best_by(&full.sweep, |e| e.rms_position_mm)
        .ok_or_else(|| anyhow!("no gain arrives on the full plant"))?;
    let best_att = best_by(&full.sweep, |e| e.max_attitude_deg)
        .ok_or_else(|| anyhow!("no gain arrives on the full plant"))?;
    let k0 = full
        .sweep
        .iter()
        .find(|s| s.gain_per_s == 0.0)
        .ok_or_else(|| anyhow!("the sweep has no K = 0"))?;
    let dt_s = 1.0 / r.rate_hz;
    let bias_positive = range(
        bias.sweep
            .iter()
            .filter(|s| s.gain_per_s > 0.0)
            .map(|s| s.errors.max_position_mm),
    );
    let fo = &full.open.errors;
    let reproduction = match setup.reproduction {
        Some((p, a)) => {
            let same = |x: f64, y: f64| (x - y).abs() <= 1e-6 * y.abs().max(1e-12);
            if same(fo.max_position_mm, p) && same(fo.max_attitude_deg, a) {
                format!(
                    "the same numbers as docs/reproduction.md's Run 5 ({} mm, {} deg)",
                    significant(p, 3),
                    significant(a, 3)
                )
            } else {
                format!(
                    "not docs/reproduction.md's Run 5 numbers ({} mm, {} deg): one of the two \
                     pages is out of date",
                    significant(p, 3),
                    significant(a, 3)
                )
            }
        }
        None => "(docs/reproduction/results.json is missing: run `rst-report` to compare)".into(),
    };
    let full_attitude_best = if best_att.gain_per_s == 0.0 {
        format!(
            "The attitude is best without a correction, at 0 /s ({} deg, {} the open loop's): \
             then both arms get the same object twist, so the sensor noise enters their relative \
             attitude only through the two resolutions, not through two commands computed from \
             two noisy attitudes as in Run 5",
            significant(best_att.errors.max_attitude_deg, 3),
            times(best_att.errors.max_attitude_deg, fo.max_attitude_deg)
        )
    } else {
        format!(
            "The attitude is best at {} /s ({} deg, {} the open loop's)",
            best_att.gain_per_s,
            significant(best_att.errors.max_attitude_deg, 3),
            times(best_att.errors.max_attitude_deg, fo.max_attitude_deg)
        )
    };
    let exact_attitude = if [ideal, lag]
        .iter()
        .all(|p| p.text.attitude_is_rounding && p.closed.errors.max_attitude_deg < rounding_deg())
    {
        format!(
            "the attitude error stays at the rounding level (below {ROUNDING_RAD:e} rad, the \
             bound the acceptance test uses) in both runs on both plants"
        )
    } else {
        format!(
            "the attitude error is {} the open loop's on the ideal plant and {} it on the \
             lag-only one",
            ideal.text.max_attitude, lag.text.max_attitude
        )
    };
    let full_open_lag = fo.max_position_mm / lag.open.errors.max_position_mm;
    Ok(PageText {
        exact_attitude,
        full_noise_effect: if (full_open_lag - 1.0).abs() < 0.2 {
            "hardly".into()
        } else {
            "noticeably".into()
        },
        full_sensed_share: if full.closed.sensed.rms_position_mm
            >= 2.0 * full.closed.errors.rms_position_mm
        {
            "most".into()
        } else {
            "part".into()
        },
        full_sensed_rms_vs_open_max: times(full.closed.sensed.rms_position_mm, fo.max_position_mm),
        full_attitude_best,
        bias_open_last_vs_closed_last: times(
            bias.open.last_position_mm,
            bias.closed.last.position_mm,
        ),
        arrival,
        sweep_all_within_tolerance: sweep_ok == sweep_total,
        sweep_within_tolerance: format!("{sweep_ok} of {sweep_total}"),
        full_open_vs_lag_open: percent(fo.max_position_mm, lag.open.errors.max_position_mm),
        ideal_share_pct: ideal.open.errors.max_position_mm / fo.max_position_mm * 100.0,
        ideal_k_times_error_mm_s: k_times(ideal),
        lag_k_times_error_mm_s: k_times(lag),
        gains_meeting_factor: gains_list(&meeting),
        gains_below_open_on_full: gains_list(&below_open),
        chosen_gain,
        full_best_vs_open: times(best.errors.max_position_mm, fo.max_position_mm),
        full_top_vs_best: times(top.errors.max_position_mm, best.errors.max_position_mm),
        full_top_vs_open: times(top.errors.max_position_mm, fo.max_position_mm),
        full_best_rms_gain_per_s: best_rms.gain_per_s,
        full_best_rms_mm: best_rms.errors.rms_position_mm,
        full_k0_vs_open: times(k0.errors.max_position_mm, fo.max_position_mm),
        noise_fraction_chosen: noise_fraction(k, dt_s),
        noise_fraction_top: noise_fraction(top.gain_per_s, dt_s),
        top_gain_per_s: top.gain_per_s,
        bias_best_gain_per_s: bias.best_gain_per_s,
        bias_positive_gains_mm: bias_positive,
        bias_settle_s: bias_settle.0,
        settle_time_constants: crate::results::SETTLE_TIME_CONSTANTS,
        bias_sensed_minus_lag_mm: bias_settle.1,
        bias_sensed_vs_lag: times(bias_settle.1, lag.closed.errors.max_position_mm),
        paper_open_position: times(fo.max_position_mm, r.paper_position_mm),
        paper_closed_position: times(full.closed.errors.max_position_mm, r.paper_position_mm),
        paper_open_attitude: times(fo.max_attitude_deg, r.paper_attitude_deg),
        reproduction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comparisons_follow_the_numbers() {
        assert_eq!(times(1.0, 13.52), "13.5 times smaller than");
        assert_eq!(times(0.416, 0.408), "1.02 times larger than");
        assert_eq!(times(1.0, 1.001), "the same as");
        assert_eq!(percent(0.1915, 0.1821), "5.2 % above");
        assert_eq!(percent(0.9, 1.0), "10 % below");
        assert_eq!(gains_list(&[3.0]), "3 /s");
        assert_eq!(gains_list(&[3.0, 4.0, 12.0]), "3, 4 and 12 /s");
    }

    #[test]
    fn the_noise_model_passes_nothing_at_zero_gain_and_all_at_deadbeat() {
        assert!(noise_fraction(0.0, 0.08).abs() < 1e-15);
        assert!((noise_fraction(12.5, 0.08) - 1.0).abs() < 1e-12);
        assert!((noise_fraction(3.0, 0.08) - (0.24f64 / 1.76).sqrt()).abs() < 1e-12);
    }
}
