//! The SACs of several vehicles computed as one batched ensemble: each vehicle keeps its own
//! actor, twin critics, targets, temperature and Adam state (stacked along a leading vehicle
//! axis, so every product is a batched matrix product and Adam, being elementwise, updates each
//! vehicle's slice as it would update that vehicle alone). The losses are summed over vehicles,
//! so each vehicle's gradients are those of its own SAC update (eqs 25-32). Only the noise
//! differs from separate updates: one draw of shape [vehicles, ...] instead of one per vehicle.
//! `benches/sac.rs` measures whether it pays against separate [`crate::sac::Sac`] updates.

use std::path::Path;

use tch::{Kind, Tensor};

use crate::replay::Batch;
use crate::sac::SacConfig;
use crate::sac_core::{CoreShape, SacCore};
use crate::stack::Stack;

/// The SACs of `vehicles` vehicles with the same observation and action sizes.
pub struct SacEnsemble {
    cfg: SacConfig,
    vehicles: i64,
    core: SacCore<Stack>,
}

/// Every vehicle's actor of a [`SacEnsemble`] as it was at one point of its training (detached
/// copies of the weights): the games of a training act with it on their own thread while the
/// ensemble updates on the training's.
pub struct ActorCopy {
    net: Stack,
    vehicles: i64,
    act_dim: i64,
}

impl ActorCopy {
    /// [`SacEnsemble::act_rows`] of the ensemble as it was when copied.
    pub fn act_rows(&self, flat: &[f32], rows: i64, deterministic: bool) -> Vec<f32> {
        act_rows(&self.net, self.vehicles, self.act_dim, flat, rows, deterministic)
    }
}

/// The act pass of a stack of actors; a sampled action is a draw (see [`crate::draw`]).
fn act_rows(actor: &Stack, vehicles: i64, act_dim: i64, flat: &[f32], rows: i64, deterministic: bool) -> Vec<f32> {
    tch::no_grad(|| {
        let o = Tensor::from_slice(flat).view([vehicles, rows, -1]);
        let out = actor.forward(&o);
        let a =
            if deterministic { crate::sac::mean_action(&out, act_dim) } else { crate::sac::squash(&out, act_dim).0 };
        Vec::<f32>::try_from(a.flatten(0, -1)).expect("float tensor")
    })
}

impl SacEnsemble {
    /// Fresh networks for `vehicles` vehicles (a draw, see [`crate::draw`]).
    pub fn new(vehicles: i64, obs_dim: i64, act_dim: i64, cfg: SacConfig) -> Result<Self, tch::TchError> {
        crate::draw(|| Self::build(vehicles, obs_dim, act_dim, cfg))
    }

    fn build(vehicles: i64, obs_dim: i64, act_dim: i64, cfg: SacConfig) -> Result<Self, tch::TchError> {
        let h = cfg.hidden;
        let shape = CoreShape {
            act_dim,
            critic_members: 2 * vehicles,
            critic_sizes: &[obs_dim + act_dim, h, h, 1],
            alpha_shape: &[vehicles, 1, 1],
            log_alpha: cfg.alpha.ln(),
            lr: (cfg.lr, cfg.lr, cfg.lr),
        };
        let core = SacCore::build(&shape, |p| Stack::like_linear(p, vehicles, &[obs_dim, h, h, 2 * act_dim]))?;
        Ok(Self { cfg, vehicles, core })
    }

    /// Write the networks (`PREFIX-{actor,critic,target,alpha}.safetensors`) and the
    /// optimisers (`PREFIX-adam.bin`) into `dir`.
    pub(crate) fn save_state(&self, dir: &Path, prefix: &str) -> Result<(), String> {
        self.core.save_state(dir, prefix)
    }

    /// Read back what [`SacEnsemble::save_state`] wrote.
    pub(crate) fn load_state(&mut self, dir: &Path, prefix: &str) -> Result<(), String> {
        self.core.load_state(dir, prefix)
    }

    /// Twin Q of every vehicle, [2V, B, 1] viewed as [V, 2, B, 1], from [V, B, obs + act].
    fn q(net: &Stack, x: &Tensor) -> Tensor {
        let (v, b, d) = (x.size()[0], x.size()[1], x.size()[2]);
        let twins = x.unsqueeze(1).expand([v, 2, b, d], false).reshape([2 * v, b, d]);
        net.forward(&twins).view([v, 2, b, 1])
    }

    /// One SAC update of every vehicle, vehicle i on `batches[i]` (all of one size).
    pub fn update(&mut self, batches: &[Batch]) {
        self.update_stacked(&Batch::stack(batches));
    }

    /// [`Self::update`] on the batches stacked by [`Batch::stack`] (which may be done on
    /// another thread).
    pub fn update_stacked(&mut self, batch: &Batch) {
        let [obs, act, rew, next, term] =
            [&batch.obs, &batch.act, &batch.rew, &batch.next, &batch.term].map(Tensor::shallow_clone);
        let alpha = self.core.log_alpha.exp().detach();
        // As in `Sac::update`: the sample at s' under no_grad, apart from the one at s.
        let (a_new, logp) = crate::sac::squash(&self.core.actor.forward(&obs), self.core.act_dim);
        let (a2, logp2) = tch::no_grad(|| crate::sac::squash(&self.core.actor.forward(&next), self.core.act_dim));
        let v = self.vehicles as f64;
        let y: Tensor = tch::no_grad(|| {
            let qt = Self::q(&self.core.target, &Tensor::cat(&[&next, &a2], 2)).amin([1i64].as_slice(), false)
                - &alpha * logp2;
            &rew + (1.0 - &term) * self.cfg.gamma * qt
        });
        // The sum over vehicles of each one's mean over twins and batch.
        let critic_loss = (Self::q(&self.core.critic, &Tensor::cat(&[&obs, &act], 2)) - y.unsqueeze(1))
            .pow_tensor_scalar(2)
            .mean(Kind::Float)
            * v;
        self.core.critic_opt.backward_step(&critic_loss);
        self.core.critic_vs.freeze();
        let q_new = Self::q(&self.core.critic, &Tensor::cat(&[&obs, &a_new], 2)).amin([1i64].as_slice(), false);
        let actor_loss = (&alpha * &logp - q_new).mean(Kind::Float) * v;
        self.core.actor_opt.backward_step(&actor_loss);
        self.core.critic_vs.unfreeze();
        let target = -(self.core.act_dim as f64);
        let alpha_loss = -(&self.core.log_alpha * (logp.detach() + target)).mean(Kind::Float) * v;
        self.core.alpha_opt.backward_step(&alpha_loss);
        self.core.soft_update(self.cfg.tau);
    }

    /// Every vehicle's action for its observation (`obs[i]`), sampled or by the mean.
    pub fn act(&self, obs: &[&[f32]], deterministic: bool) -> Vec<Vec<f32>> {
        let flat: Vec<f32> = obs.iter().flat_map(|o| o.iter().copied()).collect();
        self.act_rows(&flat, 1, deterministic).chunks(self.core.act_dim as usize).map(<[f32]>::to_vec).collect()
    }

    /// Every vehicle's actions for `rows` observations each: `flat` is [vehicles, rows, obs]
    /// row-major, the result [vehicles, rows, act] the same way; one pass for all.
    pub fn act_rows(&self, flat: &[f32], rows: i64, deterministic: bool) -> Vec<f32> {
        act_rows(&self.core.actor, self.vehicles, self.core.act_dim, flat, rows, deterministic)
    }

    /// A copy of every vehicle's actor as it is now, which acts as [`Self::act_rows`] does now,
    /// on any thread, while the ensemble goes on updating.
    pub fn actor_copy(&self) -> ActorCopy {
        ActorCopy { net: self.core.actor.detached_copy(), vehicles: self.vehicles, act_dim: self.core.act_dim }
    }

    /// Bring a copy of [`Self::actor_copy`] up to the actors as they are now.
    pub fn refresh(&self, copy: &mut ActorCopy) {
        copy.net.copy_from(&self.core.actor);
    }

    /// Vehicle `i`'s actor as a stand-alone [`crate::sac::Actor`]: the network that a saved
    /// and loaded actor is, so it acts bit for bit as the saved file will.
    pub fn actor(&self, i: i64) -> Result<crate::sac::Actor, tch::TchError> {
        let t = self.core.actor.member_tensors(i, "actor");
        let obs_dim = t[0].1.size()[1];
        crate::sac::Actor::from_tensors(&t, obs_dim, self.core.act_dim, self.cfg.hidden)
    }

    /// Save vehicle `i`'s actor in the layout of [`crate::sac::Sac::save_actor`], which
    /// [`crate::sac::Actor::load`] reads.
    pub fn save_actor(&self, i: i64, path: &std::path::Path) -> Result<(), tch::TchError> {
        Tensor::write_safetensors(&self.core.actor.member_tensors(i, "actor"), path)
    }

    /// Every weight (actors, critics, targets, temperatures), sorted by name, flattened.
    pub fn weights(&self) -> Vec<f32> {
        self.core.weights()
    }

    /// Vehicle `i`'s own weights, in the order of [`Self::weights`]: its slice of every
    /// stacked tensor (its two critics of the twin stacks).
    pub fn member_weights(&self, i: i64) -> Vec<f32> {
        let mut out = Vec::new();
        for vs in self.core.stores() {
            for (_, t) in crate::sorted_vars(vs) {
                let part = if t.size()[0] == 2 * self.vehicles { t.narrow(0, 2 * i, 2) } else { t.get(i) };
                out.extend(Vec::<f32>::try_from(part.flatten(0, -1)).expect("float tensor"));
            }
        }
        out
    }
}
