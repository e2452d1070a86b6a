//! Line charts for the report: learning curves with a band (Figs 3-6), loss curves (Fig 8) and
//! reward against a swept value or the number of pursuers with error bars (Figs 4-6, 13).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{ensure_font, Error, Result};

/// One line of a chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, y) in order of x.
    pub points: Vec<(f64, f64)>,
    /// Optional band (x, low, high), drawn shaded behind the line.
    pub band: Vec<(f64, f64, f64)>,
    /// Draw markers at the points (for few points, e.g. a sweep).
    pub markers: bool,
}

/// Settings of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart<'a> {
    /// Title on top.
    pub title: &'a str,
    /// X axis label.
    pub x: &'a str,
    /// Y axis label.
    pub y: &'a str,
    /// Logarithmic y axis (for losses).
    pub log_y: bool,
}

pub(crate) const COLOURS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
    RGBColor(0, 0, 128),
    RGBColor(128, 0, 0),
];

/// Draw `series` into `path` (.png or .svg), one panel.
pub fn draw_lines(path: &Path, chart: &Chart<'_>, series: &[Series]) -> Result<()> {
    draw_panels(path, chart, &[(String::new(), series.to_vec())])
}

/// At most this many series share a panel, so that each can be told apart.
pub const MAX_SERIES: usize = 6;

/// Split `series` into panels of at most [`MAX_SERIES`] each (titled "1 of 3", ...).
pub fn chunked(series: &[Series]) -> Vec<(String, Vec<Series>)> {
    let n = series.len().div_ceil(MAX_SERIES).max(1);
    if n == 1 {
        return vec![(String::new(), series.to_vec())];
    }
    series.chunks(MAX_SERIES).enumerate().map(|(k, c)| (format!("{} of {n}", k + 1), c.to_vec())).collect()
}

/// Draw panels of series into `path` (.png or .svg): one title on top, the panels one below the
/// other, each with its own title and its legend to the right of its plot, off the data.
pub fn draw_panels(path: &Path, chart: &Chart<'_>, panels: &[(String, Vec<Series>)]) -> Result<()> {
    ensure_font();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let err = |e: String| Error::Draw { path: path.to_path_buf(), message: e };
    let longest = panels.iter().flat_map(|p| &p.1).map(|s| s.label.chars().count()).max().unwrap_or(0);
    let legend = (40 + 8 * longest.min(48)) as u32;
    let size = (760 + legend, 40 + 440 * panels.len().max(1) as u32);
    match ext.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw_all(&root, chart, panels, legend).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw_all(&root, chart, panels, legend).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        _ => Err(Error::Format(path.to_path_buf())),
    }
}

fn draw_all<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart<'_>,
    panels: &[(String, Vec<Series>)],
    legend: u32,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (top, body) = root.split_vertically(40);
    top.draw(&Text::new(c.title, (10, 10), ("sans-serif", 22).into_font())).map_err(e)?;
    let (w, _) = body.dim_in_pixel();
    for ((title, series), area) in panels.iter().zip(body.split_evenly((panels.len().max(1), 1))) {
        let (plot, key) = area.split_horizontally(w - legend);
        draw(&plot, c, title, series)?;
        // The legend: a line of each colour and its label, top to bottom.
        for (k, s) in series.iter().enumerate() {
            let col = COLOURS[k % COLOURS.len()];
            let y = 30 + 22 * k as i32;
            key.draw(&PathElement::new(vec![(0, y + 7), (22, y + 7)], col.stroke_width(3))).map_err(e)?;
            let label: String = s.label.chars().take(48).collect();
            key.draw(&Text::new(label, (28, y), ("sans-serif", 14).into_font())).map_err(e)?;
        }
    }
    Ok(())
}

fn bounds(series: &[Series], log_y: bool) -> ((f64, f64), (f64, f64)) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    let mut see_y = |y: f64| {
        if y.is_finite() && (!log_y || y > 0.0) {
            ys = (ys.0.min(y), ys.1.max(y));
        }
    };
    for s in series {
        for &(x, y) in &s.points {
            xs = (xs.0.min(x), xs.1.max(x));
            see_y(y);
        }
        for &(x, lo, hi) in &s.band {
            xs = (xs.0.min(x), xs.1.max(x));
            see_y(lo);
            see_y(hi);
        }
    }
    if !xs.0.is_finite() {
        xs = (0.0, 1.0);
    }
    if !ys.0.is_finite() {
        ys = if log_y { (0.1, 1.0) } else { (0.0, 1.0) };
    }
    if xs.1 <= xs.0 {
        xs = (xs.0 - 0.5, xs.0 + 0.5);
    }
    if ys.1 <= ys.0 {
        ys = if log_y { (ys.0 / 2.0, ys.0 * 2.0) } else { (ys.0 - 1.0, ys.0 + 1.0) };
    }
    let pad = if log_y { 0.0 } else { 0.05 * (ys.1 - ys.0) };
    (xs, (ys.0 - pad, ys.1 + pad))
}

/// A tick label: whole numbers without a fraction, others with at most three decimals.
pub(crate) fn tick(v: f64) -> String {
    if v.fract() == 0.0 || v.abs() >= 1000.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart<'_>,
    title: &str,
    series: &[Series],
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let ((x0, x1), (y0, y1)) = bounds(series, c.log_y);
    let mut b = ChartBuilder::on(root);
    b.caption(title, ("sans-serif", 16)).margin(15).x_label_area_size(40).y_label_area_size(70);
    if c.log_y {
        let mut chart = b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(c.x)
            .y_desc(c.y)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(e)?;
        for (k, s) in series.iter().enumerate() {
            let col = COLOURS[k % COLOURS.len()];
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.1 > 0.0).collect();
            chart.draw_series(LineSeries::new(pts, col.stroke_width(2))).map_err(e)?;
        }
        return Ok(());
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(c.x)
        .y_desc(c.y)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()
        .map_err(e)?;
    for (k, s) in series.iter().enumerate() {
        let col = COLOURS[k % COLOURS.len()];
        if !s.band.is_empty() {
            let mut poly: Vec<(f64, f64)> = s.band.iter().map(|&(x, _, hi)| (x, hi)).collect();
            poly.extend(s.band.iter().rev().map(|&(x, lo, _)| (x, lo)));
            if s.markers {
                for &(x, lo, hi) in &s.band {
                    chart
                        .draw_series(std::iter::once(PathElement::new(vec![(x, lo), (x, hi)], col.stroke_width(1))))
                        .map_err(e)?;
                }
            } else {
                chart.draw_series(std::iter::once(Polygon::new(poly, col.mix(0.2).filled()))).map_err(e)?;
            }
        }
        chart.draw_series(LineSeries::new(s.points.clone(), col.stroke_width(2))).map_err(e)?;
        if s.markers {
            chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 4, col.filled()))).map_err(e)?;
        }
    }
    Ok(())
}
