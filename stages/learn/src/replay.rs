//! A replay buffer of one vehicle (decentralised training: every vehicle has its own), with
//! seeded sampling.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tch::{Device, Tensor};

/// A ring buffer of transitions (s, a, r, s', terminated).
#[derive(Debug)]
pub struct Replay {
    cap: usize,
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    act: Vec<f32>,
    rew: Vec<f32>,
    next: Vec<f32>,
    term: Vec<f32>,
    len: usize,
    head: usize,
    rng: ChaCha8Rng,
}

/// A sampled batch as tensors.
#[derive(Debug)]
pub struct Batch {
    /// Observations [B, obs].
    pub obs: Tensor,
    /// Actions [B, act].
    pub act: Tensor,
    /// Rewards [B, 1].
    pub rew: Tensor,
    /// Next observations [B, obs].
    pub next: Tensor,
    /// 1 where the transition ended the episode for real (no bootstrap), 0 otherwise;
    /// truncations are 0, so learners bootstrap through them.
    pub term: Tensor,
}

impl Batch {
    /// Batches of one size stacked along a new leading axis ([V, B, ...]): the batches of the
    /// vehicles of an ensemble, one each, as [`crate::ensemble::SacEnsemble::update_stacked`]
    /// takes them.
    pub fn stack(batches: &[Batch]) -> Batch {
        let stack = |f: fn(&Batch) -> &Tensor| Tensor::stack(&batches.iter().map(f).collect::<Vec<_>>(), 0);
        Batch {
            obs: stack(|b| &b.obs),
            act: stack(|b| &b.act),
            rew: stack(|b| &b.rew),
            next: stack(|b| &b.next),
            term: stack(|b| &b.term),
        }
    }
}

impl Replay {
    /// An empty buffer of `cap` transitions; `seed` seeds its sampling.
    pub fn new(cap: usize, obs_dim: usize, act_dim: usize, seed: u64) -> Self {
        Self {
            cap,
            obs_dim,
            act_dim,
            obs: vec![0.0; cap * obs_dim],
            act: vec![0.0; cap * act_dim],
            rew: vec![0.0; cap],
            next: vec![0.0; cap * obs_dim],
            term: vec![0.0; cap],
            len: 0,
            head: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Everything it holds and its generator's position.
    pub(crate) fn put_state(&self, w: &mut crate::checkpoint::Writer) {
        w.u64(self.cap as u64);
        w.u64(self.obs_dim as u64);
        w.u64(self.act_dim as u64);
        w.u64(self.len as u64);
        w.u64(self.head as u64);
        let (o, a, n) = (self.obs_dim, self.act_dim, self.len);
        w.f32s(&self.obs[..n * o]);
        w.f32s(&self.act[..n * a]);
        w.f32s(&self.rew[..n]);
        w.f32s(&self.next[..n * o]);
        w.f32s(&self.term[..n]);
        crate::checkpoint::put_rng(w, &self.rng);
    }

    /// Restore what [`Replay::put_state`] wrote into a buffer of the same shape.
    pub(crate) fn get_state(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), String> {
        let shape = [r.u64()?, r.u64()?, r.u64()?];
        if shape != [self.cap as u64, self.obs_dim as u64, self.act_dim as u64] {
            return Err(format!(
                "replay buffer of shape {shape:?} saved, [{}, {}, {}] expected",
                self.cap, self.obs_dim, self.act_dim
            ));
        }
        let (len, head) = (r.u64()? as usize, r.u64()? as usize);
        if len > self.cap || head >= self.cap.max(1) {
            return Err(format!("replay buffer with {len} transitions and head {head} in {}", self.cap));
        }
        let (o, a) = (self.obs_dim, self.act_dim);
        r.f32s_into(&mut self.obs[..len * o])?;
        r.f32s_into(&mut self.act[..len * a])?;
        r.f32s_into(&mut self.rew[..len])?;
        r.f32s_into(&mut self.next[..len * o])?;
        r.f32s_into(&mut self.term[..len])?;
        self.rng = crate::checkpoint::get_rng(r)?;
        self.len = len;
        self.head = head;
        Ok(())
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Add one transition (overwriting the oldest when full).
    pub fn push(&mut self, obs: &[f32], act: &[f32], rew: f32, next: &[f32], terminated: bool) {
        let (o, a, h) = (self.obs_dim, self.act_dim, self.head);
        self.obs[h * o..(h + 1) * o].copy_from_slice(obs);
        self.act[h * a..(h + 1) * a].copy_from_slice(act);
        self.rew[h] = rew;
        self.next[h * o..(h + 1) * o].copy_from_slice(next);
        self.term[h] = if terminated { 1.0 } else { 0.0 };
        self.head = (h + 1) % self.cap;
        self.len = (self.len + 1).min(self.cap);
    }

    /// `n` transitions drawn uniformly with replacement.
    pub fn sample(&mut self, n: usize) -> Batch {
        let (o, a) = (self.obs_dim, self.act_dim);
        let mut obs = Vec::with_capacity(n * o);
        let mut act = Vec::with_capacity(n * a);
        let mut rew = Vec::with_capacity(n);
        let mut next = Vec::with_capacity(n * o);
        let mut term = Vec::with_capacity(n);
        for _ in 0..n {
            let i = self.rng.random_range(0..self.len);
            obs.extend_from_slice(&self.obs[i * o..(i + 1) * o]);
            act.extend_from_slice(&self.act[i * a..(i + 1) * a]);
            rew.push(self.rew[i]);
            next.extend_from_slice(&self.next[i * o..(i + 1) * o]);
            term.push(self.term[i]);
        }
        let t = |v: &[f32], d: usize| Tensor::from_slice(v).view([n as i64, d as i64]).to_device(Device::Cpu);
        Batch { obs: t(&obs, o), act: t(&act, a), rew: t(&rew, 1), next: t(&next, o), term: t(&term, 1) }
    }
}
