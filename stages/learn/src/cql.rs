//! Conservative Q-learning (Kumar et al. 2020, the CQL(H) variant on SAC), the second offline
//! baseline of Fig 13: twin critics of three hidden layers (3 x 256), a tanh-squashed Gaussian
//! actor, automatic entropy temperature, and the conservative term
//! `weight * (logsumexp_a Q(s, a) - Q(s, a_data))`, with the log-sum-exp estimated from
//! `samples` uniform actions and `samples` actions of the policy at s and at s' each, importance
//! weighted by their densities. With `lagrange` the weight's multiplier is a dual variable that
//! holds the weighted term near a target (the Lagrangian form). With `bc_start` the actor's
//! first steps learn the data's actions, by likelihood (the warm start of Kumar et al.'s code)
//! or by BC's squared error (`bc_mse`). With `bc_lambda` the actor keeps BC's squared error after
//! the warm start, beside SAC's term scaled by the critics' mean magnitude (TD3+BC's form,
//! Fujimoto and Gu 2021).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use crate::offline::{LossCurve, Normaliser, OfflineData};
use crate::replay::Batch;
use crate::sac::{mean_action, squash, squashed_log_prob, squashed_sample, TwinCritic};
use crate::sac_core::{CoreShape, SacCore};

/// Settings of CQL.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CqlConfig {
    /// Hidden width (actor: 2 layers, critics: 3 layers).
    pub hidden: i64,
    /// Actor learning rate (3e-5).
    pub policy_lr: f64,
    /// Critic learning rate (3e-4).
    pub q_lr: f64,
    /// Conservative weight (10).
    pub weight: f64,
    /// Actions sampled per state for the log-sum-exp (10).
    pub samples: i64,
    /// Discount.
    pub gamma: f64,
    /// Soft-update coefficient of the target critics.
    pub tau: f64,
    /// Batch size.
    pub batch: usize,
    /// Gradient steps.
    pub steps: u32,
    /// Rewards are multiplied by this.
    pub reward_scale: f64,
    /// The Lagrangian form (Kumar et al. 2020, eq 4 with the dual variable): the conservative
    /// term enters the critic loss as alpha' (weight x gap - `lagrange`), alpha' >= 0 learned
    /// by dual descent at the critics' rate, so that weight x gap is held near this target
    /// instead of being pushed down without bound (default: none, a fixed weight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lagrange: Option<f64>,
    /// A warm start of the actor (Kumar et al. 2020's code, `policy_eval_start`): for its first
    /// this many steps the actor learns the data's actions by likelihood, `alpha log pi(a~|s) -
    /// log pi(a_data|s)`, instead of following the critics; the critics and the temperature
    /// learn throughout (default: none, the actor follows the critics from the first step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bc_start: Option<u32>,
    /// How the warm start fits the data's actions: by likelihood (false, the default, Kumar et
    /// al.'s code) or by the squared error of the mean action (true, BC's loss); the entropy
    /// term is the same in both.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub bc_mse: bool,
    /// A behaviour term throughout (TD3+BC's form, Fujimoto and Gu 2021, whose alpha is this
    /// lambda): once it follows the critics, the actor's loss is `lambda (alpha log pi - Q) /
    /// mean |Q| + (mean action - a_data)^2`, the mean magnitude of the batch's Q taken as a
    /// constant, so that lambda weighs the critics against BC's squared error whatever the
    /// scale of the reward (default: none, `alpha log pi - Q` alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bc_lambda: Option<f64>,
}

impl Default for CqlConfig {
    fn default() -> Self {
        Self {
            hidden: 256,
            policy_lr: 3e-5,
            q_lr: 3e-4,
            weight: 10.0,
            samples: 10,
            gamma: 0.99,
            tau: 0.005,
            batch: 256,
            steps: 5000,
            reward_scale: 0.01,
            lagrange: None,
            bc_start: None,
            bc_mse: false,
            bc_lambda: None,
        }
    }
}

/// A CQL learner: actor, twin critics and their targets, temperature, and with `lagrange` the
/// conservative term's dual variable.
pub struct Cql {
    cfg: CqlConfig,
    core: SacCore<nn::Sequential>,
    /// `lagrange`: log alpha' (0 at the start, alpha' = 1) and its Adam.
    dual: Option<Dual>,
    /// Observation normaliser.
    pub norm: Normaliser,
    /// Updates done, for `bc_start`.
    updates: u32,
}

/// The dual variable of the Lagrangian form.
struct Dual {
    _vs: nn::VarStore,
    log_alpha: Tensor,
    opt: crate::optim::Adam,
}

/// Losses of one CQL update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CqlLosses {
    /// TD loss of the critics.
    pub td: f64,
    /// Conservative term (before the weight).
    pub conservative: f64,
    /// Actor loss.
    pub actor: f64,
    /// The conservative term's multiplier alpha' of this update (1 with a fixed weight).
    pub alpha_prime: f64,
}

impl Cql {
    /// Fresh networks.
    pub fn new(obs_dim: usize, act_dim: usize, cfg: CqlConfig, norm: Normaliser) -> Result<Self, tch::TchError> {
        crate::draw(|| Self::build(obs_dim, act_dim, cfg, norm))
    }

    fn build(obs_dim: usize, act_dim: usize, cfg: CqlConfig, norm: Normaliser) -> Result<Self, tch::TchError> {
        let (o, a, h) = (obs_dim as i64, act_dim as i64, cfg.hidden);
        // The crate's Adam, as SAC and MAIDT use: libtorch's gave other bytes on another
        // processor in the reproducible mode (docs/model.md, "Optimiser").
        let shape = CoreShape {
            act_dim: a,
            critic_members: 2,
            critic_sizes: &[o + a, h, h, h, 1],
            alpha_shape: &[1],
            log_alpha: 0.0,
            lr: (cfg.policy_lr, cfg.q_lr, cfg.policy_lr),
        };
        let core = SacCore::build(&shape, |p| crate::mlp(p, &[o, h, h, 2 * a]))?;
        // After the core, and a constant: the core's draws are those of a fixed weight.
        let dual = match cfg.lagrange {
            None => None,
            Some(_) => {
                let vs = nn::VarStore::new(tch::Device::Cpu);
                let log_alpha = vs.root().var("log_alpha_prime", &[1], nn::Init::Const(0.0));
                let opt = crate::optim::Adam::new(&vs, cfg.q_lr)?;
                Some(Dual { _vs: vs, log_alpha, opt })
            }
        };
        Ok(Self { cfg, core, dual, norm, updates: 0 })
    }

    /// Train on `data`; returns the learner and the curve of its critic loss (TD plus the
    /// weighted conservative term), every 50 steps.
    pub fn train(data: &OfflineData, cfg: &CqlConfig, seed: u64) -> Result<(Self, LossCurve), tch::TchError> {
        crate::seeded(seed, || Self::train_seeded(data, cfg, seed))
    }

    fn train_seeded(data: &OfflineData, cfg: &CqlConfig, seed: u64) -> Result<(Self, LossCurve), tch::TchError> {
        let mut cql = Self::new(data.obs_dim, data.act_dim, *cfg, data.normaliser())?;
        let tr = data.transitions();
        if tr.is_empty() {
            return Err(tch::TchError::Kind("the data set has no transition".into()));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut curve = LossCurve::default();
        let mut acc = (0.0, 0);
        for step in 0..cfg.steps {
            let mut b = tr.sample(cfg.batch, cfg.reward_scale as f32, &mut rng);
            b.obs = cql.norm.tensor(&b.obs);
            b.next = cql.norm.tensor(&b.next);
            let l = cql.update(&b);
            let penalty = match cfg.lagrange {
                None => cfg.weight * l.conservative,
                Some(gap) => l.alpha_prime * (cfg.weight * l.conservative - gap),
            };
            curve.push(step + 1, l.td + penalty, 50, &mut acc);
        }
        Ok((cql, curve))
    }

    /// Both critics at (obs, act) for obs repeated: obs [B, d], act [B, N, A] -> [2, B, N].
    fn q_many(net: &TwinCritic, obs: &Tensor, act: &Tensor) -> Tensor {
        let (b, n) = (act.size()[0], act.size()[1]);
        let o = obs.unsqueeze(1).expand([b, n, -1], false).reshape([b * n, -1]);
        net.forward(&Tensor::cat(&[o, act.reshape([b * n, -1])], 1)).view([2, b, n])
    }

    /// Policy samples at obs [B, d]: actions [B, N, A] and log-probabilities [B, N].
    fn sample_many(&self, obs: &Tensor, n: i64) -> (Tensor, Tensor) {
        let b = obs.size()[0];
        let o = obs.unsqueeze(1).expand([b, n, -1], false).reshape([b * n, -1]);
        let (a, logp) = squashed_sample(&self.core.actor, self.core.act_dim, &o);
        (a.view([b, n, -1]), logp.view([b, n]))
    }

    /// One update on a batch whose observations are already normalised.
    pub fn update(&mut self, b: &Batch) -> CqlLosses {
        let alpha = self.core.log_alpha.exp().detach();
        let y: Tensor = tch::no_grad(|| {
            let (a2, logp2) = squashed_sample(&self.core.actor, self.core.act_dim, &b.next);
            let qt = self.core.target.forward(&Tensor::cat(&[&b.next, &a2], 1)).amin([0i64].as_slice(), false);
            &b.rew + (1.0 - &b.term) * self.cfg.gamma * (qt - &alpha * logp2)
        });
        let q_data = self.core.critic.forward(&Tensor::cat(&[&b.obs, &b.act], 1)); // [2, B, 1]
        let td = (&q_data - y.unsqueeze(0)).pow_tensor_scalar(2).mean(Kind::Float);
        // The conservative term: log-sum-exp over uniform and policy actions.
        let n = self.cfg.samples;
        let bs = b.obs.size()[0];
        let uniform =
            crate::draw(|| Tensor::rand([bs, n, self.core.act_dim], (Kind::Float, tch::Device::Cpu))) * 2.0 - 1.0;
        let log_uniform = (self.core.act_dim as f64) * 0.5f64.ln();
        let (a_cur, logp_cur, a_next, logp_next) = tch::no_grad(|| {
            let (a, l) = self.sample_many(&b.obs, n);
            let (a2, l2) = self.sample_many(&b.next, n);
            (a, l, a2, l2)
        });
        let q_rand = Self::q_many(&self.core.critic, &b.obs, &uniform) - log_uniform;
        let q_cur = Self::q_many(&self.core.critic, &b.obs, &a_cur) - logp_cur.unsqueeze(0);
        let q_next = Self::q_many(&self.core.critic, &b.obs, &a_next) - logp_next.unsqueeze(0);
        let cat = Tensor::cat(&[q_rand, q_cur, q_next], 2); // [2, B, 3N]
        let lse = cat.logsumexp([2i64].as_slice(), false); // [2, B]
        let conservative = (lse - q_data.squeeze_dim(2)).mean(Kind::Float);
        let (critic_loss, alpha_prime) = match (&mut self.dual, self.cfg.lagrange) {
            (Some(d), Some(gap)) => {
                let ap = d.log_alpha.exp().clamp(0.0, 1e6);
                let loss = &td + ap.detach() * (self.cfg.weight * &conservative - gap);
                // Dual descent: alpha' grows while the weighted gap is above its target.
                let dual_loss = -(&ap * (self.cfg.weight * conservative.detach() - gap)).mean(Kind::Float);
                d.opt.backward_step(&dual_loss);
                (loss, ap.double_value(&[0]))
            }
            _ => (&td + self.cfg.weight * &conservative, 1.0),
        };
        self.core.critic_opt.backward_step(&critic_loss);
        // Actor and temperature, as in SAC (eqs 30, 32).
        self.core.critic_vs.freeze();
        let warm = self.cfg.bc_start.is_some_and(|n| self.updates < n);
        let (actor_loss, logp) = if warm {
            // The warm start: the data's actions by likelihood or by BC's squared error of the
            // mean action, the entropy term as in SAC.
            let out = self.core.actor.forward(&b.obs);
            let (_, logp) = squash(&out, self.core.act_dim);
            let loss = if self.cfg.bc_mse {
                let fit = (mean_action(&out, self.core.act_dim) - &b.act).pow_tensor_scalar(2).mean(Kind::Float);
                (&alpha * &logp).mean(Kind::Float) + fit
            } else {
                let logp_data = squashed_log_prob(&out, self.core.act_dim, &b.act);
                (&alpha * &logp - logp_data).mean(Kind::Float)
            };
            (loss, logp)
        } else {
            let out = self.core.actor.forward(&b.obs);
            let (a_new, logp) = squash(&out, self.core.act_dim);
            let q_new = self.core.critic.forward(&Tensor::cat(&[&b.obs, &a_new], 1)).amin([0i64].as_slice(), false);
            let sac = (&alpha * &logp - &q_new).mean(Kind::Float);
            let loss = match self.cfg.bc_lambda {
                None => sac,
                // TD3+BC's form: SAC's term over the batch's mean |Q|, plus BC's squared error.
                Some(lambda) => {
                    let scale = q_new.abs().mean(Kind::Float).detach().clamp_min(1e-6);
                    let fit = (mean_action(&out, self.core.act_dim) - &b.act).pow_tensor_scalar(2).mean(Kind::Float);
                    sac * lambda / scale + fit
                }
            };
            (loss, logp)
        };
        self.core.actor_opt.backward_step(&actor_loss);
        self.updates += 1;
        self.core.critic_vs.unfreeze();
        let alpha_loss = -(&self.core.log_alpha * (logp.detach() - self.core.act_dim as f64)).mean(Kind::Float);
        self.core.alpha_opt.backward_step(&alpha_loss);
        tch::no_grad(|| {
            let tau = self.cfg.tau;
            // tau critic + (1 - tau) target as two products and a sum, not SAC's lerp: the
            // bytes CQL's lockfiles hold.
            for (t, s) in self.core.pairs.iter_mut() {
                let blended = &*s * tau + &*t * (1.0 - tau);
                t.copy_(&blended);
            }
        });
        CqlLosses {
            td: td.double_value(&[]),
            conservative: conservative.double_value(&[]),
            actor: actor_loss.double_value(&[]),
            alpha_prime,
        }
    }

    /// The smaller critic value at raw observations `obs` [N, d] and actions `act` [N, A].
    pub fn value(&self, obs: &Tensor, act: &Tensor) -> Tensor {
        tch::no_grad(|| {
            self.core
                .critic
                .forward(&Tensor::cat(&[self.norm.tensor(obs), act.shallow_clone()], 1))
                .amin([0i64].as_slice(), false)
        })
    }

    /// The actor's mean action, tanh of the Gaussian's mean, at raw observations `obs` [N, d]:
    /// the action an evaluation plays.
    pub fn mean_action(&self, obs: &Tensor) -> Tensor {
        tch::no_grad(|| mean_action(&self.core.actor.forward(&self.norm.tensor(obs)), self.core.act_dim))
    }

    /// Save the actor (safetensors): what acting needs.
    pub fn save_actor(&self, path: &std::path::Path) -> Result<(), tch::TchError> {
        self.core.actor_vs.save(path)
    }

    /// Every weight, sorted by name.
    pub fn weights(&self) -> Vec<f32> {
        self.core.weights()
    }
}
