//! Every formulation on the same start poses (see `main.rs`): the runs, their metrics and the
//! page that sets them side by side.

use anyhow::{bail, Context};
use rst_core::{ArmCycle, CommandStatus, Diagnostics, Tick};
use rst_exec::{CycleSink, RunReport, SinkError};
use rst_scenario::Scenario;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The formulations compared: a name and the resolver as a scenario writes it.
pub const FORMULATIONS: &[(&str, &str)] = &[
    ("Whitney, unity (Run 1)", "Whitney(weights: Unity)"),
    ("Whitney, dynamic (Run 4)", "Whitney(weights: Dynamic())"),
    ("Whitney, joint limits", "Whitney(weights: JointLimit())"),
    ("damped least squares", "Dls()"),
    ("null space (Liegeois)", "Nullspace()"),
    (
        "gradient projection, stops",
        "GradientProjection(criteria: [(criterion: Stops, weight: 1.0)], gain_per_s: 2.0)",
    ),
    (
        "gradient projection, manipulability",
        "GradientProjection(criteria: [(criterion: Manipulability, weight: 1.0)], gain_per_s: 2.0)",
    ),
    (
        "gradient projection, stops + manipulability",
        "GradientProjection(criteria: [(criterion: Stops, weight: 1.0), (criterion: Manipulability, weight: 0.5)])",
    ),
    ("task priority", "TaskPriority()"),
    ("minimum travel", "MinTravel()"),
];

/// What one run measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics {
    /// The arm arrived (at the last goal).
    pub arrived: bool,
    /// When \[s\], if it arrived.
    pub arrival_s: Option<f64>,
    /// Joint travel, summed over the joints \[rad\] (actual angles).
    pub travel_rad: f64,
    /// The nearest any joint came to a stop \[rad\].
    pub nearest_stop_rad: f64,
    /// The smallest singular value of `J` over the run.
    pub sigma_min: f64,
    /// Joint drift: `|q_end - q_start|` \[rad\] (Euclidean), meaningful for a closed path.
    pub drift_rad: f64,
}

/// A sink that measures one arm's run.
struct Meter {
    dt_s: f64,
    low: Vec<f64>,
    high: Vec<f64>,
    start: Option<Vec<f64>>,
    last: Vec<f64>,
    m: Metrics,
}

impl CycleSink for Meter {
    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        let a = &arms[0];
        let q = a.actual.q.as_slice();
        if let Some(prev) = self.start.is_some().then_some(&self.last) {
            self.m.travel_rad += q.iter().zip(prev).map(|(x, y)| (x - y).abs()).sum::<f64>();
        } else {
            self.start = Some(q.to_vec());
        }
        self.last.copy_from_slice(q);
        for ((v, lo), hi) in q.iter().zip(&self.low).zip(&self.high) {
            self.m.nearest_stop_rad = self.m.nearest_stop_rad.min(v - lo).min(hi - v);
        }
        let s = a.joint_command.diagnostics.sigma_min;
        if s.is_finite() {
            self.m.sigma_min = self.m.sigma_min.min(s);
        }
        if a.command.status == CommandStatus::Arrived && self.m.arrival_s.is_none() {
            self.m.arrived = true;
            self.m.arrival_s = Some(tick.index as f64 * self.dt_s);
        }
        Ok(())
    }

    fn finish(&mut self, _report: &RunReport) -> Result<(), SinkError> {
        if let Some(start) = &self.start {
            self.m.drift_rad = start
                .iter()
                .zip(&self.last)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
        }
        Ok(())
    }

    fn diagnostics(&self) -> Diagnostics {
        Diagnostics::Exact
    }
}

/// The two paths: Run 1's move, and the same move out and back to the start.
pub const PATHS: [&str; 2] = ["Run 1", "out and back"];

/// Run 1's scenario text with the start `q_deg`, `resolver`, and for path 1 the return leg.
fn scenario_text(base: &str, q_deg: &[f64], resolver: &str, path: usize) -> String {
    let q0 = "q0_deg: [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0]";
    let q = q_deg
        .iter()
        .map(|v| format!("{v:.4}"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut t = base
        .replace(q0, &format!("q0_deg: [{q}]"))
        .replace(
            "resolver: Whitney(weights: Unity)",
            &format!("resolver: {resolver}"),
        )
        .replace("duration_s: 40.0", "duration_s: 80.0");
    if path == 1 {
        t = t.replace(
            "GoalOriented(\n                goal: (xyz_m: (0.0, 0.40, -0.45), frame: World, relative: true),",
            "Waypoints(\n                goals: [\n                    (xyz_m: (0.0, 0.40, -0.45), frame: World, relative: true),\n                    (xyz_m: (0.0, 0.0, 0.0), frame: World, relative: true),\n                ],",
        );
    }
    t
}

/// Start poses around Run 1's: each joint within +-20 deg of it and 0.1 rad inside its stops,
/// from a fixed pseudo-random sequence (the same for every formulation).
pub fn starts(n: usize) -> Vec<Vec<f64>> {
    let base = [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0];
    rst_testkit::starts::starts_around(&rst_testkit::k1607(), &base, 20.0, 0.1, n, 1)
}

/// One run's metrics.
fn run_one(
    root: &Path,
    base: &str,
    q: &[f64],
    resolver: &str,
    path: usize,
) -> anyhow::Result<Metrics> {
    let file = root.join("scenarios/run1_unity.ron");
    let s = Scenario::from_str(&file, &scenario_text(base, q, resolver, path))
        .with_context(|| format!("{resolver} from {q:?}"))?;
    let exec = rst_sim::run::prepare(&s, &rst_sim::run::RunOptions::default(), Diagnostics::Exact)?;
    let joints = s.arms[0].arm.model.joints();
    let mut meter = Meter {
        dt_s: s.dt_s,
        low: joints.iter().map(|j| j.low_rad).collect(),
        high: joints.iter().map(|j| j.high_rad).collect(),
        start: None,
        last: vec![0.0; joints.len()],
        m: Metrics {
            nearest_stop_rad: f64::INFINITY,
            sigma_min: f64::INFINITY,
            ..Metrics::default()
        },
    };
    let outcome = exec.execute(&mut meter);
    if let Some(e) = outcome.error {
        bail!("{resolver} from {q:?}: {e}");
    }
    Ok(meter.m)
}

/// The metrics of every formulation, path and start: `rows[f][p][k]`.
pub fn compare(
    root: &Path,
    formulations: &[(&str, &str)],
    n: usize,
) -> anyhow::Result<Vec<Vec<Vec<Metrics>>>> {
    let base = std::fs::read_to_string(root.join("scenarios/run1_unity.ron"))?;
    let starts = starts(n);
    let jobs: Vec<(usize, usize, usize)> = (0..formulations.len())
        .flat_map(|f| (0..2).flat_map(move |p| (0..n).map(move |k| (f, p, k))))
        .collect();
    let results: Mutex<Vec<Option<anyhow::Result<Metrics>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    let next = AtomicUsize::new(0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(f, p, k)) = jobs.get(i) else { break };
                let r = run_one(root, &base, &starts[k], formulations[f].1, p);
                results.lock().expect("no panic holding it")[i] = Some(r);
            });
        }
    });
    let mut flat = results
        .into_inner()
        .expect("no panic holding it")
        .into_iter();
    let mut rows = Vec::new();
    for _ in formulations {
        let mut per_path = Vec::new();
        for _ in 0..2 {
            let mut runs = Vec::new();
            for _ in 0..n {
                runs.push(flat.next().flatten().context("a run is missing")??);
            }
            per_path.push(runs);
        }
        rows.push(per_path);
    }
    Ok(rows)
}

/// The median and the `p` quantile of `xs`.
fn median_and(mut xs: Vec<f64>, p: f64) -> (f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    xs.sort_by(f64::total_cmp);
    let at = |p: f64| xs[((xs.len() - 1) as f64 * p).round() as usize];
    (at(0.5), at(p))
}

/// The median and the 90th percentile of `xs` (the bad tail of a cost).
fn median_p90(xs: Vec<f64>) -> (f64, f64) {
    median_and(xs, 0.9)
}

/// Write `formulations.md` and `formulations/travel_drift.svg` into `docs`.
pub fn write_page(docs: &Path, rows: &[Vec<Vec<Metrics>>], n: usize) -> anyhow::Result<()> {
    let mut md = String::new();
    writeln!(md, "# The formulations side by side")?;
    writeln!(md)?;
    writeln!(
        md,
        "Every formulation of rst on the same {n} start poses of Run 1's maneuver on the RRC \
         K-1607 (each joint within +-20 deg of Run 1's start and 0.1 rad inside its stops; the \
         move of (0, +0.40, -0.45) m, the limits, simulated arm and seed of \
         `scenarios/run1_unity.ron`), and of a closed path: the same move out and back to the \
         start (`Waypoints`). Regenerate with `cargo run --release -p rst-formulations` \
         (`tools/rst-formulations`). Medians over the starts, in brackets the bad tail: the 90th \
         percentile of a cost (arrival time, travel, drift), the 10th of a margin (nearest \
         approach to a stop, smallest singular value of `J`); travel is summed over the seven \
         joints; the drift is `|q_end - q_start|` after the \
         closed path, the repeatability users of redundant arms check first (a closed POR path \
         need not close in the joints)."
    )?;
    writeln!(md)?;
    writeln!(md, "| formulation | arrived | arrival s | travel deg | nearest stop deg | smallest sigma | out and back: travel deg | drift deg |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for ((name, _), r) in FORMULATIONS.iter().zip(rows) {
        let (run1, closed) = (&r[0], &r[1]);
        let arrived =
            run1.iter().filter(|m| m.arrived).count() + closed.iter().filter(|m| m.arrived).count();
        let f = |xs: Vec<f64>, k: f64| {
            let (m, p) = median_p90(xs);
            format!("{:.2} ({:.2})", m * k, p * k)
        };
        let margin = |xs: Vec<f64>, k: f64| {
            let (m, p) = median_and(xs, 0.1);
            format!("{:.2} ({:.2})", m * k, p * k)
        };
        let deg = 180.0 / std::f64::consts::PI;
        writeln!(
            md,
            "| {name} | {arrived} of {} | {} | {} | {} | {} | {} | {} |",
            2 * n,
            f(run1.iter().filter_map(|m| m.arrival_s).collect(), 1.0),
            f(run1.iter().map(|m| m.travel_rad).collect(), deg),
            margin(run1.iter().map(|m| m.nearest_stop_rad).collect(), deg),
            margin(run1.iter().map(|m| m.sigma_min).collect(), 1.0),
            f(closed.iter().map(|m| m.travel_rad).collect(), deg),
            f(closed.iter().map(|m| m.drift_rad).collect(), deg),
        )?;
    }
    writeln!(md)?;
    writeln!(md, "![Joint travel on Run 1 and drift after the closed path, per formulation](formulations/travel_drift.svg)")?;
    writeln!(md)?;
    md.push_str(include_str!("choose.md"));
    std::fs::create_dir_all(docs.join("formulations"))?;
    std::fs::write(docs.join("formulations.md"), md)?;
    std::fs::write(docs.join("formulations/travel_drift.svg"), svg(rows)?)?;
    Ok(())
}

/// Two panels of horizontal bars (median, with a whisker to the 90th percentile): joint travel
/// on Run 1, joint drift after the closed path.
fn svg(rows: &[Vec<Vec<Metrics>>]) -> anyhow::Result<String> {
    let deg = 180.0 / std::f64::consts::PI;
    let (w, row_h, left, panel_w) = (980.0, 26.0, 330.0, 300.0);
    let h = 60.0 + row_h * rows.len() as f64;
    let mut s = String::new();
    writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">"#
    )?;
    writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#)?;
    type Values = Box<dyn Fn(&Vec<Vec<Metrics>>) -> Vec<f64>>;
    let panels: [(&str, Values); 2] = [
        (
            "joint travel on Run 1 [deg]",
            Box::new(move |r| r[0].iter().map(|m| m.travel_rad * deg).collect()),
        ),
        (
            "drift after out and back [deg]",
            Box::new(move |r| r[1].iter().map(|m| m.drift_rad * deg).collect()),
        ),
    ];
    for (p, (title, values)) in panels.iter().enumerate() {
        let x0 = left + p as f64 * (panel_w + 20.0);
        let stats: Vec<(f64, f64)> = rows.iter().map(|r| median_p90(values(r))).collect();
        let max = stats.iter().map(|s| s.1).fold(0.0, f64::max).max(1e-9);
        writeln!(
            s,
            r#"<text x="{x0}" y="20" font-weight="bold">{title}</text>"#
        )?;
        for (i, (m, p90)) in stats.iter().enumerate() {
            let y = 35.0 + row_h * i as f64;
            let bw = panel_w * m / max;
            let ww = panel_w * p90 / max;
            writeln!(
                s,
                r##"<rect x="{x0}" y="{y}" width="{bw:.1}" height="{:.1}" fill="#4c78a8"/>"##,
                row_h - 8.0
            )?;
            writeln!(
                s,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="black"/>"#,
                x0 + bw,
                y + (row_h - 8.0) / 2.0,
                x0 + ww,
                y + (row_h - 8.0) / 2.0
            )?;
            writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}">{m:.1}</text>"#,
                x0 + ww + 4.0,
                y + 13.0
            )?;
        }
    }
    for (i, (name, _)) in FORMULATIONS.iter().enumerate() {
        let y = 35.0 + row_h * i as f64 + 13.0;
        writeln!(
            s,
            r#"<text x="{:.1}" y="{y:.1}" text-anchor="end">{name}</text>"#,
            left - 10.0
        )?;
    }
    writeln!(s, "</svg>")?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_comparison_measures_every_run() {
        let root = rst_testkit::workspace_root();
        let two = &FORMULATIONS[..2];
        let rows = compare(&root, two, 2).unwrap();
        assert_eq!(rows.len(), 2);
        for r in &rows {
            for (p, runs) in r.iter().enumerate() {
                for m in runs {
                    assert!(m.arrived, "{m:?}");
                    assert!(m.travel_rad > 0.1 && m.travel_rad.is_finite(), "{m:?}");
                    assert!(
                        m.nearest_stop_rad > 0.0 && m.nearest_stop_rad < 3.0,
                        "{m:?}"
                    );
                    assert!(m.sigma_min > 0.0 && m.sigma_min < 3.0, "{m:?}");
                    if p == 1 {
                        // out and back: the joints travel more, and end near (not at) the start
                        assert!(m.drift_rad < 0.5, "{m:?}");
                    }
                }
            }
            assert!(r[1][0].travel_rad > r[0][0].travel_rad);
        }
        // the same start, the same formulation, the same numbers
        let again = compare(&root, two, 2).unwrap();
        assert_eq!(rows, again);
    }
}
