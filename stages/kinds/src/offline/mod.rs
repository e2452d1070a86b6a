//! The `offline` stage (paper section V-C, Algorithm 1 lines 18-30): one model per vehicle of
//! a rollout's data set, trained by an offline learner: MAIDT (a Decision Transformer per
//! vehicle, eqs 34-37), behaviour cloning or CQL. Every vehicle's model learns from that
//! vehicle's rows only (decentralised). Writes `<algo>-<vehicle>.safetensors` per vehicle,
//! `model.json` (the card: settings, observation statistics, target returns) and `loss.csv`
//! (Fig 8: the loss of every vehicle every 50 updates).
//!
//! This is the kind's contract, without libtorch: the learner and its settings (parsed and
//! checked once here), the input, version and resources. The training is the `run` function
//! the training crate gives it (`mmots_train::offline`), in the worker process.
//!
//! **A learner** is one module here ([`maidt`], [`bc`], [`cql`]: its params struct, defaults,
//! checks and a [`Contract`]) and one in `mmots_train::learners` (its training and its
//! policy), each registered by one line: [`LEARNERS`] here, `mmots_train::learners::LEARNERS`
//! there (docs/architecture.md).

use std::sync::Arc;

use mmots_pipeline::{InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_sim::Role;
use serde::{Serialize, Serializer};
use serde_json::Value;

use crate::maisac::{Run, Selection};

pub use bc::BcParams;
pub use cql::{BcFit, CqlParams};
pub use maidt::{Gelu, MaidtParams};

/// Every offline learner, one line each (the order of `mmots datasets`' and the report's
/// tables).
pub static LEARNERS: &[&Contract] = &[&maidt::CONTRACT, &bc::CONTRACT, &cql::CONTRACT];

/// An offline learner as the planning side has it.
#[derive(Debug)]
pub struct Contract {
    /// Its name: `algo` in a spec, its policy's name in `rollout` and `evaluate`, the prefix of
    /// its network files.
    pub name: &'static str,
    /// Every setting it takes, so that a setting of another learner is refused by name.
    pub settings: &'static [&'static str],
    /// Its params (the spec's, less `algo`) parsed and checked, defaults filled in; errors name
    /// the key below `params`.
    pub parse: fn(&Value) -> Result<Box<dyn LearnerParams>, ParamError>,
}

/// A learner's parsed params. What enters the key is [`LearnerParams::to_value`], under
/// `algo`.
pub trait LearnerParams: std::fmt::Debug + Send + Sync {
    /// Gradient steps per vehicle.
    fn steps(&self) -> u32;
    /// The roles trained, if limited.
    fn roles(&self) -> Option<&[Role]>;
    /// The selection by playing, if asked for.
    fn select(&self) -> Option<&Selection> {
        None
    }
    /// The params as they enter the key and the worker's request.
    fn to_value(&self) -> Value;
    /// For the training side, which downcasts to its own params struct.
    fn as_any(&self) -> &dyn std::any::Any;
}

/// `impl LearnerParams` for a params struct with `steps` and `roles` fields whose key is
/// `key_params(self, $key)`; `select` for one with a `select` field too.
macro_rules! learner_params {
    ($t:ty, $key:expr $(, $select:ident)?) => {
        impl $crate::offline::LearnerParams for $t {
            fn steps(&self) -> u32 {
                self.steps
            }
            fn roles(&self) -> Option<&[mmots_sim::Role]> {
                self.roles.as_deref()
            }
            $(fn $select(&self) -> Option<&$crate::maisac::Selection> {
                self.select.as_ref()
            })?
            fn to_value(&self) -> serde_json::Value {
                mmots_pipeline::key_params(self, $key)
            }
            fn as_any(&self) -> &dyn std::any::Any {
                self
            }
        }
    };
}
use learner_params;

pub mod bc;
pub mod cql;
pub mod maidt;

/// The check of a value, `Err` naming `k`, what was found and what was wanted.
pub(crate) fn range(k: &str, ok: bool, found: String, want: &str) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError::new(k, format!("expected {want}, found {found}")))
    }
}

/// A finite positive number.
pub(crate) fn positive(k: &str, x: f64) -> Result<(), ParamError> {
    range(k, x.is_finite() && x > 0.0, x.to_string(), "a positive number")
}

/// The loss of every vehicle every 50 updates (Fig 8).
pub const LOSS: OutputSpec = OutputSpec::file("loss.csv");
/// The model card: the learner, its settings, the observation statistics, target returns.
pub const MODEL_CARD: OutputSpec = OutputSpec::file("model.json");
/// The candidates played when the model is picked by playing (`select`).
pub const SELECTION_CSV: OutputSpec = OutputSpec::optional("selection.csv");

/// The networks, one file a vehicle, named by the learner (`<algo>-<vehicle>.safetensors`).
pub const NETWORKS: OutputSpec = OutputSpec::optional("*.safetensors");
static OUTPUTS: [OutputSpec; 4] = [LOSS, MODEL_CARD, NETWORKS, SELECTION_CSV];

/// An offline learner, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Algo(&'static str);

impl Algo {
    /// The learners of [`LEARNERS`].
    pub fn all() -> impl Iterator<Item = Algo> {
        LEARNERS.iter().map(|c| Algo(c.name))
    }

    /// The policy that plays this learner's models.
    pub fn policy(self) -> mmots_game::policy::PolicyChoice {
        mmots_game::policy::PolicyChoice::Trained(self.0)
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        self.0
    }

    /// A learner's name as it is, registered or not (for the training side's own registry).
    pub fn named(name: &'static str) -> Self {
        Algo(name)
    }
}

/// Parameters of an offline stage: the learner, named by `algo`, and its own settings; a
/// setting of another learner is refused by name.
#[derive(Debug, Clone)]
pub struct OfflineParams {
    /// The learner.
    pub algo: Algo,
    /// Its settings.
    pub learner: Arc<dyn LearnerParams>,
}

impl Serialize for OfflineParams {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut v = self.learner.to_value();
        if let Value::Object(m) = &mut v {
            m.insert("algo".into(), Value::String(self.algo.name().into()));
        }
        v.serialize(s)
    }
}

impl OfflineParams {
    /// The learner.
    pub fn algo(&self) -> Algo {
        self.algo
    }

    /// Gradient steps per vehicle.
    pub fn steps(&self) -> u32 {
        self.learner.steps()
    }

    /// The roles trained, if limited.
    pub fn roles(&self) -> Option<&[Role]> {
        self.learner.roles()
    }

    /// The selection by playing, if asked for.
    pub fn select(&self) -> Option<&Selection> {
        self.learner.select()
    }

    /// The learner's own params struct, `P`.
    pub fn get<P: 'static>(&self) -> Option<&P> {
        self.learner.as_any().downcast_ref::<P>()
    }
}

/// Parse and check an `offline` stage's params with the learners of [`LEARNERS`].
pub fn parse(params: &Value) -> Result<OfflineParams, ParamError> {
    parse_with(LEARNERS, params)
}

/// Parse and check an `offline` stage's params, one of `learners`, defaults filled in; errors
/// name the key below `params`.
pub fn parse_with(learners: &[&'static Contract], params: &Value) -> Result<OfflineParams, ParamError> {
    let m = params.as_object().ok_or_else(|| ParamError::new("", format!("expected a mapping, found {params}")))?;
    let name = match m.get("algo") {
        Some(Value::String(s)) => s.as_str(),
        Some(other) => return Err(ParamError::new("algo", format!("expected a learner's name, found {other}"))),
        None => return Err(ParamError::new("", "missing field `algo`")),
    };
    let Some(contract) = learners.iter().find(|c| c.name == name) else {
        let all: Vec<String> = learners.iter().map(|c| format!("`{}`", c.name)).collect();
        return Err(ParamError::new("algo", format!("unknown variant `{name}`, expected one of {}", all.join(", "))));
    };
    // A setting of another learner gets its own message, before serde's "unknown field".
    let known = |k: &str| learners.iter().any(|c| c.settings.contains(&k));
    if let Some(k) = m.keys().find(|k| k.as_str() != "algo" && !contract.settings.contains(&k.as_str()) && known(k)) {
        return Err(ParamError::new(k.as_str(), format!("not a setting of {name}")));
    }
    let mut rest = m.clone();
    rest.remove("algo");
    let learner = (contract.parse)(&Value::Object(rest))?;
    let steps = learner.steps();
    range("steps", (1..=10_000_000).contains(&steps), steps.to_string(), "1..=10000000")?;
    if learner.roles().is_some_and(<[Role]>::is_empty) {
        return Err(ParamError::new("roles", "expected at least one role"));
    }
    Ok(OfflineParams { algo: Algo(contract.name), learner: Arc::from(learner) })
}

/// The `offline` kind.
#[derive(Clone)]
pub struct OfflineKind {
    /// The training (none: isolated, it runs in the worker).
    pub run: Option<Run<OfflineParams>>,
    /// Its learners.
    pub learners: Vec<&'static Contract>,
}

impl Default for OfflineKind {
    fn default() -> Self {
        Self::new(None, LEARNERS.to_vec())
    }
}

impl OfflineKind {
    /// The kind with `learners`, trained by `run`.
    pub fn new(run: Option<Run<OfflineParams>>, learners: Vec<&'static Contract>) -> Self {
        Self { run, learners }
    }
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
        Ok(serde_json::to_value(parse_with(&self.learners, params)?).expect("serialisable"))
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
        let p = parse_with(&self.learners, ctx.params)?;
        run(&p, ctx)
    }
}
