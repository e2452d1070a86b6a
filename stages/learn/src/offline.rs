//! Offline data for one vehicle (paper eqs 23 and 35): its trajectories, each a run of
//! (return-to-go, observation, action, reward) to the vehicle's end of episode, with the
//! statistics the learners normalise observations with, and helpers shared by BC, CQL and the
//! Decision Transformer.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tch::Tensor;

use crate::replay::Batch;

/// One vehicle's episode.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Observations, `obs_dim` per step.
    pub obs: Vec<f32>,
    /// Actions in [-1, 1], `act_dim` per step.
    pub act: Vec<f32>,
    /// Rewards per step.
    pub rew: Vec<f32>,
    /// Returns-to-go per step (eq 35).
    pub rtg: Vec<f32>,
    /// Whether the last step ended the episode for real (false: cut off, or still running).
    pub terminated: bool,
}

impl Trajectory {
    /// Steps.
    pub fn len(&self) -> usize {
        self.rew.len()
    }

    /// Whether it has no step.
    pub fn is_empty(&self) -> bool {
        self.rew.is_empty()
    }

    /// Total reward.
    pub fn total(&self) -> f64 {
        self.rew.iter().map(|&r| r as f64).sum()
    }
}

/// One vehicle's data set.
#[derive(Debug, Clone, PartialEq)]
pub struct OfflineData {
    /// Observation size.
    pub obs_dim: usize,
    /// Action size.
    pub act_dim: usize,
    /// Its episodes.
    pub trajectories: Vec<Trajectory>,
}

/// Per-dimension mean and standard deviation of the observations (stored with a model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normaliser {
    /// Mean per dimension.
    pub mean: Vec<f32>,
    /// Standard deviation per dimension (at least 1e-6).
    pub std: Vec<f32>,
}

impl Normaliser {
    /// Normalise one observation in place.
    pub fn apply(&self, obs: &mut [f32]) {
        for ((o, m), s) in obs.iter_mut().zip(&self.mean).zip(&self.std) {
            *o = (*o - m) / s;
        }
    }

    /// Normalise a batch [N, obs_dim].
    pub fn tensor(&self, obs: &Tensor) -> Tensor {
        let d = self.mean.len() as i64;
        (obs - Tensor::from_slice(&self.mean).view([1, d])) / Tensor::from_slice(&self.std).view([1, d])
    }
}

impl OfflineData {
    /// Steps over all trajectories.
    pub fn steps(&self) -> usize {
        self.trajectories.iter().map(Trajectory::len).sum()
    }

    /// Observation statistics over every step.
    pub fn normaliser(&self) -> Normaliser {
        let d = self.obs_dim;
        let n = self.steps().max(1) as f64;
        let mut sum = vec![0f64; d];
        let mut sq = vec![0f64; d];
        for t in &self.trajectories {
            for o in t.obs.chunks_exact(d) {
                for k in 0..d {
                    sum[k] += o[k] as f64;
                    sq[k] += (o[k] as f64).powi(2);
                }
            }
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
        let std = sq.iter().zip(&mean).map(|(q, m)| ((q / n - m * m).max(0.0).sqrt().max(1e-6)) as f32).collect();
        Normaliser { mean: mean.iter().map(|&m| m as f32).collect(), std }
    }

    /// The best total reward of a trajectory.
    pub fn best_return(&self) -> f64 {
        self.trajectories.iter().map(Trajectory::total).fold(f64::NEG_INFINITY, f64::max)
    }

    /// Every transition (s, a, r, s', terminated) as flat arrays. The last step of a
    /// trajectory that was cut off has no next observation in the data and is left out, so
    /// the learners bootstrap through truncation and never through termination.
    pub fn transitions(&self) -> Transitions {
        self.transitions_with(false)
    }

    /// Every step as a transition, the last step of a cut-off trajectory included (its next
    /// observation is its own): for behaviour cloning, which reads only (s, a).
    pub fn transitions_all(&self) -> Transitions {
        self.transitions_with(true)
    }

    fn transitions_with(&self, keep_cut: bool) -> Transitions {
        let (d, a) = (self.obs_dim, self.act_dim);
        let mut t = Transitions { obs_dim: d, act_dim: a, ..Transitions::default() };
        for tr in &self.trajectories {
            let n = tr.len();
            for i in 0..n {
                let last = i + 1 == n;
                if last && !tr.terminated && !keep_cut {
                    continue;
                }
                t.obs.extend_from_slice(&tr.obs[i * d..(i + 1) * d]);
                t.act.extend_from_slice(&tr.act[i * a..(i + 1) * a]);
                t.rew.push(tr.rew[i]);
                let next = if last { i } else { i + 1 };
                t.next.extend_from_slice(&tr.obs[next * d..(next + 1) * d]);
                t.term.push(if last && tr.terminated { 1.0 } else { 0.0 });
            }
        }
        t
    }
}

/// Transitions of a data set.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Transitions {
    /// Observation size.
    pub obs_dim: usize,
    /// Action size.
    pub act_dim: usize,
    /// Observations.
    pub obs: Vec<f32>,
    /// Actions.
    pub act: Vec<f32>,
    /// Rewards.
    pub rew: Vec<f32>,
    /// Next observations.
    pub next: Vec<f32>,
    /// 1 after a termination.
    pub term: Vec<f32>,
}

impl Transitions {
    /// Transitions held.
    pub fn len(&self) -> usize {
        self.rew.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.rew.is_empty()
    }

    /// A batch of `n` drawn uniformly with replacement; rewards multiplied by `scale`.
    pub fn sample(&self, n: usize, scale: f32, rng: &mut ChaCha8Rng) -> Batch {
        let (d, a) = (self.obs_dim, self.act_dim);
        let mut b = (Vec::with_capacity(n * d), Vec::with_capacity(n * a), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..n {
            let i = rng.random_range(0..self.len());
            b.0.extend_from_slice(&self.obs[i * d..(i + 1) * d]);
            b.1.extend_from_slice(&self.act[i * a..(i + 1) * a]);
            b.2.push(self.rew[i] * scale);
            b.3.extend_from_slice(&self.next[i * d..(i + 1) * d]);
            b.4.push(self.term[i]);
        }
        let t = |v: &[f32], k: usize| Tensor::from_slice(v).view([n as i64, k as i64]);
        Batch { obs: t(&b.0, d), act: t(&b.1, a), rew: t(&b.2, 1), next: t(&b.3, d), term: t(&b.4, 1) }
    }
}

/// A loss curve: (update, loss) every `every` updates, averaged over them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LossCurve {
    /// Update index at the end of each window.
    pub step: Vec<u32>,
    /// Mean loss over the window.
    pub loss: Vec<f64>,
}

impl LossCurve {
    /// Record `loss` of update `step`, keeping window means of `every` updates.
    pub fn push(&mut self, step: u32, loss: f64, every: u32, acc: &mut (f64, u32)) {
        acc.0 += loss;
        acc.1 += 1;
        if acc.1 >= every {
            self.step.push(step);
            self.loss.push(acc.0 / acc.1 as f64);
            *acc = (0.0, 0);
        }
    }
}
