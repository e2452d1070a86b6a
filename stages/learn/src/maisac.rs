//! MAISAC (paper section V-B, Algorithm 1 lines 1-17): independent SAC for every vehicle,
//! decentralised training and execution. Every vehicle has its own networks, optimisers and
//! replay buffer and learns from its own observations and rewards; one update per vehicle per
//! environment step after a warm-up of random actions. The vehicles of a role are computed as
//! one batched ensemble ([`SacEnsemble`]; the same functions, in fewer and larger kernels).

use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env, RoleLimits};
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::ensemble::SacEnsemble;
use crate::replay::Replay;
use crate::sac::{Actor, SacConfig};

/// Settings of a MAISAC run (Table I where it has them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaisacConfig {
    /// Every vehicle's SAC.
    pub sac: SacConfig,
    /// Training episodes (Table I: 140).
    pub episodes: u32,
    /// Environment steps with uniform random actions before learning starts (counted over
    /// all games).
    pub warmup: usize,
    /// Batch size (Table I: 256).
    pub batch: usize,
    /// Replay capacity per vehicle (Table I: 5e5).
    pub replay: usize,
    /// Rewards are multiplied by this before they enter the buffers (a capture is 900).
    pub reward_scale: f64,
    /// Whether the evaders learn too (the paper: every vehicle learns). When not, they play
    /// the scripted evader and only the pursuers have networks.
    pub learn_evaders: bool,
    /// Games played side by side (episodes `g, g + games, ...` of a round at once): one actor
    /// pass for all of them, every vehicle's transitions in its own buffer (1: the paper's).
    pub games: usize,
    /// Updates of every vehicle per environment step of one game (1: the paper's). With
    /// several games a ratio below 1 collects more steps for the same updates.
    pub utd: f64,
    /// Training-only terms added to eq 22's reward before it enters the buffers.
    pub shaping: Shaping,
    /// How many of the `games` are played as stage 2 of the same scenario (all pursuers on
    /// one evader of `stage2_evader_v_max`, the game ends at a capture): the game that the
    /// data sets are collected in, so that the pursuers meet each other. Needs scripted
    /// evaders. 0: every game is `env`'s.
    pub stage2_games: usize,
    /// Largest speed of the stage-2 games' evader (m/s).
    pub stage2_evader_v_max: f64,
    /// A safety filter in training ([`ShieldConfig`]; `None`: the paper's training). The
    /// filter itself is the [`Shield`] given to [`train_resumable`].
    pub shield: Option<ShieldConfig>,
}

/// What a safety filter does in training (a training lever; docs/model.md, "A safety filter
/// in training"): every learner's command u is passed to the filter, which gives the safe
/// command u_f nearest to it. The learner pays `penalty` times the squared distance between
/// the two in its normalised action space (each coordinate in [-1, 1]) on top of its training
/// reward, so that it learns to need no correction; with `execute` the game plays u_f instead
/// of u (the buffer keeps u, the action the learner chose). Not potential-based; evaluations,
/// the expert's selection and every recorded reward play and score the learner unfiltered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldConfig {
    /// Weight of the squared correction (in the units of the unscaled training reward).
    pub penalty: f64,
    /// Whether the game plays the filtered command.
    pub execute: bool,
}

/// The filter of [`ShieldConfig`]: the safe command nearest to `u` for vehicle `i` of `env`
/// (implemented on the CBF-QP by the training crate, which has it).
pub trait Shield {
    /// The command to let through.
    fn safe(&mut self, env: &Env, i: usize, u: Action) -> Action;
}

impl Default for MaisacConfig {
    fn default() -> Self {
        Self {
            sac: SacConfig::default(),
            episodes: 140,
            warmup: 1000,
            batch: 256,
            replay: 500_000,
            reward_scale: 0.01,
            learn_evaders: true,
            games: 1,
            utd: 1.0,
            shaping: Shaping::default(),
            stage2_games: 0,
            stage2_evader_v_max: 2.0,
            shield: None,
        }
    }
}

pub use mmots_sim::shaping::Shaping;

/// What one training episode came to.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    /// Episode index.
    pub episode: u32,
    /// Steps it lasted.
    pub steps: u32,
    /// Total (unscaled) reward per vehicle.
    pub rewards: Vec<f64>,
    /// Captures per vehicle (a pursuer's catches, an evader's times caught).
    pub captures: Vec<u32>,
    /// Steps per vehicle with the collision penalty (eq 18) in its reward.
    pub near_steps: Vec<u32>,
    /// How each vehicle's episode ended.
    pub ends: Vec<&'static str>,
    /// Each vehicle's eq-22 reward by weighted term [r_C, r_E1, r_E2, r_T] (sums to its reward).
    pub terms: Vec<[f64; 4]>,
    /// What the training reward added to each vehicle's eq-22 reward (shaping and contact
    /// penalty; 0 with the paper's reward).
    pub shaping: Vec<f64>,
    /// The stage of the game it was (1 or 2); a stage-2 game of a stage-1 training has fewer
    /// evaders, and its record is padded with zeros for the missing ones.
    pub stage: u8,
}

/// What a training loop counts of an episode, vehicle by vehicle.
pub(crate) struct Tally {
    rewards: Vec<f64>,
    near_steps: Vec<u32>,
    captures: Vec<u32>,
    ends: Vec<&'static str>,
    terms: Vec<[f64; 4]>,
    shaping: Vec<f64>,
}

impl Tally {
    /// Nothing counted yet for `n` vehicles.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            rewards: vec![0.0; n],
            near_steps: vec![0; n],
            captures: vec![0; n],
            ends: vec!["running"; n],
            terms: vec![[0.0; 4]; n],
            shaping: vec![0.0; n],
        }
    }

    /// Count what training added to vehicle `i`'s reward this step.
    pub(crate) fn shaped(&mut self, i: usize, added: f64) {
        self.shaping[i] += added;
    }

    /// Count vehicle `i`'s last step.
    pub(crate) fn see(&mut self, env: &Env, i: usize) {
        let info = &env.infos()[i];
        self.rewards[i] += env.rewards()[i];
        self.near_steps[i] += u32::from(info.terms.collision != 0.0);
        self.captures[i] += info.captures;
        for (acc, x) in self.terms[i].iter_mut().zip(env.config().reward.weighted(&info.terms)) {
            *acc += x;
        }
        if let Some(e) = info.end {
            self.ends[i] = e.as_str();
        }
    }

    /// The record of episode `episode`, which lasted `steps`, padded to `n` vehicles.
    pub(crate) fn finish_padded(mut self, episode: u32, steps: u32, stage: u8, n: usize) -> EpisodeRecord {
        self.rewards.resize(n, 0.0);
        self.near_steps.resize(n, 0);
        self.captures.resize(n, 0);
        self.ends.resize(n, "absent");
        self.terms.resize(n, [0.0; 4]);
        self.shaping.resize(n, 0.0);
        let mut r = self.finish(episode, steps);
        r.stage = stage;
        r
    }

    /// The record of episode `episode`, which lasted `steps`.
    pub(crate) fn finish(self, episode: u32, steps: u32) -> EpisodeRecord {
        EpisodeRecord {
            stage: 1,
            episode,
            steps,
            rewards: self.rewards,
            captures: self.captures,
            near_steps: self.near_steps,
            ends: self.ends,
            terms: self.terms,
            shaping: self.shaping,
        }
    }
}

/// A command in the role's box from an action in [-1, 1]^2.
pub fn to_command(a: &[f32], l: &RoleLimits) -> Action {
    Action::new(l.v_min + (a[0] as f64 + 1.0) * 0.5 * (l.v_max - l.v_min), a[1] as f64 * l.w_max)
}

/// The action in [-1, 1]^2 of a command (the inverse of [`to_command`]).
pub fn from_command(u: Action, l: &RoleLimits) -> [f32; 2] {
    let span = (l.v_max - l.v_min).max(1e-9);
    [((u.v - l.v_min) / span * 2.0 - 1.0) as f32, (u.w / l.w_max) as f32]
}

/// The learners of a MAISAC run, one SAC per vehicle: the learners of one role (one
/// observation size) are one [`SacEnsemble`].
pub struct Learners {
    /// Each group's ensemble and the learner indices it holds, in member order.
    groups: Vec<(SacEnsemble, Vec<usize>)>,
    /// Learner index -> (group, member).
    slot: Vec<(usize, i64)>,
}

impl Learners {
    /// Learners `0..n` of `env` (the first n vehicles), grouped by observation size.
    fn new(env: &Env, n: usize, cfg: SacConfig) -> Result<Self, tch::TchError> {
        let mut sizes: Vec<usize> = Vec::new();
        for i in 0..n {
            let d = env.obs_size(env.role(i));
            if !sizes.contains(&d) {
                sizes.push(d);
            }
        }
        let mut groups = Vec::new();
        let mut slot = vec![(0, 0); n];
        for d in sizes {
            let members: Vec<usize> = (0..n).filter(|&i| env.obs_size(env.role(i)) == d).collect();
            for (m, &i) in members.iter().enumerate() {
                slot[i] = (groups.len(), m as i64);
            }
            groups.push((SacEnsemble::new(members.len() as i64, d as i64, 2, cfg)?, members));
        }
        Ok(Self { groups, slot })
    }

    /// Number of learners.
    pub fn len(&self) -> usize {
        self.slot.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.slot.is_empty()
    }

    /// Learner `i`'s action for `obs`: sampled, or the mean when `deterministic`.
    pub fn act(&self, i: usize, obs: &[f32], deterministic: bool) -> Vec<f32> {
        let (g, m) = self.slot[i];
        let (ens, members) = &self.groups[g];
        let obs: Vec<&[f32]> = vec![obs; members.len()];
        ens.act(&obs, deterministic).swap_remove(m as usize)
    }

    /// Every learner's action, learner i for `obs[i]`, one ensemble pass per group.
    pub fn act_all(&self, obs: &[&[f32]], deterministic: bool) -> Vec<Vec<f32>> {
        let mut out = vec![Vec::new(); self.len()];
        for (ens, members) in &self.groups {
            let o: Vec<&[f32]> = members.iter().map(|&i| obs[i]).collect();
            for (a, &i) in ens.act(&o, deterministic).into_iter().zip(members) {
                out[i] = a;
            }
        }
        out
    }

    /// Every learner's actions in several games: `obs[i][r]` is learner i's observation in
    /// game r (the same number of games for every learner); one ensemble pass per group.
    pub fn act_games(&self, obs: &[Vec<&[f32]>], deterministic: bool) -> Vec<Vec<[f32; 2]>> {
        let mut out = vec![Vec::new(); self.len()];
        for (ens, members) in &self.groups {
            let rows = obs[members[0]].len();
            let flat: Vec<f32> = members.iter().flat_map(|&i| obs[i].iter().flat_map(|o| o.iter().copied())).collect();
            let a = ens.act_rows(&flat, rows as i64, deterministic);
            for (m, &i) in members.iter().enumerate() {
                out[i] = (0..rows).map(|r| [a[(m * rows + r) * 2], a[(m * rows + r) * 2 + 1]]).collect();
            }
        }
        out
    }

    /// Learner `i`'s actor on its own, acting bit for bit as its saved file will.
    pub fn actor(&self, i: usize) -> Result<Actor, tch::TchError> {
        let (g, m) = self.slot[i];
        self.groups[g].0.actor(m)
    }

    /// Save learner `i`'s actor (safetensors, read by [`Actor::load`]).
    pub fn save_actor(&self, i: usize, path: &std::path::Path) -> Result<(), tch::TchError> {
        let (g, m) = self.slot[i];
        self.groups[g].0.save_actor(m, path)
    }

    /// Learner `i`'s weights (actor, twin critics, targets, temperature), flattened.
    pub fn weights(&self, i: usize) -> Vec<f32> {
        let (g, m) = self.slot[i];
        self.groups[g].0.member_weights(m)
    }
}

/// Train one SAC per vehicle of `env`; episode k runs with seed `seed * 1_000_003 + k`.
/// `after` sees every finished episode with the learners (to checkpoint them).
pub fn train(
    env: &mut Env,
    cfg: &MaisacConfig,
    seed: u64,
    after: impl FnMut(&EpisodeRecord, &Learners) -> Result<(), String>,
) -> Result<(Learners, Vec<EpisodeRecord>), String> {
    crate::seeded(seed, || train_seeded(env, cfg, seed, None, None, |_| Ok(()), after))
}

/// [`train`] that can go on from a checkpoint: `resume` is a folder that
/// [`TrainSnapshot::write`] wrote for the same environment, config and seed, and `round_end`
/// sees the training after each round of games (with its `after` calls made), where it may
/// write a snapshot. A training resumed from any of its snapshots returns what the
/// uninterrupted one returns, bit for bit (tested). `shield` is the filter of `cfg.shield`.
pub fn train_resumable(
    env: &mut Env,
    cfg: &MaisacConfig,
    seed: u64,
    resume: Option<&Path>,
    shield: Option<&mut dyn Shield>,
    round_end: impl FnMut(&TrainSnapshot<'_>) -> Result<(), String>,
    after: impl FnMut(&EpisodeRecord, &Learners) -> Result<(), String>,
) -> Result<(Learners, Vec<EpisodeRecord>), String> {
    crate::seeded(seed, || train_seeded(env, cfg, seed, resume, shield, round_end, after))
}

/// A training between two rounds of games: what a checkpoint holds.
pub struct TrainSnapshot<'a> {
    agents: &'a Learners,
    buffers: &'a [Replay],
    rng: &'a ChaCha8Rng,
    steps: usize,
    credit: f64,
    round: u32,
    episodes: u32,
    history: &'a [EpisodeRecord],
}

const STATE_MAGIC: &[u8; 8] = b"mmotsck1";

fn intern_end(s: &str) -> &'static str {
    const KNOWN: &[&str] =
        &["running", "absent", "collision", "boundary", "vortex", "captured", "step-limit", "no-opponent"];
    KNOWN.iter().copied().find(|k| *k == s).unwrap_or_else(|| Box::leak(s.to_string().into_boxed_str()))
}

impl TrainSnapshot<'_> {
    /// Episodes finished.
    pub fn episodes_done(&self) -> u32 {
        self.episodes
    }

    /// Write the whole state into `dir` (which must exist and be empty).
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        use crate::checkpoint::{put_rng, write, Writer};
        for (k, (ens, _)) in self.agents.groups.iter().enumerate() {
            ens.save_state(dir, &format!("group{k}"))?;
        }
        let mut w = Writer::default();
        w.0.extend_from_slice(STATE_MAGIC);
        w.u64(crate::checkpoint::FORMAT as u64);
        w.u64(self.round as u64);
        w.u64(self.steps as u64);
        w.u64(self.credit.to_bits());
        w.u64(crate::draws_so_far().unwrap_or(0));
        put_rng(&mut w, self.rng);
        w.u64(self.buffers.len() as u64);
        for b in self.buffers {
            b.put_state(&mut w);
        }
        w.u64(self.history.len() as u64);
        for r in self.history {
            w.u64(r.episode as u64);
            w.u64(r.steps as u64);
            w.u64(r.stage as u64);
            w.u64(r.rewards.len() as u64);
            for i in 0..r.rewards.len() {
                w.u64(r.rewards[i].to_bits());
                w.u64(r.captures[i] as u64);
                w.u64(r.near_steps[i] as u64);
                w.bytes(r.ends[i].as_bytes());
                for t in r.terms[i] {
                    w.u64(t.to_bits());
                }
                w.u64(r.shaping[i].to_bits());
            }
        }
        write(&dir.join("state.bin"), &w.0)
    }
}

/// Counters of a resumed training.
struct Resumed {
    round: u32,
    steps: usize,
    credit: f64,
    history: Vec<EpisodeRecord>,
}

fn restore(dir: &Path, agents: &mut Learners, buffers: &mut [Replay], rng: &mut ChaCha8Rng) -> Result<Resumed, String> {
    use crate::checkpoint::{get_rng, read, Reader};
    let path = dir.join("state.bin");
    let bytes = read(&path)?;
    let what = path.display().to_string();
    if bytes.len() < 8 || &bytes[..8] != STATE_MAGIC {
        return Err(format!("{what}: not a MAISAC checkpoint"));
    }
    let mut r = Reader::new(&bytes[8..], what.clone());
    let format = r.u64()?;
    if format != crate::checkpoint::FORMAT as u64 {
        return Err(format!("{what}: checkpoint format {format}, this build reads {}", crate::checkpoint::FORMAT));
    }
    let round = r.u64()? as u32;
    let steps = r.u64()? as usize;
    let credit = f64::from_bits(r.u64()?);
    let draws = r.u64()?;
    *rng = get_rng(&mut r)?;
    let nb = r.u64()? as usize;
    if nb != buffers.len() {
        return Err(format!("{what}: {nb} replay buffers saved, {} expected", buffers.len()));
    }
    for b in buffers.iter_mut() {
        b.get_state(&mut r)?;
    }
    let nh = r.u64()? as usize;
    let mut history = Vec::with_capacity(nh);
    for _ in 0..nh {
        let episode = r.u64()? as u32;
        let steps = r.u64()? as u32;
        let stage = r.u64()? as u8;
        let n = r.u64()? as usize;
        let mut rec = EpisodeRecord {
            episode,
            steps,
            rewards: Vec::with_capacity(n),
            captures: Vec::with_capacity(n),
            near_steps: Vec::with_capacity(n),
            ends: Vec::with_capacity(n),
            terms: Vec::with_capacity(n),
            shaping: Vec::with_capacity(n),
            stage,
        };
        for _ in 0..n {
            rec.rewards.push(f64::from_bits(r.u64()?));
            rec.captures.push(r.u64()? as u32);
            rec.near_steps.push(r.u64()? as u32);
            let end = std::str::from_utf8(r.bytes()?).map_err(|e| format!("{what}: {e}"))?;
            rec.ends.push(intern_end(end));
            let mut t = [0.0; 4];
            for x in t.iter_mut() {
                *x = f64::from_bits(r.u64()?);
            }
            rec.terms.push(t);
            rec.shaping.push(f64::from_bits(r.u64()?));
        }
        history.push(rec);
    }
    r.done()?;
    for (k, (ens, _)) in agents.groups.iter_mut().enumerate() {
        ens.load_state(dir, &format!("group{k}"))?;
    }
    crate::resume_draws(draws);
    Ok(Resumed { round, steps, credit, history })
}

fn train_seeded(
    env: &mut Env,
    cfg: &MaisacConfig,
    seed: u64,
    resume: Option<&Path>,
    mut shield: Option<&mut dyn Shield>,
    mut round_end: impl FnMut(&TrainSnapshot<'_>) -> Result<(), String>,
    mut after: impl FnMut(&EpisodeRecord, &Learners) -> Result<(), String>,
) -> Result<(Learners, Vec<EpisodeRecord>), String> {
    let n = env.n_agents();
    let ng = cfg.games.max(1);
    // Learners first (every vehicle, or the pursuers only); the others are scripted.
    let learners = if cfg.learn_evaders { n } else { env.config().pursuers };
    let mut agents = Learners::new(env, learners, cfg.sac).map_err(|e| e.to_string())?;
    let mut buffers: Vec<Replay> = (0..learners)
        .map(|i| Replay::new(cfg.replay, env.obs_size(env.role(i)), 2, seed.wrapping_add(i as u64)))
        .collect();
    if cfg.stage2_games > ng || (cfg.stage2_games > 0 && cfg.learn_evaders) {
        return Err(format!(
            "stage2_games: expected at most games ({ng}), with scripted evaders; found {}",
            cfg.stage2_games
        ));
    }
    let mut envs: Vec<Env> = Vec::with_capacity(ng);
    for g in 0..ng {
        if g < ng - cfg.stage2_games {
            envs.push(env.clone());
        } else {
            let mut c = env.config().clone();
            c.stage = 2;
            c.on_capture = None;
            c.evader.v_max = cfg.stage2_evader_v_max;
            envs.push(Env::new(c).map_err(|e| format!("stage2_games: {e}"))?);
        }
    }
    if cfg.shield.is_some() != shield.is_some() {
        return Err("shield: the training's settings and its filter must come together".into());
    }
    let sizes: Vec<usize> = envs.iter().map(Env::n_agents).collect();
    let mut scripted: Vec<Vec<Box<dyn Policy + Send>>> = envs
        .iter()
        .map(|e| (learners..e.n_agents()).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(e.role(i), 0)).collect())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let gamma = cfg.sac.gamma;
    let mut steps = 0usize;
    let mut credit = 0.0f64;
    let mut history = Vec::new();
    let mut acts = vec![vec![Action::default(); n]; ng];
    let mut raw: Vec<Vec<[f32; 2]>> = vec![vec![[0.0; 2]; n]; ng];
    let mut phi = vec![vec![0.0f64; n]; ng];
    let mut correction = vec![vec![0.0f64; n]; ng];
    let mut before: Vec<Vec<Vec<f32>>> = vec![vec![Vec::new(); n]; ng];
    let mut active = vec![vec![false; n]; ng];
    let mut round = 0u32;
    if let Some(dir) = resume {
        let r = restore(dir, &mut agents, &mut buffers, &mut rng)?;
        round = r.round;
        steps = r.steps;
        credit = r.credit;
        history = r.history;
    }
    while round * (ng as u32) < cfg.episodes {
        let first = round * ng as u32;
        let here = (cfg.episodes - first).min(ng as u32) as usize;
        let mut tallies: Vec<Tally> = (0..here).map(|g| Tally::new(sizes[g])).collect();
        let share = cfg.shaping.penalty_share(first);
        for g in 0..here {
            let ep_seed = seed.wrapping_mul(1_000_003).wrapping_add((first as usize + g) as u64);
            envs[g].reset_in_place(ep_seed).map_err(|e| e.to_string())?;
            for p in scripted[g].iter_mut() {
                p.reset(ep_seed);
            }
            for (i, p) in phi[g].iter_mut().enumerate().take(learners) {
                *p = cfg.shaping.potential(&envs[g], i);
            }
        }
        while envs[..here].iter().any(Env::running) {
            let running: Vec<usize> = (0..here).filter(|&g| envs[g].running()).collect();
            for &g in &running {
                let e = &envs[g];
                let n = sizes[g];
                for i in 0..n {
                    before[g][i].clear();
                    before[g][i].extend_from_slice(e.obs(i));
                    active[g][i] = e.active(i);
                }
                for i in learners..n {
                    if active[g][i] {
                        acts[g][i] = scripted[g][i - learners].act(e, i);
                    }
                }
            }
            // One pass per group for every learner of every running game; a vehicle that has
            // left ignores its action.
            let policy_acts = if steps < cfg.warmup {
                None
            } else {
                let obs: Vec<Vec<&[f32]>> =
                    (0..learners).map(|i| running.iter().map(|&g| before[g][i].as_slice()).collect()).collect();
                Some(agents.act_games(&obs, false))
            };
            for (r, &g) in running.iter().enumerate() {
                for i in 0..learners {
                    if !active[g][i] {
                        continue;
                    }
                    let a = match &policy_acts {
                        None => [rng.random_range(-1.0..1.0f32), rng.random_range(-1.0..1.0f32)],
                        Some(p) => p[i][r],
                    };
                    raw[g][i] = a;
                    let lim = envs[g].limits(envs[g].role(i));
                    acts[g][i] = to_command(&a, lim);
                    if let (Some(sc), Some(sh)) = (&cfg.shield, shield.as_deref_mut()) {
                        let u = sh.safe(&envs[g], i, acts[g][i]);
                        let f = from_command(u, lim);
                        let d = (a[0] - f[0]).powi(2) + (a[1] - f[1]).powi(2);
                        correction[g][i] = sc.penalty * d as f64;
                        if sc.execute {
                            acts[g][i] = u;
                        }
                    }
                }
            }
            // The games' step and the buffers' new transitions (a closure, so that with several
            // games it can run on a second core while the updates run on this one).
            let step_games = |envs: &mut [Env],
                              buffers: &mut [Replay],
                              tallies: &mut [Tally],
                              phi: &mut [Vec<f64>]|
             -> Result<(), String> {
                for &g in &running {
                    let e = &mut envs[g];
                    let n = sizes[g];
                    e.step_in_place(&acts[g][..n]).map_err(|err| err.to_string())?;
                    for i in 0..n {
                        if !active[g][i] {
                            continue;
                        }
                        tallies[g].see(e, i);
                        if i >= learners {
                            continue;
                        }
                        let (r, next_phi) = cfg.shaping.reward(e, i, phi[g][i], gamma, share);
                        let r = r - correction[g][i];
                        phi[g][i] = next_phi;
                        tallies[g].shaped(i, r - e.rewards()[i]);
                        // Truncation is not an end: the learner bootstraps through it.
                        buffers[i].push(
                            &before[g][i],
                            &raw[g][i],
                            (r * cfg.reward_scale) as f32,
                            e.obs(i),
                            e.terminated()[i],
                        );
                    }
                }
                Ok(())
            };
            steps += running.len();
            // `utd` updates per vehicle per game step (every vehicle of a group at once, each
            // on its own batch), once the warm-up is over and every buffer of the group holds
            // a batch.
            let mut due = 0;
            if steps >= cfg.warmup {
                credit += cfg.utd * running.len() as f64;
                while credit >= 1.0 - 1e-9 {
                    credit -= 1.0;
                    due += 1;
                }
            }
            if ng == 1 {
                // The paper's loop: the step, then the updates, which see its transitions.
                step_games(&mut envs, &mut buffers, &mut tallies, &mut phi)?;
                for _ in 0..due {
                    for (ens, members) in agents.groups.iter_mut() {
                        if members.iter().all(|&i| buffers[i].len() >= cfg.batch) {
                            let batches: Vec<_> = members.iter().map(|&i| buffers[i].sample(cfg.batch)).collect();
                            ens.update(&batches);
                        }
                    }
                }
            } else {
                // Games side by side: the updates' batches are drawn first, from the buffers
                // as they were before this step; then the games step on a second thread while
                // the updates run on this one (torch stays on the thread of `seeded`). The
                // same seed gives the same bytes: every draw happens in a fixed order.
                let mut work: Vec<Vec<(usize, Vec<crate::replay::Batch>)>> = Vec::with_capacity(due);
                for _ in 0..due {
                    let mut round_work = Vec::new();
                    for (k, (_, members)) in agents.groups.iter().enumerate() {
                        if members.iter().all(|&i| buffers[i].len() >= cfg.batch) {
                            round_work.push((k, members.iter().map(|&i| buffers[i].sample(cfg.batch)).collect()));
                        }
                    }
                    work.push(round_work);
                }
                let groups = &mut agents.groups;
                std::thread::scope(|sc| {
                    let stepper = sc.spawn(|| step_games(&mut envs, &mut buffers, &mut tallies, &mut phi));
                    for round_work in &work {
                        for (k, batches) in round_work {
                            groups[*k].0.update(batches);
                        }
                    }
                    stepper.join().unwrap_or_else(|p| std::panic::resume_unwind(p))
                })?;
            }
        }
        for (g, tally) in tallies.into_iter().enumerate() {
            let rec = tally.finish_padded(first + g as u32, envs[g].t(), envs[g].config().stage, n);
            after(&rec, &agents)?;
            history.push(rec);
        }
        round += 1;
        round_end(&TrainSnapshot {
            agents: &agents,
            buffers: &buffers,
            rng: &rng,
            steps,
            credit,
            round,
            episodes: (round * ng as u32).min(cfg.episodes),
            history: &history,
        })?;
    }
    Ok((agents, history))
}

/// A vehicle driven by a trained actor.
pub struct SacPolicy {
    actor: Actor,
}

impl SacPolicy {
    /// From an actor.
    pub fn new(actor: Actor) -> Self {
        Self { actor }
    }
}

impl Policy for SacPolicy {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        to_command(&self.actor.act(env.obs(agent)), env.limits(env.role(agent)))
    }
}
