//! CQL (Kumar et al. 2020) on SAC, a critic pair and an actor per vehicle (the baseline of
//! Fig 13), with the optional warm start and behaviour term of TD3+BC. Its settings, defaults
//! and checks, as the planning side has them; the training is `mmots_train::learners::cql`.

use mmots_pipeline::ParamError;
use mmots_sim::Role;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{positive, range, Contract, LearnerParams};

/// CQL as the `offline` kind has it (`algo: cql`).
pub static CONTRACT: Contract = Contract {
    name: "cql",
    settings: &[
        "steps",
        "batch",
        "hidden",
        "cql_weight",
        "samples",
        "policy_lr",
        "q_lr",
        "reward_scale",
        "cql_gap",
        "cql_tau",
        "bc_start",
        "bc_fit",
        "bc_lambda",
        "roles",
    ],
    parse,
};

/// The settings with a default that enter the key even at it (those before the key was
/// declared); any other enters only away from its default.
const KEY: &[&str] = &["batch", "hidden", "cql_weight", "samples", "policy_lr", "q_lr", "reward_scale"];

/// CQL's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CqlParams {
    /// Gradient steps per vehicle.
    pub steps: u32,
    /// Batch size (256).
    #[serde(default = "batch")]
    pub batch: usize,
    /// Hidden width (256).
    #[serde(default = "hidden")]
    pub hidden: i64,
    /// Conservative weight (10).
    #[serde(default = "cql_weight")]
    pub cql_weight: f64,
    /// Actions sampled per state (10).
    #[serde(default = "samples")]
    pub samples: i64,
    /// Actor learning rate (3e-5).
    #[serde(default = "policy_lr")]
    pub policy_lr: f64,
    /// Critic learning rate (3e-4).
    #[serde(default = "q_lr")]
    pub q_lr: f64,
    /// Reward multiplier (0.01).
    #[serde(default = "reward_scale")]
    pub reward_scale: f64,
    /// The Lagrangian form: the target of `cql_weight` x (logsumexp_a Q - Q(s, a_data)), held
    /// by a learned multiplier (default: none, the fixed weight).
    #[serde(default)]
    pub cql_gap: Option<f64>,
    /// Soft-update coefficient of the target critics (default: none, 0.005, Kumar et al.
    /// 2020's; left out of the key then, so the keys of earlier specs stand).
    #[serde(default)]
    pub cql_tau: Option<f64>,
    /// The actor's warm start (Kumar et al. 2020's code, `policy_eval_start`): its first this
    /// many steps learn the data's actions by likelihood, the critics learn throughout
    /// (default: none, left out of the key).
    #[serde(default)]
    pub bc_start: Option<u32>,
    /// How the warm start fits the data's actions (needs `bc_start`): by likelihood (the
    /// default, Kumar et al.'s code; left out of the key) or by the squared error of the mean
    /// action, BC's loss.
    #[serde(default)]
    pub bc_fit: BcFit,
    /// A behaviour term throughout (TD3+BC's form, Fujimoto and Gu 2021, their alpha): once
    /// the actor follows the critics its loss is `bc_lambda (alpha log pi - Q) / mean |Q|` plus
    /// BC's squared error of the mean action (default: none, SAC's term alone; left out of the
    /// key).
    #[serde(default)]
    pub bc_lambda: Option<f64>,
    /// Train the vehicles of these roles only (default: every vehicle of the data set).
    #[serde(default)]
    pub roles: Option<Vec<Role>>,
}

/// How CQL's warm start fits the data's actions (`bc_fit`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BcFit {
    /// -log pi(a_data|s), Kumar et al. 2020's code.
    #[default]
    Likelihood,
    /// The squared error of the mean action, tanh of the Gaussian's mean (BC's loss).
    Mse,
}

impl BcFit {
    /// Whether it is the default.
    pub fn is_likelihood(&self) -> bool {
        *self == BcFit::Likelihood
    }
}

fn batch() -> usize {
    256
}
fn hidden() -> i64 {
    256
}
fn cql_weight() -> f64 {
    10.0
}
fn samples() -> i64 {
    10
}
fn policy_lr() -> f64 {
    3e-5
}
fn q_lr() -> f64 {
    3e-4
}
fn reward_scale() -> f64 {
    0.01
}

fn parse(v: &Value) -> Result<Box<dyn LearnerParams>, ParamError> {
    let c: CqlParams = serde_json::from_value(v.clone()).map_err(ParamError::from_serde)?;
    range("batch", (1..=65_536).contains(&c.batch), c.batch.to_string(), "1..=65536")?;
    range("hidden", (1..=4096).contains(&c.hidden), c.hidden.to_string(), "1..=4096")?;
    let w = c.cql_weight;
    range("cql_weight", w.is_finite() && w >= 0.0, w.to_string(), ">= 0")?;
    range("samples", (1..=1000).contains(&c.samples), c.samples.to_string(), "1..=1000")?;
    positive("policy_lr", c.policy_lr)?;
    positive("q_lr", c.q_lr)?;
    positive("reward_scale", c.reward_scale)?;
    if let Some(g) = c.cql_gap {
        positive("cql_gap", g)?;
    }
    if let Some(t) = c.cql_tau {
        range("cql_tau", t > 0.0 && t <= 1.0, t.to_string(), "0 < cql_tau <= 1")?;
    }
    if let Some(n) = c.bc_start {
        range("bc_start", (1..=c.steps).contains(&n), n.to_string(), &format!("1..={} (steps)", c.steps))?;
    }
    if let Some(l) = c.bc_lambda {
        positive("bc_lambda", l)?;
    }
    if c.bc_start.is_none() && !c.bc_fit.is_likelihood() {
        return Err(ParamError::new("bc_fit", "a fit of the warm start needs bc_start"));
    }
    Ok(Box::new(c))
}

super::learner_params!(CqlParams, KEY);
