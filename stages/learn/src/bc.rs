//! Behaviour cloning, the first offline baseline of Fig 13: an MLP (256-256) from normalised
//! observations to actions in [-1, 1] (tanh output), trained by mean squared error on the data
//! set's actions.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use crate::offline::{LossCurve, Normaliser, OfflineData};

/// Settings of BC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BcConfig {
    /// Hidden width (2 layers).
    pub hidden: i64,
    /// Adam learning rate.
    pub lr: f64,
    /// Batch size.
    pub batch: usize,
    /// Gradient steps.
    pub steps: u32,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self { hidden: 256, lr: 1e-3, batch: 256, steps: 5000 }
    }
}

/// A BC policy: the network and the normaliser it was trained with.
pub struct Bc {
    vs: nn::VarStore,
    net: nn::Sequential,
    /// Observation normaliser.
    pub norm: Normaliser,
    act_dim: i64,
}

impl Bc {
    /// Untrained network for observations of `obs_dim`.
    pub fn new(obs_dim: usize, act_dim: usize, hidden: i64, norm: Normaliser) -> Self {
        crate::draw(|| Self::build(obs_dim, act_dim, hidden, norm, false))
    }

    fn build(obs_dim: usize, act_dim: usize, hidden: i64, norm: Normaliser, zeros: bool) -> Self {
        let vs = nn::VarStore::new(tch::Device::Cpu);
        let net = crate::mlp_init(&(vs.root() / "bc"), &[obs_dim as i64, hidden, hidden, act_dim as i64], zeros);
        Self { vs, net, norm, act_dim: act_dim as i64 }
    }

    /// Train on `data` with `seed`; returns the loss curve (every 50 steps).
    pub fn train(data: &OfflineData, cfg: &BcConfig, seed: u64) -> Result<(Self, LossCurve), tch::TchError> {
        crate::seeded(seed, || Self::train_seeded(data, cfg, seed))
    }

    fn train_seeded(data: &OfflineData, cfg: &BcConfig, seed: u64) -> Result<(Self, LossCurve), tch::TchError> {
        let bc = Self::new(data.obs_dim, data.act_dim, cfg.hidden, data.normaliser());
        let tr = data.transitions_all();
        // The crate's Adam, as SAC and MAIDT use: libtorch's gave other bytes on another
        // processor in the reproducible mode (docs/model.md, "Optimiser").
        let mut opt = crate::optim::Adam::new(&bc.vs, cfg.lr)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut curve = LossCurve::default();
        let mut acc = (0.0, 0);
        for step in 0..cfg.steps {
            let b = tr.sample(cfg.batch, 1.0, &mut rng);
            let pred = bc.net.forward(&bc.norm.tensor(&b.obs)).tanh();
            let loss = (pred - &b.act).pow_tensor_scalar(2).mean(Kind::Float);
            opt.backward_step(&loss);
            curve.push(step + 1, loss.double_value(&[]), 50, &mut acc);
        }
        Ok((bc, curve))
    }

    /// The action for one raw observation.
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        tch::no_grad(|| {
            let mut o = obs.to_vec();
            self.norm.apply(&mut o);
            let x = Tensor::from_slice(&o).view([1, o.len() as i64]);
            Vec::<f32>::try_from(self.net.forward(&x).tanh().view([self.act_dim])).expect("float tensor")
        })
    }

    /// Load weights saved by [`Network::save`](crate::Network::save) into a network of the given sizes.
    pub fn load(
        path: &std::path::Path,
        obs_dim: usize,
        act_dim: usize,
        hidden: i64,
        norm: Normaliser,
    ) -> Result<Self, tch::TchError> {
        let mut bc = Self::build(obs_dim, act_dim, hidden, norm, true);
        crate::Network::fill_from(&mut bc, path)?;
        Ok(bc)
    }
}

impl crate::Network for Bc {
    fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }
    fn var_store_mut(&mut self) -> &mut nn::VarStore {
        &mut self.vs
    }
}
