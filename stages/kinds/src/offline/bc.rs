//! Behaviour cloning: a network per vehicle fitted to the data's actions (the baseline of
//! Fig 13). Its settings, defaults and checks, as the planning side has them; the training
//! is `mmots_train::learners::bc`.

use mmots_pipeline::ParamError;
use mmots_sim::Role;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{range, Contract, LearnerParams};

/// BC as the `offline` kind has it (`algo: bc`).
pub static CONTRACT: Contract = Contract { name: "bc", settings: &["steps", "batch", "lr", "hidden", "roles"], parse };

/// The settings with a default that enter the key even at it (those before the key was
/// declared); any other enters only away from its default.
const KEY: &[&str] = &["batch", "lr", "hidden"];

/// Behaviour cloning's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BcParams {
    /// Gradient steps per vehicle.
    pub steps: u32,
    /// Batch size (256).
    #[serde(default = "batch")]
    pub batch: usize,
    /// Adam learning rate (1e-3).
    #[serde(default = "bc_lr")]
    pub lr: f64,
    /// Hidden width, 2 layers (256).
    #[serde(default = "hidden")]
    pub hidden: i64,
    /// Train the vehicles of these roles only (default: every vehicle of the data set).
    #[serde(default)]
    pub roles: Option<Vec<Role>>,
}

fn batch() -> usize {
    256
}
fn bc_lr() -> f64 {
    1e-3
}
fn hidden() -> i64 {
    256
}

fn parse(v: &Value) -> Result<Box<dyn LearnerParams>, ParamError> {
    let b: BcParams = serde_json::from_value(v.clone()).map_err(ParamError::from_serde)?;
    range("batch", (1..=65_536).contains(&b.batch), b.batch.to_string(), "1..=65536")?;
    range("lr", b.lr.is_finite() && b.lr > 0.0 && b.lr < 1.0, b.lr.to_string(), "0 < lr < 1")?;
    range("hidden", (1..=4096).contains(&b.hidden), b.hidden.to_string(), "1..=4096")?;
    Ok(Box::new(b))
}

super::learner_params!(BcParams, KEY);
