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

use crate::ensemble::{ActorCopy, SacEnsemble};
use crate::replay::Replay;
use crate::sac::{Actor, SacConfig};

mod run;
mod snapshot;

use run::train_seeded;
pub use snapshot::TrainSnapshot;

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
    /// Pursuers of the stage-2 games (0: the training game's). With more than the learners,
    /// pursuer k is driven by learner k mod learners and its transitions go to that
    /// learner's buffer, as the evaluations play more pursuers than were trained, so that
    /// the pursuers that share an actor meet each other while they learn.
    pub stage2_pursuers: usize,
    /// Least distance between the evader and every pursuer at the start of a stage-2 game
    /// (`None`: the scenario's `spawn.min_separation`).
    pub stage2_separation: Option<f64>,
    /// A safety filter in training ([`ShieldConfig`]; `None`: the paper's training). The
    /// filter itself is the [`Shield`] given to [`train_resumable`].
    pub shield: Option<ShieldConfig>,
    /// Start no round of games at or after this episode (`None`: train every one of
    /// `episodes`; a multiple of `games` ends the training after a whole round). Nothing
    /// before the stop depends on it: the stopped training's weights, buffers and records up
    /// to there are the whole training's (`maisac`'s `stop`).
    pub stop_at: Option<u32>,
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
/// (implemented on the CBF-QP by the training crate, which has it). It runs on the games'
/// thread.
pub trait Shield: Send {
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
            stage2_pursuers: 0,
            stage2_separation: None,
            shield: None,
            stop_at: None,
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

    /// The record of episode `episode`, which lasted `steps`, in the `n` vehicles of the
    /// training's game: a vehicle driven by learner k (`drivers`) counts in column k, the
    /// others (scripted, after the driven ones) in the columns after the learners', and a
    /// column no vehicle of this game fills is padded with zeros ("absent"). A column that
    /// holds several vehicles (a stage-2 game with `stage2_pursuers`) sums their rewards,
    /// captures, penalty steps and terms, and says a contact end if any of them had one.
    pub(crate) fn finish_folded(
        self,
        episode: u32,
        steps: u32,
        stage: u8,
        drivers: &[Option<usize>],
        n: usize,
    ) -> EpisodeRecord {
        let learners = drivers.iter().flatten().max().map_or(0, |k| k + 1);
        let driven = drivers.iter().filter(|d| d.is_some()).count();
        let mut out = Tally::new(n);
        out.ends = vec!["absent"; n];
        for (i, d) in drivers.iter().enumerate() {
            let c = d.unwrap_or(learners + i - driven);
            if c >= n {
                continue;
            }
            out.rewards[c] += self.rewards[i];
            out.near_steps[c] += self.near_steps[i];
            out.captures[c] += self.captures[i];
            out.shaping[c] += self.shaping[i];
            for (a, x) in out.terms[c].iter_mut().zip(self.terms[i]) {
                *a += x;
            }
            let contact = |e: &str| matches!(e, "collision" | "boundary" | "vortex");
            if out.ends[c] == "absent" || (contact(self.ends[i]) && !contact(out.ends[c])) {
                out.ends[c] = self.ends[i];
            }
        }
        let mut r = out.finish(episode, steps);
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
        games_pass(
            self.len(),
            obs,
            self.groups.iter().map(|(e, m)| (m, |f: &[f32], r| e.act_rows(f, r, deterministic))),
        )
    }

    /// Every learner's actor as it is now, to act with on another thread ([`Actors`]).
    pub fn actors(&self) -> Actors {
        Actors { groups: self.groups.iter().map(|(e, m)| (e.actor_copy(), m.clone())).collect(), n: self.len() }
    }

    /// Bring `actors` (of [`Self::actors`]) up to the learners as they are now.
    pub fn refresh(&self, actors: &mut Actors) {
        for ((e, _), (c, _)) in self.groups.iter().zip(actors.groups.iter_mut()) {
            e.refresh(c);
        }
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

/// Every learner's actor as it was at one point of a training ([`Learners::actors`]): the
/// training's games act with it on their own thread while the learners update.
pub struct Actors {
    groups: Vec<(ActorCopy, Vec<usize>)>,
    n: usize,
}

impl Actors {
    /// [`Learners::act_games`] of the learners as they were when copied or last refreshed.
    pub fn act_games(&self, obs: &[Vec<&[f32]>], deterministic: bool) -> Vec<Vec<[f32; 2]>> {
        games_pass(self.n, obs, self.groups.iter().map(|(c, m)| (m, |f: &[f32], r| c.act_rows(f, r, deterministic))))
    }
}

/// One act pass per group for every learner of several games (`obs[i][r]`: learner i in game
/// r), `groups` giving each group's members and its pass over [members, rows, obs] rows.
fn games_pass<'a, F: Fn(&[f32], i64) -> Vec<f32>>(
    n: usize,
    obs: &[Vec<&[f32]>],
    groups: impl Iterator<Item = (&'a Vec<usize>, F)>,
) -> Vec<Vec<[f32; 2]>> {
    let mut out = vec![Vec::new(); n];
    for (members, pass) in groups {
        let rows = obs[members[0]].len();
        let flat: Vec<f32> = members.iter().flat_map(|&i| obs[i].iter().flat_map(|o| o.iter().copied())).collect();
        let a = pass(&flat, rows as i64);
        for (m, &i) in members.iter().enumerate() {
            out[i] = (0..rows).map(|r| [a[(m * rows + r) * 2], a[(m * rows + r) * 2 + 1]]).collect();
        }
    }
    out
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

#[cfg(test)]
mod tests {
    use super::Tally;

    /// A stage-2 game of 4 pursuers and an evader, learners 0 and 1 driving pursuers k mod 2:
    /// each learner's column sums its two vehicles, the evader takes the column after the
    /// learners', the training game's second evader's column is absent, and a contact end of
    /// either vehicle shows.
    #[test]
    fn a_record_folds_the_vehicles_of_a_learner_into_its_column() {
        let mut t = Tally::new(5);
        t.rewards = vec![1.0, 2.0, 4.0, 8.0, 16.0];
        t.near_steps = vec![1, 0, 3, 5, 0];
        t.captures = vec![0, 1, 1, 0, 2];
        t.ends = vec!["capture", "truncated", "collision", "truncated", "captured"];
        t.terms = (0..5).map(|i| [i as f64, 1.0, 0.0, -1.0]).collect();
        t.shaping = vec![0.5, 0.25, 0.5, 0.0, 0.0];
        let r = t.finish_folded(7, 90, 2, &[Some(0), Some(1), Some(0), Some(1), None], 4);
        assert_eq!((r.episode, r.steps, r.stage), (7, 90, 2));
        assert_eq!(r.rewards, [5.0, 10.0, 16.0, 0.0]);
        assert_eq!(r.near_steps, [4, 5, 0, 0]);
        assert_eq!(r.captures, [1, 1, 2, 0]);
        assert_eq!(r.ends, ["collision", "truncated", "captured", "absent"]);
        assert_eq!(r.terms[0], [2.0, 2.0, 0.0, -2.0]);
        assert_eq!(r.terms[1], [4.0, 2.0, 0.0, -2.0]);
        assert_eq!(r.shaping, [1.0, 0.25, 0.0, 0.0]);
        // The training's own game: every vehicle in its own column.
        let mut t = Tally::new(3);
        t.rewards = vec![1.0, 2.0, 3.0];
        let r = t.finish_folded(0, 1, 2, &[Some(0), Some(1), None], 4);
        assert_eq!(r.rewards, [1.0, 2.0, 3.0, 0.0]);
        assert_eq!(r.ends, ["running", "running", "running", "absent"]);
    }
}
