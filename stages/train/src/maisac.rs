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

use mmots_game::scenario::read_scenario;
use mmots_kinds::maisac::{self, IppoParams, MaisacParams};
use mmots_learn::maisac::{train_resumable, Learners, MaisacConfig, Shield, ShieldConfig};
use mmots_learn::sac::SacConfig;
use mmots_pipeline::{StageContext, StageError, StageOutput};
use mmots_sim::{Env, Role};

use crate::pick::Picker;
use crate::policy::ModelCard;
use crate::resume::{checkpoint_interval, Checkpoint, Kept};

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
        stage2_pursuers: p.stage2_pursuers.unwrap_or(0),
        stage2_separation: p.stage2_separation,
        shield: p.shield.as_ref().map(|sh| ShieldConfig { penalty: sh.penalty, execute: sh.execute }),
        stop_at: p.stop.map(|_| p.trained_episodes()),
    };
    // `stop: suboptimal`: the suboptimal checkpoint alone; no expert, no candidate played.
    let stopped = p.stop.is_some();
    let mut filter = p.shield.as_ref().map(|sh| CbfShield(mmots_safety::SafetyFilter::new(sh.filter)));
    let learners = if p.learn_evaders { env.n_agents() } else { np };
    let sub_ep = p.suboptimal_episode();
    let out = ctx.out_dir;
    let mut picker = match &p.select {
        Some(sel) if !stopped => Some(Picker::new(ctx, sel)?),
        _ => None,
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
    // `select`: the candidates play their games on a thread of their own, in training order,
    // while the training goes on (their actors are copies, and playing draws nothing, so the
    // scores are those of playing them in turn). A checkpoint first waits until every
    // candidate sent has played, so that it holds the picker's whole state and its expert.
    let has_picker = picker.is_some();
    let picker = std::sync::Mutex::new(picker);
    let played = std::sync::Mutex::new(Played { count: 0, error: None });
    let played_more = std::sync::Condvar::new();
    let sent = std::cell::Cell::new(0usize);
    let wait_played = || -> Result<(), String> {
        let mut g = played.lock().unwrap_or_else(|e| e.into_inner());
        while g.count < sent.get() && g.error.is_none() {
            g = played_more.wait(g).unwrap_or_else(|e| e.into_inner());
        }
        g.error.clone().map_or(Ok(()), Err)
    };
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
        if snap.episodes_done() >= p.trained_episodes() || (!cancelled && last_checkpoint.elapsed() < every) {
            return Ok(());
        }
        wait_played()?;
        let pk = picker.lock().unwrap_or_else(|e| e.into_inner());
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
    let (to_picker, candidates) = std::sync::mpsc::channel::<Candidate>();
    // Closed once the training returns (or unwinds), which ends the selection's thread.
    let to_picker = std::cell::RefCell::new(Some(to_picker));
    // `stop: suboptimal` has no picker, and so no candidate.
    let every_candidate = p.select.as_ref().filter(|_| has_picker).map(|sel| sel.every);
    let after = |rec: &mmots_learn::maisac::EpisodeRecord, agents: &Learners| -> Result<(), String> {
        let mut st = st.borrow_mut();
        let (sps, ups) = rate.episode(rec.steps);
        let pr = history_row(&mut st.csv, rec, np);
        let record = st.best.is_none_or(|(_, b)| pr > b);
        if record {
            st.best = Some((rec.episode, pr));
        }
        match every_candidate {
            None if record && !stopped => save("expert", agents)?,
            None => {}
            Some(every) => {
                if let Some(e) = &played.lock().unwrap_or_else(|e| e.into_inner()).error {
                    return Err(e.clone());
                }
                if record || (rec.episode + 1).is_multiple_of(every) {
                    let actors = (0..agents.len()).map(|i| agents.actor(i)).collect::<Result<Vec<_>, _>>();
                    let actors = actors.map_err(|e| e.to_string())?;
                    to_picker
                        .borrow()
                        .as_ref()
                        .expect("open while the training runs")
                        .send(Candidate { episode: rec.episode, reward: pr, actors })
                        .map_err(|_| "the selection's thread stopped".to_string())?;
                    sent.set(sent.get() + 1);
                }
            }
        }
        if rec.episode == sub_ep {
            st.sub = Some((rec.episode, pr));
            save("suboptimal", agents)?;
        }
        ctx.progress.inc(
            1,
            &format!("episode {}: pursuer reward {pr:.1}; so far {sps:.0} steps/s, {ups:.0} updates/s", rec.episode),
        );
        Ok(())
    };
    let save_expert = |actors: &[mmots_learn::sac::Actor]| -> Result<(), String> {
        for (a, n) in actors.iter().zip(&names) {
            a.save(&out.join(format!("expert-{n}.safetensors"))).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    let trained = std::thread::scope(|sc| {
        if has_picker {
            let (picker, played, played_more, save_expert) = (&picker, &played, &played_more, &save_expert);
            sc.spawn(move || {
                // A panic here still wakes a checkpoint that waits on the selection.
                let _woken = WakeOnPanic(played, played_more);
                for c in candidates {
                    let failed = played.lock().unwrap_or_else(|e| e.into_inner()).error.is_some();
                    let r = if failed {
                        Ok(())
                    } else {
                        let mut pk = picker.lock().unwrap_or_else(|e| e.into_inner());
                        let pk = pk.as_mut().expect("a picker with select");
                        pk.try_candidate(c.episode, c.reward, &c.actors[..np.min(learners)]).and_then(|better| {
                            if better {
                                save_expert(&c.actors)
                            } else {
                                Ok(())
                            }
                        })
                    };
                    let mut g = played.lock().unwrap_or_else(|e| e.into_inner());
                    g.count += 1;
                    if let Err(e) = r {
                        g.error.get_or_insert(e);
                    }
                    played_more.notify_all();
                }
            });
        } else {
            drop(candidates);
        }
        let _close = CloseOnDrop(&to_picker);
        train_resumable(
            &mut env,
            &mc,
            run_seed(ctx.seed, p.replicate),
            resume.as_ref().map(|d| d.join("learn")).as_deref(),
            filter.as_mut().map(|f| f as &mut dyn Shield),
            round_end,
            after,
        )
    });
    trained?;
    if let Some(e) = played.into_inner().unwrap_or_else(|e| e.into_inner()).error {
        return Err(e.into());
    }
    let Kept { best, sub, csv } = st.into_inner();
    let picker = picker.into_inner().unwrap_or_else(|e| e.into_inner());
    let (expert, selection) = match picker {
        None if stopped => (None, None),
        None => (Some(best.expect("at least one episode")), None),
        Some(pk) => {
            std::fs::write(out.join(maisac::SELECTION_CSV.name), pk.csv()).map_err(|e| e.to_string())?;
            let (expert, card) = pk.finish();
            (Some(expert), card)
        }
    };
    let card = ModelCard {
        agents: (0..learners).map(|i| (names[i].clone(), env.role(i))).collect(),
        obs_dims: (0..learners).map(|i| env.obs_size(env.role(i))).collect(),
        hidden: p.hidden,
        expert_hidden: None,
        expert,
        suboptimal: sub.expect("the suboptimal episode is within training"),
        selection,
        distilled: None,
    };
    let _ = Role::Pursuer;
    std::fs::write(out.join(maisac::HISTORY.name), csv).map_err(|e| e.to_string())?;
    let file = crate::policy::Card::Maisac(card);
    std::fs::write(out.join(maisac::MODEL_CARD.name), serde_json::to_vec_pretty(&file).expect("serialisable"))
        .map_err(|e| e.to_string())?;
    Ok(StageOutput::default())
}

/// Environment steps and SAC updates per second of training so far, for the progress line:
/// `utd` updates per learning vehicle per game step once the warm-up is over. Wall-clock time
/// (the selection plays its games beside the training); it reaches no artifact.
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

/// A candidate of `select` on its way to the selection's thread: its training episode and
/// reward, and a copy of every learner's actor (the pursuers' play).
struct Candidate {
    episode: u32,
    reward: f64,
    actors: Vec<mmots_learn::sac::Actor>,
}

/// The selection thread's count of candidates played, and its first error.
struct Played {
    count: usize,
    error: Option<String>,
}

/// Sets the selection's error and wakes whoever waits on it when its thread panics.
struct WakeOnPanic<'a>(&'a std::sync::Mutex<Played>, &'a std::sync::Condvar);

impl Drop for WakeOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let mut g = self.0.lock().unwrap_or_else(|e| e.into_inner());
            g.error.get_or_insert_with(|| "the selection's thread panicked".into());
            self.1.notify_all();
        }
    }
}

/// Empties its cell when dropped: the selection's channel closes when the training returns or
/// unwinds.
struct CloseOnDrop<'a, T>(&'a std::cell::RefCell<Option<T>>);

impl<T> Drop for CloseOnDrop<'_, T> {
    fn drop(&mut self) {
        self.0.borrow_mut().take();
    }
}
