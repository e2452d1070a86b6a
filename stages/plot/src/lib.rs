//! Pictures of the game as in the paper's Figs 7 and 9-12: the area, the obstacles, the
//! vortex cores (where the current is at least the safe current) and each vehicle's track.
//! Text uses DejaVu Sans, bundled with the project, so no system font is needed; the output
//! is PNG or SVG by the file's extension.

pub mod bars;
pub mod lines;

use std::path::{Path, PathBuf};
use std::sync::Once;

use mmots_sim::{CurrentField, Role, ScenarioConfig};
use nalgebra::Vector2;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// Errors of the plotter.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The drawing backend failed.
    #[error("{path}: {message}")]
    Draw {
        /// The file being drawn.
        path: PathBuf,
        /// What the backend said.
        message: String,
    },
    /// Neither `.png` nor `.svg`.
    #[error("{0}: expected a .png or .svg file name")]
    Format(PathBuf),
}

/// Result with this crate's error.
pub type Result<T> = std::result::Result<T, Error>;

/// One vehicle's path.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Label in the legend, e.g. `pursuer_0`.
    pub label: String,
    /// Its side.
    pub role: Role,
    /// Positions in order (m).
    pub points: Vec<(f64, f64)>,
    /// How it ended, written at its last point (e.g. "collision").
    pub end: Option<String>,
}

const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();

fn ensure_font() {
    FONT_ONCE.call_once(|| {
        // The bytes are a valid TrueType font compiled into the binary.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

const PURSUER_COLOURS: [RGBColor; 4] =
    [RGBColor(31, 119, 180), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(23, 190, 207)];
const EVADER_COLOURS: [RGBColor; 4] =
    [RGBColor(214, 39, 40), RGBColor(255, 127, 14), RGBColor(227, 119, 194), RGBColor(140, 86, 75)];

/// Draw `tracks` over the scenario's map into `path` (.png or .svg), `title` on top.
pub fn draw_tracks(path: &Path, scenario: &ScenarioConfig, tracks: &[Track], title: &str) -> Result<()> {
    ensure_font();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let err = |e: String| Error::Draw { path: path.to_path_buf(), message: e };
    let size = (900, 860);
    match ext.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            draw(&root, scenario, tracks, title).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            draw(&root, scenario, tracks, title).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))
        }
        _ => Err(Error::Format(path.to_path_buf())),
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    sc: &ScenarioConfig,
    tracks: &[Track],
    title: &str,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let [w, h] = sc.area;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..w, 0.0..h)
        .map_err(e)?;
    chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").light_line_style(WHITE.mix(0.0)).draw().map_err(e)?;

    // Vortex cores: cells where the true current is at least the safe current.
    let field = CurrentField { vortices: sc.vortices.clone() };
    let cell = 2.0;
    let (nx, ny) = ((w / cell) as usize, (h / cell) as usize);
    let mut cells = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let (x, y) = (i as f64 * cell, j as f64 * cell);
            let s = field.speed(Vector2::new(x + cell / 2.0, y + cell / 2.0));
            if s >= sc.core_current {
                cells.push(Rectangle::new([(x, y), (x + cell, y + cell)], RGBColor(255, 150, 150).filled()));
            } else if s >= sc.reward.safe_current {
                cells.push(Rectangle::new([(x, y), (x + cell, y + cell)], RGBColor(255, 215, 215).filled()));
            }
        }
    }
    chart
        .draw_series(cells)
        .map_err(e)?
        .label("current >= safe current")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], RGBColor(255, 200, 200).filled()));
    chart
        .draw_series(sc.vortices.iter().map(|v| Cross::new((v.x, v.y), 5, RGBColor(180, 0, 0).stroke_width(2))))
        .map_err(e)?;

    // Obstacles, drawn as polygons so that they scale with the axes.
    chart
        .draw_series(sc.obstacles.iter().map(|o| {
            let pts: Vec<(f64, f64)> = (0..64)
                .map(|k| {
                    let a = k as f64 / 64.0 * std::f64::consts::TAU;
                    (o.x + o.radius * a.cos(), o.y + o.radius * a.sin())
                })
                .collect();
            Polygon::new(pts, RGBColor(120, 120, 120).filled())
        }))
        .map_err(e)?
        .label("obstacle")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], RGBColor(120, 120, 120).filled()));

    // Pieces of one vehicle's track (split at respawns) share its colour and legend entry.
    let mut seen: Vec<(String, RGBColor)> = Vec::new();
    let (mut np, mut ne) = (0, 0);
    for t in tracks {
        let known = seen.iter().find(|(l, _)| *l == t.label).map(|(_, c)| *c);
        let colour = known.unwrap_or_else(|| {
            let c = match t.role {
                Role::Pursuer => {
                    np += 1;
                    PURSUER_COLOURS[(np - 1) % PURSUER_COLOURS.len()]
                }
                Role::Evader => {
                    ne += 1;
                    EVADER_COLOURS[(ne - 1) % EVADER_COLOURS.len()]
                }
            };
            seen.push((t.label.clone(), c));
            c
        });
        let series = chart.draw_series(LineSeries::new(t.points.iter().copied(), colour.stroke_width(2))).map_err(e)?;
        if known.is_none() {
            series
                .label(t.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour.stroke_width(2)));
        }
        if let (Some(first), Some(last)) = (t.points.first(), t.points.last()) {
            chart.draw_series([Circle::new(*first, 5, colour.filled())]).map_err(e)?;
            chart.draw_series([TriangleMarker::new(*last, 7, colour.filled())]).map_err(e)?;
            if let Some(end) = &t.end {
                chart
                    .draw_series([Text::new(
                        end.clone(),
                        (last.0 + 3.0, last.1 + 3.0),
                        ("sans-serif", 14).into_font().color(&colour),
                    )])
                    .map_err(e)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_png_and_svg_and_refuses_other_formats() {
        let dir = tempfile::tempdir().unwrap();
        let sc = ScenarioConfig::complex();
        let tracks = vec![Track {
            label: "pursuer_0".into(),
            role: Role::Pursuer,
            points: vec![(10.0, 10.0), (100.0, 80.0), (200.0, 120.0)],
            end: Some("collision".into()),
        }];
        for name in ["a.png", "a.svg"] {
            let p = dir.path().join(name);
            draw_tracks(&p, &sc, &tracks, "test").unwrap();
            assert!(std::fs::metadata(&p).unwrap().len() > 1000);
        }
        let svg = std::fs::read_to_string(dir.path().join("a.svg")).unwrap();
        assert!(svg.contains("pursuer_0") && svg.contains("collision"));
        assert!(matches!(draw_tracks(&dir.path().join("a.jpg"), &sc, &tracks, "t"), Err(Error::Format(_))));
    }
}
