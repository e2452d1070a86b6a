//! The `evaluate` stage: a policy per role for E episodes with fixed evaluation seeds
//! (episode i uses seed S + seed_offset + i, the same for every policy), one Parquet row per
//! episode with the rewards per role and vehicle, captures, time to first capture,
//! collisions, vortex entries and why it ended, and the pursuers' eq-22 reward split by
//! term (weighted, summing to `pursuer_reward`) with their penalty steps. With `filter`, the pursuers' commands pass
//! through the CBF-QP safety filter and the policy reads `<policy> + filter`.

use std::sync::{Arc, Mutex};

use mmots_pipeline::{InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_safety::{FilterConfig, FilterStats, Filtered};
use mmots_sim::policy::Policy;
use mmots_sim::{EndReason, Env, Role};
use serde_json::{json, Value};

use crate::episode::run_episodes;
use crate::game::{policy_name, Game};
use crate::rollout::{policy_set, take};
use crate::scenario::read_scenario;
use crate::table::EvalRecord;

/// One row an episode (the evaluation table).
pub const EVAL_TABLE: OutputSpec = OutputSpec::file("eval.parquet");

/// Default distance between the spec seed and the first evaluation seed, so that evaluation
/// episodes are not the rollout's.
pub const SEED_OFFSET: u64 = 1_000_000;

/// The `evaluate` kind; with a [`ModelLoader`](crate::policy::ModelLoader) it plays trained
/// policies here, without one their instances are isolated (they run in the worker).
#[derive(Default, Clone)]
pub struct EvaluateKind {
    /// Opens the `model` input.
    pub loader: Option<Arc<dyn crate::policy::ModelLoader>>,
    /// The trained policies' names a `model` input may hold.
    pub trained: Vec<&'static str>,
}

/// Games an evaluation plays side by side.
const BATCH: usize = 64;

/// A placeholder while a policy is moved into its wrapper.
struct Idle;

impl Policy for Idle {
    fn act(&mut self, _: &Env, _: usize) -> mmots_sim::Action {
        mmots_sim::Action::default()
    }
}

/// What an evaluation's params come to: the game, the seed offset, the filter, and the name of
/// the pursuers' policy in tables.
type Parsed = (Game, u64, Option<FilterConfig>, Option<String>);

fn parse(params: &Value, trained: &[&str]) -> Result<Parsed, ParamError> {
    let (rest, off) = take(params, "seed_offset")?;
    let (rest, name) = take(&rest, "label")?;
    let name = match name {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) if !s.trim().is_empty() && !s.contains(',') => Some(s),
        Some(other) => {
            return Err(ParamError::new("label", format!("expected a non-empty name without commas, found {other}")))
        }
    };
    let (rest, filter) = take(&rest, "filter")?;
    let game: Game = serde_json::from_value(rest).map_err(ParamError::from_serde)?;
    game.check(trained)?;
    let off = match off {
        None | Some(Value::Null) => SEED_OFFSET,
        Some(v) => v
            .as_u64()
            .ok_or_else(|| ParamError::new("seed_offset", format!("expected a non-negative integer, found {v}")))?,
    };
    // `filter: true` for the defaults, or a mapping of FilterConfig's fields.
    let filter = match filter {
        None | Some(Value::Null) | Some(Value::Bool(false)) => None,
        Some(Value::Bool(true)) => Some(FilterConfig::default()),
        Some(v) => {
            let f: FilterConfig = serde_json::from_value(v).map_err(|e| ParamError::new("filter", e.to_string()))?;
            f.check().map_err(|(k, m)| ParamError::new(format!("filter.{k}"), m))?;
            Some(f)
        }
    };
    Ok((game, off, filter, name))
}

/// The label of the pursuers' policy in tables: `scripted`, or `scripted + filter`; `name`
/// (the `label` param, e.g. `maidt (expert data)`) replaces the policy's name.
fn label(game: &Game, filter: &Option<FilterConfig>, name: &Option<String>) -> String {
    let base = name.clone().unwrap_or_else(|| policy_name(game.policy).to_string());
    match filter {
        Some(_) => format!("{base} + filter"),
        None => base,
    }
}

impl StageKind for EvaluateKind {
    /// Evaluation games.
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "2G", "4h")
    }
    fn name(&self) -> &'static str {
        "evaluate"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[EVAL_TABLE]
    }
    fn version(&self) -> u32 {
        // 2: the safety-filter columns.
        // 3: the pursuers' reward by term (weighted r_C, r_E1, r_E2, r_T) and penalty steps.
        // 4: up to 64 games side by side, a Decision Transformer's vehicles in one batch.
        4
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "scenario", all: false, optional: false },
            InputSpec { name: "model", all: false, optional: true },
        ]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        let (game, off, filter, name) = parse(params, &self.trained)?;
        let mut v = serde_json::to_value(&game).expect("serialisable");
        v["seed_offset"] = json!(off);
        if let Some(n) = name {
            v["label"] = json!(n);
        }
        v["filter"] = serde_json::to_value(filter).expect("serialisable");
        Ok(v)
    }
    fn required_inputs(&self, params: &Value) -> Vec<&'static str> {
        crate::policy::required_inputs(params)
    }
    fn numeric(&self, params: &Value) -> bool {
        // A trained policy acts through libtorch.
        crate::policy::required_inputs(params).contains(&"model")
    }
    fn isolated(&self, params: &Value) -> bool {
        self.loader.is_none() && self.numeric(params)
    }
    fn work_units(&self, params: &Value) -> u64 {
        params["episodes"].as_u64().unwrap_or(1)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let (game, off, filter, name) = parse(ctx.params, &self.trained)?;
        let policy_label = label(&game, &filter, &name);
        let cfg = game.apply(read_scenario(ctx)?)?;
        let env = Env::new(cfg.clone()).map_err(|e| e.to_string())?;
        let set = policy_set(ctx, &game, self.loader.as_deref())?;
        let np = cfg.pursuers;
        let mut rows = Vec::with_capacity(game.episodes as usize);
        // Games side by side, BATCH at a time: a Decision Transformer computes all its
        // vehicles of all of them in one pass (other policies act one vehicle at a time).
        let mut done = Vec::with_capacity(game.episodes as usize);
        let mut envs: Vec<Env> = (0..BATCH.min(game.episodes as usize)).map(|_| env.clone()).collect();
        for first in (0..game.episodes).step_by(BATCH) {
            if ctx.cancelled() {
                return Err(StageError::cancelled());
            }
            let here = (game.episodes - first).min(BATCH as u32) as usize;
            let seeds: Vec<u64> =
                (0..here).map(|g| ctx.seed.wrapping_add(off).wrapping_add((first as usize + g) as u64)).collect();
            let mut pols = Vec::with_capacity(here);
            let mut all_stats = Vec::with_capacity(here);
            for &seed in &seeds {
                let mut p = set.build(&env, seed)?;
                // The filter wraps the pursuers' policy; the evader's is left as it is.
                let stats = Arc::new(Mutex::new(FilterStats::default()));
                if let Some(f) = filter {
                    for q in p.iter_mut().take(np) {
                        let inner = std::mem::replace(q, Box::new(Idle));
                        *q = Box::new(Filtered::new(inner, f, stats.clone()));
                    }
                }
                pols.push(p);
                all_stats.push(stats);
            }
            let sums = run_episodes(&mut envs[..here], &mut pols, &seeds, &|| set.flush())
                .map_err(|e| format!("episodes {first}..{} (seeds from {}): {e}", first as usize + here, seeds[0]))?;
            done.extend(sums.into_iter().zip(all_stats).zip(seeds));
        }
        for (ep, ((s, stats), seed)) in done.into_iter().enumerate() {
            let ep = ep as u32;
            let pr: f64 = s.rewards[..np].iter().sum();
            let count = |f: &dyn Fn(EndReason) -> bool| s.ends[..np].iter().flatten().filter(|e| f(**e)).count() as u32;
            let caught: u32 = s.captures[..np].iter().sum();
            let why = if caught > 0 {
                "captured"
            } else if s.steps >= cfg.max_steps {
                "step-limit"
            } else if (0..env.n_agents())
                .any(|i| env.role(i) == Role::Evader && s.ends[i].is_some_and(|e| !e.is_truncation()))
            {
                "evader-lost"
            } else {
                "pursuers-lost"
            };
            let st = *stats.lock().unwrap_or_else(|e| e.into_inner());
            rows.push(EvalRecord {
                scenario: cfg.name.clone(),
                policy: policy_label.clone(),
                evader_policy: policy_name(game.evader()).into(),
                pursuers: np as u32,
                episode: ep,
                seed,
                pursuer_reward: pr,
                evader_reward: s.rewards[np..].iter().sum(),
                vehicle_rewards: s.rewards.clone(),
                captures: caught,
                captured: caught > 0,
                first_capture_s: s.first_capture.map(|t| t as f64 * cfg.dt),
                collisions: count(&|e| e == EndReason::Collision),
                boundary: count(&|e| e == EndReason::Boundary),
                vortex_entries: s.vortex_entries[..np].iter().sum(),
                vortex_ends: count(&|e| e == EndReason::Vortex),
                steps: s.steps,
                end: why.into(),
                filtered: filter.is_some(),
                filter: [st.steps, st.solved, st.relaxed, st.failed],
                terms: std::array::from_fn(|k| s.terms[..np].iter().map(|t| t[k]).sum()),
                penalty_steps: [s.collision_steps[..np].iter().sum(), s.vortex_steps[..np].iter().sum()],
            });
            ctx.progress.inc(1, &format!("episode {ep}: pursuer reward {pr:.1}"));
        }
        crate::table::write(&ctx.out_dir.join(EVAL_TABLE.name), &rows)?;
        Ok(StageOutput::default())
    }
}
