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

const COLOURS: [RGBColor; 12] = [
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

/// Draw `series` into `path` (.png or .svg).
pub fn draw_lines(path: &Path, chart: &Chart<'_>, series: &[Series]) -> Result<()> {
    ensure_font();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let err = |e: String| Error::Draw { path: path.to_path_buf(), message: e };
    let size = (900, 560);
    match ext.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(&root, chart, series).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(&root, chart, series).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        _ => Err(Error::Format(path.to_path_buf())),
    }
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

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart<'_>,
    series: &[Series],
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let ((x0, x1), (y0, y1)) = bounds(series, c.log_y);
    let mut b = ChartBuilder::on(root);
    b.caption(c.title, ("sans-serif", 22)).margin(15).x_label_area_size(40).y_label_area_size(70);
    if c.log_y {
        let mut chart = b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(e)?;
        chart.configure_mesh().x_desc(c.x).y_desc(c.y).draw().map_err(e)?;
        for (k, s) in series.iter().enumerate() {
            let col = COLOURS[k % COLOURS.len()];
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| p.1 > 0.0).collect();
            chart
                .draw_series(LineSeries::new(pts, col.stroke_width(2)))
                .map_err(e)?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(e)?;
        return Ok(());
    }
    let mut chart = b.build_cartesian_2d(x0..x1, y0..y1).map_err(e)?;
    chart.configure_mesh().x_desc(c.x).y_desc(c.y).draw().map_err(e)?;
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
        chart
            .draw_series(LineSeries::new(s.points.clone(), col.stroke_width(2)))
            .map_err(e)?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        if s.markers {
            chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 4, col.filled()))).map_err(e)?;
        }
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(e)?;
    Ok(())
}
