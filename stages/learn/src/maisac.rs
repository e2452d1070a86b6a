//! MAISAC (paper section V-B, Algorithm 1 lines 1-17): independent SAC for every vehicle,
//! decentralised training and execution. Every vehicle has its own networks, optimisers and
//! replay buffer and learns from its own observations and rewards; one update per vehicle per
//! environment step after a warm-up of random actions. The vehicles of a role are computed as
//! one batched ensemble ([`SacEnsemble`]; the same functions, in fewer and larger kernels).

use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env, RoleLimits};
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
    /// Environment steps with uniform random actions before learning starts.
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
        }
    }
}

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
}

/// What a training loop counts of an episode, vehicle by vehicle.
pub(crate) struct Tally {
    rewards: Vec<f64>,
    near_steps: Vec<u32>,
    captures: Vec<u32>,
    ends: Vec<&'static str>,
}

impl Tally {
    /// Nothing counted yet for `n` vehicles.
    pub(crate) fn new(n: usize) -> Self {
        Self { rewards: vec![0.0; n], near_steps: vec![0; n], captures: vec![0; n], ends: vec!["running"; n] }
    }

    /// Count vehicle `i`'s last step.
    pub(crate) fn see(&mut self, env: &Env, i: usize) {
        let info = &env.infos()[i];
        self.rewards[i] += env.rewards()[i];
        self.near_steps[i] += u32::from(info.terms.collision != 0.0);
        self.captures[i] += info.captures;
        if let Some(e) = info.end {
            self.ends[i] = e.as_str();
        }
    }

    /// The record of episode `episode`, which lasted `steps`.
    pub(crate) fn finish(self, episode: u32, steps: u32) -> EpisodeRecord {
        EpisodeRecord {
            episode,
            steps,
            rewards: self.rewards,
            captures: self.captures,
            near_steps: self.near_steps,
            ends: self.ends,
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
    crate::seeded(seed, || train_seeded(env, cfg, seed, after))
}

fn train_seeded(
    env: &mut Env,
    cfg: &MaisacConfig,
    seed: u64,
    mut after: impl FnMut(&EpisodeRecord, &Learners) -> Result<(), String>,
) -> Result<(Learners, Vec<EpisodeRecord>), String> {
    let n = env.n_agents();
    // Learners first (every vehicle, or the pursuers only); the others are scripted.
    let learners = if cfg.learn_evaders { n } else { env.config().pursuers };
    let mut scripted: Vec<Box<dyn Policy + Send>> =
        (learners..n).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(env.role(i), 0)).collect();
    let mut agents = Learners::new(env, learners, cfg.sac).map_err(|e| e.to_string())?;
    let mut buffers: Vec<Replay> = (0..learners)
        .map(|i| Replay::new(cfg.replay, env.obs_size(env.role(i)), 2, seed.wrapping_add(i as u64)))
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut steps = 0usize;
    let mut history = Vec::new();
    let mut acts = vec![Action::default(); n];
    let mut raw: Vec<[f32; 2]> = vec![[0.0; 2]; n];
    for ep in 0..cfg.episodes {
        let ep_seed = seed.wrapping_mul(1_000_003).wrapping_add(ep as u64);
        env.reset_in_place(ep_seed).map_err(|e| e.to_string())?;
        for p in scripted.iter_mut() {
            p.reset(ep_seed);
        }
        let mut tally = Tally::new(n);
        while env.running() {
            let before: Vec<Vec<f32>> = (0..n).map(|i| env.obs(i).to_vec()).collect();
            let active: Vec<bool> = (0..n).map(|i| env.active(i)).collect();
            for i in learners..n {
                if active[i] {
                    acts[i] = scripted[i - learners].act(env, i);
                }
            }
            // One pass per group for every learner; a vehicle that has left ignores its action.
            let policy_acts = if steps < cfg.warmup {
                None
            } else {
                let obs: Vec<&[f32]> = before[..learners].iter().map(Vec::as_slice).collect();
                Some(agents.act_all(&obs, false))
            };
            for i in 0..learners {
                if !active[i] {
                    continue;
                }
                let a = match &policy_acts {
                    None => [rng.random_range(-1.0..1.0f32), rng.random_range(-1.0..1.0f32)],
                    Some(p) => [p[i][0], p[i][1]],
                };
                raw[i] = a;
                acts[i] = to_command(&a, env.limits(env.role(i)));
            }
            env.step_in_place(&acts).map_err(|e| e.to_string())?;
            steps += 1;
            for i in 0..n {
                if !active[i] {
                    continue;
                }
                let r = env.rewards()[i];
                tally.see(env, i);
                if i >= learners {
                    continue;
                }
                // Truncation is not an end: the learner bootstraps through it.
                buffers[i].push(&before[i], &raw[i], (r * cfg.reward_scale) as f32, env.obs(i), env.terminated()[i]);
            }
            // One update per vehicle per step (every vehicle of a group at once, each on its
            // own batch), once the warm-up is over and every buffer of the group holds a batch.
            if steps >= cfg.warmup {
                for (ens, members) in agents.groups.iter_mut() {
                    if members.iter().all(|&i| buffers[i].len() >= cfg.batch) {
                        let batches: Vec<_> = members.iter().map(|&i| buffers[i].sample(cfg.batch)).collect();
                        ens.update(&batches);
                    }
                }
            }
        }
        let rec = tally.finish(ep, env.t());
        after(&rec, &agents)?;
        history.push(rec);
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
