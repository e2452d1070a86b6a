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
//!
//! The training itself; the kind's contract (params, inputs, version) is
//! `mmots_kinds::maisac`.

use std::fmt::Write;
use std::path::Path;

use mmots_game::scenario::read_scenario;
use mmots_kinds::maisac::{self, IppoParams, MaisacParams, Score, Selection, SELECTION_SEED_OFFSET};
use mmots_learn::maisac::{train_resumable, Learners, MaisacConfig, Shield, ShieldConfig};
use mmots_learn::sac::SacConfig;
use mmots_pipeline::{StageContext, StageError, StageOutput};
use mmots_sim::{Env, Role};
use serde_json::Value;

use crate::policy::ModelCard;

/// The CBF-QP filter as a training shield (`shield`).
struct CbfShield(mmots_safety::SafetyFilter);

impl Shield for CbfShield {
    fn safe(&mut self, env: &Env, i: usize, u: mmots_sim::Action) -> mmots_sim::Action {
        self.0.filter(env, i, u).0
    }
}

/// Train a `maisac` instance.
pub fn run_maisac(p: &MaisacParams, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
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
        shield: p.shield.as_ref().map(|sh| ShieldConfig { penalty: sh.penalty, execute: sh.execute }),
    };
    let mut filter = p.shield.as_ref().map(|sh| CbfShield(mmots_safety::SafetyFilter::new(sh.filter)));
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
        filter.as_mut().map(|f| f as &mut dyn Shield),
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
            std::fs::write(out.join(maisac::SELECTION_CSV.name), pk.csv()).map_err(|e| e.to_string())?;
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
    std::fs::write(out.join(maisac::HISTORY.name), csv).map_err(|e| e.to_string())?;
    std::fs::write(out.join(maisac::MODEL_CARD.name), serde_json::to_vec_pretty(&card).expect("serialisable"))
        .map_err(|e| e.to_string())?;
    Ok(StageOutput::default())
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

type Tried = Vec<(u32, f64, f64, f64)>;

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
                "tried": t.iter().map(|(e, a, c, k)| (*e, a.to_bits(), c.to_bits(), k.to_bits())).collect::<Vec<_>>(),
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
                                t.get(3).and_then(Value::as_u64).map_or(f64::NAN, f64::from_bits),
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
    /// (episode, training reward, mean selection reward, selection capture rate) per
    /// candidate, in training order.
    tried: Tried,
    best: Option<usize>,
}

impl<'s> Picker<'s> {
    fn new(ctx: &StageContext<'_>, sel: &'s Selection) -> Result<Self, StageError> {
        let sg = crate::pick::SelectionGames::new(ctx, "selection", sel)?;
        let games = sg
            .configs
            .into_iter()
            .map(|cfg| {
                let np = cfg.pursuers;
                let env = Env::new(cfg).map_err(|e| e.to_string())?;
                let evader =
                    (np..env.n_agents()).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(env.role(i), 0)).collect();
                Ok((env, evader))
            })
            .collect::<Result<_, String>>()?;
        Ok(Self { sel, games, seed: sg.seed, tried: vec![], best: None })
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
        let mut captured = 0u32;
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
                let mut caught = false;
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
                    caught |= env.infos()[..np].iter().any(|f| f.captures > 0);
                }
                captured += u32::from(caught);
            }
        }
        let games = (self.sel.episodes as usize * self.games.len()) as f64;
        let (score, capture) = (total / games, captured as f64 / games);
        self.tried.push((episode, training_reward, score, capture));
        let better = self.best.is_none_or(|b| {
            let t = self.tried[b];
            self.sel.score.better((capture, score), (t.3, t.2))
        });
        if better {
            self.best = Some(self.tried.len() - 1);
        }
        Ok(better)
    }

    /// The candidates; their capture rates too when they rank them (the file of a selection
    /// by reward is what it was before `score`).
    fn csv(&self) -> String {
        let by_capture = self.sel.score == Score::Capture;
        let mut s = String::from("episode,training_reward,selection_reward");
        s.push_str(if by_capture { ",selection_capture\n" } else { "\n" });
        for (e, t, r, c) in &self.tried {
            let _ = write!(s, "{e},{t:.6},{r:.6}");
            if by_capture {
                let _ = write!(s, ",{c:.6}");
            }
            s.push('\n');
        }
        s
    }

    /// The expert (episode, training reward) and the card's record of the selection.
    fn finish(self) -> ((u32, f64), Option<crate::policy::SelectionCard>) {
        let b = self.best.expect("the first episode is a candidate");
        let (e, t, r, _) = self.tried[b];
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

/// Train an `ippo` instance.
pub fn run_ippo(p: &IppoParams, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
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
    let (agents, _) = mmots_learn::ppo::train(&mut env, &pc, p.episodes, run_seed(ctx.seed, p.replicate), |rec, _| {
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
    std::fs::write(ctx.out_dir.join(maisac::HISTORY.name), csv).map_err(|e| e.to_string())?;
    Ok(StageOutput::default())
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
) -> Result<(mmots_sim::ScenarioConfig, Env), StageError> {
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
