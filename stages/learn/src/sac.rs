//! Soft actor-critic for one vehicle (paper section V-B, eqs 25-32): twin critics with target
//! critics (soft update, Algorithm 1 line 15), a tanh-squashed Gaussian actor with the
//! log-probability correction, and automatic entropy temperature (target entropy -|A|).
//! MAISAC is one of these per vehicle, each with its own replay buffer.

use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use crate::mlp;
use crate::replay::Batch;
use crate::sac_core::{CoreShape, SacCore};
use crate::sorted_vars;
pub use crate::stack::Stack;
pub(crate) use crate::stack::TwinCritic;

/// Hyper-parameters (Table I where it has them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SacConfig {
    /// Hidden width of every network (Table I: 256).
    pub hidden: i64,
    /// Learning rate of actor, critics and temperature (Table I: 3e-4).
    pub lr: f64,
    /// Discount gamma (Table I: 0.99).
    pub gamma: f64,
    /// Soft-update coefficient kappa (Table I: 0.01).
    pub tau: f64,
    /// Initial temperature alpha (Table I: 0.2).
    pub alpha: f64,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self { hidden: 256, lr: 3e-4, gamma: 0.99, tau: 0.01, alpha: 0.2 }
    }
}

const LOG_STD_MIN: f64 = -20.0;
const LOG_STD_MAX: f64 = 2.0;

/// Losses of one update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SacLosses {
    /// Critic loss (eqs 25-26, summed over the twins).
    pub critic: f64,
    /// Actor loss (eq 30).
    pub actor: f64,
    /// Temperature loss (eq 32).
    pub alpha: f64,
    /// Temperature after the update.
    pub alpha_value: f64,
}

/// A trained actor for acting only: the deterministic action tanh(mean).
pub struct Actor {
    vs: nn::VarStore,
    net: nn::Sequential,
    act_dim: i64,
}

impl Actor {
    /// An actor of the given sizes with weights from the safetensors file `path` (written by
    /// [`Sac::save_actor`]; the store keeps it under its hash, without an extension).
    pub fn load(path: &std::path::Path, obs_dim: i64, act_dim: i64, hidden: i64) -> Result<Self, tch::TchError> {
        let mut vs = nn::VarStore::new(tch::Device::Cpu);
        let net = crate::mlp_init(&(vs.root() / "actor"), &[obs_dim, hidden, hidden, 2 * act_dim], true);
        crate::load_safetensors(&mut vs, path)?;
        Ok(Self { vs, net, act_dim })
    }

    /// A fresh actor of the given sizes (the layout of a saved actor, default initialisation);
    /// draws from torch's generator (inside [`crate::seeded`], from the seed given there).
    pub fn fresh(obs_dim: i64, act_dim: i64, hidden: i64) -> Self {
        crate::draw(|| {
            let vs = nn::VarStore::new(tch::Device::Cpu);
            let net = crate::mlp_init(&(vs.root() / "actor"), &[obs_dim, hidden, hidden, 2 * act_dim], false);
            Self { vs, net, act_dim }
        })
    }

    /// This actor widened to `hidden` units a layer, acting as it does (Chen, Goodfellow and
    /// Shlens 2016's function-preserving widening, Net2WiderNet, with zero outgoing weights for
    /// the new units instead of split ones): each weight and bias keeps its values in the
    /// block of the old units; the new units' incoming weights are a fresh initialisation (a
    /// draw from torch's generator) and their outgoing weights are zero, so until a fit moves
    /// them the new units change no output. An error when `hidden` is below the actor's width.
    pub fn widened(&self, hidden: i64) -> Result<Self, tch::TchError> {
        let old = self.vs.variables();
        let first = old
            .get("actor.layer0.weight")
            .ok_or_else(|| tch::TchError::FileFormat("widened: no tensor 'actor.layer0.weight'".into()))?;
        let (h, obs_dim) = (first.size()[0], first.size()[1]);
        if hidden < h {
            return Err(tch::TchError::Shape(format!(
                "widened: {hidden} units a layer is narrower than the actor's {h}"
            )));
        }
        let wide = Self::fresh(obs_dim, self.act_dim, hidden);
        tch::no_grad(|| {
            for (name, var) in wide.vs.variables() {
                let src = &old[&name];
                let rows = src.size()[0];
                if src.dim() == 1 {
                    var.narrow(0, 0, rows).copy_(src);
                } else {
                    let cols = src.size()[1];
                    var.narrow(0, 0, rows).narrow(1, 0, cols).copy_(src);
                    let extra = var.size()[1] - cols;
                    if extra > 0 {
                        // The old units read none of the new ones.
                        let _ = var.narrow(0, 0, rows).narrow(1, cols, extra).zero_();
                    }
                }
            }
        });
        Ok(wide)
    }

    /// An actor of the given sizes with the named tensors (the layout of a saved actor), as
    /// [`Actor::load`] would build it from a file holding them; draws nothing.
    pub fn from_tensors(
        tensors: &[(String, Tensor)],
        obs_dim: i64,
        act_dim: i64,
        hidden: i64,
    ) -> Result<Self, tch::TchError> {
        let mut vs = nn::VarStore::new(tch::Device::Cpu);
        let net = crate::mlp_init(&(vs.root() / "actor"), &[obs_dim, hidden, hidden, 2 * act_dim], true);
        let saved = tensors.iter().map(|(n, t)| (n.clone(), t.shallow_clone())).collect();
        crate::fill(&mut vs, &saved, "ensemble member")?;
        Ok(Self { vs, net, act_dim })
    }

    /// The action in [-1, 1]^act for one observation.
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        let _ = &self.vs;
        tch::no_grad(|| {
            let o = Tensor::from_slice(obs).view([1, obs.len() as i64]);
            let a = mean_action(&self.net.forward(&o), self.act_dim);
            Vec::<f32>::try_from(a.flatten(0, -1)).expect("float tensor")
        })
    }
}

/// Half-planes in the action space that [`Actor::fit_mean_with`] keeps the mean action in.
#[derive(Debug, Clone, Copy)]
pub struct Barrier<'a> {
    /// For each row of the set, `per_row` half-planes `c . x <= d`, each as the action's size
    /// of coefficients c and then d (an all-zero half-plane holds everywhere).
    pub rows: &'a [f32],
    /// Half-planes a row.
    pub per_row: usize,
    /// The weight of the squared excess beside the squared error.
    pub weight: f64,
}

impl Actor {
    /// Fit the mean action tanh(mean(s)) to `labels` (rows of the action size, one per row of
    /// `obs`) by squared error: `steps` Adam steps at `lr` on minibatches of `batch` rows drawn
    /// with `seed`, from the weights the actor has. The log standard deviation is left to
    /// follow the shared layers (acting reads the mean only). Returns the mean loss over every
    /// row before and after. For distilling a filtered policy into its actor
    /// (`mmots_train::distill`).
    pub fn fit_mean(
        &mut self,
        obs: &[f32],
        labels: &[f32],
        steps: u32,
        batch: usize,
        lr: f64,
        seed: u64,
    ) -> Result<(f64, f64), tch::TchError> {
        self.fit_mean_with(obs, labels, None, steps, batch, lr, seed)
    }

    /// [`Actor::fit_mean`] with, where `barrier` is given, a second term: for each row its
    /// half-planes `c . x <= d` in the action space, and `weight` times the sum over them of
    /// max(0, c . tanh(mean(s)) - d)^2, averaged over the minibatch, added to the squared
    /// error. The minibatches are the same rows as without it; the returned losses are the
    /// squared error alone.
    #[allow(clippy::too_many_arguments)]
    pub fn fit_mean_with(
        &mut self,
        obs: &[f32],
        labels: &[f32],
        barrier: Option<Barrier<'_>>,
        steps: u32,
        batch: usize,
        lr: f64,
        seed: u64,
    ) -> Result<(f64, f64), tch::TchError> {
        use rand::{Rng, SeedableRng};
        let a = self.act_dim as usize;
        let n = labels.len() / a.max(1);
        if n == 0 || labels.len() != n * a || !obs.len().is_multiple_of(n) {
            return Err(tch::TchError::Shape(format!(
                "fit_mean: {} observation values and {} labels of {a} are not rows of one set",
                obs.len(),
                labels.len()
            )));
        }
        // Values of one row's half-planes.
        let hw = barrier.map_or(0, |b| b.per_row * (a + 1));
        if let Some(b) = barrier {
            if b.per_row == 0 || b.rows.len() != n * hw {
                return Err(tch::TchError::Shape(format!(
                    "fit_mean: {} half-plane values are not {} rows of {} half-planes of {}",
                    b.rows.len(),
                    n,
                    b.per_row,
                    a + 1
                )));
            }
        }
        let d = obs.len() / n;
        let all_x = Tensor::from_slice(obs).view([n as i64, d as i64]);
        let all_y = Tensor::from_slice(labels).view([n as i64, a as i64]);
        let whole = |net: &nn::Sequential| {
            tch::no_grad(|| {
                (mean_action(&net.forward(&all_x), self.act_dim) - &all_y).pow_tensor_scalar(2).mean(Kind::Float)
            })
            .double_value(&[])
        };
        let before = whole(&self.net);
        self.vs.unfreeze();
        let mut opt = crate::optim::Adam::new(&self.vs, lr)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (mut xb, mut yb, mut hb) = (vec![0f32; batch * d], vec![0f32; batch * a], vec![0f32; batch * hw]);
        for _ in 0..steps {
            for j in 0..batch {
                let r = rng.random_range(0..n);
                xb[j * d..(j + 1) * d].copy_from_slice(&obs[r * d..(r + 1) * d]);
                yb[j * a..(j + 1) * a].copy_from_slice(&labels[r * a..(r + 1) * a]);
                if let Some(b) = barrier {
                    hb[j * hw..(j + 1) * hw].copy_from_slice(&b.rows[r * hw..(r + 1) * hw]);
                }
            }
            let x = Tensor::from_slice(&xb).view([batch as i64, d as i64]);
            let y = Tensor::from_slice(&yb).view([batch as i64, a as i64]);
            let mean = mean_action(&self.net.forward(&x), self.act_dim);
            let squared = (&mean - y).pow_tensor_scalar(2).mean(Kind::Float);
            let loss = match barrier {
                None => squared,
                Some(b) => {
                    let h = Tensor::from_slice(&hb).view([batch as i64, b.per_row as i64, a as i64 + 1]);
                    let c = h.narrow(2, 0, a as i64);
                    let rhs = h.select(2, a as i64);
                    let excess = ((c * mean.unsqueeze(1)).sum_dim_intlist(2, false, Kind::Float) - rhs).relu();
                    squared
                        + excess.pow_tensor_scalar(2).sum_dim_intlist(1, false, Kind::Float).mean(Kind::Float)
                            * b.weight
                }
            };
            opt.backward_step(&loss);
        }
        self.vs.freeze();
        Ok((before, whole(&self.net)))
    }

    /// Write the weights as [`Sac::save_actor`] does (read back by [`Actor::load`]).
    pub fn save(&self, path: &std::path::Path) -> Result<(), tch::TchError> {
        Tensor::write_safetensors(&sorted_vars(&self.vs), path)
    }
}

/// One vehicle's SAC.
pub struct Sac {
    cfg: SacConfig,
    core: SacCore<nn::Sequential>,
}

/// A tanh-squashed Gaussian sample from an actor whose output is (mean, log std), and its
/// log-probability with the change-of-variables correction (eq 29).
pub(crate) fn squashed_sample(actor: &nn::Sequential, act_dim: i64, obs: &Tensor) -> (Tensor, Tensor) {
    squash(&actor.forward(obs), act_dim)
}

/// The mean action of a tanh-squashed Gaussian, tanh of its mean, from an actor's output (mean
/// and log standard deviation along the last axis): the action an evaluation plays.
pub(crate) fn mean_action(out: &Tensor, act_dim: i64) -> Tensor {
    out.split(act_dim, -1)[0].tanh()
}

/// A tanh-squashed Gaussian sample and its log-probability from an actor's output (mean and
/// log standard deviation along the last axis), for any leading shape.
pub(crate) fn squash(out: &Tensor, act_dim: i64) -> (Tensor, Tensor) {
    let parts = out.split(act_dim, -1);
    let (mean, log_std) = (&parts[0], parts[1].clamp(LOG_STD_MIN, LOG_STD_MAX));
    let std = log_std.exp();
    let eps = crate::draw(|| Tensor::randn_like(mean));
    let u = mean + &std * &eps;
    let a = u.tanh();
    let logp = squashed_density(&eps, &log_std, &a);
    (a, logp)
}

/// log N(u; mean, std) - sum log(1 - tanh(u)^2), the change of variables of the squash, from
/// z = (u - mean) / std, the log standard deviation and a = tanh(u); summed over the last axis.
fn squashed_density(z: &Tensor, log_std: &Tensor, a: &Tensor) -> Tensor {
    let log_n = (z.pow_tensor_scalar(2) * -0.5 - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln()).sum_dim_intlist(
        [-1i64].as_slice(),
        true,
        Kind::Float,
    );
    let corr =
        (a.pow_tensor_scalar(2) * -1.0 + (1.0 + 1e-6)).log().sum_dim_intlist([-1i64].as_slice(), true, Kind::Float);
    log_n - corr
}

/// The log-probability [.., 1] of actions `act` in [-1, 1] under the tanh-squashed Gaussian of
/// an actor's output (`squash`'s density, evaluated at given actions rather than drawn ones).
/// Actions are first pulled `ACT_EDGE` inside the interval: at +-1 the pre-squash value is
/// infinite, and an expert that saturates its commands gives such actions (5.8 % of quick's
/// expert speed commands are within 0.01 of the edge:
/// `scripts/py experiments/tools/saturation.py` on its data set).
pub(crate) fn squashed_log_prob(out: &Tensor, act_dim: i64, act: &Tensor) -> Tensor {
    let parts = out.split(act_dim, -1);
    let (mean, log_std) = (&parts[0], parts[1].clamp(LOG_STD_MIN, LOG_STD_MAX));
    let a = act.clamp(-1.0 + ACT_EDGE, 1.0 - ACT_EDGE);
    let u = a.atanh();
    let z = (u - mean) / log_std.exp();
    squashed_density(&z, &log_std, &a)
}

/// How far inside [-1, 1] `squashed_log_prob` moves an action first (atanh(1 - 1e-4) = 4.95).
const ACT_EDGE: f64 = 1e-4;

impl Sac {
    /// Fresh networks for observations of `obs_dim` and actions of `act_dim` in [-1, 1].
    pub fn new(obs_dim: i64, act_dim: i64, cfg: SacConfig) -> Result<Self, tch::TchError> {
        crate::draw(|| Self::build(obs_dim, act_dim, cfg))
    }

    fn build(obs_dim: i64, act_dim: i64, cfg: SacConfig) -> Result<Self, tch::TchError> {
        let shape = CoreShape {
            act_dim,
            critic_members: 2,
            critic_sizes: &[obs_dim + act_dim, cfg.hidden, cfg.hidden, 1],
            alpha_shape: &[1],
            log_alpha: cfg.alpha.ln(),
            lr: (cfg.lr, cfg.lr, cfg.lr),
        };
        let core = SacCore::build(&shape, |p| mlp(p, &[obs_dim, cfg.hidden, cfg.hidden, 2 * act_dim]))?;
        Ok(Self { cfg, core })
    }

    /// Squashed sample and its log-probability for a batch of observations.
    fn sample(&self, obs: &Tensor) -> (Tensor, Tensor) {
        squashed_sample(&self.core.actor, self.core.act_dim, obs)
    }

    /// Both critics, [2, B, 1].
    fn q(net: &TwinCritic, obs: &Tensor, act: &Tensor) -> Tensor {
        net.forward(&Tensor::cat(&[obs, act], 1))
    }

    /// The smaller of the twins, [B, 1].
    fn q_min(net: &TwinCritic, obs: &Tensor, act: &Tensor) -> Tensor {
        Self::q(net, obs, act).amin([0i64].as_slice(), false)
    }

    /// The action for one observation: the mean squashed (`deterministic`) or a sample.
    pub fn act(&self, obs: &[f32], deterministic: bool) -> Vec<f32> {
        tch::no_grad(|| {
            let o = Tensor::from_slice(obs).view([1, obs.len() as i64]);
            let a = if deterministic {
                mean_action(&self.core.actor.forward(&o), self.core.act_dim)
            } else {
                self.sample(&o).0
            };
            Vec::<f32>::try_from(a.flatten(0, -1)).expect("float tensor")
        })
    }

    /// Current temperature alpha.
    pub fn alpha(&self) -> f64 {
        self.core.log_alpha.exp().double_value(&[0])
    }

    /// One gradient step on every network from a batch, then the soft target update.
    pub fn update(&mut self, b: &Batch) -> SacLosses {
        let alpha = self.core.log_alpha.exp().detach();
        // The sample at s' for the target needs no gradient: a pass of its own under no_grad
        // keeps the actor's backward to the batch at s (one pass over (s, s') would carry the
        // zero gradients of s' through every layer's backward, half of its work). The critic
        // step below does not touch the actor, so the sample at s for eq 30 can be drawn first.
        let (a_new, logp) = self.sample(&b.obs);
        let (a2, logp2) = tch::no_grad(|| self.sample(&b.next));
        // eqs 25-28: targets through the target critics, no bootstrap after a termination.
        let y: Tensor = tch::no_grad(|| {
            let qt = Self::q_min(&self.core.target, &b.next, &a2) - &alpha * logp2;
            &b.rew + (1.0 - &b.term) * self.cfg.gamma * qt
        });
        // 0.5 mean (Q1 - y)^2 + 0.5 mean (Q2 - y)^2 is the mean over both twins.
        let critic_loss =
            (Self::q(&self.core.critic, &b.obs, &b.act) - y.unsqueeze(0)).pow_tensor_scalar(2).mean(Kind::Float);
        self.core.critic_opt.backward_step(&critic_loss);
        // eq 30 with the reparameterised sample. The critics are frozen meanwhile: the actor's
        // loss needs gradients through them, not of their weights.
        self.core.critic_vs.freeze();
        let q_new = Self::q_min(&self.core.critic, &b.obs, &a_new);
        let actor_loss = (&alpha * &logp - q_new).mean(Kind::Float);
        self.core.actor_opt.backward_step(&actor_loss);
        self.core.critic_vs.unfreeze();
        // eq 32 with target entropy -|A|.
        let target = -(self.core.act_dim as f64);
        let alpha_loss = -(&self.core.log_alpha * (logp.detach() + target)).mean(Kind::Float);
        self.core.alpha_opt.backward_step(&alpha_loss);
        self.core.soft_update(self.cfg.tau);
        SacLosses {
            critic: critic_loss.double_value(&[]),
            actor: actor_loss.double_value(&[]),
            alpha: alpha_loss.double_value(&[]),
            alpha_value: self.alpha(),
        }
    }

    /// The critics' smaller value of actions `act` at observations `obs` (both [N, dim]).
    pub fn value(&self, obs: &Tensor, act: &Tensor) -> Tensor {
        tch::no_grad(|| Self::q_min(&self.core.critic, obs, act))
    }

    /// Save the actor's weights (safetensors when the name ends in `.safetensors`).
    pub fn save_actor(&self, path: &std::path::Path) -> Result<(), tch::TchError> {
        self.core.actor_vs.save(path)
    }

    /// Every weight, sorted by name, flattened (for hashing and determinism checks).
    pub fn weights(&self) -> Vec<f32> {
        self.core.weights()
    }
}
