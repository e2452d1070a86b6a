//! The `maisac` stage (paper section V-B, Algorithm 1 lines 1-17): one SAC per vehicle in the
//! stage-1 game (by default 2 pursuers each chasing its own slow evader, which respawns on
//! capture). Writes the per-episode rewards (`history.csv`, for Figs 3-6), the expert
//! checkpoint (the episode with the highest total pursuer reward, as in the paper), the
//! suboptimal one (the checkpoint after episode floor(suboptimal_at x (episodes - 1)), early in
//! training; default 20 %), one safetensors file per vehicle each, and `model.json`.
//!
//! With `select`, the expert is instead the candidate checkpoint (every `every`-th episode,
//! and every episode that sets a new training record) with the highest mean pursuer reward
//! over `episodes` games of the data-collection game for each number of pursuers in
//! `pursuers` (the `selection` input's scenario against the scripted evader), played on seeds
//! of their own; `selection.csv` lists the candidates.

use std::fmt::Write;
use std::path::Path;

use mmots_learn::maisac::{train_resumable, Learners, MaisacConfig, Shaping};
use mmots_learn::sac::SacConfig;
use mmots_pipeline::{InputSpec, ParamError, StageContext, StageKind, StageOutput};
use mmots_sim::{Env, Role};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::policy::ModelCard;
use crate::scenario::read_scenario;

/// Parameters of a MAISAC run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaisacParams {
    /// Replicate index: trainings that differ only in it use different seeds (spec seed + 7919
    /// x replicate), so a sweep over it gives independent runs that one report can gather
    /// (a sweep over `seed` gives each its own report).
    #[serde(default)]
    pub replicate: u32,
    /// Training episodes (Table I: 140).
    pub episodes: u32,
    /// Random-action steps before learning starts.
    #[serde(default = "d_warmup")]
    pub warmup: usize,
    /// Batch size (Table I: 256).
    #[serde(default = "d_batch")]
    pub batch: usize,
    /// Replay capacity per vehicle (Table I: 5e5).
    #[serde(default = "d_replay")]
    pub replay: usize,
    /// Hidden width (Table I: 256).
    #[serde(default = "d_hidden")]
    pub hidden: i64,
    /// Learning rate (Table I: 3e-4).
    #[serde(default = "d_lr")]
    pub lr: f64,
    /// Reward multiplier before the replay buffer.
    #[serde(default = "d_scale")]
    pub reward_scale: f64,
    /// Pursuers, each with its own evader in stage 1 (Table I: 2).
    #[serde(default = "d_pursuers")]
    pub pursuers: usize,
    /// Stage of the game (default 1).
    #[serde(default = "d_stage")]
    pub stage: u8,
    /// Step limit (default: the scenario's; Table I: 6000).
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// Largest evader speed (stage 1's evaders are slow; default 1 m/s).
    #[serde(default = "d_evader")]
    pub evader_v_max: f64,
    /// Where in training the suboptimal checkpoint is taken, as a fraction of the episodes.
    #[serde(default = "d_sub")]
    pub suboptimal_at: f64,
    /// Whether the evaders learn too (default, as in the paper); when false they play the
    /// scripted evader and the model holds the pursuers only.
    #[serde(default = "d_true")]
    pub learn_evaders: bool,
    /// Pick the expert by playing candidate checkpoints (default: by training reward, as in
    /// the paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub select: Option<Selection>,
    /// Games played side by side with one actor pass (default 1, the paper's).
    #[serde(default = "d_games", skip_serializing_if = "is_one")]
    pub games: usize,
    /// Updates of every vehicle per environment step of one game (default 1, the paper's).
    #[serde(default = "d_utd", skip_serializing_if = "is_one_f")]
    pub utd: f64,
    /// How many of the `games` are stage-2 games of the training scenario (all pursuers on one
    /// evader of `stage2_evader_v_max`; default 0). Needs `learn_evaders: false`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub stage2_games: usize,
    /// Largest speed of the stage-2 games' evader (default 2 m/s, the data sets' game).
    #[serde(default = "d_evader2", skip_serializing_if = "is_two")]
    pub stage2_evader_v_max: f64,
    /// Training-only reward terms ([`Shaping`]; default none: eq 22 as the paper has it;
    /// docs/model.md, "Training levers"). Histories, data sets and evaluations keep eq 22's.
    #[serde(default, skip_serializing_if = "Shaping::is_default")]
    pub shaping: Shaping,
}

fn d_games() -> usize {
    1
}
fn d_utd() -> f64 {
    1.0
}
fn d_evader2() -> f64 {
    2.0
}
fn is_two(v: &f64) -> bool {
    *v == 2.0
}
fn is_zero(v: &usize) -> bool {
    *v == 0
}
fn is_one(v: &usize) -> bool {
    *v == 1
}
fn is_one_f(v: &f64) -> bool {
    *v == 1.0
}

/// How the expert is picked when it is picked by playing (the `select` parameter).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Every `every`-th episode's checkpoint is a candidate (besides every training record).
    pub every: u32,
    /// Games each candidate plays.
    pub episodes: u32,
    /// Numbers of pursuers: each candidate plays `episodes` games with each (default [2], the
    /// data sets' number); the score is the mean pursuer reward over all of them.
    #[serde(default = "d_select_pursuers")]
    pub pursuers: Vec<usize>,
    /// Step limit of those games (default: the scenario's).
    #[serde(default)]
    pub max_steps: Option<u32>,
}

/// Seeds of the selection games: game i uses the stage seed + this + i, apart from the
/// evaluations' (`evaluate::SEED_OFFSET`) and the rollouts' (from 0).
pub const SELECTION_SEED_OFFSET: u64 = 2_000_000;

fn d_warmup() -> usize {
    1000
}
fn d_batch() -> usize {
    256
}
fn d_replay() -> usize {
    500_000
}
fn d_hidden() -> i64 {
    256
}
fn d_lr() -> f64 {
    3e-4
}
fn d_scale() -> f64 {
    0.01
}
fn d_pursuers() -> usize {
    2
}
fn d_select_pursuers() -> Vec<usize> {
    vec![2]
}
fn d_stage() -> u8 {
    1
}
fn d_evader() -> f64 {
    1.0
}
fn d_sub() -> f64 {
    0.2
}
fn d_true() -> bool {
    true
}

/// The checks that MAISAC and IPPO share: the game they train in and the common settings.
#[allow(clippy::too_many_arguments)]
fn check_training(
    episodes: u32,
    hidden: i64,
    lr: f64,
    reward_scale: f64,
    pursuers: usize,
    stage: u8,
    evader_v_max: f64,
) -> Result<(), ParamError> {
    let checks: [(&str, bool, String); 7] = [
        ("episodes", (1..=100_000).contains(&episodes), format!("expected 1..=100000, found {episodes}")),
        ("hidden", (1..=4096).contains(&hidden), format!("expected 1..=4096, found {hidden}")),
        ("lr", lr.is_finite() && lr > 0.0 && lr < 1.0, format!("expected 0 < lr < 1, found {lr}")),
        (
            "reward_scale",
            reward_scale.is_finite() && reward_scale > 0.0,
            format!("expected a positive number, found {reward_scale}"),
        ),
        ("pursuers", (1..=16).contains(&pursuers), format!("expected 1..=16, found {pursuers}")),
        ("stage", (1..=2).contains(&stage), format!("expected 1 or 2, found {stage}")),
        (
            "evader_v_max",
            evader_v_max.is_finite() && evader_v_max > 0.0 && evader_v_max <= 20.0,
            format!("expected 0 < v <= 20 m/s, found {evader_v_max}"),
        ),
    ];
    first_failure(checks)
}

/// The first failed check as an error naming its key.
fn first_failure<const N: usize>(checks: [(&str, bool, String); N]) -> Result<(), ParamError> {
    match checks.into_iter().find(|c| !c.1) {
        Some((k, _, msg)) => Err(ParamError::new(k, msg)),
        None => Ok(()),
    }
}

fn parse(params: &Value) -> Result<MaisacParams, ParamError> {
    let p: MaisacParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    check_training(p.episodes, p.hidden, p.lr, p.reward_scale, p.pursuers, p.stage, p.evader_v_max)?;
    first_failure([
        ("batch", (1..=65_536).contains(&p.batch), format!("expected 1..=65536, found {}", p.batch)),
        ("replay", p.replay >= p.batch && p.replay <= 50_000_000, format!("expected batch..=5e7, found {}", p.replay)),
        ("suboptimal_at", (0.0..=1.0).contains(&p.suboptimal_at), format!("expected 0..=1, found {}", p.suboptimal_at)),
        ("games", (1..=256).contains(&p.games), format!("expected 1..=256, found {}", p.games)),
        ("utd", p.utd.is_finite() && p.utd > 0.0 && p.utd <= 64.0, format!("expected 0 < utd <= 64, found {}", p.utd)),
    ])?;
    p.shaping.check().map_err(|(k, m)| ParamError::new(format!("shaping.{k}"), m))?;
    first_failure([
        (
            "stage2_games",
            p.stage2_games <= p.games && (p.stage2_games == 0 || !p.learn_evaders),
            format!("expected at most `games` ({}), with learn_evaders: false; found {}", p.games, p.stage2_games),
        ),
        (
            "stage2_evader_v_max",
            p.stage2_evader_v_max.is_finite() && p.stage2_evader_v_max > 0.0 && p.stage2_evader_v_max <= 20.0,
            format!("expected 0 < v <= 20 m/s, found {}", p.stage2_evader_v_max),
        ),
    ])?;
    if let Some(sel) = &p.select {
        first_failure([
            ("select.every", (1..=100_000).contains(&sel.every), format!("expected 1..=100000, found {}", sel.every)),
            (
                "select.episodes",
                (1..=10_000).contains(&sel.episodes),
                format!("expected 1..=10000, found {}", sel.episodes),
            ),
            (
                "select.pursuers",
                !sel.pursuers.is_empty() && sel.pursuers.iter().all(|n| (1..=16).contains(n)),
                format!("expected a list of numbers in 1..=16, found {:?}", sel.pursuers),
            ),
            ("select.max_steps", sel.max_steps != Some(0), "expected at least 1".to_string()),
        ])?;
    }
    Ok(p)
}

/// The `maisac` kind.
pub struct MaisacKind;

impl StageKind for MaisacKind {
    /// A training: Table I's scale runs for hours (the `paper` profile sets its own).
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "24h")
    }
    fn name(&self) -> &'static str {
        "maisac"
    }
    fn version(&self) -> u32 {
        // 2: one actor pass over (s, s') per update and the soft update as a lerp.
        // 3: torch's draws seeded per draw (`mmots_learn::draw`), so trainings run at once.
        // 4: the vehicles of a role as one batched ensemble, every one updated every step.
        // 5: the fused Adam (`mmots_learn::optim`); `select.pursuers` a list.
        // 6: history.csv has captures, penalty steps, contact ends and the reward by term;
        //    `games`, `utd` and `shaping`.
        // 7: history.csv says the stage of each game (`stage2_games`).
        // 8: with several games, the step runs beside the updates, which draw before it.
        8
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "scenario", all: false, optional: false },
            InputSpec { name: "selection", all: false, optional: true },
        ]
    }
    fn resolve(&self, params: &Value, _: &Value) -> Result<Value, ParamError> {
        Ok(serde_json::to_value(parse(params)?).expect("serialisable"))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn required_inputs(&self, params: &Value) -> Vec<&'static str> {
        if params.get("select").is_some_and(|v| !v.is_null()) {
            vec!["scenario", "selection"]
        } else {
            vec!["scenario"]
        }
    }
    fn work_units(&self, params: &Value) -> u64 {
        params["episodes"].as_u64().unwrap_or(1)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, String> {
        let p = parse(ctx.params).map_err(|e| format!("{}: {}", e.path, e.message))?;
        let (cfg, mut env) = training_env(ctx, p.stage, p.pursuers, p.evader_v_max, p.max_steps)?;
        let names = env.agent_names();
        let np = cfg.pursuers;
        let mc = MaisacConfig {
            sac: SacConfig { hidden: p.hidden, lr: p.lr, ..SacConfig::default() },
            episodes: p.episodes,
            warmup: p.warmup,
            batch: p.batch,
            replay: p.replay,
            reward_scale: p.reward_scale,
            learn_evaders: p.learn_evaders,
            games: p.games,
            utd: p.utd,
            shaping: p.shaping,
            stage2_games: p.stage2_games,
            stage2_evader_v_max: p.stage2_evader_v_max,
        };
        let learners = if p.learn_evaders { env.n_agents() } else { np };
        let sub_ep = (p.suboptimal_at * (p.episodes - 1) as f64).floor() as u32;
        let out = ctx.out_dir;
        let mut picker = match &p.select {
            Some(sel) => Some(Picker::new(ctx, sel)?),
            None => None,
        };
        let mut st = Kept { best: None, sub: None, csv: history_header(&names) };
        // Go on from a checkpoint of this key, if a killed run left one.
        let ck = Checkpoint::new(ctx.checkpoint);
        let resume = ck.latest();
        if let Some(dir) = &resume {
            let tried = ck.restore(dir, out, &mut st)?;
            if let (Some(pk), Some((tried, best))) = (picker.as_mut(), tried) {
                pk.tried = tried;
                pk.best = best;
            }
        }
        let st = std::cell::RefCell::new(st);
        let picker = std::cell::RefCell::new(picker);
        let save = |prefix: &str, agents: &Learners| -> Result<(), String> {
            for (i, n) in names.iter().enumerate().take(agents.len()) {
                agents.save_actor(i, &out.join(format!("{prefix}-{n}.safetensors"))).map_err(|e| e.to_string())?;
            }
            Ok(())
        };
        let mut rate = UpdateRate::new(p.warmup, learners, p.utd);
        let every = checkpoint_interval();
        let mut last_checkpoint = std::time::Instant::now();
        let round_end = |snap: &mmots_learn::maisac::TrainSnapshot<'_>| -> Result<(), String> {
            // Interrupted (Ctrl-C, or the SIGTERM of a cluster's time limit): a checkpoint
            // first, so that the next run loses nothing.
            let cancelled = ctx.cancelled();
            if snap.episodes_done() >= p.episodes || (!cancelled && last_checkpoint.elapsed() < every) {
                return Ok(());
            }
            let pk = picker.borrow();
            ck.write(snap, out, &st.borrow(), pk.as_ref().map(|p| (&p.tried, p.best)))?;
            last_checkpoint = std::time::Instant::now();
            if cancelled {
                return Err(format!("cancelled; checkpoint after {} episodes kept", snap.episodes_done()));
            }
            Ok(())
        };
        if let Some(dir) = &resume {
            eprintln!("[mmots] {}: resuming from the checkpoint {}", ctx.instance, dir.display());
        }
        train_resumable(
            &mut env,
            &mc,
            run_seed(ctx.seed, p.replicate),
            resume.as_ref().map(|d| d.join("learn")).as_deref(),
            round_end,
            |rec, agents| {
                let mut st = st.borrow_mut();
                let (sps, ups) = rate.episode(rec.steps);
                let pr = history_row(&mut st.csv, rec, np);
                let record = st.best.is_none_or(|(_, b)| pr > b);
                if record {
                    st.best = Some((rec.episode, pr));
                }
                match picker.borrow_mut().as_mut() {
                    None if record => save("expert", agents)?,
                    None => {}
                    Some(pk) => {
                        let candidate = record || (rec.episode + 1) % pk.sel.every == 0;
                        if candidate && pk.try_candidate(rec.episode, pr, agents, np.min(agents.len()))? {
                            save("expert", agents)?;
                        }
                    }
                }
                if rec.episode == sub_ep {
                    st.sub = Some((rec.episode, pr));
                    save("suboptimal", agents)?;
                }
                ctx.progress.inc(
                    1,
                    &format!(
                        "episode {}: pursuer reward {pr:.1}; so far {sps:.0} steps/s, {ups:.0} updates/s",
                        rec.episode
                    ),
                );
                Ok(())
            },
        )?;
        let Kept { best, sub, csv } = st.into_inner();
        let picker = picker.into_inner();
        let (expert, selection) = match picker {
            None => (best.expect("at least one episode"), None),
            Some(pk) => {
                std::fs::write(out.join("selection.csv"), pk.csv()).map_err(|e| e.to_string())?;
                pk.finish()
            }
        };
        let card = ModelCard {
            agents: (0..learners).map(|i| (names[i].clone(), env.role(i))).collect(),
            obs_dims: (0..learners).map(|i| env.obs_size(env.role(i))).collect(),
            hidden: p.hidden,
            expert,
            suboptimal: sub.expect("the suboptimal episode is within training"),
            selection,
        };
        let _ = Role::Pursuer;
        std::fs::write(out.join("history.csv"), csv).map_err(|e| e.to_string())?;
        std::fs::write(out.join("model.json"), serde_json::to_vec_pretty(&card).expect("serialisable"))
            .map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

/// What the `maisac` kind keeps between episodes besides the training itself.
struct Kept {
    /// (episode, training reward) of the best episode so far.
    best: Option<(u32, f64)>,
    /// The suboptimal checkpoint's (episode, training reward).
    sub: Option<(u32, f64)>,
    /// history.csv so far.
    csv: String,
}

/// Seconds between two checkpoints of a training: `MMOTS_CHECKPOINT_SECS` (0: after every
/// round of games), else 300. Checkpoints never change an artifact's bytes, so this is not
/// part of any key.
fn checkpoint_interval() -> std::time::Duration {
    let secs = std::env::var("MMOTS_CHECKPOINT_SECS").ok().and_then(|v| v.parse::<u64>().ok()).unwrap_or(300);
    std::time::Duration::from_secs(secs)
}

/// A training's checkpoints in the folder the pipeline gives the key: `state/` is the last
/// complete one (`learn/` the training's state, `kept.json` the kind's, `out/` the files
/// written so far, `complete` last); a new one is written beside it and renamed over it.
struct Checkpoint<'a> {
    dir: &'a Path,
}

type Tried = Vec<(u32, f64, f64)>;

impl<'a> Checkpoint<'a> {
    fn new(dir: &'a Path) -> Self {
        Self { dir }
    }

    /// The last complete checkpoint, if any (`state/`, or an `old.*` left by a crash between
    /// two renames).
    fn latest(&self) -> Option<std::path::PathBuf> {
        let state = self.dir.join("state");
        if state.join("complete").is_file() {
            return Some(state);
        }
        std::fs::read_dir(self.dir).ok()?.flatten().map(|e| e.path()).find(|p| {
            p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("old.")) && p.join("complete").is_file()
        })
    }

    fn write(
        &self,
        snap: &mmots_learn::maisac::TrainSnapshot<'_>,
        out: &Path,
        kept: &Kept,
        picker: Option<(&Tried, Option<usize>)>,
    ) -> Result<(), String> {
        let err = |p: &Path, e: std::io::Error| format!("checkpoint {}: {e}", p.display());
        let tmp = self.dir.join(format!("tmp.{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(tmp.join("learn")).map_err(|e| err(&tmp, e))?;
        std::fs::create_dir_all(tmp.join("out")).map_err(|e| err(&tmp, e))?;
        snap.write(&tmp.join("learn"))?;
        let bits = |x: Option<(u32, f64)>| x.map(|(e, r)| (e, r.to_bits()));
        let json = serde_json::json!({
            "best": bits(kept.best),
            "sub": bits(kept.sub),
            "csv": kept.csv,
            "picker": picker.map(|(t, b)| serde_json::json!({
                "tried": t.iter().map(|(e, a, c)| (*e, a.to_bits(), c.to_bits())).collect::<Vec<_>>(),
                "best": b,
            })),
        });
        std::fs::write(tmp.join("kept.json"), serde_json::to_vec(&json).expect("serialisable"))
            .map_err(|e| err(&tmp, e))?;
        for e in std::fs::read_dir(out).map_err(|e| err(out, e))?.flatten() {
            std::fs::copy(e.path(), tmp.join("out").join(e.file_name())).map_err(|x| err(&e.path(), x))?;
        }
        std::fs::write(tmp.join("complete"), format!("{} episodes\n", snap.episodes_done()))
            .map_err(|e| err(&tmp, e))?;
        let state = self.dir.join("state");
        let old = self.dir.join(format!("old.{}", std::process::id()));
        if state.exists() {
            std::fs::rename(&state, &old).map_err(|e| err(&state, e))?;
        }
        std::fs::rename(&tmp, &state).map_err(|e| err(&tmp, e))?;
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    }

    /// Put the files and the kind's state of checkpoint `dir` back; the selection's candidates
    /// if it had a selection.
    #[allow(clippy::type_complexity)]
    fn restore(&self, dir: &Path, out: &Path, kept: &mut Kept) -> Result<Option<(Tried, Option<usize>)>, String> {
        let bad = |m: String| format!("checkpoint {}: {m}", dir.display());
        for e in std::fs::read_dir(dir.join("out")).map_err(|e| bad(e.to_string()))?.flatten() {
            std::fs::copy(e.path(), out.join(e.file_name())).map_err(|e| bad(e.to_string()))?;
        }
        let text = std::fs::read(dir.join("kept.json")).map_err(|e| bad(e.to_string()))?;
        let v: Value = serde_json::from_slice(&text).map_err(|e| bad(format!("kept.json: {e}")))?;
        let pair = |v: &Value| -> Option<(u32, f64)> {
            let a = v.as_array()?;
            Some((a.first()?.as_u64()? as u32, f64::from_bits(a.get(1)?.as_u64()?)))
        };
        kept.best = pair(&v["best"]);
        kept.sub = pair(&v["sub"]);
        kept.csv = v["csv"].as_str().ok_or_else(|| bad("kept.json: no csv".into()))?.to_string();
        let picker = v.get("picker").filter(|p| !p.is_null()).map(|p| {
            let tried = p["tried"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|t| {
                            let t = t.as_array()?;
                            Some((
                                t.first()?.as_u64()? as u32,
                                f64::from_bits(t.get(1)?.as_u64()?),
                                f64::from_bits(t.get(2)?.as_u64()?),
                            ))
                        })
                        .collect()
                })
                .unwrap_or_default();
            (tried, p["best"].as_u64().map(|b| b as usize))
        });
        Ok(picker)
    }
}

/// Environment steps and SAC updates per second of training so far, for the progress line:
/// `utd` updates per learning vehicle per game step once the warm-up is over. Wall-clock time
/// (the selection's games included); it reaches no artifact.
struct UpdateRate {
    warmup: usize,
    learners: usize,
    utd: f64,
    steps: usize,
    since: std::time::Instant,
}

impl UpdateRate {
    fn new(warmup: usize, learners: usize, utd: f64) -> Self {
        Self { warmup, learners, utd, steps: 0, since: std::time::Instant::now() }
    }

    /// (steps/s, updates/s) since the start, after an episode of `steps` steps.
    fn episode(&mut self, steps: u32) -> (f64, f64) {
        self.steps += steps as usize;
        let updates = self.steps.saturating_sub(self.warmup) as f64 * self.utd * self.learners as f64;
        let t = self.since.elapsed().as_secs_f64().max(1e-9);
        (self.steps as f64 / t, updates / t)
    }
}

/// Plays candidate checkpoints in the data-collection game and keeps the best (`select`).
struct Picker<'s> {
    sel: &'s Selection,
    /// One game per number of pursuers, with its scripted evaders.
    games: Vec<(Env, Vec<Box<dyn mmots_sim::Policy + Send>>)>,
    seed: u64,
    /// (episode, training reward, selection score) per candidate, in training order.
    tried: Vec<(u32, f64, f64)>,
    best: Option<usize>,
}

impl<'s> Picker<'s> {
    fn new(ctx: &StageContext<'_>, sel: &'s Selection) -> Result<Self, String> {
        let base = crate::scenario::read_scenario_from(ctx, "selection")?;
        let games = sel
            .pursuers
            .iter()
            .map(|&np| {
                let mut cfg = base.clone();
                cfg.pursuers = np;
                if let Some(m) = sel.max_steps {
                    cfg.max_steps = m;
                }
                cfg.validate().map_err(|e| format!("select: {e}"))?;
                let env = Env::new(cfg).map_err(|e| e.to_string())?;
                let evader =
                    (np..env.n_agents()).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(env.role(i), 0)).collect();
                Ok((env, evader))
            })
            .collect::<Result<_, String>>()?;
        Ok(Self { sel, games, seed: ctx.seed.wrapping_add(SELECTION_SEED_OFFSET), tried: vec![], best: None })
    }

    /// Play the pursuers' actors (pursuer k drives with actor k mod their number, by its mean
    /// action) against the scripted evader; true when they are the best so far. Game g of
    /// every number of pursuers starts from the same seed.
    fn try_candidate(
        &mut self,
        episode: u32,
        training_reward: f64,
        learners: &Learners,
        trained_pursuers: usize,
    ) -> Result<bool, String> {
        let actors: Vec<mmots_learn::sac::Actor> =
            (0..trained_pursuers).map(|i| learners.actor(i)).collect::<Result<_, _>>().map_err(|e| e.to_string())?;
        let mut total = 0.0;
        for (env, evader) in self.games.iter_mut() {
            let np = env.config().pursuers;
            let mut acts = vec![mmots_sim::Action::default(); env.n_agents()];
            for g in 0..self.sel.episodes {
                let seed = self.seed.wrapping_add(g as u64);
                let fail = |e: mmots_sim::Error| format!("select: game {g} with {np} pursuers (seed {seed}): {e}");
                env.reset_in_place(seed).map_err(fail)?;
                for e in evader.iter_mut() {
                    e.reset(seed);
                }
                while env.running() {
                    for (i, act) in acts.iter_mut().enumerate() {
                        if !env.active(i) {
                            continue;
                        }
                        *act = if i < np {
                            // The stand-alone actor, as the rollouts and evaluations load it.
                            let a = actors[i % trained_pursuers].act(env.obs(i));
                            mmots_learn::maisac::to_command(&a, env.limits(env.role(i)))
                        } else {
                            evader[i - np].act(env, i)
                        };
                    }
                    env.step_in_place(&acts).map_err(fail)?;
                    total += env.rewards()[..np].iter().sum::<f64>();
                }
            }
        }
        let score = total / (self.sel.episodes as usize * self.games.len()) as f64;
        self.tried.push((episode, training_reward, score));
        let better = self.best.is_none_or(|b| score > self.tried[b].2);
        if better {
            self.best = Some(self.tried.len() - 1);
        }
        Ok(better)
    }

    fn csv(&self) -> String {
        let mut s = String::from("episode,training_reward,selection_reward\n");
        for (e, t, r) in &self.tried {
            let _ = writeln!(s, "{e},{t:.6},{r:.6}");
        }
        s
    }

    /// The expert (episode, training reward) and the card's record of the selection.
    fn finish(self) -> ((u32, f64), Option<crate::policy::SelectionCard>) {
        let b = self.best.expect("the first episode is a candidate");
        let (e, t, r) = self.tried[b];
        let card = crate::policy::SelectionCard {
            episodes: self.sel.episodes,
            pursuers: self.sel.pursuers.clone(),
            seed_offset: SELECTION_SEED_OFFSET,
            candidates: self.tried.len(),
            expert_reward: r,
        };
        ((e, t), Some(card))
    }
}

/// Parameters of an IPPO run (the baseline of Fig 3): the game of a MAISAC run and PPO's own
/// settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IppoParams {
    /// Replicate index: trainings that differ only in it use different seeds (spec seed + 7919
    /// x replicate), so a sweep over it gives independent runs that one report can gather
    /// (a sweep over `seed` gives each its own report).
    #[serde(default)]
    pub replicate: u32,
    /// Training episodes.
    pub episodes: u32,
    /// Hidden width.
    #[serde(default = "d_hidden")]
    pub hidden: i64,
    /// Learning rate.
    #[serde(default = "d_lr")]
    pub lr: f64,
    /// Reward multiplier.
    #[serde(default = "d_scale")]
    pub reward_scale: f64,
    /// Steps of one vehicle per rollout.
    #[serde(default = "d_horizon")]
    pub horizon: usize,
    /// Epochs per rollout.
    #[serde(default = "d_epochs")]
    pub epochs: usize,
    /// Minibatch size.
    #[serde(default = "d_minibatch")]
    pub minibatch: usize,
    /// Pursuers (stage 1: each with its own evader).
    #[serde(default = "d_pursuers")]
    pub pursuers: usize,
    /// Stage of the game.
    #[serde(default = "d_stage")]
    pub stage: u8,
    /// Step limit.
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// Largest evader speed.
    #[serde(default = "d_evader")]
    pub evader_v_max: f64,
}

fn d_horizon() -> usize {
    2048
}
fn d_epochs() -> usize {
    10
}
fn d_minibatch() -> usize {
    64
}

fn parse_ippo(params: &Value) -> Result<IppoParams, ParamError> {
    let p: IppoParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    check_training(p.episodes, p.hidden, p.lr, p.reward_scale, p.pursuers, p.stage, p.evader_v_max)?;
    first_failure([
        ("horizon", (1..=1_000_000).contains(&p.horizon), format!("expected 1..=1000000, found {}", p.horizon)),
        ("epochs", (1..=1000).contains(&p.epochs), format!("expected 1..=1000, found {}", p.epochs)),
        ("minibatch", (1..=65_536).contains(&p.minibatch), format!("expected 1..=65536, found {}", p.minibatch)),
    ])?;
    Ok(p)
}

/// The `ippo` kind: one PPO per vehicle in the game of a MAISAC run; writes `history.csv` in
/// the same format as `maisac` (for Fig 3) and the final weights per vehicle.
pub struct IppoKind;

impl StageKind for IppoKind {
    /// A training, like MAISAC's.
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "24h")
    }
    fn name(&self) -> &'static str {
        "ippo"
    }
    fn version(&self) -> u32 {
        // 2: torch's draws seeded per draw (`mmots_learn::draw`).
        // 3: history.csv has captures, penalty steps, contact ends and the reward by term.
        3
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "scenario", all: false, optional: false }]
    }
    fn resolve(&self, params: &Value, _: &Value) -> Result<Value, ParamError> {
        Ok(serde_json::to_value(parse_ippo(params)?).expect("serialisable"))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn work_units(&self, params: &Value) -> u64 {
        params["episodes"].as_u64().unwrap_or(1)
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, String> {
        let p = parse_ippo(ctx.params).map_err(|e| format!("{}: {}", e.path, e.message))?;
        let (cfg, mut env) = training_env(ctx, p.stage, p.pursuers, p.evader_v_max, p.max_steps)?;
        let names = env.agent_names();
        let pc = mmots_learn::ppo::PpoConfig {
            hidden: p.hidden,
            lr: p.lr,
            reward_scale: p.reward_scale,
            horizon: p.horizon,
            epochs: p.epochs,
            minibatch: p.minibatch,
            ..Default::default()
        };
        let mut csv = history_header(&names);
        let np = cfg.pursuers;
        let mut since = std::time::Instant::now();
        let (agents, _) =
            mmots_learn::ppo::train(&mut env, &pc, p.episodes, run_seed(ctx.seed, p.replicate), |rec, _| {
                if ctx.cancelled() {
                    return Err("cancelled".into());
                }
                let pr = history_row(&mut csv, rec, np);
                // PPO updates once a rollout is full, so the rate is of environment steps
                // (learning included); wall-clock time, for the progress line only.
                let sps = rec.steps as f64 / since.elapsed().as_secs_f64().max(1e-9);
                ctx.progress.inc(1, &format!("episode {}: pursuer reward {pr:.1}, {sps:.0} steps/s", rec.episode));
                since = std::time::Instant::now();
                Ok(())
            })?;
        for (a, n) in agents.iter().zip(&names) {
            a.save(&ctx.out_dir.join(format!("ppo-{n}.safetensors"))).map_err(|e| e.to_string())?;
        }
        std::fs::write(ctx.out_dir.join("history.csv"), csv).map_err(|e| e.to_string())?;
        Ok(StageOutput::default())
    }
}

/// The header of `history.csv`: the episode, its steps, the pursuers' total eq-22 reward, each
/// vehicle's, then the pursuers' captures, penalty steps (eq 18), contact ends, their reward by
/// weighted term and what the training reward added to it.
fn history_header(names: &[String]) -> String {
    let mut csv = String::from("episode,steps,pursuer_reward");
    for n in names {
        let _ = write!(csv, ",{n}");
    }
    csv.push_str(",captures,near_steps,contact_ends,r_collision,r_approach,r_capture,r_vortex,shaping,stage\n");
    csv
}

/// Append one episode to `history.csv`; returns the pursuers' total reward.
fn history_row(csv: &mut String, rec: &mmots_learn::maisac::EpisodeRecord, pursuers: usize) -> f64 {
    let pr: f64 = rec.rewards[..pursuers].iter().sum();
    let _ = write!(csv, "{},{},{pr:.6}", rec.episode, rec.steps);
    for r in &rec.rewards {
        let _ = write!(csv, ",{r:.6}");
    }
    let p = ..pursuers;
    let captures: u32 = rec.captures[p].iter().sum();
    let near: u32 = rec.near_steps[p].iter().sum();
    let contact = rec.ends[p].iter().filter(|e| matches!(**e, "collision" | "boundary" | "vortex")).count();
    let _ = write!(csv, ",{captures},{near},{contact}");
    for k in 0..4 {
        let _ = write!(csv, ",{:.6}", rec.terms[p].iter().map(|t| t[k]).sum::<f64>());
    }
    let _ = writeln!(csv, ",{:.6},{}", rec.shaping[p].iter().sum::<f64>(), rec.stage);
    pr
}

/// The training seed of replicate `r` of a stage with seed `seed`.
fn run_seed(seed: u64, r: u32) -> u64 {
    seed.wrapping_add(7919 * r as u64)
}

/// The game a training stage plays: the input scenario with its stage, pursuers, evader speed
/// and step limit.
fn training_env(
    ctx: &StageContext<'_>,
    stage: u8,
    pursuers: usize,
    evader_v_max: f64,
    max_steps: Option<u32>,
) -> Result<(mmots_sim::ScenarioConfig, Env), String> {
    let mut cfg = read_scenario(ctx)?;
    cfg.stage = stage;
    cfg.pursuers = pursuers;
    cfg.evader.v_max = evader_v_max;
    if let Some(m) = max_steps {
        cfg.max_steps = m;
    }
    cfg.validate().map_err(|e| e.to_string())?;
    let env = Env::new(cfg.clone()).map_err(|e| e.to_string())?;
    Ok((cfg, env))
}
