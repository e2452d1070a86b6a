//! Many environments stepped together for fast rollouts: one flat action slice in, flat
//! reward and flag slices out, finished episodes restarted on request with the next seed.

use crate::env::{Action, Env};
use crate::error::Result;
use crate::scenario::ScenarioConfig;

/// A batch of identical environments. Episode `k` of the batch (counted over all of its
/// environments in the order they are restarted) runs with seed `base_seed + k`.
#[derive(Debug, Clone)]
pub struct BatchEnv {
    envs: Vec<Env>,
    base_seed: u64,
    next_episode: u64,
    episode_of: Vec<u64>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

impl BatchEnv {
    /// `n` environments of one scenario, each reset to its first episode.
    pub fn new(cfg: ScenarioConfig, n: usize, base_seed: u64) -> Result<Self> {
        let proto = Env::new(cfg)?;
        let agents = proto.n_agents();
        let mut b = Self {
            envs: vec![proto; n],
            base_seed,
            next_episode: 0,
            episode_of: vec![0; n],
            rewards: vec![0.0; n * agents],
            terminated: vec![false; n * agents],
            truncated: vec![false; n * agents],
        };
        for e in 0..n {
            b.restart(e)?;
        }
        Ok(b)
    }

    fn restart(&mut self, e: usize) -> Result<()> {
        self.episode_of[e] = self.next_episode;
        self.envs[e].reset_in_place(self.base_seed.wrapping_add(self.next_episode))?;
        self.next_episode += 1;
        Ok(())
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Agents per environment.
    pub fn agents(&self) -> usize {
        self.envs.first().map_or(0, Env::n_agents)
    }

    /// Environment `e`.
    pub fn env(&self, e: usize) -> &Env {
        &self.envs[e]
    }

    /// Episode index (not seed) that environment `e` is running.
    pub fn episode_of(&self, e: usize) -> u64 {
        self.episode_of[e]
    }

    /// Step every running environment; `actions[e * agents + i]` is agent `i` of env `e`.
    /// Finished environments are skipped until [`BatchEnv::restart_finished`].
    pub fn step(&mut self, actions: &[Action]) -> Result<()> {
        let a = self.agents();
        assert_eq!(actions.len(), a * self.envs.len(), "one action per agent per environment");
        for (e, env) in self.envs.iter_mut().enumerate() {
            let range = e * a..(e + 1) * a;
            if env.running() {
                env.step_in_place(&actions[range.clone()])?;
                self.rewards[range.clone()].copy_from_slice(env.rewards());
                self.terminated[range.clone()].copy_from_slice(env.terminated());
                self.truncated[range].copy_from_slice(env.truncated());
            } else {
                self.rewards[range].fill(0.0);
            }
        }
        Ok(())
    }

    /// Restart every finished environment with the next episode's seed; returns how many.
    pub fn restart_finished(&mut self) -> Result<usize> {
        let mut n = 0;
        for e in 0..self.envs.len() {
            if !self.envs[e].running() {
                self.restart(e)?;
                n += 1;
            }
        }
        Ok(n)
    }

    /// Rewards of the last step, `[env][agent]`.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }

    /// Terminated flags of the last step, `[env][agent]`.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }

    /// Truncated flags of the last step, `[env][agent]`.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }
}
