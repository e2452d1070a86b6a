//! The `offline` stage (paper section V-C, Algorithm 1 lines 18-30): one model per vehicle of
//! a rollout's data set, trained by MAIDT (a Decision Transformer per vehicle, eqs 34-37),
//! behaviour cloning or CQL. Every vehicle's model learns from that vehicle's rows only
//! (decentralised). Writes `<algo>-<vehicle>.safetensors` per vehicle, `model.json` (the
//! card: settings, observation statistics, target returns) and `loss.csv` (Fig 8: the loss of
//! every vehicle every 50 updates).
//!
//! This is the kind's contract, without libtorch: the learner and its settings (parsed and
//! checked once here), the input, version and resources. The training is the `run` function
//! the training crate gives it (`mmots_train::offline`), in the worker process.

use mmots_pipeline::{InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_sim::Role;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::maisac::{Run, Selection};

/// The loss of every vehicle every 50 updates (Fig 8).
pub const LOSS: OutputSpec = OutputSpec::file("loss.csv");
/// The model card: the learner, its settings, the observation statistics, target returns.
pub const MODEL_CARD: OutputSpec = OutputSpec::file("model.json");
/// The networks, one file a vehicle, named by the learner (`maidt-`, `bc-`, `cql-`).
pub const NETWORKS: [OutputSpec; 3] = [
    OutputSpec::optional("maidt-*.safetensors"),
    OutputSpec::optional("bc-*.safetensors"),
    OutputSpec::optional("cql-*.safetensors"),
];
/// The candidates played when the model is picked by playing (`select`).
pub const SELECTION_CSV: OutputSpec = OutputSpec::optional("selection.csv");
static OUTPUTS: [OutputSpec; 6] = [LOSS, MODEL_CARD, NETWORKS[0], NETWORKS[1], NETWORKS[2], SELECTION_CSV];

/// The offline learners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// A Decision Transformer per vehicle.
    Maidt,
    /// Behaviour cloning.
    Bc,
    /// Conservative Q-learning.
    Cql,
}

impl Algo {
    /// The learner whose models policy `p` plays, if it is an offline learner's.
    pub fn of(p: mmots_game::policy::PolicyChoice) -> Option<Self> {
        use mmots_game::policy::PolicyChoice as P;
        match p {
            P::Maidt => Some(Algo::Maidt),
            P::Bc => Some(Algo::Bc),
            P::Cql => Some(Algo::Cql),
            _ => None,
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Maidt => "maidt",
            Algo::Bc => "bc",
            Algo::Cql => "cql",
        }
    }
}

/// Parameters of an offline stage: one variant a learner, named by `algo`, each with its own
/// settings and defaults; a setting of another learner is refused by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "algo", rename_all = "kebab-case")]
pub enum OfflineParams {
    /// A Decision Transformer per vehicle (MAIDT).
    Maidt(MaidtParams),
    /// Behaviour cloning.
    Bc(BcParams),
    /// Conservative Q-learning.
    Cql(CqlParams),
}

/// MAIDT's settings (the paper's Decision Transformer, eqs 34-37).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaidtParams {
    /// Gradient steps per vehicle (paper: 5000 an iteration).
    pub steps: u32,
    /// Batch size in segments (64).
    #[serde(default = "d::dt_batch")]
    pub batch: usize,
    /// AdamW learning rate (1e-4).
    #[serde(default = "d::dt_lr")]
    pub lr: f64,
    /// Context length K (20).
    #[serde(default = "d::context")]
    pub context: i64,
    /// Embedding width (128).
    #[serde(default = "d::width")]
    pub width: i64,
    /// Transformer blocks (3).
    #[serde(default = "d::layers")]
    pub layers: i64,
    /// Attention heads (1).
    #[serde(default = "d::heads")]
    pub heads: i64,
    /// Dropout (0.1).
    #[serde(default = "d::dropout")]
    pub dropout: f64,
    /// AdamW weight decay (1e-4).
    #[serde(default = "d::weight_decay")]
    pub weight_decay: f64,
    /// Linear learning-rate warm-up steps (default: a tenth of `steps`, 1 to 1000; filled in
    /// by [`parse`]).
    #[serde(default)]
    pub warmup: Option<u32>,
    /// Gradient-norm clip (0.25).
    #[serde(default = "d::clip")]
    pub clip: f64,
    /// Return-to-go divisor (1000).
    #[serde(default = "d::rtg_scale")]
    pub rtg_scale: f64,
    /// Target return when acting (default: the best episode return of that vehicle in the
    /// data; the paper conditions on 18817).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_return: Option<f64>,
    /// Train the vehicles of these roles only (default: every vehicle of the data set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roles: Option<Vec<Role>>,
    /// Write the candidate (every `select.every` steps, and the last) that plays best in games
    /// of the `selection` input's scenario, on the selection seeds (stage seed + 2 000 000 + i;
    /// default: the last step's model). `selection.csv` lists the candidates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub select: Option<Selection>,
    /// The blocks' GELU (default `tanh`, GPT-2's approximation; `exact`).
    #[serde(default, skip_serializing_if = "Gelu::is_tanh")]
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
    /// Whether it is the default (left out of the resolved params, so no key moves).
    pub fn is_likelihood(&self) -> bool {
        *self == BcFit::Likelihood
    }
}

impl Gelu {
    /// Whether it is the default (left out of the resolved params, so no key moves).
    pub fn is_tanh(&self) -> bool {
        *self == Gelu::Tanh
    }
}

/// Behaviour cloning's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BcParams {
    /// Gradient steps per vehicle.
    pub steps: u32,
    /// Batch size (256).
    #[serde(default = "d::batch")]
    pub batch: usize,
    /// Adam learning rate (1e-3).
    #[serde(default = "d::bc_lr")]
    pub lr: f64,
    /// Hidden width, 2 layers (256).
    #[serde(default = "d::hidden")]
    pub hidden: i64,
    /// Train the vehicles of these roles only (default: every vehicle of the data set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roles: Option<Vec<Role>>,
}

/// CQL's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CqlParams {
    /// Gradient steps per vehicle.
    pub steps: u32,
    /// Batch size (256).
    #[serde(default = "d::batch")]
    pub batch: usize,
    /// Hidden width (256).
    #[serde(default = "d::hidden")]
    pub hidden: i64,
    /// Conservative weight (10).
    #[serde(default = "d::cql_weight")]
    pub cql_weight: f64,
    /// Actions sampled per state (10).
    #[serde(default = "d::samples")]
    pub samples: i64,
    /// Actor learning rate (3e-5).
    #[serde(default = "d::policy_lr")]
    pub policy_lr: f64,
    /// Critic learning rate (3e-4).
    #[serde(default = "d::q_lr")]
    pub q_lr: f64,
    /// Reward multiplier (0.01).
    #[serde(default = "d::reward_scale")]
    pub reward_scale: f64,
    /// The Lagrangian form: the target of `cql_weight` x (logsumexp_a Q - Q(s, a_data)), held
    /// by a learned multiplier (default: none, the fixed weight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cql_gap: Option<f64>,
    /// Soft-update coefficient of the target critics (default: none, 0.005, Kumar et al.
    /// 2020's; left out of the key then, so the keys of earlier specs stand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cql_tau: Option<f64>,
    /// The actor's warm start (Kumar et al. 2020's code, `policy_eval_start`): its first this
    /// many steps learn the data's actions by likelihood, the critics learn throughout
    /// (default: none, left out of the key).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bc_start: Option<u32>,
    /// How the warm start fits the data's actions (needs `bc_start`): by likelihood (the
    /// default, Kumar et al.'s code; left out of the key) or by the squared error of the mean
    /// action, BC's loss.
    #[serde(default, skip_serializing_if = "BcFit::is_likelihood")]
    pub bc_fit: BcFit,
    /// A behaviour term throughout (TD3+BC's form, Fujimoto and Gu 2021, their alpha): once
    /// the actor follows the critics its loss is `bc_lambda (alpha log pi - Q) / mean |Q|` plus
    /// BC's squared error of the mean action (default: none, SAC's term alone; left out of the
    /// key).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bc_lambda: Option<f64>,
    /// Train the vehicles of these roles only (default: every vehicle of the data set).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roles: Option<Vec<Role>>,
}

/// The defaults of the learners' settings.
mod d {
    pub fn dt_batch() -> usize {
        64
    }
    pub fn dt_lr() -> f64 {
        1e-4
    }
    pub fn context() -> i64 {
        20
    }
    pub fn width() -> i64 {
        128
    }
    pub fn layers() -> i64 {
        3
    }
    pub fn heads() -> i64 {
        1
    }
    pub fn dropout() -> f64 {
        0.1
    }
    pub fn weight_decay() -> f64 {
        1e-4
    }
    pub fn clip() -> f64 {
        0.25
    }
    pub fn rtg_scale() -> f64 {
        1000.0
    }
    pub fn batch() -> usize {
        256
    }
    pub fn bc_lr() -> f64 {
        1e-3
    }
    pub fn hidden() -> i64 {
        256
    }
    pub fn cql_weight() -> f64 {
        10.0
    }
    pub fn samples() -> i64 {
        10
    }
    pub fn policy_lr() -> f64 {
        3e-5
    }
    pub fn q_lr() -> f64 {
        3e-4
    }
    pub fn reward_scale() -> f64 {
        0.01
    }
}

impl MaidtParams {
    /// The warm-up steps: as given, else a tenth of `steps`, 1 to 1000 (what [`parse`] fills in).
    pub fn warmup_steps(&self) -> u32 {
        self.warmup.unwrap_or((self.steps / 10).clamp(1, 1000))
    }
}

impl OfflineParams {
    /// The learner.
    pub fn algo(&self) -> Algo {
        match self {
            OfflineParams::Maidt(_) => Algo::Maidt,
            OfflineParams::Bc(_) => Algo::Bc,
            OfflineParams::Cql(_) => Algo::Cql,
        }
    }

    /// Gradient steps per vehicle.
    pub fn steps(&self) -> u32 {
        match self {
            OfflineParams::Maidt(p) => p.steps,
            OfflineParams::Bc(p) => p.steps,
            OfflineParams::Cql(p) => p.steps,
        }
    }

    /// The roles trained, if limited.
    pub fn roles(&self) -> Option<&[Role]> {
        match self {
            OfflineParams::Maidt(p) => p.roles.as_deref(),
            OfflineParams::Bc(p) => p.roles.as_deref(),
            OfflineParams::Cql(p) => p.roles.as_deref(),
        }
    }

    /// The selection by playing, if asked for (MAIDT's only).
    pub fn select(&self) -> Option<&Selection> {
        match self {
            OfflineParams::Maidt(p) => p.select.as_ref(),
            _ => None,
        }
    }
}

/// Every setting name of every learner, for the error that names a setting of another one.
const SETTINGS: [(&str, &[&str]); 3] = [
    (
        "maidt",
        &[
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
        ],
    ),
    ("bc", &["steps", "batch", "lr", "hidden", "roles"]),
    (
        "cql",
        &[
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
    ),
];

/// Parse and check an `offline` stage's params, defaults filled in; errors name the key below
/// `params`.
pub fn parse(params: &Value) -> Result<OfflineParams, ParamError> {
    // A setting of another learner gets its own message, before serde's "unknown field".
    if let (Some(m), Some(algo)) = (params.as_object(), params.get("algo").and_then(Value::as_str)) {
        if let Some((_, mine)) = SETTINGS.iter().find(|(a, _)| *a == algo) {
            let known = |k: &str| SETTINGS.iter().any(|(_, s)| s.contains(&k));
            if let Some(k) = m.keys().find(|k| k.as_str() != "algo" && !mine.contains(&k.as_str()) && known(k)) {
                return Err(ParamError::new(k.as_str(), format!("not a setting of {algo}")));
            }
        }
    }
    let mut p: OfflineParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    let steps = p.steps();
    let range = |k: &str, ok: bool, found: String, want: &str| {
        if ok {
            Ok(())
        } else {
            Err(ParamError::new(k, format!("expected {want}, found {found}")))
        }
    };
    let positive = |k: &str, x: f64| range(k, x.is_finite() && x > 0.0, x.to_string(), "a positive number");
    range("steps", (1..=10_000_000).contains(&steps), steps.to_string(), "1..=10000000")?;
    let roles = p.roles().map(<[Role]>::is_empty);
    if roles == Some(true) {
        return Err(ParamError::new("roles", "expected at least one role"));
    }
    match &mut p {
        OfflineParams::Maidt(m) => {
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
        }
        OfflineParams::Bc(b) => {
            range("batch", (1..=65_536).contains(&b.batch), b.batch.to_string(), "1..=65536")?;
            range("lr", b.lr.is_finite() && b.lr > 0.0 && b.lr < 1.0, b.lr.to_string(), "0 < lr < 1")?;
            range("hidden", (1..=4096).contains(&b.hidden), b.hidden.to_string(), "1..=4096")?;
        }
        OfflineParams::Cql(c) => {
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
        }
    }
    Ok(p)
}

/// The `offline` kind.
#[derive(Clone, Copy, Default)]
pub struct OfflineKind {
    /// The training (none: isolated, it runs in the worker).
    pub run: Option<Run<OfflineParams>>,
}

impl StageKind for OfflineKind {
    /// An offline training (MAIDT's Decision Transformer is the heaviest).
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "12h")
    }
    fn name(&self) -> &'static str {
        "offline"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &OUTPUTS
    }
    fn version(&self) -> u32 {
        // 2: torch's draws seeded per draw (`mmots_learn::draw`), so trainings run at once.
        // 3: the Decision Transformer on the fused AdamW (`mmots_learn::optim`).
        // 4: BC and CQL on it too (libtorch's Adam was not reproducible across processors).
        // 5: model.json carries its type tag (`"type": "offline"`) and the learner's settings
        //    as one tagged `settings`; its `selection` names the step written `picked`.
        5
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "data", all: false, optional: false },
            // A second data set of the same game, learnt from together with `data`.
            InputSpec { name: "extra_data", all: false, optional: true },
            InputSpec { name: "selection", all: false, optional: true },
        ]
    }
    fn required_inputs(&self, params: &Value) -> Vec<&'static str> {
        if params.get("select").is_some_and(|v| !v.is_null()) {
            vec!["data", "selection"]
        } else {
            vec!["data"]
        }
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        Ok(serde_json::to_value(parse(params)?).expect("serialisable"))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn work_units(&self, params: &Value) -> u64 {
        params["steps"].as_u64().unwrap_or(1).div_ceil(50)
    }
    fn isolated(&self, _: &Value) -> bool {
        self.run.is_none()
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let run = self.run.ok_or("offline runs in the worker process (this one has no libtorch)")?;
        let p = parse(ctx.params)?;
        run(&p, ctx)
    }
}
