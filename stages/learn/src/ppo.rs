//! PPO for one vehicle and IPPO, the baseline of Fig 3: one PPO learner per vehicle (its own
//! actor, critic, optimiser and rollout buffer), the clipped surrogate objective (clip 0.2),
//! generalised advantage estimation (lambda 0.95), and the usual defaults: 2048 steps a
//! rollout, 10 epochs of minibatches of 64, Adam 3e-4, value coefficient 0.5, gradient clip
//! 0.5, a state-independent log standard deviation. Actions are Gaussian and clipped to
//! [-1, 1] only on the way to the vehicle. Values bootstrap through truncation, never through
//! termination.

use mmots_sim::{Action, Env};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use crate::maisac::{to_command, EpisodeRecord, Tally};

/// PPO settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PpoConfig {
    /// Hidden width of actor and critic (2 layers).
    pub hidden: i64,
    /// Adam learning rate.
    pub lr: f64,
    /// Discount.
    pub gamma: f64,
    /// GAE lambda.
    pub lambda: f64,
    /// Clipping of the probability ratio.
    pub clip: f64,
    /// Steps of one vehicle per rollout.
    pub horizon: usize,
    /// Epochs per rollout.
    pub epochs: usize,
    /// Minibatch size.
    pub minibatch: usize,
    /// Weight of the value loss.
    pub value_coef: f64,
    /// Weight of the entropy bonus.
    pub entropy_coef: f64,
    /// Gradient-norm clip.
    pub max_grad_norm: f64,
    /// Rewards are multiplied by this.
    pub reward_scale: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            hidden: 256,
            lr: 3e-4,
            gamma: 0.99,
            lambda: 0.95,
            clip: 0.2,
            horizon: 2048,
            epochs: 10,
            minibatch: 64,
            value_coef: 0.5,
            entropy_coef: 0.0,
            max_grad_norm: 0.5,
            reward_scale: 0.01,
        }
    }
}

/// One vehicle's PPO.
pub struct Ppo {
    cfg: PpoConfig,
    vs: nn::VarStore,
    actor: nn::Sequential,
    critic: nn::Sequential,
    log_std: Tensor,
    opt: crate::optim::Adam,
    buf: Rollout,
}

#[derive(Default)]
struct Rollout {
    obs: Vec<f32>,
    act: Vec<f32>,
    logp: Vec<f32>,
    rew: Vec<f32>,
    value: Vec<f32>,
    /// Value of the observation after the step when the episode was cut off there.
    cut_value: Vec<f32>,
    term: Vec<bool>,
    end: Vec<bool>,
}

impl Ppo {
    /// Fresh networks.
    pub fn new(obs_dim: i64, act_dim: i64, cfg: PpoConfig) -> Result<Self, tch::TchError> {
        crate::draw(|| Self::build(obs_dim, act_dim, cfg))
    }

    fn build(obs_dim: i64, act_dim: i64, cfg: PpoConfig) -> Result<Self, tch::TchError> {
        let vs = nn::VarStore::new(tch::Device::Cpu);
        let actor = crate::mlp(&(vs.root() / "actor"), &[obs_dim, cfg.hidden, cfg.hidden, act_dim]);
        let critic = crate::mlp(&(vs.root() / "critic"), &[obs_dim, cfg.hidden, cfg.hidden, 1]);
        let log_std = vs.root().var("log_std", &[act_dim], nn::Init::Const(-0.5));
        // The crate's fused Adam (PyTorch's formula and defaults), as MAISAC's and the offline
        // learners': libtorch's `nn::Adam` gave other bytes on another processor.
        let opt = crate::optim::Adam::new(&vs, cfg.lr)?;
        Ok(Self { cfg, vs, actor, critic, log_std, opt, buf: Rollout::default() })
    }

    fn log_prob(&self, mean: &Tensor, act: &Tensor) -> Tensor {
        let z = (act - mean) / self.log_std.exp();
        (z.pow_tensor_scalar(2) * -0.5 - &self.log_std - 0.5 * (2.0 * std::f64::consts::PI).ln()).sum_dim_intlist(
            [-1i64].as_slice(),
            false,
            Kind::Float,
        )
    }

    /// A sampled action, its log-probability and the value of `obs`.
    pub fn sample(&self, obs: &[f32]) -> (Vec<f32>, f32, f32) {
        tch::no_grad(|| {
            let o = Tensor::from_slice(obs).view([1, obs.len() as i64]);
            let mean = self.actor.forward(&o);
            let a = &mean + crate::draw(|| Tensor::randn_like(&mean)) * self.log_std.exp();
            let logp = self.log_prob(&mean, &a).double_value(&[0]) as f32;
            let v = self.critic.forward(&o).double_value(&[0, 0]) as f32;
            (Vec::<f32>::try_from(a.view([-1])).expect("float"), logp, v)
        })
    }

    /// The value of one observation.
    pub fn value(&self, obs: &[f32]) -> f32 {
        tch::no_grad(|| {
            self.critic.forward(&Tensor::from_slice(obs).view([1, obs.len() as i64])).double_value(&[0, 0]) as f32
        })
    }

    /// Record one step. `cut_value` is V(s') when the episode was truncated after it.
    #[allow(clippy::too_many_arguments)]
    pub fn record(&mut self, obs: &[f32], act: &[f32], logp: f32, value: f32, rew: f64, term: bool, cut: Option<f32>) {
        let b = &mut self.buf;
        b.obs.extend_from_slice(obs);
        b.act.extend_from_slice(act);
        b.logp.push(logp);
        b.value.push(value);
        b.rew.push((rew * self.cfg.reward_scale) as f32);
        b.term.push(term);
        b.end.push(term || cut.is_some());
        b.cut_value.push(cut.unwrap_or(0.0));
    }

    /// Steps waiting for an update.
    pub fn pending(&self) -> usize {
        self.buf.rew.len()
    }

    /// Update on the buffer; `last_value` is V of the current observation when the rollout
    /// stops mid-episode. Clears the buffer.
    pub fn update(&mut self, last_value: f32, rng: &mut ChaCha8Rng) {
        let b = std::mem::take(&mut self.buf);
        let n = b.rew.len();
        if n == 0 {
            return;
        }
        let (g, l) = (self.cfg.gamma as f32, self.cfg.lambda as f32);
        let mut adv = vec![0f32; n];
        let mut next_adv = 0f32;
        for t in (0..n).rev() {
            let next_v = if b.term[t] {
                0.0
            } else if b.end[t] {
                b.cut_value[t]
            } else if t + 1 < n {
                b.value[t + 1]
            } else {
                last_value
            };
            let carry = if b.end[t] { 0.0 } else { next_adv };
            let delta = b.rew[t] + g * next_v - b.value[t];
            adv[t] = delta + g * l * carry;
            next_adv = adv[t];
        }
        let ret: Vec<f32> = adv.iter().zip(&b.value).map(|(a, v)| a + v).collect();
        let d = b.obs.len() / n;
        let a = b.act.len() / n;
        let obs = Tensor::from_slice(&b.obs).view([n as i64, d as i64]);
        let act = Tensor::from_slice(&b.act).view([n as i64, a as i64]);
        let old_logp = Tensor::from_slice(&b.logp);
        let ret = Tensor::from_slice(&ret);
        let adv = Tensor::from_slice(&adv);
        let adv = (&adv - adv.mean(Kind::Float)) / (adv.std(true) + 1e-8);
        let mut idx: Vec<i64> = (0..n as i64).collect();
        for _ in 0..self.cfg.epochs {
            idx.shuffle(rng);
            for chunk in idx.chunks(self.cfg.minibatch) {
                let i = Tensor::from_slice(chunk);
                let (o, ac) = (obs.index_select(0, &i), act.index_select(0, &i));
                let logp = self.log_prob(&self.actor.forward(&o), &ac);
                let ratio = (&logp - old_logp.index_select(0, &i)).exp();
                let ad = adv.index_select(0, &i);
                let surr = (&ratio * &ad).min_other(&(ratio.clamp(1.0 - self.cfg.clip, 1.0 + self.cfg.clip) * &ad));
                let v = self.critic.forward(&o).squeeze_dim(1);
                let v_loss = (v - ret.index_select(0, &i)).pow_tensor_scalar(2).mean(Kind::Float);
                let entropy = (&self.log_std + 0.5 * (1.0 + (2.0 * std::f64::consts::PI).ln())).sum(Kind::Float);
                let loss = -surr.mean(Kind::Float) + self.cfg.value_coef * v_loss - self.cfg.entropy_coef * entropy;
                self.opt.backward_step_clip_norm(&loss, self.cfg.max_grad_norm);
            }
        }
    }

    /// Save actor, critic and log-std (safetensors).
    pub fn save(&self, path: &std::path::Path) -> Result<(), tch::TchError> {
        self.vs.save(path)
    }

    /// Every weight, sorted by name.
    pub fn weights(&self) -> Vec<f32> {
        crate::flat_weights(&[&self.vs])
    }
}

/// IPPO: one PPO per vehicle of `env`; episode k runs with seed `seed * 1_000_003 + k`, as in
/// MAISAC, so the two see the same starts. `after` sees every finished episode.
pub fn train(
    env: &mut Env,
    cfg: &PpoConfig,
    episodes: u32,
    seed: u64,
    after: impl FnMut(&EpisodeRecord, &[Ppo]) -> Result<(), String>,
) -> Result<(Vec<Ppo>, Vec<EpisodeRecord>), String> {
    crate::seeded(seed, || train_seeded(env, cfg, episodes, seed, after))
}

fn train_seeded(
    env: &mut Env,
    cfg: &PpoConfig,
    episodes: u32,
    seed: u64,
    mut after: impl FnMut(&EpisodeRecord, &[Ppo]) -> Result<(), String>,
) -> Result<(Vec<Ppo>, Vec<EpisodeRecord>), String> {
    let n = env.n_agents();
    let mut agents: Vec<Ppo> = (0..n)
        .map(|i| Ppo::new(env.obs_size(env.role(i)) as i64, 2, *cfg).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut history = Vec::new();
    let mut acts = vec![Action::default(); n];
    let mut taken: Vec<(Vec<f32>, f32, f32)> = vec![(Vec::new(), 0.0, 0.0); n];
    for ep in 0..episodes {
        env.reset_in_place(seed.wrapping_mul(1_000_003).wrapping_add(ep as u64)).map_err(|e| e.to_string())?;
        let mut tally = Tally::new(n);
        while env.running() {
            let before: Vec<Vec<f32>> = (0..n).map(|i| env.obs(i).to_vec()).collect();
            let active: Vec<bool> = (0..n).map(|i| env.active(i)).collect();
            for i in 0..n {
                if active[i] {
                    taken[i] = agents[i].sample(&before[i]);
                    let a: Vec<f32> = taken[i].0.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
                    acts[i] = to_command(&a, env.limits(env.role(i)));
                }
            }
            env.step_in_place(&acts).map_err(|e| e.to_string())?;
            for i in 0..n {
                if !active[i] {
                    continue;
                }
                let r = env.rewards()[i];
                tally.see(env, i);
                let cut = env.truncated()[i].then(|| agents[i].value(env.obs(i)));
                let (a, logp, v) = &taken[i];
                let (a, logp, v) = (a.clone(), *logp, *v);
                agents[i].record(&before[i], &a, logp, v, r, env.terminated()[i], cut);
                if agents[i].pending() >= cfg.horizon {
                    let last = if env.active(i) { agents[i].value(env.obs(i)) } else { 0.0 };
                    agents[i].update(last, &mut rng);
                }
            }
        }
        let rec = tally.finish(ep, env.t());
        after(&rec, &agents)?;
        history.push(rec);
    }
    Ok((agents, history))
}
