//! The `rollout` stage: any built-in policy for E episodes (episode i with seed S + i), one
//! Parquet row per vehicle per step (eq 23: s_t, a_t, r_t and the flags), registered as a data
//! set. Also the writer behind `mmots sim`.

use std::path::Path;

use mmots_pipeline::{DatasetOut, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_sim::{obs_names, EndReason, Env, RewardConfig, Role, ScenarioConfig};
use mmots_traj::{Row, TrajectoryWriter};
use serde_json::{json, Map, Value};

use crate::episode::{run_episode, Buffers, EpisodeSummary, StepRecord};
use crate::game::{policy_name, Game};
use crate::policy::{ModelLoader, PolicySet};
use crate::scenario::read_scenario;

/// The games, one row a vehicle and step (`mmots_traj`'s schema).
pub const DATA: OutputSpec = OutputSpec::file("data.parquet");
/// Where the data came from: the policy, its training reward, seeds, the game.
pub const DATASET_JSON: OutputSpec = OutputSpec::file("dataset.json");

/// The Parquet key-value metadata of a trajectory file.
pub fn metadata(
    cfg: &ScenarioConfig,
    env: &Env,
    policies: &PolicySet,
    seed: u64,
    episodes: u32,
) -> Vec<(String, String)> {
    let k = cfg.sonar.beams;
    vec![
        ("mmots.scenario".to_string(), serde_json::to_string(cfg).expect("serialisable")),
        (
            "mmots.obs_names.pursuer".to_string(),
            serde_json::to_string(&obs_names(Role::Pursuer, k, cfg.observation)).expect("serialisable"),
        ),
        (
            "mmots.obs_names.evader".to_string(),
            serde_json::to_string(&obs_names(Role::Evader, k, cfg.observation)).expect("serialisable"),
        ),
        ("mmots.policy.pursuer".to_string(), policy_name(policies.pursuer).to_string()),
        ("mmots.policy.evader".to_string(), policy_name(policies.evader).to_string()),
        ("mmots.seed".to_string(), seed.to_string()),
        ("mmots.episodes".to_string(), episodes.to_string()),
        ("mmots.detection_radius_m".to_string(), format!("{:.6}", env.detection_radius())),
        ("mmots.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
    ]
}

/// The Parquet row of a step record whose return-to-go is `rtg`, in a game whose reward weights
/// are `weights`.
pub fn row<'a>(episode: u32, r: &StepRecord<'a>, rtg: f64, dt: f64, weights: &RewardConfig) -> Row<'a> {
    Row {
        episode,
        agent: r.agent as u16,
        role: r.role.as_str(),
        step: r.step,
        t: r.step as f64 * dt,
        x: r.state.eta.x,
        y: r.state.eta.y,
        heading: r.state.eta.z,
        surge: r.state.nu.x,
        sway: r.state.nu.y,
        yaw_rate: r.state.nu.z,
        current_x: r.current.x,
        current_y: r.current.y,
        obs: r.obs,
        action_v: r.action.v,
        action_w: r.action.w,
        reward: r.reward,
        return_to_go: rtg,
        terminated: r.terminated,
        truncated: r.truncated,
        end_reason: r.info.end.map(EndReason::as_str),
        captures: r.info.captures,
        clearance: r.info.clearance,
        reward_terms: weights.weighted(&r.info.terms),
        final_obs: r.final_obs,
    }
}

/// Play `episodes` episodes from `seed` and write them to `out`; `each` sees every record
/// and `done` every episode's summary. Returns the rows written.
#[allow(clippy::too_many_arguments)]
pub fn write_rollout(
    cfg: &ScenarioConfig,
    policies: &PolicySet,
    episodes: u32,
    seed: u64,
    out: &Path,
    mut each: impl FnMut(u32, &StepRecord<'_>),
    mut done: impl FnMut(u32, &EpisodeSummary) -> Result<(), String>,
) -> Result<u64, String> {
    let mut env = Env::new(cfg.clone()).map_err(|e| e.to_string())?;
    let mut w =
        TrajectoryWriter::create(out, metadata(cfg, &env, policies, seed, episodes)).map_err(|e| e.to_string())?;
    let mut buf = Buffers::default();
    // An episode's records wait here until its returns-to-go are known.
    let mut pending: Vec<StepRecord<'static>> = Vec::new();
    let mut obs: Vec<f32> = Vec::new();
    let mut ranges: Vec<(usize, usize)> = Vec::new();
    // Final observations, by record index (only a vehicle's last record has one).
    let mut finals: Vec<(usize, Vec<f32>)> = Vec::new();
    for ep in 0..episodes {
        let s = seed.wrapping_add(ep as u64);
        let mut pols = policies.build(&env, s)?;
        pending.clear();
        obs.clear();
        ranges.clear();
        finals.clear();
        let summary = run_episode(&mut env, &mut pols, s, &mut buf, |r| {
            each(ep, r);
            ranges.push((obs.len(), r.obs.len()));
            obs.extend_from_slice(r.obs);
            if let Some(f) = r.final_obs {
                finals.push((pending.len(), f.to_vec()));
            }
            pending.push(StepRecord { obs: &[], final_obs: None, ..*r });
            Ok(())
        })
        .map_err(|e| format!("episode {ep} (seed {s}): {e}"))?;
        // eq 35: each vehicle's reverse cumulative sum of rewards within the episode.
        let n = env.n_agents();
        let mut rtg: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let rewards: Vec<f64> = pending.iter().filter(|r| r.agent == i).map(|r| r.reward).collect();
                mmots_traj::returns_to_go(&rewards)
            })
            .collect();
        let mut next = vec![0usize; n];
        let mut finals_iter = finals.iter().peekable();
        for (j, (r, &(off, len))) in pending.iter().zip(&ranges).enumerate() {
            let k = next[r.agent];
            next[r.agent] += 1;
            let final_obs = finals_iter.next_if(|(at, _)| *at == j).map(|(_, f)| f.as_slice());
            let rec = StepRecord { obs: &obs[off..off + len], final_obs, ..*r };
            w.push(&row(ep, &rec, rtg[r.agent][k], cfg.dt, &cfg.reward)).map_err(|e| e.to_string())?;
        }
        rtg.clear();
        done(ep, &summary)?;
    }
    w.finish().map_err(|e| e.to_string())
}

/// Take `key` out of a params object.
pub(crate) fn take(params: &Value, key: &str) -> Result<(Value, Option<Value>), ParamError> {
    let mut m: Map<String, Value> = match params {
        Value::Object(m) => m.clone(),
        Value::Null => Map::new(),
        other => return Err(ParamError::new("", format!("expected a mapping, found {other}"))),
    };
    let v = m.remove(key);
    Ok((Value::Object(m), v))
}

/// The `rollout` kind; with a [`ModelLoader`] it plays trained policies here, without one
/// their instances are isolated (they run in the worker, whose kind has one).
#[derive(Default, Clone)]
pub struct RolloutKind {
    /// Opens the `model` input.
    pub loader: Option<std::sync::Arc<dyn ModelLoader>>,
    /// The trained policies' names a `model` input may hold.
    pub trained: Vec<&'static str>,
}

/// The policies of a game, with the `model` input when it has one.
pub(crate) fn policy_set(
    ctx: &StageContext<'_>,
    game: &Game,
    loader: Option<&dyn ModelLoader>,
) -> Result<PolicySet, StageError> {
    let model = match ctx.inputs.get("model") {
        Some(_) => {
            let loader = loader.ok_or("this process cannot open a trained model (it runs in the worker)")?;
            Some(loader.open(ctx.input("model")?)?)
        }
        None if game.needs_model() => {
            return Err(StageError::new(format!("policy '{}' needs a `model` input", game.policy.name()))
                .at_path("inputs.model"))
        }
        None => None,
    };
    Ok(PolicySet { pursuer: game.policy, evader: game.evader(), model })
}

fn parse(params: &Value, trained: &[&str]) -> Result<(Game, Option<String>), ParamError> {
    let (rest, dataset) = take(params, "dataset")?;
    let game: Game = serde_json::from_value(rest).map_err(ParamError::from_serde)?;
    game.check(trained)?;
    let dataset = match dataset {
        None | Some(Value::Null) => None,
        Some(Value::String(s))
            if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') =>
        {
            Some(s)
        }
        Some(other) => {
            return Err(ParamError::new(
                "dataset",
                format!("expected a name of letters, digits, '-' or '_', found {other}"),
            ))
        }
    };
    Ok((game, dataset))
}

impl StageKind for RolloutKind {
    /// Episodes of a policy to Parquet.
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "2G", "4h")
    }
    fn name(&self) -> &'static str {
        "rollout"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[DATA, DATASET_JSON]
    }
    fn version(&self) -> u32 {
        // v2: the return_to_go column; v3: the final_obs column (each vehicle's observation
        // after its last step, which an offline-RL data set such as Minari's needs) and the
        // reward's weighted terms (reward_collision, _approach, _capture, _vortex).
        3
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [mmots_pipeline::InputSpec] {
        &[
            mmots_pipeline::InputSpec { name: "scenario", all: false, optional: false },
            mmots_pipeline::InputSpec { name: "model", all: false, optional: true },
        ]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        let (game, dataset) = parse(params, &self.trained)?;
        let mut v = serde_json::to_value(&game).expect("serialisable");
        v["dataset"] = json!(dataset);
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
        let (game, dataset) = parse(ctx.params, &self.trained)?;
        let cfg = game.apply(read_scenario(ctx)?)?;
        let mut rows_by_ep = 0u64;
        let set = policy_set(ctx, &game, self.loader.as_deref())?;
        let rows = write_rollout(
            &cfg,
            &set,
            game.episodes,
            ctx.seed,
            &ctx.out_dir.join(DATA.name),
            |_, _| rows_by_ep += 1,
            |ep, s| {
                if ctx.cancelled() {
                    return Err("cancelled".into());
                }
                let pr: f64 = s.rewards[..cfg.pursuers].iter().sum();
                ctx.progress.inc(1, &format!("episode {ep}: pursuer reward {pr:.1}"));
                Ok(())
            },
        )?;
        debug_assert_eq!(rows, rows_by_ep);
        let schema: Vec<Value> = mmots_traj::schema()
            .fields()
            .iter()
            .map(|f| json!({"name": f.name(), "type": f.data_type().to_string()}))
            .collect();
        // The policy's training reward, for the registry and the offline stages.
        let training = match set.model.as_ref().and_then(|m| m.training(game.policy)) {
            Some((episode, reward)) => json!({"episode": episode, "pursuer_reward": reward}),
            None => Value::Null,
        };
        let about = json!({
            "dataset": dataset,
            "policy": {"pursuer": policy_name(game.policy), "evader": policy_name(game.evader())},
            "training": training.clone(),
            "seeds": {"first": ctx.seed, "last": ctx.seed + game.episodes as u64 - 1},
            "episodes": game.episodes,
            "rows": rows,
            "pursuers": cfg.pursuers,
            "stage": cfg.stage,
            "scenario": cfg.name,
        });
        std::fs::write(ctx.out_dir.join(DATASET_JSON.name), serde_json::to_vec_pretty(&about).expect("serialisable"))
            .map_err(|e| e.to_string())?;
        let datasets = dataset
            .map(|name| DatasetOut {
                name,
                files: vec![DATA.name.into(), DATASET_JSON.name.into()],
                rows,
                episodes: game.episodes as u64,
                schema: Value::Array(schema),
                info: json!({
                    "scenario": cfg,
                    "policy": {"pursuer": policy_name(game.policy), "evader": policy_name(game.evader())},
                    "training": training,
                    "seeds": {"first": ctx.seed, "last": ctx.seed + game.episodes as u64 - 1},
                    "pursuers": cfg.pursuers,
                    "stage": cfg.stage,
                }),
            })
            .into_iter()
            .collect();
        Ok(StageOutput { datasets })
    }
}
