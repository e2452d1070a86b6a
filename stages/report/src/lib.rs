//! The `report` stage: the paper's figures (PNG and SVG, drawn with plotters and the bundled
//! font), tables computed from the evaluation Parquet files, and `report.md`, which
//! embeds the figures, names the stage keys and data sets each came from, and sets the results
//! beside the paper's. Everything is a function of the inputs' bytes, so a warm re-run gives
//! the same files.
//!
//! Inputs, all fan-in and optional: `histories` (maisac or ippo stages: learning curves, Figs
//! 3-6), `losses` (offline stages: Fig 8), `evals` (evaluate stages: Fig 13 and the table),
//! `tracks` (rollout stages: Figs 7, 9-12).

mod claims;
mod curves;
mod facts;
mod table;

use std::fmt::Write;

use mmots_pipeline::{
    InputArtifact, InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput,
};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The report: text, tables, links to the figures.
pub const REPORT_MD: OutputSpec = OutputSpec::file("report.md");
/// What the report writes beside it: figures (SVG and PNG) and tables (CSV).
pub const FIGURES: [OutputSpec; 3] =
    [OutputSpec::optional("*.svg"), OutputSpec::optional("*.png"), OutputSpec::optional("*.csv")];
static OUTPUTS: [OutputSpec; 4] = [REPORT_MD, FIGURES[0], FIGURES[1], FIGURES[2]];

pub use facts::EvalRow;
pub use table::{iqm, stratified_bootstrap_iqm, stratified_bootstrap_mean};

/// Parameters of a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportParams {
    /// Title of the report.
    pub title: String,
    /// Moving-average window of the learning curves (episodes).
    #[serde(default = "d_smooth")]
    pub smooth: usize,
    /// Bootstrap resamples of the interquartile-mean interval.
    #[serde(default = "d_bootstrap")]
    pub bootstrap: usize,
    /// A sentence or two on what this report shows, put under the title.
    #[serde(default)]
    pub about: String,
}

fn d_smooth() -> usize {
    10
}
fn d_bootstrap() -> usize {
    2000
}

fn parse(params: &Value) -> Result<ReportParams, ParamError> {
    let p: ReportParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    if p.title.trim().is_empty() {
        return Err(ParamError::new("title", "expected a non-empty title"));
    }
    if !(1..=10_000).contains(&p.smooth) {
        return Err(ParamError::new("smooth", format!("expected 1..=10000, found {}", p.smooth)));
    }
    if !(100..=1_000_000).contains(&p.bootstrap) {
        return Err(ParamError::new("bootstrap", format!("expected 100..=1000000, found {}", p.bootstrap)));
    }
    Ok(p)
}

/// The code identity of the `report` kind (part of its keys only).
pub const CODE: &str = concat!("mmots-report ", env!("CARGO_PKG_VERSION"));

/// The `report` kind.
pub struct ReportKind;

/// A figure drawn, for the report.
#[derive(Debug, Clone)]
pub(crate) struct Figure {
    /// Base file name (without extension).
    pub name: String,
    /// Caption.
    pub caption: String,
    /// Where it came from: (instance, key, data sets).
    pub sources: Vec<(String, String, Vec<String>)>,
}

pub(crate) fn source(a: &InputArtifact) -> (String, String, Vec<String>) {
    (a.instance.clone(), a.key.clone(), a.datasets.clone())
}

pub(crate) fn both(
    out: &std::path::Path,
    name: &str,
    draw: impl Fn(&std::path::Path) -> Result<(), StageError>,
) -> Result<(), StageError> {
    draw(&out.join(format!("{name}.png")))?;
    draw(&out.join(format!("{name}.svg")))
}

impl StageKind for ReportKind {
    fn name(&self) -> &'static str {
        "report"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &OUTPUTS
    }
    fn publish(&self) -> mmots_pipeline::Publish {
        mmots_pipeline::Publish::Folder { entry: REPORT_MD.name }
    }
    fn version(&self) -> u32 {
        // 2: Fig 13 draws the offline learners only; twelve colours. 3: its title says so.
        // 4: a sweep that changes direction more than once "goes up and down".
        // 5: the table of what the reward is made of; the training curve's captures.
        // 6: its inputs' keys, which report.md names, join its key (`input_keys`); the keys it
        //    names are of key format 2.
        // 7: Fig 13 as grouped bars (a panel per game and condition, symmetric-log axis, mean
        //    intervals); at most six lines a panel, legends beside the plots.
        // 8: Fig 13's ticks where every bar is within the symmetric log's linear part.
        8
    }
    fn code(&self) -> &'static str {
        CODE
    }
    fn reads_input_ids(&self) -> bool {
        true
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "histories", all: true, optional: true },
            InputSpec { name: "losses", all: true, optional: true },
            InputSpec { name: "evals", all: true, optional: true },
            InputSpec { name: "tracks", all: true, optional: true },
        ]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        Ok(serde_json::to_value(parse(params)?).expect("serialisable"))
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let p = parse(ctx.params)?;
        let out = ctx.out_dir;
        let get = |n: &str| ctx.inputs.get(n).cloned().unwrap_or_default();
        let mut figures = Vec::new();
        let mut sections = String::new();
        let mut facts = facts::Facts::default();
        let histories = get("histories");
        if !histories.is_empty() {
            curves::learning(out, &histories, p.smooth, &mut figures, &mut sections, &mut facts)?;
        }
        let losses = get("losses");
        if !losses.is_empty() {
            curves::losses(out, &losses, &mut figures, &mut sections, &mut facts)?;
        }
        let evals = get("evals");
        if !evals.is_empty() {
            table::evaluations(out, &evals, p.bootstrap, ctx.seed, &mut figures, &mut sections, &mut facts)?;
        }
        let tracks = get("tracks");
        if !tracks.is_empty() {
            curves::tracks(out, &tracks, &mut figures, &mut sections)?;
        }
        ctx.progress.inc(1, "figures drawn");
        let mut md = format!("# {}\n\n", p.title);
        if !p.about.is_empty() {
            let _ = writeln!(md, "{}\n", p.about.trim());
        }
        let _ = writeln!(
            md,
            "Generated by the stage instance `{}` (kind `report`) from the cached artifacts listed at the end; \
             rerunning the spec redraws the same bytes.\n",
            ctx.instance
        );
        md.push_str(&sections);
        let cmp = claims::compare(&facts);
        if !cmp.is_empty() {
            md.push_str("## Beside the paper\n\n");
            md.push_str(&cmp);
            md.push('\n');
        }
        md.push_str("## Figures and their sources\n\n");
        for f in &figures {
            let _ = writeln!(md, "- `{}` ({}): {}", f.name, f.caption, source_list(&f.sources));
        }
        std::fs::write(out.join(REPORT_MD.name), md).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

fn source_list(sources: &[(String, String, Vec<String>)]) -> String {
    sources
        .iter()
        .map(|(i, k, d)| {
            let ds = if d.is_empty() { String::new() } else { format!(", data set {}", d.join(", ")) };
            format!("{i} (key {}{ds})", &k[..k.len().min(12)])
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The label of an input without its seed (or replicate) axis, and the value of each other
/// axis, from the assignment the plan gave it: `train[seed=1,scenario.pursuer.v_max=2.4]`
/// gives `train[scenario.pursuer.v_max=2.4]`, `[("scenario.pursuer.v_max", "2.4")]` and the
/// seed `1`.
pub fn split_instance(a: &InputArtifact) -> (String, Vec<(String, String)>, Option<String>) {
    let mut axes = Vec::new();
    let mut seed = None;
    for (k, v) in &a.axes {
        if k == "seed" || k == "replicate" {
            seed = Some(v.clone());
        } else {
            axes.push((k.clone(), v.clone()));
        }
    }
    let label = if axes.is_empty() {
        a.stage.clone()
    } else {
        format!("{}[{}]", a.stage, axes.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(","))
    };
    (label, axes, seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instance_labels_split_into_name_axes_and_seed() {
        let art = |stage: &str, axes: &[(&str, &str)]| InputArtifact {
            instance: String::new(),
            stage: stage.into(),
            axes: axes.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect(),
            key: String::new(),
            datasets: Vec::new(),
            files: Default::default(),
        };
        let (l, a, s) = split_instance(&art("train", &[("seed", "1"), ("scenario.pursuer.v_max", "2.4")]));
        assert_eq!(l, "train[scenario.pursuer.v_max=2.4]");
        assert_eq!(a, vec![("scenario.pursuer.v_max".to_string(), "2.4".to_string())]);
        assert_eq!(s.as_deref(), Some("1"));
        assert_eq!(split_instance(&art("ippo", &[])).0, "ippo");
        // A value with a comma stays whole (the id alone could not be split back).
        let (l, a, _) = split_instance(&art("eval", &[("label", "bc, filtered"), ("replicate", "2")]));
        assert_eq!((l.as_str(), a[0].1.as_str()), ("eval[label=bc, filtered]", "bc, filtered"));
    }
}
