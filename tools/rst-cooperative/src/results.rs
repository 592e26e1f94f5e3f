//! Every number of the page, from the recordings (the table, the figures) and the run
//! summaries (the sweep, the arrivals), and the sentences that compare them, each computed from
//! the numbers it states.

use crate::runs::{Finished, Loop, Plant, GAINS_PER_S, PLANTS};
use crate::series::{max_rms, ErrorSeries};
use crate::text;
use anyhow::{anyhow, bail};
use rst_sim::run::RunSummary;
use serde::Serialize;

/// The paper's Run 5 (docs/reproduction.md, claim g): one third of an inch \[mm\].
pub const PAPER_POSITION_MM: f64 = 25.4 / 3.0;
/// The paper's Run 5: half a degree \[deg\].
pub const PAPER_ATTITUDE_DEG: f64 = 0.5;
/// The factor: the closed loop's largest relative grasp error at least this many
/// times below the open loop's on the ideal and the lag-only plant.
pub const REQUIRED_FACTOR: f64 = 10.0;
/// An attitude error below this is rounding \[rad\] (the open loop on the ideal plant is at
/// 1e-8 rad; the acceptance test `crates/rst-sim/tests/cooperative.rs` uses the same bound).
pub const ROUNDING_RAD: f64 = 1e-7;

/// Largest and RMS of the position and attitude parts of an error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Errors {
    /// Largest position error \[mm\].
    pub max_position_mm: f64,
    /// RMS over the run \[mm\].
    pub rms_position_mm: f64,
    /// Largest attitude error \[deg\].
    pub max_attitude_deg: f64,
    /// RMS over the run \[deg\].
    pub rms_attitude_deg: f64,
}

impl Errors {
    /// From per-cycle series in SI (m, rad).
    pub fn of(position_m: &[f64], attitude_rad: &[f64]) -> Self {
        let (mp, rp) = max_rms(position_m);
        let (ma, ra) = max_rms(attitude_rad);
        Self {
            max_position_mm: mp * 1e3,
            rms_position_mm: rp * 1e3,
            max_attitude_deg: ma.to_degrees(),
            rms_attitude_deg: ra.to_degrees(),
        }
    }
}

/// Where the run ended: the object's (cooperative) or the later of the two arms' (open loop)
/// arrival.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Arrival {
    /// Command status at the end (`arrived`, `stalled`, ...; the worse arm's in the open loop).
    pub status: String,
    /// Arrival time \[s\] (the later arm's in the open loop), `null` if it did not arrive.
    pub arrival_s: Option<f64>,
    /// Actual position error from the goal at the end \[mm\] (the larger arm's).
    pub final_position_error_mm: Option<f64>,
    /// Actual angle error from the goal at the end \[deg\] (the larger arm's).
    pub final_angle_error_deg: Option<f64>,
    /// Arrived, with both final errors within the command's tolerances.
    pub within_tolerance: bool,
    /// Why the run ended badly (`rst-sim`'s message), `null` when it did not.
    pub failure: Option<String>,
}

fn largest(mut v: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    v.try_fold(f64::NEG_INFINITY, |acc, x| Some(acc.max(x?)))
        .filter(|x| x.is_finite())
}

impl Arrival {
    fn of(f: &Finished, tol: Tolerance) -> anyhow::Result<Self> {
        let s = &f.summary;
        let (status, arrival_s, pos_m, ang_rad) = match f.spec.mode {
            Loop::Closed => {
                let o = s
                    .object
                    .as_ref()
                    .ok_or_else(|| anyhow!("run `{}` has no object summary", f.spec.name))?;
                (
                    o.status.clone(),
                    o.arrival_time_s,
                    o.final_position_error_m,
                    o.final_angle_error_rad,
                )
            }
            Loop::Open => (
                s.arms
                    .iter()
                    .map(|a| a.status.clone())
                    .find(|st| st != "arrived")
                    .unwrap_or_else(|| "arrived".to_string()),
                largest(s.arms.iter().map(|a| a.arrival_time_s)),
                largest(s.arms.iter().map(|a| a.final_position_error_m)),
                largest(s.arms.iter().map(|a| a.final_angle_error_rad)),
            ),
        };
        let within_tolerance = status == "arrived"
            && pos_m.is_some_and(|p| p <= tol.position_m)
            && ang_rad.is_some_and(|a| a <= tol.angle_deg.to_radians());
        Ok(Self {
            status,
            arrival_s,
            final_position_error_mm: pos_m.map(|p| p * 1e3),
            final_angle_error_deg: ang_rad.map(f64::to_degrees),
            within_tolerance,
            failure: f.failure.clone(),
        })
    }
}

/// The command's tolerances (the object's in the cooperative scenario; the arms' in Run 5
/// are the same).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// Position \[m\].
    pub position_m: f64,
    /// Angle \[deg\].
    pub angle_deg: f64,
}

/// The open-loop Run 5 on one plant.
#[derive(Clone, Debug, Serialize)]
pub struct OpenRun {
    /// Recorded cycles.
    pub cycles: usize,
    /// The inter-arm error (`position_m`, `attitude_rad` of `/coordination/error`).
    pub errors: Errors,
    /// When the position error is largest \[s\].
    pub peak_position_s: f64,
    /// The position error at the last cycle \[mm\].
    pub last_position_mm: f64,
    /// The arms' arrival.
    pub arrival: Arrival,
}

/// The relative grasp error at the last cycle, actual and as sensed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FinalErrors {
    /// Actual position error \[mm\].
    pub position_mm: f64,
    /// Sensed position error \[mm\].
    pub sensed_position_mm: f64,
    /// Actual attitude error \[deg\].
    pub attitude_deg: f64,
    /// Sensed attitude error \[deg\].
    pub sensed_attitude_deg: f64,
}

/// The cooperative run on one plant.
#[derive(Clone, Debug, Serialize)]
pub struct ClosedRun {
    /// Recorded cycles.
    pub cycles: usize,
    /// The inter-arm (relative grasp) error from the actual poses.
    pub errors: Errors,
    /// The same from the sensed poses: what the coordinator's feedback sees.
    pub sensed: Errors,
    /// Both at the last cycle.
    pub last: FinalErrors,
    /// The object's arrival.
    pub arrival: Arrival,
}

/// Open loop over closed loop (how many times smaller the closed loop's error is).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Ratios {
    /// Largest position errors.
    pub max_position: f64,
    /// RMS position errors.
    pub rms_position: f64,
    /// Largest attitude errors.
    pub max_attitude: f64,
    /// RMS attitude errors.
    pub rms_attitude: f64,
}

fn ratio(open: f64, closed: f64) -> f64 {
    if closed > 0.0 {
        open / closed
    } else {
        f64::INFINITY
    }
}

impl Ratios {
    fn of(open: &Errors, closed: &Errors) -> Self {
        Self {
            max_position: ratio(open.max_position_mm, closed.max_position_mm),
            rms_position: ratio(open.rms_position_mm, closed.rms_position_mm),
            max_attitude: ratio(open.max_attitude_deg, closed.max_attitude_deg),
            rms_attitude: ratio(open.rms_attitude_deg, closed.rms_attitude_deg),
        }
    }
}

/// One gain of the sweep (from the run summary, unrecorded).
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// Both gains \[1/s\].
    pub gain_per_s: f64,
    /// The relative grasp error (actual).
    pub errors: Errors,
    /// The object's arrival.
    pub arrival: Arrival,
}

/// Everything about one plant.
#[derive(Clone, Debug, Serialize)]
pub struct PlantResult {
    /// Key (`ideal`, `lag`, `full`, `bias`).
    pub key: String,
    /// Label.
    pub label: String,
    /// The two arms' `plant`, as the scenarios were given them.
    pub plant_ron: [String; 2],
    /// Run 5, open loop.
    pub open: OpenRun,
    /// The cooperative run at the scenario's gain.
    pub closed: ClosedRun,
    /// Open over closed.
    pub ratio: Ratios,
    /// The sweep, in the order of the gains.
    pub sweep: Vec<SweepRow>,
    /// The gain of the sweep with the smallest largest position error \[1/s\].
    pub best_gain_per_s: f64,
    /// That error \[mm\].
    pub best_max_position_mm: f64,
    /// The sentences about this plant.
    pub text: text::PlantText,
}

/// The page's numbers.
#[derive(Clone, Debug, Serialize)]
pub struct Results {
    /// The open-loop scenario.
    pub open_scenario: String,
    /// The cooperative scenario.
    pub closed_scenario: String,
    /// Control rate \[Hz\].
    pub rate_hz: f64,
    /// Seed of both scenarios.
    pub seed: u64,
    /// The cooperative scenario's gain \[1/s\] (position and attitude alike).
    pub chosen_gain_per_s: f64,
    /// The largest gain the coordinator accepts at this rate \[1/s\].
    pub max_gain_per_s: f64,
    /// The sweep's gains \[1/s\].
    pub gains_per_s: Vec<f64>,
    /// Runs made (recorded and sweep).
    pub run_count: usize,
    /// The command's tolerances.
    pub tolerance: Tolerance,
    /// The tolerance in mm, for the page.
    pub tolerance_position_mm: f64,
    /// The factor.
    pub required_factor: f64,
    /// The paper's Run 5 \[mm\].
    pub paper_position_mm: f64,
    /// The paper's Run 5 \[deg\].
    pub paper_attitude_deg: f64,
    /// Per plant, by key.
    pub plants: std::collections::BTreeMap<String, PlantResult>,
    /// The sentences about all plants.
    pub text: text::PageText,
}

/// Facts of the scenarios the results need.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Control rate \[Hz\].
    pub rate_hz: f64,
    /// Seed (the same in both scenarios).
    pub seed: u64,
    /// The cooperative scenario's gain \[1/s\].
    pub chosen_gain_per_s: f64,
    /// The command's tolerances.
    pub tolerance: Tolerance,
    /// Run 5's numbers as docs/reproduction/results.json has them (`g.max_position_mm`,
    /// `g.max_attitude_deg`), when that file is there.
    pub reproduction: Option<(f64, f64)>,
}

fn grasp_errors(s: &RunSummary, name: &str) -> anyhow::Result<Errors> {
    let g = s
        .coordination
        .as_ref()
        .and_then(|c| c.grasps.as_ref())
        .ok_or_else(|| anyhow!("run `{name}` reports no grasps"))?;
    Ok(Errors {
        max_position_mm: g.max_position_m * 1e3,
        rms_position_mm: g.rms_position_m * 1e3,
        max_attitude_deg: g.max_attitude_rad.to_degrees(),
        rms_attitude_deg: g.rms_attitude_rad.to_degrees(),
    })
}

/// Check that the cooperative run's `position_m`/`attitude_rad` are its grasp errors (the held
/// relative grasp pose is the identity), so that the two runs compare field for field.
fn check_same_field(s: &ErrorSeries, name: &str) -> anyhow::Result<()> {
    let g = s
        .grasp
        .as_ref()
        .ok_or_else(|| anyhow!("run `{name}`: no grasp errors on /coordination/error"))?;
    for (k, ((p, gp), (a, ga))) in s
        .position_m
        .iter()
        .zip(&g.position_m)
        .zip(s.attitude_rad.iter().zip(&g.attitude_rad))
        .enumerate()
    {
        if (p - gp).abs() > 1e-12 || (a - ga).abs() > 1e-9 {
            bail!(
                "run `{name}` cycle {k}: the POR distance {p} m, {a} rad is not the relative \
                 grasp error {gp} m, {ga} rad: the held relative grasp pose is not the identity"
            );
        }
    }
    Ok(())
}

/// The results of one plant from its two recorded runs (and their series) and its sweep.
pub fn plant_result(
    plant: &Plant,
    open: (&Finished, &ErrorSeries),
    closed: (&Finished, &ErrorSeries),
    sweep: &[&Finished],
    setup: &Setup,
) -> anyhow::Result<PlantResult> {
    let (of, os) = open;
    let (cf, cs) = closed;
    check_same_field(cs, &cf.spec.name)?;
    let g = cs.grasp.as_ref().expect("checked by check_same_field");
    let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
    let peak = os
        .position_m
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(k, _)| k);
    let open_run = OpenRun {
        cycles: os.t_s.len(),
        errors: Errors::of(&os.position_m, &os.attitude_rad),
        peak_position_s: os.t_s[peak],
        last_position_mm: last(&os.position_m) * 1e3,
        arrival: Arrival::of(of, setup.tolerance)?,
    };
    let closed_run = ClosedRun {
        cycles: cs.t_s.len(),
        errors: Errors::of(&cs.position_m, &cs.attitude_rad),
        sensed: Errors::of(&g.sensed_position_m, &g.sensed_attitude_rad),
        last: FinalErrors {
            position_mm: last(&g.position_m) * 1e3,
            sensed_position_mm: last(&g.sensed_position_m) * 1e3,
            attitude_deg: last(&g.attitude_rad).to_degrees(),
            sensed_attitude_deg: last(&g.sensed_attitude_rad).to_degrees(),
        },
        arrival: Arrival::of(cf, setup.tolerance)?,
    };
    // the recorded run and the summary agree (the recorder's poses are the sink's)
    let from_summary = grasp_errors(&cf.summary, &cf.spec.name)?;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-9);
    if !close(
        from_summary.max_position_mm,
        closed_run.errors.max_position_mm,
    ) || !close(
        from_summary.rms_position_mm,
        closed_run.errors.rms_position_mm,
    ) {
        bail!(
            "run `{}`: the summary's grasp error {from_summary:?} is not the recording's {:?}",
            cf.spec.name,
            closed_run.errors
        );
    }
    let mut rows = Vec::with_capacity(sweep.len());
    for f in sweep {
        let k = f
            .spec
            .gain_per_s
            .ok_or_else(|| anyhow!("sweep run `{}` without a gain", f.spec.name))?;
        let errors = grasp_errors(&f.summary, &f.spec.name)?;
        // the sweep's run at the scenario's gain is the recorded run, unrecorded
        if k == setup.chosen_gain_per_s && errors != from_summary {
            bail!(
                "run `{}` at the scenario's gain {k} /s: {errors:?} unrecorded against {:?} \
                 recorded",
                f.spec.name,
                from_summary
            );
        }
        rows.push(SweepRow {
            gain_per_s: k,
            errors,
            arrival: Arrival::of(f, setup.tolerance)?,
        });
    }
    let best = rows
        .iter()
        .filter(|r| r.arrival.within_tolerance)
        .min_by(|a, b| {
            a.errors
                .max_position_mm
                .total_cmp(&b.errors.max_position_mm)
        })
        .ok_or_else(|| anyhow!("plant `{}`: no gain of the sweep arrives", plant.key))?;
    let (best_gain_per_s, best_max_position_mm) = (best.gain_per_s, best.errors.max_position_mm);
    let ratio = Ratios::of(&open_run.errors, &closed_run.errors);
    let mut r = PlantResult {
        key: plant.key.to_string(),
        label: plant.label.to_string(),
        plant_ron: plant.ron.map(str::to_string),
        open: open_run,
        closed: closed_run,
        ratio,
        sweep: rows,
        best_gain_per_s,
        best_max_position_mm,
        text: text::PlantText::default(),
    };
    r.text = text::plant_text(&r, setup);
    Ok(r)
}

/// All results from the finished runs (in the order of [`crate::runs::specs`]) and the series
/// of the recorded ones (by run name).
pub fn analyse(
    runs: &[Finished],
    series: &std::collections::BTreeMap<String, ErrorSeries>,
    setup: &Setup,
) -> anyhow::Result<Results> {
    let find = |name: &str| -> anyhow::Result<(&Finished, &ErrorSeries)> {
        let f = runs
            .iter()
            .find(|f| f.spec.name == name)
            .ok_or_else(|| anyhow!("no run `{name}`"))?;
        let s = series
            .get(name)
            .ok_or_else(|| anyhow!("no recording of run `{name}`"))?;
        Ok((f, s))
    };
    let mut plants = std::collections::BTreeMap::new();
    for (p, plant) in PLANTS.iter().enumerate() {
        let sweep: Vec<&Finished> = runs
            .iter()
            .filter(|f| f.spec.plant == p && f.spec.gain_per_s.is_some())
            .collect();
        if sweep.len() != GAINS_PER_S.len() {
            bail!("plant `{}`: {} sweep runs", plant.key, sweep.len());
        }
        let r = plant_result(
            plant,
            find(&format!("open_{}", plant.key))?,
            find(&format!("closed_{}", plant.key))?,
            &sweep,
            setup,
        )?;
        plants.insert(plant.key.to_string(), r);
    }
    let max_gain_per_s = rst_coordinate::MAX_GAIN_TIMES_PERIOD * setup.rate_hz;
    let mut results = Results {
        open_scenario: crate::runs::OPEN.to_string(),
        closed_scenario: crate::runs::CLOSED.to_string(),
        rate_hz: setup.rate_hz,
        seed: setup.seed,
        chosen_gain_per_s: setup.chosen_gain_per_s,
        max_gain_per_s,
        gains_per_s: GAINS_PER_S.to_vec(),
        run_count: runs.len(),
        tolerance: setup.tolerance,
        tolerance_position_mm: setup.tolerance.position_m * 1e3,
        required_factor: REQUIRED_FACTOR,
        paper_position_mm: PAPER_POSITION_MM,
        paper_attitude_deg: PAPER_ATTITUDE_DEG,
        plants,
        text: text::PageText::default(),
    };
    let bias_settle = bias_settle(
        &find("closed_bias")?.1.grasp,
        &find("closed_lag")?.1.grasp,
        &find("closed_bias")?.1.t_s,
        setup.chosen_gain_per_s,
    )?;
    results.text = text::page_text(&results, setup, bias_settle)?;
    Ok(results)
}

/// How many time constants `1/K` of the closed loop the bias plant is given to settle.
pub const SETTLE_TIME_CONSTANTS: f64 = 6.0;

/// The time by which the closed loop at gain `k_per_s` has settled ([`SETTLE_TIME_CONSTANTS`]
/// time constants `1/K`) \[s\], and from then on the largest difference between the bias
/// plant's sensed relative position error and the lag-only plant's actual one \[mm\].
fn bias_settle(
    bias: &Option<crate::series::GraspSeries>,
    lag: &Option<crate::series::GraspSeries>,
    t_s: &[f64],
    k_per_s: f64,
) -> anyhow::Result<(f64, f64)> {
    let (Some(bias), Some(lag)) = (bias, lag) else {
        bail!("the cooperative runs have no grasp errors");
    };
    if k_per_s.is_nan() || k_per_s <= 0.0 {
        bail!("a gain of {k_per_s} /s does not settle");
    }
    let settle_s = SETTLE_TIME_CONSTANTS / k_per_s;
    let k = t_s
        .iter()
        .position(|t| *t >= settle_s - 1e-9)
        .ok_or_else(|| anyhow!("the run ends before {settle_s} s"))?;
    let diff = bias.sensed_position_m[k..]
        .iter()
        .zip(lag.position_m.get(k..).unwrap_or(&[]))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    Ok((settle_s, diff * 1e3))
}
