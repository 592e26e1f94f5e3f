//! The page's figures: the inter-arm error over time (open loop against closed, every plant),
//! the gain sweep, and what the feedback sees against the actual error.

use crate::plots::{Figure, Line, Panel};
use crate::results::{Results, ROUNDING_RAD};
use crate::runs::PLANTS;
use crate::series::ErrorSeries;
use anyhow::anyhow;
use plotters::style::RGBColor;
use std::collections::BTreeMap;

/// One colour per plant, in the order of [`PLANTS`].
pub const PLANT_COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
];

/// Degrees per radian, the scale of the attitude panels.
const DEG: f64 = 180.0 / std::f64::consts::PI;

fn points(t: &[f64], v: &[f64], scale: f64) -> Vec<(f64, f64)> {
    t.iter().zip(v).map(|(t, x)| (*t, x * scale)).collect()
}

/// The lines of a figure's two panels, position and attitude, built side by side.
#[derive(Default)]
struct Lines {
    pos: Vec<Line>,
    att: Vec<Line>,
}

impl Lines {
    /// A line in each panel drawn as `style` (label, colour, dash, dots; its points unused).
    fn push(&mut self, style: Line, pos: Vec<(f64, f64)>, att: Vec<(f64, f64)>) {
        self.pos.push(Line {
            points: pos,
            ..style.clone()
        });
        self.att.push(Line {
            points: att,
            ..style
        });
    }
}

/// The legend of lines pushed in pairs: the first of each pair in one row, the second in the
/// next.
fn pairs_in_rows(lines: &[Line]) -> Vec<Line> {
    let mut legend: Vec<Line> = lines.iter().step_by(2).cloned().collect();
    legend.extend(lines.iter().skip(1).step_by(2).cloned());
    legend
}

fn panel(title: &str, x: &str, y: &str, decades: f64, lines: Vec<Line>) -> Panel {
    Panel {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        log_y: true,
        decades,
        lines,
        vlines: Vec::new(),
    }
}

const GREY: RGBColor = RGBColor(110, 110, 110);

/// The attitude below which an error is rounding, as a grey dashed level from `x0` to `x1`.
fn rounding_line(x0: f64, x1: f64) -> Line {
    let deg = ROUNDING_RAD.to_degrees();
    Line::dashed(
        format!("rounding level ({ROUNDING_RAD:e} rad)"),
        GREY,
        vec![(x0, deg), (x1, deg)],
    )
}

/// The time span of the recorded runs.
fn time_span(series: &BTreeMap<String, ErrorSeries>) -> (f64, f64) {
    let t1 = series
        .values()
        .filter_map(|s| s.t_s.last().copied())
        .fold(0.0, f64::max);
    (0.0, t1)
}

/// The inter-arm error over time: position and attitude, open loop dashed, closed solid.
pub fn inter_arm_error(series: &BTreeMap<String, ErrorSeries>) -> anyhow::Result<Figure> {
    let mut lines = Lines::default();
    for (plant, color) in PLANTS.iter().zip(PLANT_COLORS) {
        for (prefix, how) in [("open", "open loop"), ("closed", "closed loop")] {
            let name = format!("{prefix}_{}", plant.key);
            let s = series
                .get(&name)
                .ok_or_else(|| anyhow!("no recording of `{name}`"))?;
            let style = Line {
                dashed: prefix == "open",
                ..Line::solid(format!("{}, {how}", plant.label), color, Vec::new())
            };
            lines.push(
                style,
                points(&s.t_s, &s.position_m, 1e3),
                points(&s.t_s, &s.attitude_rad, DEG),
            );
        }
    }
    let Lines { pos, mut att } = lines;
    // legend: the open loops in the first row, the closed loops in the second
    let mut legend = pairs_in_rows(&pos);
    let (t0, t1) = time_span(series);
    att.push(rounding_line(t0, t1));
    legend.push(rounding_line(t0, t1));
    Ok(Figure {
        stem: "fig_inter_arm_error".into(),
        title: "Run 5: inter-arm error, open loop (dashed) against closed loop (solid)".into(),
        size: (1600, 780),
        panels: vec![
            panel(
                "distance between the PORs |p2 - p1|",
                "time [s]",
                "position error [mm] (log)",
                7.0,
                pos,
            ),
            panel(
                "attitude difference, angle of R2 R1^T",
                "time [s]",
                "attitude error [deg] (log)",
                10.0,
                att,
            ),
        ],
        legend,
        legend_cols: 4,
    })
}

/// The gain sweep: the closed loop's largest errors against the gain, the open loop's as a
/// dashed level, per plant.
pub fn gain_sweep(r: &Results) -> anyhow::Result<Figure> {
    let mut lines = Lines::default();
    let (k0, k1) = (
        r.gains_per_s.first().copied().unwrap_or(0.0),
        r.gains_per_s.last().copied().unwrap_or(1.0),
    );
    for (plant, color) in PLANTS.iter().zip(PLANT_COLORS) {
        let p = r
            .plants
            .get(plant.key)
            .ok_or_else(|| anyhow!("no results of plant `{}`", plant.key))?;
        let xy = |f: &dyn Fn(&crate::results::Errors) -> f64| {
            p.sweep
                .iter()
                .map(|row| (row.gain_per_s, f(&row.errors)))
                .collect::<Vec<_>>()
        };
        lines.push(
            Line::solid(format!("{}, closed loop", plant.label), color, Vec::new()).with_dots(),
            xy(&|e| e.max_position_mm),
            xy(&|e| e.max_attitude_deg),
        );
        let level = |v: f64| vec![(k0, v), (k1, v)];
        lines.push(
            Line::dashed(format!("{}, open loop", plant.label), color, Vec::new()),
            level(p.open.errors.max_position_mm),
            level(p.open.errors.max_attitude_deg),
        );
    }
    let Lines { pos, mut att } = lines;
    let mut legend = pairs_in_rows(&pos);
    att.push(rounding_line(k0, k1));
    legend.push(rounding_line(k0, k1));
    legend.push(Line::dashed(
        format!("the scenario's gain ({} /s)", r.chosen_gain_per_s),
        GREY,
        Vec::new(),
    ));
    Ok(Figure {
        stem: "fig_gain_sweep".into(),
        title: format!(
            "Cooperative Run 5: largest relative grasp error against the coordinator's gain \
             (scenario: {} /s)",
            r.chosen_gain_per_s
        ),
        size: (1600, 780),
        panels: vec![
            Panel {
                vlines: vec![r.chosen_gain_per_s],
                ..panel(
                    "largest position error",
                    "gain K, position and attitude [1/s]",
                    "largest position error [mm] (log)",
                    6.0,
                    pos,
                )
            },
            Panel {
                vlines: vec![r.chosen_gain_per_s],
                ..panel(
                    "largest attitude error",
                    "gain K, position and attitude [1/s]",
                    "largest attitude error [deg] (log)",
                    10.0,
                    att,
                )
            },
        ],
        legend,
        legend_cols: 4,
    })
}

/// The closed loop on the plants with sensor error: the relative grasp error as the
/// coordinator senses it (dashed) against the actual one (solid).
pub fn sensed_actual(series: &BTreeMap<String, ErrorSeries>) -> anyhow::Result<Figure> {
    let mut lines = Lines::default();
    for (plant, color) in PLANTS.iter().zip(PLANT_COLORS) {
        if !matches!(plant.key, "lag" | "full" | "bias") {
            continue;
        }
        let name = format!("closed_{}", plant.key);
        let s = series
            .get(&name)
            .ok_or_else(|| anyhow!("no recording of `{name}`"))?;
        let g = s
            .grasp
            .as_ref()
            .ok_or_else(|| anyhow!("`{name}` has no grasp errors"))?;
        lines.push(
            Line::solid(format!("{}, actual", plant.label), color, Vec::new()),
            points(&s.t_s, &g.position_m, 1e3),
            points(&s.t_s, &g.attitude_rad, DEG),
        );
        if plant.key == "lag" {
            // exact sensing: sensed and actual are the same
            continue;
        }
        lines.push(
            Line::dashed(format!("{}, sensed", plant.label), color, Vec::new()),
            points(&s.t_s, &g.sensed_position_m, 1e3),
            points(&s.t_s, &g.sensed_attitude_rad, DEG),
        );
    }
    let Lines { pos, att } = lines;
    let legend = pos.clone();
    Ok(Figure {
        stem: "fig_sensed_actual".into(),
        title: "Cooperative Run 5: relative grasp error as the coordinator senses it (dashed) and \
                actual (solid)"
            .into(),
        size: (1600, 780),
        panels: vec![
            panel(
                "relative grasp position error",
                "time [s]",
                "position error [mm] (log)",
                5.0,
                pos,
            ),
            panel(
                "relative grasp attitude error",
                "time [s]",
                "attitude error [deg] (log)",
                9.0,
                att,
            ),
        ],
        legend,
        legend_cols: 5,
    })
}
