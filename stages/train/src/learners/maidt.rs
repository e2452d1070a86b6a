//! MAIDT's training and policy (paper section V-C, eqs 34-37): a Decision Transformer per
//! vehicle (`mmots_learn::dt`), its vehicles acting in one batched pass. The planning side is
//! `mmots_kinds::offline::maidt`.

use std::path::Path;
use std::sync::{Arc, Mutex};

use mmots_kinds::offline::{self, MaidtParams, OfflineParams};
use mmots_learn::dt::{DecisionTransformer, DtConfig, DtState};
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData};
use mmots_learn::Network;
use mmots_sim::policy::Policy;
use serde_json::Value;

use super::{fields, tch, Learner, Registration, StepHook};
use crate::batched::{lock, DtBatch, DtCache};

/// MAIDT as the worker has it.
pub static LEARNER: Registration = Registration { contract: &offline::maidt::CONTRACT, from_params, load };

/// MAIDT's settings, and the target return it was asked to act at.
#[derive(Debug, Clone, PartialEq)]
pub struct Maidt {
    /// What `model.json` records.
    pub cfg: DtConfig,
    /// `target_return` of the params (default: each vehicle's best episode in the data).
    pub target_return: Option<f64>,
}

fn from_params(p: &OfflineParams, max_timestep: i64) -> Result<Box<dyn Learner>, String> {
    let m: &MaidtParams = p.get().ok_or("maidt: params of another learner")?;
    let cfg = DtConfig {
        context: m.context,
        width: m.width,
        layers: m.layers,
        heads: m.heads,
        dropout: m.dropout,
        lr: m.lr,
        weight_decay: m.weight_decay,
        warmup: m.warmup_steps(),
        clip: m.clip,
        batch: m.batch,
        steps: m.steps,
        rtg_scale: m.rtg_scale,
        max_timestep,
        gelu: match m.gelu {
            offline::Gelu::Tanh => mmots_learn::dt::Gelu::Tanh,
            offline::Gelu::Exact => mmots_learn::dt::Gelu::Exact,
        },
    };
    Ok(Box::new(Maidt { cfg, target_return: m.target_return }))
}

fn load(settings: Value) -> Result<Box<dyn Learner>, String> {
    let cfg: DtConfig = serde_json::from_value(settings).map_err(|e| e.to_string())?;
    Ok(Box::new(Maidt { cfg, target_return: None }))
}

impl Learner for Maidt {
    fn settings(&self) -> Vec<(String, Value)> {
        fields(&self.cfg)
    }

    fn target_returns(&self, data: &[OfflineData]) -> Vec<f64> {
        data.iter().map(|d| self.target_return.unwrap_or_else(|| d.best_return())).collect()
    }

    fn train(&self, data: &OfflineData, seed: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String> {
        let (dt, curve) = DecisionTransformer::train(data, &self.cfg, seed, |step, loss, dt| {
            hook(step, loss, &|p: &Path| dt.save(p).map_err(tch(p)))
        })?;
        dt.save(file).map_err(tch(file))?;
        Ok(curve)
    }

    fn policy(
        &self,
        file: &Path,
        obs_dim: usize,
        norm: Normaliser,
        target_return: Option<f64>,
        shared: &DtCache,
    ) -> Result<Box<dyn Policy + Send>, String> {
        let target = target_return.ok_or("the MAIDT card has no target return for this vehicle")?;
        let key = file.display().to_string();
        let mut dts = lock(shared);
        let net = match dts.get(&key) {
            Some(d) => d.clone(),
            None => {
                let dt = DecisionTransformer::load(file, obs_dim, 2, self.cfg, norm).map_err(tch(file))?;
                let d = Arc::new(Mutex::new(DtBatch::new(dt)));
                dts.insert(key, d.clone());
                d
            }
        };
        let state = DtState::new(lock(&net).net(), target);
        Ok(Box::new(crate::batched::DtPolicy::new(net, state)))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
