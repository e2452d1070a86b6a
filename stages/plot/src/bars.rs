//! Grouped bar charts (Fig 13 as the paper draws it): one group of bars per category (the
//! number of pursuers), one bar per series (a learner) with its interval, in one or more
//! panels that share the series' colours and one legend below them. The y axis may be a
//! symmetric logarithm, so that +900 and -200 000 are both read on one panel.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::lines::COLOURS;
use crate::{ensure_font, Error, Result};

/// One bar series: a value and its interval per group, `None` where it has no bar.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarSeries {
    /// Legend label (the same label gets the same colour in every panel).
    pub label: String,
    /// Per group: (value, low, high).
    pub values: Vec<Option<(f64, f64, f64)>>,
}

/// One panel: its title, the groups' labels along x and the series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarPanel {
    /// Title above the panel.
    pub title: String,
    /// The groups' labels, left to right.
    pub groups: Vec<String>,
    /// The bars of each group, in this order.
    pub series: Vec<BarSeries>,
}

/// Settings of a bar chart.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart<'a> {
    /// Title on top.
    pub title: &'a str,
    /// X axis label.
    pub x: &'a str,
    /// Y axis label.
    pub y: &'a str,
    /// Symmetric-log y axis with this linear threshold (`None`: linear).
    pub symlog: Option<f64>,
    /// Panels per row.
    pub columns: usize,
}

/// The symmetric log: linear within `t` of zero, logarithmic beyond.
pub fn symlog(y: f64, t: f64) -> f64 {
    y.signum() * (1.0 + y.abs() / t).log10()
}

/// The inverse of [`symlog`].
pub fn symlog_inv(v: f64, t: f64) -> f64 {
    v.signum() * t * (10f64.powf(v.abs()) - 1.0)
}

/// A short label: 1 200 -> "1.2k", -150 000 -> "-150k".
fn short(y: f64) -> String {
    let a = y.abs();
    let s = if a >= 1e6 {
        format!("{:.0}M", a / 1e6)
    } else if a >= 1e3 {
        let k = a / 1e3;
        if k.fract().abs() < 1e-9 {
            format!("{k:.0}k")
        } else {
            format!("{k:.1}k")
        }
    } else if a.fract() != 0.0 && a < 10.0 {
        format!("{a:.1}")
    } else {
        format!("{a:.0}")
    };
    if y < 0.0 {
        format!("-{s}")
    } else {
        s
    }
}

/// About five ticks at steps of 1, 2 or 5 times a power of ten.
fn nice_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|s| *s >= raw).unwrap_or(10.0 * p);
    let mut v = Vec::new();
    let mut y = (lo / step).ceil() * step;
    while y <= hi {
        v.push(y);
        y += step;
    }
    v
}

/// Draw `panels` into `path` (.png or .svg).
pub fn draw_bars(path: &Path, chart: &BarChart<'_>, panels: &[BarPanel]) -> Result<()> {
    ensure_font();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let err = |e: String| Error::Draw { path: path.to_path_buf(), message: e };
    // An empty panel (no series) leaves its place in the grid blank.
    let cols = chart.columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let size = (560 * cols as u32, 380 * rows as u32 + 110);
    match ext.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(&root, chart, panels, cols).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(&root, chart, panels, cols).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        _ => Err(Error::Format(path.to_path_buf())),
    }
}

/// Every series label, in the order of first appearance (the colour order).
fn labels(panels: &[BarPanel]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in panels.iter().flat_map(|p| &p.series) {
        if !out.contains(&s.label) {
            out.push(s.label.clone());
        }
    }
    out
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &BarChart<'_>,
    panels: &[BarPanel],
    cols: usize,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (w, h) = root.dim_in_pixel();
    let (top, rest) = root.split_vertically(40);
    top.draw(&Text::new(c.title, (10, 10), ("sans-serif", 22).into_font())).map_err(e)?;
    let (body, legend) = rest.split_vertically(h - 40 - 70);
    let names = labels(panels);
    let colour = |l: &str| COLOURS[names.iter().position(|n| n == l).unwrap_or(0) % COLOURS.len()];
    // The legend, below the panels: a swatch and the label, left to right.
    let mut x = 20i32;
    let mut y = 10i32;
    for n in &names {
        let width = 40 + 8 * n.chars().count() as i32;
        if x + width > w as i32 - 10 {
            x = 20;
            y += 24;
        }
        let col = colour(n);
        legend.draw(&Rectangle::new([(x, y), (x + 18, y + 14)], col.filled())).map_err(e)?;
        legend.draw(&Text::new(n.as_str(), (x + 24, y), ("sans-serif", 15).into_font())).map_err(e)?;
        x += width;
    }
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = body.split_evenly((rows, cols));
    for (p, area) in panels.iter().zip(areas) {
        if p.series.is_empty() {
            continue;
        }
        let t = c.symlog;
        let f = |y: f64| t.map_or(y, |t| symlog(y, t));
        let mut lo = 0f64;
        let mut hi = 0f64;
        for s in &p.series {
            for &(v, a, b) in s.values.iter().flatten() {
                for y in [v, a, b] {
                    if y.is_finite() {
                        lo = lo.min(f(y));
                        hi = hi.max(f(y));
                    }
                }
            }
        }
        if hi <= lo {
            hi = lo + 1.0;
        }
        let pad = 0.06 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        // Ticks: zero and the powers of ten beyond the threshold (symlog), else 1-2-5 steps.
        // (position on the drawn axis, value).
        let ticks: Vec<(f64, f64)> = match t {
            Some(t) => {
                let mut v = vec![(0.0, 0.0)];
                let mut m = 10f64.powf(t.log10().ceil());
                while symlog(m, t) <= hi.max(-lo) {
                    for y in [m, -m] {
                        if (lo..=hi).contains(&symlog(y, t)) {
                            v.push((symlog(y, t), y));
                        }
                    }
                    m *= 10.0;
                }
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                if v.len() < 3 {
                    // Everything within the linear part: steps of the values themselves.
                    v = nice_ticks(symlog_inv(lo, t), symlog_inv(hi, t))
                        .into_iter()
                        .map(|y| (symlog(y, t), y))
                        .collect();
                }
                v
            }
            None => nice_ticks(lo, hi).into_iter().map(|y| (y, y)).collect(),
        };
        let n = p.groups.len().max(1);
        let mut b = ChartBuilder::on(&area);
        b.caption(&p.title, ("sans-serif", 17)).margin(10).x_label_area_size(45).y_label_area_size(60);
        let mut chart = b.build_cartesian_2d(0.0..n as f64, lo..hi).map_err(e)?;
        // plotters' own labels sit at even steps of the transformed axis; ours at the ticks.
        chart.configure_mesh().disable_mesh().x_labels(0).y_labels(0).x_desc(c.x).y_desc(c.y).draw().map_err(e)?;
        let grey = RGBColor(220, 220, 220);
        let label = |text: String, at: (f64, f64), pos: Pos, dx: i32, dy: i32| {
            let (px, py) = chart.backend_coord(&at);
            let style = ("sans-serif", 13).into_font().into_text_style(root).pos(pos);
            root.draw(&Text::new(text, (px + dx, py + dy), style)).map_err(e)
        };
        for &(at, v) in &ticks {
            label(short(v), (0.0, at), Pos::new(HPos::Right, VPos::Center), -6, 0)?;
        }
        for (g, name) in p.groups.iter().enumerate() {
            label(name.clone(), (g as f64 + 0.5, lo), Pos::new(HPos::Center, VPos::Top), 0, 6)?;
        }
        chart
            .draw_series(ticks.iter().map(|&(v, _)| PathElement::new(vec![(0.0, v), (n as f64, v)], grey)))
            .map_err(e)?;
        chart.draw_series(std::iter::once(PathElement::new(vec![(0.0, 0.0), (n as f64, 0.0)], BLACK))).map_err(e)?;
        let k = p.series.len().max(1) as f64;
        let bw = 0.8 / k;
        for (j, s) in p.series.iter().enumerate() {
            let col = colour(&s.label);
            for (g, v) in s.values.iter().enumerate() {
                let Some((v, a, bb)) = *v else { continue };
                let x0 = g as f64 + 0.1 + j as f64 * bw;
                let x1 = x0 + bw * 0.9;
                let xm = (x0 + x1) / 2.0;
                chart.draw_series(std::iter::once(Rectangle::new([(x0, 0.0), (x1, f(v))], col.filled()))).map_err(e)?;
                chart
                    .draw_series([
                        PathElement::new(vec![(xm, f(a)), (xm, f(bb))], BLACK.stroke_width(1)),
                        PathElement::new(vec![(xm - bw * 0.2, f(a)), (xm + bw * 0.2, f(a))], BLACK),
                        PathElement::new(vec![(xm - bw * 0.2, f(bb)), (xm + bw * 0.2, f(bb))], BLACK),
                    ])
                    .map_err(e)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symlog_is_odd_linear_near_zero_and_inverts() {
        for y in [-200_000.0, -950.0, -3.0, 0.0, 2.5, 900.0, 1e6] {
            assert!((symlog_inv(symlog(y, 100.0), 100.0) - y).abs() < 1e-6 * y.abs().max(1.0), "{y}");
            assert_eq!(symlog(-y, 100.0), -symlog(y, 100.0));
        }
        assert!((symlog(1.0, 100.0) - 0.01 / std::f64::consts::LN_10).abs() < 1e-4);
        assert_eq!(short(-150_000.0), "-150k");
        assert_eq!(short(1_200.0), "1.2k");
        assert_eq!(short(100.0), "100");
        assert_eq!(short(2.5), "2.5");
    }

    #[test]
    fn draws_panels_to_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("mmots-bars-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = |l: &str, m: f64| BarSeries {
            label: l.into(),
            values: vec![Some((m, m - 50.0, m + 50.0)), None, Some((-200_000.0, -250_000.0, -150_000.0))],
        };
        let panels = vec![
            BarPanel {
                title: "a".into(),
                groups: vec!["1".into(), "2".into(), "3".into()],
                series: vec![s("x", 900.0)],
            },
            BarPanel {
                title: "b".into(),
                groups: vec!["1".into(), "2".into(), "3".into()],
                series: vec![s("y", 10.0)],
            },
        ];
        let chart = BarChart { title: "t", x: "pursuers", y: "reward", symlog: Some(100.0), columns: 2 };
        for f in ["b.png", "b.svg"] {
            draw_bars(&dir.join(f), &chart, &panels).unwrap();
            assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 1000);
        }
        assert!(draw_bars(&dir.join("b.txt"), &chart, &panels).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
