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

fn points(t: &[f64], v: &[f64], scale: f64) -> Vec<(f64, f64)> {
    t.iter().zip(v).map(|(t, x)| (*t, x * scale)).collect()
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
    let mut pos = Vec::new();
    let mut att = Vec::new();
    for (plant, color) in PLANTS.iter().zip(PLANT_COLORS) {
        for (prefix, how) in [("open", "open loop"), ("closed", "closed loop")] {
            let name = format!("{prefix}_{}", plant.key);
            let s = series
                .get(&name)
                .ok_or_else(|| anyhow!("no recording of `{name}`"))?;
            let label = format!("{}, {how}", plant.label);
            let (p, a) = (
                points(&s.t_s, &s.position_m, 1e3),
                points(&s.t_s, &s.attitude_rad, 180.0 / std::f64::consts::PI),
            );
            if prefix == "open" {
                pos.push(Line::dashed(label.clone(), color, p));
                att.push(Line::dashed(label, color, a));
            } else {
                pos.push(Line::solid(label.clone(), color, p));
                att.push(Line::solid(label, color, a));
            }
        }
    }
    // legend: the open loops in the first row, the closed loops in the second
    let mut legend: Vec<Line> = pos.iter().step_by(2).cloned().collect();
    legend.extend(pos.iter().skip(1).step_by(2).cloned());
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
    let mut pos = Vec::new();
    let mut att = Vec::new();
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
        pos.push(
            Line::solid(
                format!("{}, closed loop", plant.label),
                color,
                xy(&|e| e.max_position_mm),
            )
            .with_dots(),
        );
        att.push(
            Line::solid(
                format!("{}, closed loop", plant.label),
                color,
                xy(&|e| e.max_attitude_deg),
            )
            .with_dots(),
        );
        let level = |v: f64| vec![(k0, v), (k1, v)];
        pos.push(Line::dashed(
            format!("{}, open loop", plant.label),
            color,
            level(p.open.errors.max_position_mm),
        ));
        att.push(Line::dashed(
            format!("{}, open loop", plant.label),
            color,
            level(p.open.errors.max_attitude_deg),
        ));
    }
    let mut legend: Vec<Line> = pos.iter().step_by(2).cloned().collect();
    legend.extend(pos.iter().skip(1).step_by(2).cloned());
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
    let mut pos = Vec::new();
    let mut att = Vec::new();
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
        let deg = 180.0 / std::f64::consts::PI;
        pos.push(Line::solid(
            format!("{}, actual", plant.label),
            color,
            points(&s.t_s, &g.position_m, 1e3),
        ));
        att.push(Line::solid(
            format!("{}, actual", plant.label),
            color,
            points(&s.t_s, &g.attitude_rad, deg),
        ));
        if plant.key == "lag" {
            // exact sensing: sensed and actual are the same
            continue;
        }
        pos.push(Line::dashed(
            format!("{}, sensed", plant.label),
            color,
            points(&s.t_s, &g.sensed_position_m, 1e3),
        ));
        att.push(Line::dashed(
            format!("{}, sensed", plant.label),
            color,
            points(&s.t_s, &g.sensed_attitude_rad, deg),
        ));
    }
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
