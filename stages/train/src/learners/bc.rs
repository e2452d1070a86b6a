//! Behaviour cloning's training and policy (`mmots_learn::bc`). The planning side is
//! `mmots_kinds::offline::bc`.

use std::path::Path;

use mmots_kinds::offline::{self, BcParams, OfflineParams};
use mmots_learn::bc::{Bc, BcConfig};
use mmots_learn::maisac::to_command;
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData};
use mmots_learn::Network;
use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env};
use serde_json::Value;

use super::{fields, tch, Learner, Registration, StepHook};
use crate::batched::DtCache;

/// BC as the worker has it.
pub static LEARNER: Registration = Registration { contract: &offline::bc::CONTRACT, from_params, load };

fn from_params(p: &OfflineParams, _: i64) -> Result<Box<dyn Learner>, String> {
    let b: &BcParams = p.get().ok_or("bc: params of another learner")?;
    Ok(Box::new(BcConfig { hidden: b.hidden, lr: b.lr, batch: b.batch, steps: b.steps }))
}

fn load(settings: Value) -> Result<Box<dyn Learner>, String> {
    Ok(Box::new(serde_json::from_value::<BcConfig>(settings).map_err(|e| e.to_string())?))
}

impl Learner for BcConfig {
    fn settings(&self) -> Vec<(String, Value)> {
        fields(self)
    }

    fn train(&self, data: &OfflineData, seed: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String> {
        let (bc, curve) = Bc::train(data, self, seed).map_err(|e| e.to_string())?;
        bc.save(file).map_err(tch(file))?;
        hook(self.steps, curve.loss.last().copied().unwrap_or(f64::NAN), &|p: &Path| bc.save(p).map_err(tch(p)))?;
        Ok(curve)
    }

    fn policy(
        &self,
        file: &Path,
        obs_dim: usize,
        norm: Normaliser,
        _: Option<f64>,
        _: &DtCache,
    ) -> Result<Box<dyn Policy + Send>, String> {
        Ok(Box::new(BcPolicy(Bc::load(file, obs_dim, 2, self.hidden, norm).map_err(tch(file))?)))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// A vehicle driven by behaviour cloning.
struct BcPolicy(Bc);

impl Policy for BcPolicy {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        to_command(&self.0.act(env.obs(agent)), env.limits(env.role(agent)))
    }
}
