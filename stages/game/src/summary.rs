//! The `summary` stage: every evaluation of the run gathered into one table (CSV and
//! Markdown), one row per scenario, policy pair and number of pursuers.

use std::collections::BTreeMap;
use std::fmt::Write;

use mmots_pipeline::{InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use serde_json::Value;

/// The `summary` kind.
pub struct SummaryKind;

#[derive(Default)]
struct Group {
    rewards: Vec<f64>,
    captured: u32,
    first_capture: Vec<f64>,
    collisions: u32,
    vortex_entries: u32,
    contact_ends: u32,
    terms: [f64; 4],
    penalty_steps: [u64; 2],
}

use mmots_traj::stats::{iqm, wilson};

/// The table over every evaluation, as CSV.
pub const SUMMARY_CSV: OutputSpec = OutputSpec::file("summary.csv");
/// The same table in Markdown (the binary prints it after a run).
pub const SUMMARY_MD: OutputSpec = OutputSpec::file("summary.md");

impl StageKind for SummaryKind {
    fn name(&self) -> &'static str {
        "summary"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[SUMMARY_CSV, SUMMARY_MD]
    }
    fn publish(&self) -> mmots_pipeline::Publish {
        mmots_pipeline::Publish::Print(SUMMARY_MD.name)
    }
    fn version(&self) -> u32 {
        // 2: no capture writes "-" (Markdown) and an empty cell (CSV), not NaN.
        // 3: IQM, the capture rate's Wilson interval, contact ends, the reward by term.
        3
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "evals", all: true, optional: false }]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        if params.as_object().is_some_and(|m| !m.is_empty()) {
            return Err(ParamError::new("", "the summary stage takes no params"));
        }
        Ok(Value::Object(Default::default()))
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let mut groups: BTreeMap<(String, String, String, u32), Group> = BTreeMap::new();
        for art in ctx.inputs.get("evals").map(Vec::as_slice).unwrap_or(&[]) {
            let p = art.file(crate::evaluate::EVAL_TABLE.name)?;
            for r in crate::table::read(p)? {
                let g = groups.entry((r.scenario, r.policy, r.evader_policy, r.pursuers)).or_default();
                g.rewards.push(r.pursuer_reward);
                g.captured += r.captured as u32;
                if let Some(t) = r.first_capture_s {
                    g.first_capture.push(t);
                }
                g.collisions += r.collisions + r.boundary;
                g.vortex_entries += r.vortex_entries;
                g.contact_ends += r.collisions + r.boundary + r.vortex_ends;
                for (acc, t) in g.terms.iter_mut().zip(r.terms) {
                    *acc += t;
                }
                for (acc, t) in g.penalty_steps.iter_mut().zip(r.penalty_steps) {
                    *acc += t as u64;
                }
            }
        }
        let mut csv = String::from("scenario,policy,evader_policy,pursuers,episodes,mean_reward,std_reward,iqm_reward,capture_rate,capture_rate_lo95,capture_rate_hi95,mean_time_to_capture_s,collisions_per_episode,vortex_entries_per_episode,contact_ends_per_episode,r_collision,r_approach,r_capture,r_vortex,collision_penalty_steps,vortex_penalty_steps\n");
        let mut md = String::from("| scenario | policy | evader | pursuers | episodes | mean reward | std | IQM | capture rate (95 % CI) | time to capture (s) | collisions / ep | vortex entries / ep | contact ends / ep | r_C | r_E1 | r_E2 | r_T | penalty steps C / T |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for ((scen, pol, epol, np), g) in &groups {
            let n = g.rewards.len() as f64;
            let mean = g.rewards.iter().sum::<f64>() / n;
            let std = if g.rewards.len() > 1 {
                (g.rewards.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                0.0
            };
            let mid = iqm(&g.rewards);
            let (lo, hi) = wilson(g.captured as f64, g.rewards.len());
            let ttc = (!g.first_capture.is_empty())
                .then(|| g.first_capture.iter().sum::<f64>() / g.first_capture.len() as f64);
            let (ttc_csv, ttc_md) =
                ttc.map_or((String::new(), "-".to_string()), |t| (format!("{t:.2}"), format!("{t:.1}")));
            let row = (g.captured as f64 / n, g.collisions as f64 / n, g.vortex_entries as f64 / n);
            let contact = g.contact_ends as f64 / n;
            let t = g.terms.map(|x| x / n);
            let ps = g.penalty_steps.map(|x| x as f64 / n);
            let _ = writeln!(
                csv,
                "{scen},{pol},{epol},{np},{},{mean:.4},{std:.4},{mid:.4},{:.4},{lo:.4},{hi:.4},{ttc_csv},{:.4},{:.4},{contact:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                g.rewards.len(),
                row.0,
                row.1,
                row.2,
                t[0],
                t[1],
                t[2],
                t[3],
                ps[0],
                ps[1]
            );
            let _ = writeln!(
                md,
                "| {scen} | {pol} | {epol} | {np} | {} | {mean:.1} | {std:.1} | {mid:.1} | {:.2} ({lo:.2}-{hi:.2}) | {ttc_md} | {:.2} | {:.2} | {contact:.2} | {:.0} | {:.1} | {:.0} | {:.0} | {:.1} / {:.1} |",
                g.rewards.len(),
                row.0,
                row.1,
                row.2,
                t[0],
                t[1],
                t[2],
                t[3],
                ps[0],
                ps[1]
            );
        }
        std::fs::write(ctx.out_dir.join(SUMMARY_CSV.name), csv).map_err(|e| e.to_string())?;
        std::fs::write(ctx.out_dir.join(SUMMARY_MD.name), md).map_err(|e| e.to_string())?;
        ctx.progress.inc(1, "");
        Ok(StageOutput::default())
    }
}
