//! The offline learners behind one trait: how the `offline` stage trains a vehicle's networks,
//! and how a trained vehicle acts in the game stages. A learner's settings are its learn
//! crate config (`DtConfig`, `BcConfig`, `CqlConfig`), built from its variant of
//! `mmots_kinds::offline::OfflineParams` and recorded in `model.json` as [`Settings`].
//!
//! Adding a learner: its params variant (`mmots_kinds::offline`), its algorithm and config
//! (`mmots_learn`), and here a [`Settings`] variant, its arm in [`Settings::from_params`] and
//! an `impl Learner` for its config (docs/architecture.md walks through it).

use std::path::Path;
use std::sync::{Arc, Mutex};

use mmots_kinds::offline::{Algo, OfflineParams};
use mmots_learn::bc::{Bc, BcConfig};
use mmots_learn::cql::{Cql, CqlConfig};
use mmots_learn::dt::{DecisionTransformer, DtConfig, DtState};
use mmots_learn::maisac::to_command;
use mmots_learn::offline::{LossCurve, Normaliser, OfflineData};
use mmots_learn::sac::Actor;
use mmots_learn::Network;
use mmots_sim::policy::Policy;
use mmots_sim::{Action, Env};
use serde::{Deserialize, Serialize};

use crate::policy::{lock, DtBatch, DtCache};

/// What a learner's training calls every 50 updates: `(step, loss, save)`, where `save(path)`
/// writes the networks as they are at that step. An error stops the training.
pub type StepHook<'a> = dyn FnMut(u32, f64, &dyn Fn(&Path) -> Result<(), String>) -> Result<(), String> + 'a;

/// An offline learner, implemented on its settings.
pub trait Learner {
    /// Train one vehicle on `data` with `seed` and write its networks to `file`; `hook` is
    /// called every 50 updates by the learners that report steps as they go (MAIDT, whose
    /// `select` keeps candidates), after training by the others.
    fn train(&self, data: &OfflineData, seed: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String>;

    /// A vehicle acting with the networks in `file`, trained on observations of `obs_dim`
    /// values normalised by `norm`; `target_return` is what a return-conditioned learner aims
    /// at; `shared` holds networks that several vehicles act with in one batched pass.
    fn policy(
        &self,
        file: &Path,
        obs_dim: usize,
        norm: Normaliser,
        target_return: Option<f64>,
        shared: &DtCache,
    ) -> Result<Box<dyn Policy + Send>, String>;
}

/// The settings of the learner that made an offline model, as `model.json` records them
/// (`algo` names the learner).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "algo", rename_all = "kebab-case")]
pub enum Settings {
    /// A Decision Transformer per vehicle.
    Maidt(DtConfig),
    /// Behaviour cloning.
    Bc(BcConfig),
    /// Conservative Q-learning.
    Cql(CqlConfig),
}

impl Settings {
    /// The settings of a stage's params; MAIDT's timestep embedding spans `max_timestep`
    /// steps (the data's step limit).
    pub fn from_params(p: &OfflineParams, max_timestep: i64) -> Self {
        match p {
            OfflineParams::Maidt(m) => Settings::Maidt(DtConfig {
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
                    mmots_kinds::offline::Gelu::Tanh => mmots_learn::dt::Gelu::Tanh,
                    mmots_kinds::offline::Gelu::Exact => mmots_learn::dt::Gelu::Exact,
                },
            }),
            OfflineParams::Bc(b) => {
                Settings::Bc(BcConfig { hidden: b.hidden, lr: b.lr, batch: b.batch, steps: b.steps })
            }
            OfflineParams::Cql(c) => Settings::Cql(CqlConfig {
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
                bc_mse: c.bc_fit == mmots_kinds::offline::BcFit::Mse,
                bc_lambda: c.bc_lambda,
                ..CqlConfig::default()
            }),
        }
    }

    /// Which learner.
    pub fn algo(&self) -> Algo {
        match self {
            Settings::Maidt(_) => Algo::Maidt,
            Settings::Bc(_) => Algo::Bc,
            Settings::Cql(_) => Algo::Cql,
        }
    }

    /// The learner.
    pub fn learner(&self) -> &dyn Learner {
        match self {
            Settings::Maidt(c) => c,
            Settings::Bc(c) => c,
            Settings::Cql(c) => c,
        }
    }
}

fn tch(file: &Path) -> impl Fn(mmots_learn::TchError) -> String + '_ {
    move |e| format!("{}: {e}", file.display())
}

impl Learner for DtConfig {
    fn train(&self, data: &OfflineData, seed: u64, file: &Path, hook: &mut StepHook<'_>) -> Result<LossCurve, String> {
        let (dt, curve) = DecisionTransformer::train(data, self, seed, |step, loss, dt| {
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
                let dt = DecisionTransformer::load(file, obs_dim, 2, *self, norm).map_err(tch(file))?;
                let d = Arc::new(Mutex::new(DtBatch::new(dt)));
                dts.insert(key, d.clone());
                d
            }
        };
        let state = DtState::new(lock(&net).net(), target);
        Ok(Box::new(crate::policy::DtPolicy::new(net, state)))
    }
}

impl Learner for BcConfig {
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
}

impl Learner for CqlConfig {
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
}

/// A vehicle driven by behaviour cloning.
struct BcPolicy(Bc);

impl Policy for BcPolicy {
    fn act(&mut self, env: &Env, agent: usize) -> Action {
        to_command(&self.0.act(env.obs(agent)), env.limits(env.role(agent)))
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

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_kinds_defaults_are_the_learners_defaults() {
        // The planning side (mmots-kinds, no libtorch) fills in each learner's defaults; they
        // must be the learn crate's, or a spec that leaves a setting out would get another.
        // 10 000 steps: MAIDT's warm-up default, a tenth of them, is then the config's 1000.
        let parse = |v| Settings::from_params(&mmots_kinds::offline::parse(&v).unwrap(), 6000);
        let steps = 10_000;
        let dt = DtConfig { steps, ..DtConfig::default() };
        assert_eq!(parse(json!({"algo": "maidt", "steps": steps})), Settings::Maidt(dt));
        let exact = DtConfig { gelu: mmots_learn::dt::Gelu::Exact, ..dt };
        assert_eq!(parse(json!({"algo": "maidt", "steps": steps, "gelu": "exact"})), Settings::Maidt(exact));
        // The default GELU is left out of the card, so the cards of before read and write the
        // same; the exact one is named.
        assert!(serde_json::to_value(Settings::Maidt(dt)).unwrap().get("gelu").is_none());
        assert_eq!(serde_json::to_value(Settings::Maidt(exact)).unwrap()["gelu"], "exact");
        let bc = BcConfig { steps, ..BcConfig::default() };
        assert_eq!(parse(json!({"algo": "bc", "steps": steps})), Settings::Bc(bc));
        let cql = CqlConfig { steps, ..CqlConfig::default() };
        assert_eq!(parse(json!({"algo": "cql", "steps": steps})), Settings::Cql(cql));
        // The card names its learner by the tag the params have.
        let card = serde_json::to_value(Settings::Bc(BcConfig::default())).unwrap();
        assert_eq!(card["algo"], "bc");
        assert_eq!(serde_json::from_value::<Settings>(card).unwrap().algo(), Algo::Bc);
    }
}
