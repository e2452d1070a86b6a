//! What SAC, its batched ensemble and CQL share: an actor, twin critics with a frozen target
//! copy, a temperature, an Adam for each of the three, and the (target, critic) pairs of the
//! soft update. Each learner keeps its own update (their losses differ); this is the state
//! they update, built in one order so that every learner draws its initial weights the same
//! way.

use std::path::Path;

use tch::nn;
use tch::Tensor;

use crate::optim::Adam;
use crate::stack::Stack;

/// Sizes and rates of a [`SacCore`].
pub(crate) struct CoreShape<'a> {
    /// Action size (the actor's output is twice it: mean and log standard deviation).
    pub act_dim: i64,
    /// Critic members: 2 for one vehicle's twins, 2 x vehicles for an ensemble.
    pub critic_members: i64,
    /// The critics' layer sizes, the input (observation + action) first.
    pub critic_sizes: &'a [i64],
    /// Shape of `log_alpha` ([1] for one vehicle, [vehicles, 1, 1] for an ensemble).
    pub alpha_shape: &'a [i64],
    /// Initial `log_alpha`.
    pub log_alpha: f64,
    /// Learning rates of the actor, the critics and the temperature.
    pub lr: (f64, f64, f64),
}

/// The state of a SAC-style learner, see the module's text.
pub(crate) struct SacCore<A> {
    pub act_dim: i64,
    pub actor_vs: nn::VarStore,
    pub actor: A,
    pub critic_vs: nn::VarStore,
    pub critic: Stack,
    pub target_vs: nn::VarStore,
    pub target: Stack,
    pub alpha_vs: nn::VarStore,
    pub log_alpha: Tensor,
    pub actor_opt: Adam,
    pub critic_opt: Adam,
    pub alpha_opt: Adam,
    /// (target, critic) tensors in name order, for the soft update.
    pub pairs: Vec<(Tensor, Tensor)>,
}

impl<A> SacCore<A> {
    /// Fresh networks: the actor from `actor` under the path `actor`, then the critics, their
    /// target copy (frozen), the temperature and the optimisers, in this order (the order of
    /// the draws, so it is part of every learner's bytes).
    pub fn build(shape: &CoreShape, actor: impl FnOnce(&nn::Path) -> A) -> Result<Self, tch::TchError> {
        let dev = tch::Device::Cpu;
        let actor_vs = nn::VarStore::new(dev);
        let actor = actor(&(actor_vs.root() / "actor"));
        let critic_vs = nn::VarStore::new(dev);
        let critic = Stack::new(&(critic_vs.root() / "twin"), shape.critic_members, shape.critic_sizes);
        let mut target_vs = nn::VarStore::new(dev);
        let target = Stack::new(&(target_vs.root() / "twin"), shape.critic_members, shape.critic_sizes);
        target_vs.copy(&critic_vs)?;
        target_vs.freeze();
        let alpha_vs = nn::VarStore::new(dev);
        let log_alpha = alpha_vs.root().var("log_alpha", shape.alpha_shape, nn::Init::Const(shape.log_alpha));
        let actor_opt = Adam::new(&actor_vs, shape.lr.0)?;
        let critic_opt = Adam::new(&critic_vs, shape.lr.1)?;
        let alpha_opt = Adam::new(&alpha_vs, shape.lr.2)?;
        let pairs = crate::sorted_vars(&target_vs)
            .into_iter()
            .zip(crate::sorted_vars(&critic_vs))
            .map(|((_, t), (_, s))| (t, s))
            .collect();
        Ok(Self {
            act_dim: shape.act_dim,
            actor_vs,
            actor,
            critic_vs,
            critic,
            target_vs,
            target,
            alpha_vs,
            log_alpha,
            actor_opt,
            critic_opt,
            alpha_opt,
            pairs,
        })
    }

    /// Algorithm 1 line 15: target <- tau critic + (1 - tau) target, as one lerp per tensor.
    pub fn soft_update(&mut self, tau: f64) {
        tch::no_grad(|| {
            for (t, s) in self.pairs.iter_mut() {
                let _ = t.lerp_(s, tau);
            }
        });
    }

    /// Every weight (actor, critics, targets, temperature), sorted by name, flattened.
    pub fn weights(&self) -> Vec<f32> {
        crate::flat_weights(&self.stores())
    }

    /// The four stores in the order of [`Self::weights`].
    pub fn stores(&self) -> [&nn::VarStore; 4] {
        [&self.actor_vs, &self.critic_vs, &self.target_vs, &self.alpha_vs]
    }

    /// Write the networks (`PREFIX-{actor,critic,target,alpha}.safetensors`) and the
    /// optimisers (`PREFIX-adam.bin`) into `dir`.
    pub fn save_state(&self, dir: &Path, prefix: &str) -> Result<(), String> {
        use crate::checkpoint::{save_vs, write, Writer};
        save_vs(&self.actor_vs, &dir.join(format!("{prefix}-actor.safetensors")))?;
        save_vs(&self.critic_vs, &dir.join(format!("{prefix}-critic.safetensors")))?;
        save_vs(&self.target_vs, &dir.join(format!("{prefix}-target.safetensors")))?;
        save_vs(&self.alpha_vs, &dir.join(format!("{prefix}-alpha.safetensors")))?;
        let mut w = Writer::default();
        self.actor_opt.put_state(&mut w);
        self.critic_opt.put_state(&mut w);
        self.alpha_opt.put_state(&mut w);
        write(&dir.join(format!("{prefix}-adam.bin")), &w.0)
    }

    /// Read back what [`SacCore::save_state`] wrote.
    pub fn load_state(&mut self, dir: &Path, prefix: &str) -> Result<(), String> {
        use crate::checkpoint::{load_vs, read, Reader};
        load_vs(&mut self.actor_vs, &dir.join(format!("{prefix}-actor.safetensors")))?;
        load_vs(&mut self.critic_vs, &dir.join(format!("{prefix}-critic.safetensors")))?;
        load_vs(&mut self.target_vs, &dir.join(format!("{prefix}-target.safetensors")))?;
        load_vs(&mut self.alpha_vs, &dir.join(format!("{prefix}-alpha.safetensors")))?;
        let path = dir.join(format!("{prefix}-adam.bin"));
        let bytes = read(&path)?;
        let mut r = Reader::new(&bytes, path.display().to_string());
        self.actor_opt.get_state(&mut r)?;
        self.critic_opt.get_state(&mut r)?;
        self.alpha_opt.get_state(&mut r)?;
        r.done()
    }
}
