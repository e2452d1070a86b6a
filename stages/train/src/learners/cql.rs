//! CQL's training and policy (`mmots_learn::cql`: CQL(H) on SAC, the actor acting on
//! normalised observations). The planning side is `mmots_kinds::offline::cql`.

use std::path::Path;

use mmots_kinds::offline::{self, CqlParams, OfflineParams};
use mmots_learn::cql::{Cql, CqlConfig};
use mmots_learn::maisac::to_command;
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData};
use mmots_learn::sac::Actor;
use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env};
use serde_json::Value;

use super::{fields, tch, Learner, Registration, StepHook};
use crate::batched::DtCache;

/// CQL as the worker has it.
pub static LEARNER: Registration = Registration { contract: &offline::cql::CONTRACT, from_params, load };

fn from_params(p: &OfflineParams, _: i64) -> Result<Box<dyn Learner>, String> {
    let c: &CqlParams = p.get().ok_or("cql: params of another learner")?;
    Ok(Box::new(CqlConfig {
        hidden: c.hidden,
        policy_lr: c.policy_lr,
        q_lr: c.q_lr,
        weight: c.cql_weight,
        samples: c.samples,
        batch: c.batch,
        steps: c.steps,
        reward_scale: c.reward_scale,
        lagrange: c.cql_gap,
        tau: c.cql_tau.unwrap_or(CqlConfig::default().tau),
        bc_start: c.bc_start,
        bc_mse: c.bc_fit == offline::BcFit::Mse,
        bc_lambda: c.bc_lambda,
        ..CqlConfig::default()
    }))
}

fn load(settings: Value) -> Result<Box<dyn Learner>, String> {
    Ok(Box::new(serde_json::from_value::<CqlConfig>(settings).map_err(|e| e.to_string())?))
}

impl Learner for CqlConfig {
    fn settings(&self) -> Vec<(String, Value)> {
        fields(self)
    }

    fn train(&self, data: &OfflineData, seed: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String> {
        let (cql, curve) = Cql::train(data, self, seed).map_err(|e| e.to_string())?;
        cql.save_actor(file).map_err(tch(file))?;
        let last = curve.loss.last().copied().unwrap_or(f64::NAN);
        hook(self.steps, last, &|p: &Path| cql.save_actor(p).map_err(tch(p)))?;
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
        let actor = Actor::load(file, obs_dim as i64, 2, self.hidden).map_err(tch(file))?;
        Ok(Box::new(NormalisedSac { actor, norm }))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// A vehicle driven by a CQL actor, which reads normalised observations.
struct NormalisedSac {
    actor: Actor,
    norm: Normaliser,
}

impl Policy for NormalisedSac {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        let mut o = env.obs(agent).to_vec();
        self.norm.apply(&mut o);
        to_command(&self.actor.act(&o), env.limits(env.role(agent)))
    }
}
