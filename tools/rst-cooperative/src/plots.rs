//! The page's figures as data ([`Figure`]: side-by-side [`Panel`]s of [`Line`]s) and their SVG
//! rendering with plotters. A logarithmic y axis is drawn as the decimal logarithm on a linear
//! axis with whole decades labelled; values at or below the axis floor are drawn on the floor.
//! Text is measured with rst-report's TrueType font ([`rst_report::figures::init_font`]: DejaVu
//! Sans or Liberation Sans from the system, or the file named by `RST_REPORT_FONT`).

use anyhow::{anyhow, Context};
use plotters::coord::Shift;
use plotters::prelude::*;
use rst_report::figures::{finite_range, font, init_font, DrawResult};
use std::path::Path;

/// One line of a panel.
#[derive(Clone, Debug)]
pub struct Line {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Draw a dot at every point.
    pub dots: bool,
    /// The data (x, y), axis units (y before taking a logarithm).
    pub points: Vec<(f64, f64)>,
}

impl Line {
    /// A solid line.
    pub fn solid(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            dashed: false,
            dots: false,
            points,
        }
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            dashed: true,
            ..Self::solid(label, color, points)
        }
    }

    /// With a dot at every point.
    pub fn with_dots(mut self) -> Self {
        self.dots = true;
        self
    }
}

/// One chart.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X axis label, with unit.
    pub x_label: String,
    /// Y axis label, with unit.
    pub y_label: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Fewest decades a logarithmic axis spans below its largest value (values further down
    /// are drawn on the floor).
    pub decades: f64,
    /// The lines.
    pub lines: Vec<Line>,
    /// Vertical reference lines at these x values (grey, dotted).
    pub vlines: Vec<f64>,
}

/// A figure: a title, panels side by side and one legend below them for all.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem: written as `<stem>.svg`.
    pub stem: String,
    /// Title at the top.
    pub title: String,
    /// Size in SVG user units.
    pub size: (u32, u32),
    /// The panels, left to right.
    pub panels: Vec<Panel>,
    /// The legend's entries (label, colour, dash), in rows of `legend_cols`.
    pub legend: Vec<Line>,
    /// Entries per legend row.
    pub legend_cols: usize,
}

/// The y range of a panel in plotted units, and the floor of a log axis.
fn y_range(p: &Panel) -> (f64, f64, f64) {
    let ys = || p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1));
    if p.log_y {
        let hi = ys().filter(|y| y.is_finite()).fold(0.0, f64::max);
        let lo_pos = ys()
            .filter(|y| y.is_finite() && *y > 0.0)
            .fold(f64::INFINITY, f64::min);
        if hi.is_nan() || hi <= 0.0 {
            return (-1.0, 1.0, 0.1);
        }
        let top = hi.log10().ceil();
        let bottom = lo_pos
            .log10()
            .floor()
            .max(top - p.decades.max(1.0))
            .min(top - 1.0);
        (bottom, top, 10f64.powf(bottom))
    } else {
        let (lo, hi) = finite_range(ys());
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return (0.0, 1.0, 0.0);
        }
        let pad = 0.05 * (hi - lo).max(1e-12);
        (lo - pad, hi + pad, 0.0)
    }
}

/// `10^v` as a tick label for whole `v` (`1e-3`, `0.01`, `1`, `100`), nothing otherwise.
pub fn decade_label(v: f64) -> String {
    if (v - v.round()).abs() > 1e-9 {
        return String::new();
    }
    let n = v.round() as i32;
    match n {
        -2..=3 => format!("{}", 10f64.powi(n)),
        _ => format!("1e{n}"),
    }
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> DrawResult<(), DB> {
    let (x0, x1) = finite_range(p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0)));
    let (x0, x1) = if x0 < x1 { (x0, x1) } else { (0.0, 1.0) };
    let (y0, y1, floor) = y_range(p);
    let map = |y: f64| {
        if p.log_y {
            y.max(floor).log10()
        } else {
            y
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, font(19.0))
        .margin(10)
        .x_label_area_size(46)
        .y_label_area_size(74)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let log = p.log_y;
    let fmt_y = move |v: &f64| {
        if log {
            decade_label(*v)
        } else {
            format!("{v}")
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .y_label_formatter(&fmt_y)
        .label_style(font(14.0))
        .axis_desc_style(font(16.0))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(205, 205, 205));
    if log {
        mesh.y_labels((y1 - y0).round() as usize + 1);
    }
    mesh.draw()?;
    for &x in &p.vlines {
        chart.draw_series(DashedLineSeries::new(
            vec![(x, y0), (x, y1)],
            3,
            4,
            RGBColor(110, 110, 110).stroke_width(2),
        ))?;
    }
    for l in &p.lines {
        let pts: Vec<(f64, f64)> = l.points.iter().map(|&(x, y)| (x, map(y))).collect();
        let style = l.color.stroke_width(2);
        if l.dashed {
            chart.draw_series(DashedLineSeries::new(pts.clone(), 7, 5, style))?;
        } else {
            chart.draw_series(LineSeries::new(pts.clone(), style))?;
        }
        if l.dots {
            let color = l.color;
            chart.draw_series(pts.iter().map(move |&q| Circle::new(q, 4, color.filled())))?;
        }
    }
    Ok(())
}

/// Height of one legend row.
const LEGEND_ROW: u32 = 26;

/// A legend glyph (a short line, dashed or solid) at `(x, y)` and its label.
fn draw_entry<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    l: &Line,
    (x, y): (i32, i32),
) -> DrawResult<(), DB> {
    let style = l.color.stroke_width(2);
    if l.dashed {
        for (a, b) in [(0, 9), (15, 24), (30, 36)] {
            area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], style))?;
        }
    } else {
        area.draw(&PathElement::new(vec![(x, y), (x + 36, y)], style))?;
    }
    if l.dots {
        area.draw(&Circle::new((x + 18, y), 4, l.color.filled()))?;
    }
    area.draw(&Text::new(l.label.clone(), (x + 46, y - 8), font(15.0)))?;
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> DrawResult<(), DB> {
    root.fill(&WHITE)?;
    let body = root.titled(&f.title, font(22.0))?;
    let cols = f.legend_cols.max(1);
    let rows = f.legend.len().div_ceil(cols) as u32;
    let (_, h) = body.dim_in_pixel();
    let legend_h = if rows == 0 { 0 } else { rows * LEGEND_ROW + 16 };
    let (charts, legend) = body.split_vertically(h.saturating_sub(legend_h));
    let cells = charts.split_evenly((1, f.panels.len().max(1)));
    for (cell, panel) in cells.iter().zip(&f.panels) {
        draw_panel(cell, panel)?;
    }
    let (w, _) = legend.dim_in_pixel();
    let col_w = (w.saturating_sub(120) / cols as u32) as i32;
    for (k, l) in f.legend.iter().enumerate() {
        let (r, c) = ((k / cols) as i32, (k % cols) as i32);
        let at = (
            90 + c * col_w,
            8 + r * LEGEND_ROW as i32 + LEGEND_ROW as i32 / 2,
        );
        draw_entry(&legend, l, at)?;
    }
    root.present()?;
    Ok(())
}

/// The SVG text of `f`.
pub fn svg(f: &Figure) -> anyhow::Result<String> {
    init_font()?;
    let mut out = String::new();
    draw_figure(
        SVGBackend::with_string(&mut out, f.size).into_drawing_area(),
        f,
    )
    .map_err(|e| anyhow!("{e}"))
    .with_context(|| format!("drawing {}", f.stem))?;
    Ok(out)
}

/// Write `f` as `<dir>/<stem>.svg`; the path written.
pub fn save(f: &Figure, dir: &Path) -> anyhow::Result<std::path::PathBuf> {
    let path = dir.join(format!("{}.svg", f.stem));
    std::fs::write(&path, svg(f)?).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decades_are_labelled_and_the_rest_is_not() {
        assert_eq!(decade_label(-6.0), "1e-6");
        assert_eq!(decade_label(-2.0), "0.01");
        assert_eq!(decade_label(0.0), "1");
        assert_eq!(decade_label(2.0), "100");
        assert_eq!(decade_label(-1.5), "");
    }

    #[test]
    fn a_log_axis_spans_whole_decades_down_to_its_floor() {
        let p = Panel {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            log_y: true,
            decades: 4.0,
            lines: vec![Line::solid(
                "",
                BLACK,
                vec![(0.0, 0.0), (1.0, 3e-9), (2.0, 0.02)],
            )],
            vlines: Vec::new(),
        };
        let (lo, hi, floor) = y_range(&p);
        assert!((hi - (-1.0)).abs() < 1e-12 && (lo - (-5.0)).abs() < 1e-12);
        assert!((floor - 1e-5).abs() < 1e-18);
    }
}
