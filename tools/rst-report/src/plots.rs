//! The report's figures, built from the recordings ([`Evidence`]) and the measured
//! [`Results`]: Figures 6 to 9 of the paper, the POR path comparison of claim a, the weight
//! sweep of claim e and the rotation variant of claim h.

use crate::claims::{pyr_history_deg, Results};
use crate::data::ArmSeries;
use crate::evidence::Evidence;
use crate::figures::{Figure, LegendAt, Marker, Panel, Series};
use crate::metrics;
use nalgebra::Vector3;
use plotters::style::RGBColor;

/// Colours of x, y, z components.
const XYZ: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];

/// Colours of Runs 1 to 4.
const RUN_COLORS: [RGBColor; 4] = [
    RGBColor(0, 0, 0),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];

/// Colours of joints 1 to 7.
const JOINT_COLORS: [RGBColor; 7] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

const JOINT_MARKERS: [Marker; 7] = [
    Marker::Triangle,
    Marker::Square,
    Marker::Circle,
    Marker::Diamond,
    Marker::Cross,
    Marker::Star,
    Marker::Dot,
];

fn xyz_series(t: &[f64], v: &[Vector3<f64>], scale: f64, names: [&str; 3]) -> Vec<Series> {
    (0..3)
        .map(|c| {
            Series::line(
                names[c],
                XYZ[c],
                t.iter().zip(v).map(|(t, x)| (*t, x[c] * scale)).collect(),
            )
        })
        .collect()
}

/// Figure 6: POR position, velocity, pitch-yaw-roll and angular velocity histories.
fn figure6(a: &ArmSeries, stem: &str, title: &str) -> Figure {
    let t = &a.t_s;
    let mut pyr = pyr_history_deg(a);
    for v in &mut pyr {
        let v0 = v.first().copied().unwrap_or(0.0);
        v.iter_mut().for_each(|x| *x -= v0);
    }
    let names = ["pitch", "yaw", "roll"];
    let pyr_series = (0..3)
        .map(|c| {
            Series::line(
                names[c],
                XYZ[c],
                t.iter().zip(&pyr[c]).map(|(t, x)| (*t, *x)).collect(),
            )
        })
        .collect();
    let panel = |title: &str, y: &str, series: Vec<Series>, min_span: f64| Panel {
        title: title.into(),
        x_label: "time [s]".into(),
        y_label: y.into(),
        y_min_span: min_span,
        series,
        legend: true,
        ..Panel::default()
    };
    Figure {
        stem: stem.into(),
        title: title.into(),
        rows: 2,
        cols: 2,
        size: (1600, 1100),
        panels: vec![
            panel(
                "POR position (world)",
                "position [m]",
                xyz_series(t, &a.por_position, 1.0, ["x", "y", "z"]),
                0.01,
            ),
            panel(
                "POR velocity (world)",
                "velocity [mm/s]",
                xyz_series(t, &a.por_velocity, 1e3, ["vx", "vy", "vz"]),
                1.0,
            ),
            panel(
                "POR orientation, pitch-yaw-roll angles from the start",
                "angle change [deg]",
                pyr_series,
                1.0,
            ),
            panel(
                "POR rotational velocity (world)",
                "rate [deg/s]",
                xyz_series(
                    t,
                    &a.por_angular_velocity,
                    180.0 / std::f64::consts::PI,
                    ["wx", "wy", "wz"],
                ),
                0.5,
            ),
        ],
        legend_cell: Vec::new(),
    }
}

const RUN_LABELS: [&str; 4] = [
    "Run 1 (unity)",
    "Run 2 (joint 6 x100)",
    "Run 3 (joints 2, 6 x100)",
    "Run 4 (dynamic)",
];

/// Figures 7 and 8: one panel per joint, Runs 1 to 4 overlaid, a marker per run.
fn joint_figure(
    arms: &[&ArmSeries],
    rates: bool,
    stem: &str,
    title: &str,
    markers: [Marker; 4],
) -> Figure {
    let dof = arms[0].dof();
    let every = 12;
    let run_series = |k: usize, j: usize| {
        let a = arms[k];
        let v = if rates { &a.qd } else { &a.q };
        Series::line(
            RUN_LABELS[k],
            RUN_COLORS[k],
            a.t_s
                .iter()
                .zip(v)
                .map(|(t, q)| (*t, q[j].to_degrees()))
                .collect(),
        )
        .with_marker(markers[k], every, 3 * k)
    };
    let panels = (0..dof)
        .map(|j| Panel {
            title: format!("joint {}", j + 1),
            x_label: "time [s]".into(),
            y_label: if rates {
                "joint rate [deg/s]".into()
            } else {
                "joint angle [deg]".into()
            },
            y_min_span: if rates { 0.2 } else { 1.0 },
            series: (0..arms.len()).map(|k| run_series(k, j)).collect(),
            ..Panel::default()
        })
        .collect();
    let legend_cell = (0..arms.len())
        .map(|k| {
            Series::line(RUN_LABELS[k], RUN_COLORS[k], Vec::new()).with_marker(markers[k], 1, 0)
        })
        .collect();
    Figure {
        stem: stem.into(),
        title: title.into(),
        rows: 4,
        cols: 2,
        size: (1400, 1750),
        panels,
        legend_cell,
    }
}

/// Figure 9: inter-arm POR errors of Run 5.
fn figure9(ev: &Evidence) -> anyhow::Result<Figure> {
    let c = ev.data["run5"]
        .coordination
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("run5 has no coordination error"))?;
    let t = &c.t_s;
    let pts = |v: &[f64], s: f64| t.iter().zip(v).map(|(t, x)| (*t, x * s)).collect();
    let deg = 180.0 / std::f64::consts::PI;
    Ok(Figure {
        stem: "fig9_run5_arm_errors".into(),
        title: "Figure 9 - POR errors between arms 1 and 2, Run 5".into(),
        rows: 1,
        cols: 2,
        size: (1600, 650),
        panels: vec![
            Panel {
                title: "POR position error |p2 - p1|".into(),
                x_label: "time [s]".into(),
                y_label: "error [mm]".into(),
                y_min_span: 0.01,
                series: vec![
                    Series::line("instantaneous", XYZ[2], pts(&c.position_m, 1e3)),
                    Series::line("RMS so far", XYZ[0], pts(&c.position_rms_m, 1e3)).dashed(),
                ],
                legend: true,
                ..Panel::default()
            },
            Panel {
                title: "POR attitude error, angle of R2 R1^T".into(),
                x_label: "time [s]".into(),
                y_label: "error [deg]".into(),
                y_min_span: 0.001,
                series: vec![
                    Series::line("instantaneous", XYZ[2], pts(&c.attitude_rad, deg)),
                    Series::line("RMS so far", XYZ[0], pts(&c.attitude_rms_rad, deg)).dashed(),
                ],
                legend: true,
                ..Panel::default()
            },
        ],
        legend_cell: Vec::new(),
    })
}

/// Claim a: distance of each run's POR from Run 1's path, geometric and at equal times.
fn figure_paths(ev: &Evidence) -> anyhow::Result<Figure> {
    let a1 = ev.arm("run1")?;
    let mut geo = Vec::new();
    let mut eq = Vec::new();
    for (k, name) in ["run2", "run3", "run4"].iter().enumerate() {
        let a = ev.arm(name)?;
        let d = metrics::path_distances(&a.por_position, &a1.por_position);
        geo.push(
            Series::line(
                RUN_LABELS[k + 1],
                RUN_COLORS[k + 1],
                a.t_s.iter().zip(&d).map(|(t, d)| (*t, d * 1e3)).collect(),
            )
            .with_marker(FIG7_MARKERS[k + 1], 12, 4 * k),
        );
        eq.push(
            Series::line(
                RUN_LABELS[k + 1],
                RUN_COLORS[k + 1],
                a.t_s
                    .iter()
                    .zip(a.por_position.iter().zip(&a1.por_position))
                    .map(|(t, (p, q))| (*t, (p - q).norm() * 1e3))
                    .collect(),
            )
            .with_marker(FIG7_MARKERS[k + 1], 12, 4 * k),
        );
    }
    let panel = |title: &str, series| Panel {
        title: title.into(),
        x_label: "time [s]".into(),
        y_label: "distance [mm]".into(),
        y_min_span: 0.001,
        series,
        legend: true,
        legend_at: LegendAt::UpperLeft,
        ..Panel::default()
    };
    Ok(Figure {
        stem: "fig_a_por_paths".into(),
        title: "Claim a - POR of Runs 2 to 4 against Run 1".into(),
        rows: 1,
        cols: 2,
        size: (1600, 650),
        panels: vec![
            panel("distance to Run 1's POR path (geometric)", geo),
            panel("distance to Run 1's POR at the same time", eq),
        ],
        legend_cell: Vec::new(),
    })
}

const FIG7_MARKERS: [Marker; 4] = [
    Marker::Triangle,
    Marker::Square,
    Marker::Circle,
    Marker::Star,
];
const FIG8_MARKERS: [Marker; 4] = [
    Marker::Triangle,
    Marker::Square,
    Marker::Circle,
    Marker::Dot,
];

/// Claim e: travel of each joint and distance from Run 1 against the joint-6 weight ratio.
fn figure_sweep(r: &Results) -> Option<Figure> {
    let e = r.e.as_ref()?;
    let x: Vec<f64> = e.ratios.iter().map(|r| r.log10()).collect();
    let dof = e.travel_deg.first()?.len();
    let travel = (0..dof)
        .map(|j| {
            Series::line(
                format!("joint {}", j + 1),
                JOINT_COLORS[j % 7],
                x.iter()
                    .zip(&e.travel_deg)
                    .map(|(x, t)| (*x, t[j]))
                    .collect(),
            )
            .with_marker(JOINT_MARKERS[j % 7], 1, 0)
        })
        .collect();
    let rms = vec![Series::line(
        "all joints",
        RGBColor(0, 0, 0),
        x.iter()
            .zip(&e.rms_from_run1_deg)
            .map(|(x, y)| (*x, *y))
            .collect(),
    )
    .with_marker(Marker::Circle, 1, 0)];
    Some(Figure {
        stem: "fig_e_weight_sweep".into(),
        title: "Claim e - Run 2's maneuver, joint 6 weight ratio from 1 to 10000".into(),
        rows: 1,
        cols: 2,
        size: (1600, 700),
        panels: vec![
            Panel {
                title: "joint travel".into(),
                x_label: "A6 / A_other (log scale)".into(),
                y_label: "travel [deg]".into(),
                x_log10: true,
                series: travel,
                vlines: vec![2.0],
                legend: true,
                ..Panel::default()
            },
            Panel {
                title: "RMS joint-angle difference from Run 1".into(),
                x_label: "A6 / A_other (log scale)".into(),
                y_label: "RMS difference [deg]".into(),
                x_log10: true,
                series: rms,
                vlines: vec![2.0],
                legend: true,
                legend_at: LegendAt::LowerRight,
                ..Panel::default()
            },
        ],
        legend_cell: Vec::new(),
    })
}

/// Every figure of the report.
pub fn all(ev: &Evidence, r: &Results) -> anyhow::Result<Vec<Figure>> {
    let arms: Vec<&ArmSeries> = ["run1", "run2", "run3", "run4"]
        .iter()
        .map(|n| ev.arm(n))
        .collect::<anyhow::Result<_>>()?;
    let mut figs = vec![
        figure6(
            arms[0],
            "fig6_run1_por",
            "Figure 6 - POR position and velocity histories, Run 1",
        ),
        joint_figure(
            &arms,
            false,
            "fig7_joint_angles",
            "Figure 7 - Joint angle histories, Runs 1 to 4",
            FIG7_MARKERS,
        ),
        joint_figure(
            &arms,
            true,
            "fig8_joint_rates",
            "Figure 8 - Joint rate histories, Runs 1 to 4",
            FIG8_MARKERS,
        ),
        figure9(ev)?,
        figure_paths(ev)?,
    ];
    if let Some(f) = figure_sweep(r) {
        figs.push(f);
    }
    if let Ok(a) = ev.arm("h_rotation") {
        figs.push(figure6(
            a,
            "fig6_rotation_por",
            "Figure 6 (claim h) - Run 1's maneuver with a rotation added",
        ));
    }
    Ok(figs)
}
