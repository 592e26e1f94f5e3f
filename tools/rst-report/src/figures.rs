//! Figures as data ([`Figure`]: a grid of [`Panel`]s of [`Series`]) and one renderer for PNG
//! and SVG (plotters). Text uses a TrueType font read from the system (DejaVu Sans or
//! Liberation Sans, or the file named by `RST_REPORT_FONT`) through plotters' `ab_glyph`
//! backend, so the pictures do not depend on fontconfig's choice. The font ([`init_font`],
//! [`font`]) and the drawing helpers ([`DrawResult`], [`finite_range`]) serve
//! `rst-cooperative`'s renderer too.

use anyhow::{anyhow, Context};
type BackendCoord = (i32, i32);
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// A marker drawn along a series (the paper's Figures 7 and 8 use one per run).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// Outlined triangle (the paper's Run 1).
    Triangle,
    /// Outlined square (Run 2).
    Square,
    /// Outlined circle (Run 3).
    Circle,
    /// Filled five-pointed star (Run 4 in Figure 7).
    Star,
    /// Filled dot (Run 4 in Figure 8).
    Dot,
    /// Outlined diamond.
    Diamond,
    /// A cross.
    Cross,
}

/// One line of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Line colour.
    pub color: RGBColor,
    /// Marker, drawn every `marker_every` points starting at `marker_offset`.
    pub marker: Option<Marker>,
    /// Points between markers (at least 1).
    pub marker_every: usize,
    /// First marked point.
    pub marker_offset: usize,
    /// Dashed line.
    pub dashed: bool,
    /// Draw no line, only the markers.
    pub markers_only: bool,
    /// The data, in axis units.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A solid line without markers.
    pub fn line(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            color,
            marker: None,
            marker_every: 1,
            marker_offset: 0,
            dashed: false,
            markers_only: false,
            points,
        }
    }

    /// With a marker every `every` points from `offset`.
    pub fn with_marker(mut self, marker: Marker, every: usize, offset: usize) -> Self {
        self.marker = Some(marker);
        self.marker_every = every.max(1);
        self.marker_offset = offset;
        self
    }

    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One chart of a figure.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X axis label, with unit.
    pub x_label: String,
    /// Y axis label, with unit.
    pub y_label: String,
    /// X values are decimal logarithms: label ticks as powers of ten.
    pub x_log10: bool,
    /// Smallest y span shown (a flat history is drawn in a window at least this tall).
    pub y_min_span: f64,
    /// The lines.
    pub series: Vec<Series>,
    /// Vertical reference lines at these x values (dashed grey).
    pub vlines: Vec<f64>,
    /// Draw this panel's legend.
    pub legend: bool,
    /// Where the legend goes.
    pub legend_at: LegendAt,
}

/// Legend position inside a panel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegendAt {
    /// Upper right corner.
    #[default]
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
}

/// A figure: a title and a grid of panels, filled row by row; a grid cell left over can hold
/// a legend of its own.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem: the figure is written as `<stem>.png` and `<stem>.svg`.
    pub stem: String,
    /// Title at the top.
    pub title: String,
    /// Grid rows.
    pub rows: usize,
    /// Grid columns.
    pub cols: usize,
    /// Pixel size (PNG) or user units (SVG).
    pub size: (u32, u32),
    /// The panels.
    pub panels: Vec<Panel>,
    /// Entries of a legend drawn in the first grid cell after the panels (empty: none).
    pub legend_cell: Vec<Series>,
}

const FONT: &str = "sans-serif";
const FONT_CANDIDATES: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
];

/// Register the font once per process (the path of `RST_REPORT_FONT`, else the first of the
/// usual DejaVu Sans or Liberation Sans locations that exists).
pub fn init_font() -> anyhow::Result<()> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        let env = std::env::var("RST_REPORT_FONT").ok();
        let candidates: Vec<String> = env
            .iter()
            .cloned()
            .chain(FONT_CANDIDATES.iter().map(|s| s.to_string()))
            .collect();
        let path = candidates
            .iter()
            .find(|p| Path::new(p).is_file())
            .ok_or_else(|| {
                format!(
                    "no TrueType font found for the figures: looked for {}; install \
                     fonts-dejavu-core or set RST_REPORT_FONT to a .ttf file",
                    candidates.join(", ")
                )
            })?;
        let bytes = std::fs::read(path).map_err(|e| format!("reading the font {path}: {e}"))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FONT, FontStyle::Normal, bytes)
            .map_err(|_| format!("{path} is not a TrueType font plotters can read"))
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

/// The registered font (see [`init_font`]) at `size` pixels.
pub fn font(size: f64) -> FontDesc<'static> {
    (FONT, size).into_font()
}

fn closed(points: Vec<(i32, i32)>) -> Vec<(i32, i32)> {
    let mut p = points;
    if let Some(first) = p.first().copied() {
        p.push(first);
    }
    p
}

fn regular(n: usize, r: f64, start: f64) -> Vec<(i32, i32)> {
    (0..n)
        .map(|k| {
            let a = start + 2.0 * std::f64::consts::PI * (k as f64) / n as f64;
            ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
        })
        .collect()
}

fn star(r: i32) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let a = std::f64::consts::PI * (k as f64) / 5.0 - std::f64::consts::FRAC_PI_2;
            let rr = if k % 2 == 0 {
                r as f64
            } else {
                r as f64 * 0.45
            };
            ((rr * a.cos()).round() as i32, (rr * a.sin()).round() as i32)
        })
        .collect()
}

/// Outline (a polyline) and filled area (a polygon) of a marker of radius `r` pixels, relative
/// to its centre; either may be empty.
fn marker_shape(kind: Marker, r: i32) -> (Vec<BackendCoord>, Vec<BackendCoord>) {
    let s = r * 4 / 5;
    match kind {
        Marker::Triangle => (
            closed(vec![(0, -r), (r, r * 3 / 4), (-r, r * 3 / 4)]),
            vec![],
        ),
        Marker::Square => (closed(vec![(-s, -s), (s, -s), (s, s), (-s, s)]), vec![]),
        Marker::Circle => (closed(regular(16, r as f64, 0.0)), vec![]),
        Marker::Star => (vec![], star(r + 1)),
        Marker::Dot => (vec![], regular(16, r as f64 * 0.7, 0.0)),
        Marker::Diamond => (closed(vec![(0, -r), (r, 0), (0, r), (-r, 0)]), vec![]),
        Marker::Cross => (vec![(-s, -s), (s, s), (0, 0), (-s, s), (s, -s)], vec![]),
    }
}

type MarkerElement<C, DB> =
    ComposedElement<C, DB, PathElement<BackendCoord>, Polygon<BackendCoord>>;

/// A style that draws nothing (for the empty part of a marker or glyph).
fn invisible(color: RGBColor) -> ShapeStyle {
    color.mix(0.0).filled()
}

fn part_style(color: RGBColor, empty: bool, filled: bool) -> ShapeStyle {
    if empty {
        invisible(color)
    } else if filled {
        color.filled()
    } else {
        color.stroke_width(2)
    }
}

/// The marker `kind` centred on `at` (any coordinate type), `r` pixels in radius.
fn marker_at<C, DB: DrawingBackend>(
    kind: Marker,
    at: C,
    r: i32,
    color: RGBColor,
) -> MarkerElement<C, DB> {
    let (outline, fill) = marker_shape(kind, r);
    let (so, sf) = (
        part_style(color, outline.is_empty(), false),
        part_style(color, fill.is_empty(), true),
    );
    EmptyElement::at(at) + PathElement::new(outline, so) + Polygon::new(fill, sf)
}

type Glyph<DB> = ComposedElement<
    BackendCoord,
    DB,
    PathElement<BackendCoord>,
    ComposedElement<
        BackendCoord,
        DB,
        ComposedElement<BackendCoord, DB, PathElement<BackendCoord>, PathElement<BackendCoord>>,
        Polygon<BackendCoord>,
    >,
>;

/// The legend glyph of a series: a short line (dashed, or none for markers only) and its
/// marker, starting at `at`.
fn glyph<DB: DrawingBackend>(s: &Series, at: BackendCoord) -> Glyph<DB> {
    let (first, second) = if s.markers_only {
        (vec![], vec![])
    } else if s.dashed {
        (vec![(0, 0), (8, 0)], vec![(20, 0), (28, 0)])
    } else {
        (vec![(0, 0), (28, 0)], vec![])
    };
    let (outline, fill) = match s.marker {
        Some(m) => marker_shape(m, 6),
        None => (vec![], vec![]),
    };
    let shift = |v: Vec<(i32, i32)>| v.into_iter().map(|(x, y)| (x + 14, y)).collect::<Vec<_>>();
    let c = s.color;
    EmptyElement::at(at)
        + PathElement::new(first.clone(), part_style(c, first.is_empty(), false))
        + PathElement::new(second.clone(), part_style(c, second.is_empty(), false))
        + PathElement::new(
            shift(outline.clone()),
            part_style(c, outline.is_empty(), false),
        )
        + Polygon::new(shift(fill.clone()), part_style(c, fill.is_empty(), true))
}

/// Smallest and largest finite value; `(inf, -inf)` when there is none.
pub fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

fn padded_range(values: impl Iterator<Item = f64>, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = finite_range(values);
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = (hi - lo)
        .max(min_span)
        .max(1e-12 * lo.abs().max(hi.abs()).max(1.0));
    let mid = 0.5 * (lo + hi);
    if hi - lo < span {
        lo = mid - 0.5 * span;
        hi = mid + 0.5 * span;
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn pow10_label(v: f64) -> String {
    let p = 10f64.powf(v);
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", p.round())
    } else if p >= 10.0 {
        format!("{p:.0}")
    } else {
        format!("{p:.2}")
    }
}

/// What drawing on a plotters backend `DB` returns.
pub type DrawResult<T, DB> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    scale: f64,
) -> DrawResult<(), DB> {
    let xs = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0));
    let (x0, x1) = if p.x_log10 {
        padded_range(xs, 0.0)
    } else {
        // time axes: exactly the sampled interval
        let (lo, hi) = finite_range(xs);
        if lo < hi {
            (lo, hi)
        } else {
            padded_range([lo, hi].into_iter(), 1.0)
        }
    };
    let (y0, y1) = padded_range(
        p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)),
        p.y_min_span,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, font(20.0 * scale))
        .margin((8.0 * scale) as i32)
        .x_label_area_size((44.0 * scale) as i32)
        .y_label_area_size((78.0 * scale) as i32)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let log = p.x_log10;
    let fmt_x = move |v: &f64| {
        if log {
            pow10_label(*v)
        } else {
            format!("{v}")
        }
    };
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&fmt_x)
        .label_style(font(15.0 * scale))
        .axis_desc_style(font(17.0 * scale))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()?;
    for &x in &p.vlines {
        chart.draw_series(DashedLineSeries::new(
            vec![(x, y0), (x, y1)],
            6,
            5,
            RGBColor(120, 120, 120).stroke_width(1),
        ))?;
    }
    for s in &p.series {
        let style = s.color.stroke_width(2);
        let anno = if s.markers_only {
            chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        } else if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.clone(), 8, 6, style))?
        } else {
            chart.draw_series(LineSeries::new(s.points.clone(), style))?
        };
        if p.legend {
            let legend = s.clone();
            anno.label(s.label.clone())
                .legend(move |at| glyph(&legend, at));
        }
        if let Some(m) = s.marker {
            let color = s.color;
            chart.draw_series(
                s.points
                    .iter()
                    .skip(s.marker_offset)
                    .step_by(s.marker_every)
                    .map(move |&q| marker_at(m, q, (6.0 * scale) as i32, color)),
            )?;
        }
    }
    if p.legend {
        chart
            .configure_series_labels()
            .position(match p.legend_at {
                LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
                LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
                LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .label_font(font(15.0 * scale))
            .legend_area_size((34.0 * scale) as i32)
            .draw()?;
    }
    Ok(())
}

fn draw_legend_cell<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Series],
    scale: f64,
) -> DrawResult<(), DB> {
    let (w, h) = area.dim_in_pixel();
    let line_h = (34.0 * scale) as i32;
    let top = (h as i32 - line_h * entries.len() as i32) / 2;
    let left = (w as i32 / 5).max(10);
    for (k, s) in entries.iter().enumerate() {
        let y = top + line_h * k as i32 + line_h / 2;
        area.draw(&glyph(s, (left, y)))?;
        area.draw(&Text::new(
            s.label.clone(),
            (left + (40.0 * scale) as i32, y - (10.0 * scale) as i32),
            font(20.0 * scale),
        ))?;
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> DrawResult<(), DB> {
    let scale = f64::from(f.size.0) / 1600.0 * 1.25;
    root.fill(&WHITE)?;
    let body = root.titled(&f.title, font(24.0 * scale))?;
    let cells = body.split_evenly((f.rows, f.cols));
    for (cell, panel) in cells.iter().zip(&f.panels) {
        draw_panel(cell, panel, scale)?;
    }
    if !f.legend_cell.is_empty() {
        if let Some(cell) = cells.get(f.panels.len()) {
            draw_legend_cell(cell, &f.legend_cell, scale)?;
        }
    }
    root.present()?;
    Ok(())
}

/// Encode an RGB image as PNG: indexed (8-bit palette) when it has at most 256 colours, which
/// is lossless and several times smaller for plots, else RGB; best compression.
pub fn encode_png(rgb: &[u8], size: (u32, u32)) -> anyhow::Result<Vec<u8>> {
    let mut palette: Vec<[u8; 3]> = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut indices = Vec::with_capacity(rgb.len() / 3);
    for px in rgb.chunks_exact(3) {
        let c = [px[0], px[1], px[2]];
        let next = palette.len();
        let i = *index.entry(c).or_insert(next);
        if i == next {
            palette.push(c);
            if palette.len() > 256 {
                break;
            }
        }
        indices.push(i as u8);
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size.0, size.1);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let indexed = palette.len() <= 256;
        if indexed {
            enc.set_color(png::ColorType::Indexed);
            enc.set_palette(palette.concat());
        } else {
            enc.set_color(png::ColorType::Rgb);
        }
        let mut w = enc.write_header()?;
        w.write_image_data(if indexed { &indices } else { rgb })?;
    }
    Ok(out)
}

/// Write `f` as `<dir>/<stem>.png` and `<dir>/<stem>.svg`.
pub fn save(f: &Figure, dir: &Path) -> anyhow::Result<()> {
    init_font()?;
    let png = dir.join(format!("{}.png", f.stem));
    let svg = dir.join(format!("{}.svg", f.stem));
    let mut rgb = vec![0u8; f.size.0 as usize * f.size.1 as usize * 3];
    draw_figure(
        BitMapBackend::with_buffer(&mut rgb, f.size).into_drawing_area(),
        f,
    )
    .map_err(|e| anyhow!("{e}"))
    .with_context(|| format!("drawing {}", png.display()))?;
    std::fs::write(&png, encode_png(&rgb, f.size)?)
        .with_context(|| format!("writing {}", png.display()))?;
    draw_figure(SVGBackend::new(&svg, f.size).into_drawing_area(), f)
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("drawing {}", svg.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_range_widens_flat_data_to_the_minimum_span() {
        let (lo, hi) = padded_range([2.0, 2.0].into_iter(), 1.0);
        assert!(lo < 1.5 && hi > 2.5 && (hi + lo - 4.0).abs() < 1e-12);
        let (lo, hi) = padded_range([0.0, 10.0].into_iter(), 1.0);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
    }

    #[test]
    fn png_of_few_colours_is_indexed_and_decodes_to_the_same_pixels() {
        let (w, h) = (4u32, 3u32);
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|k| {
                if k % 2 == 0 {
                    [255, 255, 255]
                } else {
                    [10, 20, 30]
                }
            })
            .collect();
        let bytes = encode_png(&rgb, (w, h)).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        assert_eq!(reader.info().color_type, png::ColorType::Indexed);
        let palette = reader.info().palette.clone().unwrap().into_owned();
        let mut buf = vec![0; reader.output_buffer_size()];
        let frame = reader.next_frame(&mut buf).unwrap();
        let decoded: Vec<u8> = buf[..frame.buffer_size()]
            .iter()
            .flat_map(|&i| palette[3 * i as usize..3 * i as usize + 3].to_vec())
            .collect();
        assert_eq!(decoded, rgb);
    }

    #[test]
    fn powers_of_ten_are_labelled_plainly() {
        assert_eq!(pow10_label(0.0), "1");
        assert_eq!(pow10_label(2.0), "100");
        assert_eq!(pow10_label(4.0), "10000");
    }
}
