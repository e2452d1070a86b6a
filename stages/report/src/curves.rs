//! Learning curves (Figs 3-6), loss curves (Fig 8) and trajectories (Figs 7, 9-12).

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use mmots_pipeline::{InputArtifact, StageError};
use mmots_plot::lines::{chunked, draw_lines, draw_panels, Chart, Series};
use mmots_plot::{draw_tracks, Track};
use mmots_sim::{Role, ScenarioConfig};

use crate::facts::Facts;
use crate::{both, source, split_instance, Figure};

/// A `history.csv`: per episode, the episode, the reward per pursuer and the pursuers'
/// captures (NaN in histories without that column).
fn read_history(a: &InputArtifact) -> Result<Vec<(f64, f64, f64)>, StageError> {
    let path = a.file(mmots_kinds::maisac::HISTORY.name)?;
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or_else(|| format!("{}: empty", path.display()))?.split(',').collect();
    let is_pursuer = |h: &str| h.strip_prefix("pursuer_").is_some_and(|k| k.parse::<u32>().is_ok());
    let pursuers = header.iter().filter(|h| is_pursuer(h)).count().max(1);
    let captures = header.iter().position(|h| *h == "captures");
    let mut out = Vec::new();
    for (n, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let bad = || format!("{}: line {}: expected episode,steps,pursuer_reward,...", path.display(), n + 2);
        let ep: f64 = f.first().and_then(|x| x.parse().ok()).ok_or_else(bad)?;
        let r: f64 = f.get(2).and_then(|x| x.parse().ok()).ok_or_else(bad)?;
        let c: f64 = match captures {
            Some(k) => f.get(k).and_then(|x| x.parse().ok()).ok_or_else(bad)?,
            None => f64::NAN,
        };
        out.push((ep, r / pursuers as f64, c));
    }
    Ok(out)
}

/// Trailing moving average over `w` episodes.
pub(crate) fn smooth(v: &[f64], w: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(v.len());
    let mut sum = 0.0;
    for i in 0..v.len() {
        sum += v[i];
        if i >= w {
            sum -= v[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// Figs 3-6: the smoothed reward per pursuer of every training, the mean over seeds with a
/// band of one standard deviation; and, for every swept axis, the final reward (mean of the
/// last quarter of training) against the swept value.
pub(crate) fn learning(
    out: &Path,
    arts: &[InputArtifact],
    w: usize,
    figures: &mut Vec<Figure>,
    md: &mut String,
    facts: &mut Facts,
) -> Result<(), StageError> {
    // Group the trainings by instance without the seed.
    let mut groups: BTreeMap<String, Vec<(Vec<f64>, &InputArtifact)>> = BTreeMap::new();
    let mut caught: BTreeMap<String, Vec<Vec<f64>>> = BTreeMap::new();
    let mut axes_of: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    for a in arts {
        let h = read_history(a)?;
        let (label, axes, _) = split_instance(a);
        axes_of.insert(label.clone(), axes);
        caught.entry(label.clone()).or_default().push(h.iter().map(|p| p.2).collect());
        groups.entry(label).or_default().push((h.iter().map(|p| p.1).collect(), a));
    }
    let mut series = Vec::new();
    let _ = writeln!(md, "## Learning curves\n");
    let _ = writeln!(
        md,
        "Total reward per pursuer per training episode, smoothed over {w} episodes; the line is the mean \
         over seeds and the band one standard deviation.\n"
    );
    let _ = writeln!(
        md,
        "| training | seeds | first {w} episodes | last quarter | best episode | captures / episode, first {w} | last quarter |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let mut capture_series = Vec::new();
    let mut finals: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    for (label, runs) in &groups {
        let len = runs.iter().map(|r| r.0.len()).min().unwrap_or(0);
        if len == 0 {
            continue;
        }
        let sm: Vec<Vec<f64>> = runs.iter().map(|r| smooth(&r.0[..len], w)).collect();
        let mut pts = Vec::with_capacity(len);
        let mut band = Vec::with_capacity(len);
        for i in 0..len {
            let col: Vec<f64> = sm.iter().map(|s| s[i]).collect();
            let (m, s) = mean_std(&col);
            pts.push((i as f64, m));
            band.push((i as f64, m - s, m + s));
        }
        let q = (len * 3 / 4).min(len - 1);
        let last: Vec<f64> = runs.iter().map(|r| r.0[q..len].iter().sum::<f64>() / (len - q) as f64).collect();
        let first: Vec<f64> = runs.iter().map(|r| r.0[..w.min(len)].iter().sum::<f64>() / w.min(len) as f64).collect();
        let best = runs.iter().flat_map(|r| r.0.iter().copied()).fold(f64::NEG_INFINITY, f64::max);
        let (lm, ls) = mean_std(&last);
        finals.insert(label.clone(), (lm, ls));
        let caps = &caught[label];
        let cap_first =
            caps.iter().map(|c| c[..w.min(len)].iter().sum::<f64>() / w.min(len) as f64).collect::<Vec<_>>();
        let cap_last = caps.iter().map(|c| c[q..len].iter().sum::<f64>() / (len - q) as f64).collect::<Vec<_>>();
        let cell = |v: &[f64]| {
            let m = mean_std(v).0;
            if m.is_nan() {
                "-".to_string()
            } else {
                format!("{m:.2}")
            }
        };
        let _ = writeln!(
            md,
            "| {label} | {} | {:.0} | {lm:.0} ± {ls:.0} | {best:.0} | {} | {} |",
            runs.len(),
            mean_std(&first).0,
            cell(&cap_first),
            cell(&cap_last)
        );
        if caps.iter().all(|c| c.iter().all(|x| !x.is_nan())) {
            let sm: Vec<Vec<f64>> = caps.iter().map(|c| smooth(&c[..len], w)).collect();
            let pts = (0..len).map(|i| (i as f64, sm.iter().map(|s| s[i]).sum::<f64>() / sm.len() as f64)).collect();
            capture_series.push(Series { label: label.clone(), points: pts, band: Vec::new(), markers: false });
        }
        facts.learning.push((label.clone(), mean_std(&first).0, lm, pts.iter().map(|p| p.1).sum::<f64>() / len as f64));
        series.push(Series {
            label: label.clone(),
            points: pts,
            band: if runs.len() > 1 { band } else { Vec::new() },
            markers: false,
        });
    }
    md.push('\n');
    let sources: Vec<_> = arts.iter().map(source).collect();
    let chart =
        Chart { title: "Training reward per pursuer", x: "episode", y: "total reward per pursuer", log_y: false };
    both(out, "learning", |p| draw_panels(p, &chart, &chunked(&series)).map_err(|e| StageError::new(e.to_string())))?;
    let _ = writeln!(md, "![learning curves](learning.png)\n");
    figures.push(Figure {
        name: "learning".into(),
        caption: "learning curves (Figs 3-6)".into(),
        sources: sources.clone(),
    });
    if !capture_series.is_empty() {
        let chart = Chart {
            title: "Captures per training episode (all pursuers)",
            x: "episode",
            y: "captures per episode",
            log_y: false,
        };
        both(out, "captures", |p| {
            draw_panels(p, &chart, &chunked(&capture_series)).map_err(|e| StageError::new(e.to_string()))
        })?;
        let _ = writeln!(md, "![captures per training episode](captures.png)\n");
        figures.push(Figure {
            name: "captures".into(),
            caption: format!("captures per training episode, smoothed over {w} episodes"),
            sources,
        });
    }

    // Every swept axis: final reward against the value.
    // (training, axis) -> (value, mean, std) per swept value.
    type Points = Vec<(f64, f64, f64)>;
    let mut by_axis: BTreeMap<(String, String), Points> = BTreeMap::new();
    for (label, (m, s)) in &finals {
        let name = label.split('[').next().unwrap_or(label).to_string();
        for (k, v) in &axes_of[label] {
            if let Ok(x) = v.parse::<f64>() {
                by_axis.entry((name.clone(), k.clone())).or_default().push((x, *m, *s));
            }
        }
    }
    for ((name, axis), mut pts) in by_axis {
        if pts.len() < 2 {
            continue;
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let file = format!("sweep-{name}-{}", axis.replace('.', "_"));
        let s = Series {
            label: name.clone(),
            points: pts.iter().map(|p| (p.0, p.1)).collect(),
            band: pts.iter().map(|p| (p.0, p.1 - p.2, p.1 + p.2)).collect(),
            markers: true,
        };
        let title = format!("Final reward per pursuer against {axis}");
        let chart = Chart { title: &title, x: &axis, y: "reward per pursuer, last quarter", log_y: false };
        both(out, &file, |p| {
            draw_lines(p, &chart, std::slice::from_ref(&s)).map_err(|e| StageError::new(e.to_string()))
        })?;
        let _ = writeln!(md, "### {name}: final reward against `{axis}`\n");
        let _ = writeln!(md, "| {axis} | reward per pursuer (last quarter) |\n|---|---|");
        for p in &pts {
            let _ = writeln!(md, "| {} | {:.0} ± {:.0} |", p.0, p.1, p.2);
        }
        let _ = writeln!(md, "\n![{file}]({file}.png)\n");
        facts.sweeps.push((axis.clone(), pts.iter().map(|p| (p.0, p.1)).collect()));
        let srcs = arts.iter().filter(|a| a.stage == name && !a.axes.is_empty()).map(source).collect();
        figures.push(Figure { name: file, caption: format!("final reward against {axis} (Figs 4-6)"), sources: srcs });
    }
    Ok(())
}

/// Fig 8: the training loss of every vehicle of every offline stage.
pub(crate) fn losses(
    out: &Path,
    arts: &[InputArtifact],
    figures: &mut Vec<Figure>,
    md: &mut String,
    facts: &mut Facts,
) -> Result<(), StageError> {
    // One panel per model, a line per vehicle.
    let mut panels: Vec<(String, Vec<Series>)> = Vec::new();
    let _ = writeln!(md, "## Training losses\n");
    let _ = writeln!(md, "| model | vehicle | first | last |\n|---|---|---|---|");
    for a in arts {
        let path = a.file(mmots_kinds::offline::LOSS.name)?;
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("step").split(',').collect();
        let rows: Vec<Vec<f64>> =
            lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap_or(f64::NAN)).collect()).collect();
        let mut series = Vec::new();
        for (c, name) in header.iter().enumerate().skip(1) {
            let pts: Vec<(f64, f64)> = rows.iter().filter_map(|r| Some((*r.first()?, *r.get(c)?))).collect();
            if let (Some(f), Some(l)) = (pts.first(), pts.last()) {
                let _ = writeln!(md, "| {} | {name} | {:.4} | {:.4} |", a.instance, f.1, l.1);
                facts.losses.push((a.instance.clone(), name.to_string(), f.1, l.1));
            }
            series.push(Series { label: name.to_string(), points: pts, ..Series::default() });
        }
        for (k, part) in chunked(&series).into_iter().enumerate() {
            let title = if k == 0 { a.instance.clone() } else { format!("{} ({})", a.instance, part.0) };
            panels.push((title, part.1));
        }
    }
    md.push('\n');
    let chart = Chart { title: "Training loss per vehicle", x: "update", y: "loss", log_y: true };
    both(out, "loss", |p| draw_panels(p, &chart, &panels).map_err(|e| StageError::new(e.to_string())))?;
    let _ = writeln!(md, "![losses](loss.png)\n");
    figures.push(Figure {
        name: "loss".into(),
        caption: "training loss per vehicle (Fig 8)".into(),
        sources: arts.iter().map(source).collect(),
    });
    Ok(())
}

/// Figs 7, 9-12: the first episode with a capture (else the first) of every rollout.
pub(crate) fn tracks(
    out: &Path,
    arts: &[InputArtifact],
    figures: &mut Vec<Figure>,
    md: &mut String,
) -> Result<(), StageError> {
    let _ = writeln!(md, "## Trajectories\n");
    for a in arts {
        let path = a.file(mmots_game::rollout::DATA.name)?;
        let t = mmots_traj::read(path).map_err(|e| e.to_string())?;
        let meta: BTreeMap<&str, &str> = t.metadata.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let sc: ScenarioConfig = serde_json::from_str(meta.get("mmots.scenario").copied().unwrap_or("{}"))
            .map_err(|e| format!("{}: mmots.scenario: {e}", path.display()))?;
        let ep = (0..t.step.len()).find(|&r| t.captures[r] > 0).map(|r| t.episode[r]).unwrap_or(0);
        let mut by_agent: BTreeMap<u16, Track> = BTreeMap::new();
        for r in (0..t.step.len()).filter(|&r| t.episode[r] == ep) {
            let i = t.agent[r];
            let role = if t.role[r] == "pursuer" { Role::Pursuer } else { Role::Evader };
            let tr = by_agent.entry(i).or_insert_with(|| Track {
                label: if role == Role::Pursuer {
                    format!("pursuer_{i}")
                } else {
                    format!("evader_{}", i as usize - sc.pursuers)
                },
                role,
                points: Vec::new(),
                end: None,
            });
            tr.points.push((t.x[r], t.y[r]));
        }
        let tracks: Vec<Track> = by_agent.into_values().collect();
        let safe: String =
            a.instance.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
        let file = format!("tracks-{safe}");
        let title = format!("{} (episode {ep}, {})", a.instance, sc.name);
        both(out, &file, |p| draw_tracks(p, &sc, &tracks, &title).map_err(|e| StageError::new(e.to_string())))?;
        let _ = writeln!(md, "### {}\n\n![{file}]({file}.png)\n", a.instance);
        figures.push(Figure {
            name: file,
            caption: format!("trajectories, episode {ep} (Figs 7, 9-12)"),
            sources: vec![source(a)],
        });
    }
    Ok(())
}
