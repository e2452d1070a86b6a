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
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Maidt => "maidt",
            Algo::Bc => "bc",
            Algo::Cql => "cql",
        }
    }
}

/// Parameters of an offline stage; settings a learner does not use are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OfflineParams {
    /// Which learner.
    pub algo: Algo,
    /// Gradient steps per vehicle (paper: 5000 DT steps an iteration).
    pub steps: u32,
    /// Batch size (default: DT 64, BC and CQL 256).
    #[serde(default)]
    pub batch: Option<usize>,
    /// Learning rate (default: DT 1e-4, BC 1e-3; CQL has `policy_lr` and `q_lr`).
    #[serde(default)]
    pub lr: Option<f64>,
    /// BC and CQL hidden width (256).
    #[serde(default)]
    pub hidden: Option<i64>,
    /// DT context length K (20).
    #[serde(default)]
    pub context: Option<i64>,
    /// DT width (128).
    #[serde(default)]
    pub width: Option<i64>,
    /// DT blocks (3).
    #[serde(default)]
    pub layers: Option<i64>,
    /// DT heads (1).
    #[serde(default)]
    pub heads: Option<i64>,
    /// DT dropout (0.1).
    #[serde(default)]
    pub dropout: Option<f64>,
    /// DT AdamW weight decay (1e-4).
    #[serde(default)]
    pub weight_decay: Option<f64>,
    /// DT warm-up steps (default: a tenth of `steps`, at most 1000).
    #[serde(default)]
    pub warmup: Option<u32>,
    /// DT gradient clip (0.25).
    #[serde(default)]
    pub clip: Option<f64>,
    /// DT return-to-go divisor (1000).
    #[serde(default)]
    pub rtg_scale: Option<f64>,
    /// DT target return when acting (default: the best episode return of that vehicle in the
    /// data; the paper conditions on 18817).
    #[serde(default)]
    pub target_return: Option<f64>,
    /// CQL conservative weight (10).
    #[serde(default)]
    pub cql_weight: Option<f64>,
    /// CQL actions sampled per state (10).
    #[serde(default)]
    pub samples: Option<i64>,
    /// CQL actor learning rate (3e-5).
    #[serde(default)]
    pub policy_lr: Option<f64>,
    /// CQL critic learning rate (3e-4).
    #[serde(default)]
    pub q_lr: Option<f64>,
    /// CQL reward multiplier (0.01).
    #[serde(default)]
    pub reward_scale: Option<f64>,
    /// CQL in its Lagrangian form: the target of `cql_weight` x (logsumexp_a Q - Q(s, a_data)),
    /// held by a learned multiplier (default: none, the fixed weight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cql_gap: Option<f64>,
    /// Train the vehicles of these roles only (default: every vehicle of the data set); an
    /// evaluation whose evader plays the scripted policy needs no evader model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roles: Option<Vec<Role>>,
    /// MAIDT: write the candidate (every `select.every` steps, and the last) that plays best
    /// in games of the `selection` input's scenario, on the selection seeds (stage seed +
    /// 2 000 000 + i; default: the last step's model). `selection.csv` lists the candidates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub select: Option<Selection>,
}
type Checks<'a> = Vec<(&'a str, bool, String)>;

/// Parse and check an `offline` stage's params; errors name the key below `params`.
pub fn parse(params: &Value) -> Result<OfflineParams, ParamError> {
    let p: OfflineParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    let pos = |v: Option<f64>| v.is_none_or(|x| x.is_finite() && x > 0.0);
    let unit = |v: Option<f64>| v.is_none_or(|x| (0.0..1.0).contains(&x));
    let checks: Checks = vec![
        ("steps", (1..=10_000_000).contains(&p.steps), format!("expected 1..=10000000, found {}", p.steps)),
        (
            "batch",
            p.batch.is_none_or(|b| (1..=65_536).contains(&b)),
            format!("expected 1..=65536, found {:?}", p.batch),
        ),
        ("lr", pos(p.lr) && p.lr.is_none_or(|x| x < 1.0), format!("expected 0 < lr < 1, found {:?}", p.lr)),
        (
            "hidden",
            p.hidden.is_none_or(|h| (1..=4096).contains(&h)),
            format!("expected 1..=4096, found {:?}", p.hidden),
        ),
        (
            "context",
            p.context.is_none_or(|k| (1..=1000).contains(&k)),
            format!("expected 1..=1000, found {:?}", p.context),
        ),
        ("width", p.width.is_none_or(|w| (1..=4096).contains(&w)), format!("expected 1..=4096, found {:?}", p.width)),
        ("layers", p.layers.is_none_or(|l| (1..=64).contains(&l)), format!("expected 1..=64, found {:?}", p.layers)),
        ("dropout", unit(p.dropout), format!("expected 0 <= dropout < 1, found {:?}", p.dropout)),
        (
            "weight_decay",
            p.weight_decay.is_none_or(|w| w.is_finite() && w >= 0.0),
            format!("expected >= 0, found {:?}", p.weight_decay),
        ),
        ("clip", pos(p.clip), format!("expected a positive number, found {:?}", p.clip)),
        ("rtg_scale", pos(p.rtg_scale), format!("expected a positive number, found {:?}", p.rtg_scale)),
        (
            "target_return",
            p.target_return.is_none_or(f64::is_finite),
            format!("expected a number, found {:?}", p.target_return),
        ),
        (
            "cql_weight",
            p.cql_weight.is_none_or(|w| w.is_finite() && w >= 0.0),
            format!("expected >= 0, found {:?}", p.cql_weight),
        ),
        (
            "samples",
            p.samples.is_none_or(|n| (1..=1000).contains(&n)),
            format!("expected 1..=1000, found {:?}", p.samples),
        ),
        ("policy_lr", pos(p.policy_lr), format!("expected a positive number, found {:?}", p.policy_lr)),
        ("q_lr", pos(p.q_lr), format!("expected a positive number, found {:?}", p.q_lr)),
        ("reward_scale", pos(p.reward_scale), format!("expected a positive number, found {:?}", p.reward_scale)),
        ("cql_gap", pos(p.cql_gap), format!("expected a positive number, found {:?}", p.cql_gap)),
        ("roles", p.roles.as_ref().is_none_or(|r| !r.is_empty()), "expected at least one role".to_string()),
    ];
    for (k, ok, msg) in checks {
        if !ok {
            return Err(ParamError::new(k, msg));
        }
    }
    if let (Some(w), Some(h)) = (p.width.or(Some(128)), p.heads.or(Some(1))) {
        if h < 1 || w % h != 0 {
            return Err(ParamError::new("heads", format!("expected a divisor of width {w}, found {h}")));
        }
    }
    if let Some(sel) = &p.select {
        sel.check()?;
        if p.algo != Algo::Maidt {
            return Err(ParamError::new("select", format!("{} keeps no candidates; only maidt does", p.algo.name())));
        }
        if sel.every % 50 != 0 {
            return Err(ParamError::new(
                "select.every",
                format!("expected a multiple of 50 steps, found {}", sel.every),
            ));
        }
    }
    // Settings of another learner are a mistake, not something to ignore.
    let foreign: &[(&str, bool)] = match p.algo {
        Algo::Maidt => &[
            ("hidden", p.hidden.is_some()),
            ("cql_weight", p.cql_weight.is_some()),
            ("samples", p.samples.is_some()),
            ("policy_lr", p.policy_lr.is_some()),
            ("q_lr", p.q_lr.is_some()),
            ("reward_scale", p.reward_scale.is_some()),
            ("cql_gap", p.cql_gap.is_some()),
        ],
        Algo::Bc | Algo::Cql => &[
            ("context", p.context.is_some()),
            ("width", p.width.is_some()),
            ("layers", p.layers.is_some()),
            ("heads", p.heads.is_some()),
            ("dropout", p.dropout.is_some()),
            ("weight_decay", p.weight_decay.is_some()),
            ("warmup", p.warmup.is_some()),
            ("clip", p.clip.is_some()),
            ("rtg_scale", p.rtg_scale.is_some()),
            ("target_return", p.target_return.is_some()),
        ],
    };
    let bc_only_not: &[(&str, bool)] = if p.algo == Algo::Bc {
        &[
            ("cql_weight", p.cql_weight.is_some()),
            ("samples", p.samples.is_some()),
            ("policy_lr", p.policy_lr.is_some()),
            ("q_lr", p.q_lr.is_some()),
            ("reward_scale", p.reward_scale.is_some()),
            ("cql_gap", p.cql_gap.is_some()),
        ]
    } else if p.algo == Algo::Cql {
        &[("lr", p.lr.is_some())]
    } else {
        &[]
    };
    for (k, set) in foreign.iter().chain(bc_only_not) {
        if *set {
            return Err(ParamError::new(*k, format!("not a setting of {}", p.algo.name())));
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
        4
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "data", all: false, optional: false },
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
