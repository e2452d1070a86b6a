//! MAIDT (paper section V-C, eqs 34-37): a Decision Transformer per vehicle. Its settings,
//! defaults and checks, as the planning side has them; the training is
//! `mmots_train::learners::maidt`.

use mmots_pipeline::ParamError;
use mmots_sim::Role;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{positive, range, Contract, LearnerParams};
use crate::maisac::Selection;

/// MAIDT as the `offline` kind has it (`algo: maidt`).
pub static CONTRACT: Contract = Contract {
    name: "maidt",
    settings: &[
        "steps",
        "batch",
        "lr",
        "context",
        "width",
        "layers",
        "heads",
        "dropout",
        "weight_decay",
        "warmup",
        "clip",
        "rtg_scale",
        "target_return",
        "roles",
        "select",
        "gelu",
    ],
    parse,
};

/// The settings with a default that enter the key even at it (those before the key was
/// declared); any other enters only away from its default.
const KEY: &[&str] = &[
    "batch",
    "lr",
    "context",
    "width",
    "layers",
    "heads",
    "dropout",
    "weight_decay",
    "warmup",
    "clip",
    "rtg_scale",
    "select.pursuers",
    "select.max_steps",
];

/// MAIDT's settings (the paper's Decision Transformer, eqs 34-37).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaidtParams {
    /// Gradient steps per vehicle (paper: 5000 an iteration).
    pub steps: u32,
    /// Batch size in segments (64).
    #[serde(default = "dt_batch")]
    pub batch: usize,
    /// AdamW learning rate (1e-4).
    #[serde(default = "dt_lr")]
    pub lr: f64,
    /// Context length K (20).
    #[serde(default = "context")]
    pub context: i64,
    /// Embedding width (128).
    #[serde(default = "width")]
    pub width: i64,
    /// Transformer blocks (3).
    #[serde(default = "layers")]
    pub layers: i64,
    /// Attention heads (1).
    #[serde(default = "heads")]
    pub heads: i64,
    /// Dropout (0.1).
    #[serde(default = "dropout")]
    pub dropout: f64,
    /// AdamW weight decay (1e-4).
    #[serde(default = "weight_decay")]
    pub weight_decay: f64,
    /// Linear learning-rate warm-up steps (default: a tenth of `steps`, 1 to 1000; filled in
    /// by [`parse`]).
    #[serde(default)]
    pub warmup: Option<u32>,
    /// Gradient-norm clip (0.25).
    #[serde(default = "clip")]
    pub clip: f64,
    /// Return-to-go divisor (1000).
    #[serde(default = "rtg_scale")]
    pub rtg_scale: f64,
    /// Target return when acting (default: the best episode return of that vehicle in the
    /// data; the paper conditions on 18817).
    #[serde(default)]
    pub target_return: Option<f64>,
    /// Train the vehicles of these roles only (default: every vehicle of the data set).
    #[serde(default)]
    pub roles: Option<Vec<Role>>,
    /// Write the candidate (every `select.every` steps, and the last) that plays best in games
    /// of the `selection` input's scenario, on the selection seeds (stage seed + 2 000 000 + i;
    /// default: the last step's model). `selection.csv` lists the candidates.
    #[serde(default)]
    pub select: Option<Selection>,
    /// The blocks' GELU (default `tanh`, GPT-2's approximation; `exact`).
    #[serde(default)]
    pub gelu: Gelu,
}

/// The GELU of MAIDT's blocks (`gelu`): GPT-2's tanh approximation (the default) or the exact
/// one, which computes the same function within 1e-3 in about two thirds of the training time
/// in the reproducible numeric mode (docs/model.md, MAIDT).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gelu {
    /// GPT-2's tanh approximation.
    #[default]
    Tanh,
    /// 0.5 x (1 + erf(x / sqrt 2)).
    Exact,
}

impl MaidtParams {
    /// The warm-up steps: as given, else a tenth of `steps`, 1 to 1000 (what [`parse`] fills in).
    pub fn warmup_steps(&self) -> u32 {
        self.warmup.unwrap_or((self.steps / 10).clamp(1, 1000))
    }
}

fn dt_batch() -> usize {
    64
}
fn dt_lr() -> f64 {
    1e-4
}
fn context() -> i64 {
    20
}
fn width() -> i64 {
    128
}
fn layers() -> i64 {
    3
}
fn heads() -> i64 {
    1
}
fn dropout() -> f64 {
    0.1
}
fn weight_decay() -> f64 {
    1e-4
}
fn clip() -> f64 {
    0.25
}
fn rtg_scale() -> f64 {
    1000.0
}

fn parse(v: &Value) -> Result<Box<dyn LearnerParams>, ParamError> {
    let mut m: MaidtParams = serde_json::from_value(v.clone()).map_err(ParamError::from_serde)?;
    range("batch", (1..=65_536).contains(&m.batch), m.batch.to_string(), "1..=65536")?;
    range("lr", m.lr.is_finite() && m.lr > 0.0 && m.lr < 1.0, m.lr.to_string(), "0 < lr < 1")?;
    range("context", (1..=1000).contains(&m.context), m.context.to_string(), "1..=1000")?;
    range("width", (1..=4096).contains(&m.width), m.width.to_string(), "1..=4096")?;
    range("layers", (1..=64).contains(&m.layers), m.layers.to_string(), "1..=64")?;
    let divides = m.heads >= 1 && m.width % m.heads == 0;
    range("heads", divides, m.heads.to_string(), &format!("a divisor of width {}", m.width))?;
    range("dropout", (0.0..1.0).contains(&m.dropout), m.dropout.to_string(), "0 <= dropout < 1")?;
    let wd = m.weight_decay;
    range("weight_decay", wd.is_finite() && wd >= 0.0, wd.to_string(), ">= 0")?;
    positive("clip", m.clip)?;
    positive("rtg_scale", m.rtg_scale)?;
    if let Some(t) = m.target_return {
        range("target_return", t.is_finite(), t.to_string(), "a number")?;
    }
    m.warmup = Some(m.warmup_steps());
    if let Some(sel) = &m.select {
        sel.check()?;
        let every = sel.every;
        range("select.every", every % 50 == 0, every.to_string(), "a multiple of 50 steps")?;
    }
    Ok(Box::new(m))
}

super::learner_params!(MaidtParams, KEY, select);
