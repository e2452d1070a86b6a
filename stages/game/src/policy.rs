//! Which policy drives each vehicle of a rollout or an evaluation: a built-in one, or a
//! trained one from the stage's `model` input, by the name its loader resolves (a MAISAC run's
//! expert or suboptimal checkpoint, an offline learner's model). Trained policies act through libtorch, which
//! this crate does not link: a [`ModelLoader`] given to the kind (by the training crate, in the
//! worker process) opens them, and without one the kind marks such instances isolated, to run
//! in the worker.
//!
//! A trained model has one actor per trained vehicle. Vehicle k of a role uses the actor of
//! trained vehicle k mod n of that role, so four pursuers can run from a model trained with two
//! (the paper's scalability claim): pursuers 0 and 2 share one actor, 1 and 3 the other.

use std::sync::Arc;

use mmots_pipeline::{InputArtifact, StageError};
use mmots_sim::policy::Policy;
use mmots_sim::{BuiltinPolicy, Env, Role};
use serde::{Deserialize, Serialize};

/// A trained model of a `model` input, opened.
pub trait TrainedModel: Send + Sync {
    /// The policy `which` for vehicle k of `role`, which observes `obs_dim` values.
    fn policy(
        &self,
        which: PolicyChoice,
        role: Role,
        k: usize,
        obs_dim: usize,
    ) -> Result<Box<dyn Policy + Send>, String>;
    /// Compute the queued requests of its batched policies ([`Policy::request`]).
    fn flush(&self) {}
    /// The training episode and reward of the checkpoint `which` stands for, when the model
    /// is a training run's (the expert's, the suboptimal one's).
    fn training(&self, _which: PolicyChoice) -> Option<(u32, f64)> {
        None
    }
}

/// Opens the `model` input of a stage.
pub trait ModelLoader: Send + Sync {
    /// Open `art`.
    fn open(&self, art: &InputArtifact) -> Result<Arc<dyn TrainedModel>, StageError>;
}

impl std::fmt::Debug for PolicySet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PolicySet")
            .field("pursuer", &self.pursuer)
            .field("evader", &self.evader)
            .field("model", &self.model.is_some())
            .finish()
    }
}

/// A policy for one role: a built-in one, or a trained one by the name its loader resolves
/// (`expert` and `suboptimal` for a MAISAC run's checkpoints, an offline learner's name for
/// its models). This crate names no learner: which names exist is the kinds' business
/// (`mmots_kinds::trained_policies`), and a stage refuses a name its kind was not given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PolicyChoice {
    /// The scripted pursuer or evader.
    Scripted,
    /// Uniform random commands.
    Random,
    /// A trained policy of the `model` input, by name.
    Trained(&'static str),
}

/// Each distinct name once, for the life of the process (a handful of names in all).
fn intern(name: &str) -> &'static str {
    use std::collections::BTreeSet;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<BTreeSet<&'static str>>> = OnceLock::new();
    let mut names = NAMES.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
    if let Some(n) = names.get(name) {
        return n;
    }
    let n: &'static str = Box::leak(name.to_owned().into_boxed_str());
    names.insert(n);
    n
}

impl PolicyChoice {
    /// The built-in policies' names.
    pub const BUILTIN: [&'static str; 2] = ["scripted", "random"];

    /// The policy of this name: a built-in one, else a trained one.
    pub fn parse(name: &str) -> Self {
        match name {
            "scripted" => PolicyChoice::Scripted,
            "random" => PolicyChoice::Random,
            other => PolicyChoice::Trained(intern(other)),
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            PolicyChoice::Scripted => "scripted",
            PolicyChoice::Random => "random",
            PolicyChoice::Trained(n) => n,
        }
    }

    /// Whether it needs a trained model.
    pub fn needs_model(self) -> bool {
        matches!(self, PolicyChoice::Trained(_))
    }

    /// `Err` with the names there are, when `trained` has no policy of this name.
    pub fn check(self, trained: &[&str]) -> Result<(), String> {
        match self {
            PolicyChoice::Trained(n) if !trained.contains(&n) => {
                let all: Vec<String> = Self::BUILTIN.iter().chain(trained.iter()).map(|n| format!("`{n}`")).collect();
                Err(format!("unknown policy `{n}`, expected one of {}", all.join(", ")))
            }
            _ => Ok(()),
        }
    }
}

impl Serialize for PolicyChoice {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for PolicyChoice {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(serde::de::Error::custom(format!(
                "expected a policy name of letters, digits, '-' or '_', found {name:?}"
            )));
        }
        Ok(PolicyChoice::parse(&name))
    }
}

impl From<BuiltinPolicy> for PolicyChoice {
    fn from(p: BuiltinPolicy) -> Self {
        match p {
            BuiltinPolicy::Scripted => PolicyChoice::Scripted,
            BuiltinPolicy::Random => PolicyChoice::Random,
        }
    }
}

/// The policies of both roles, and the model the trained ones come from.
#[derive(Clone)]
pub struct PolicySet {
    /// The pursuers' policy.
    pub pursuer: PolicyChoice,
    /// The evaders' policy.
    pub evader: PolicyChoice,
    /// The trained model, when a choice needs one.
    pub model: Option<Arc<dyn TrainedModel>>,
}

impl PolicySet {
    /// Compute the queued requests of the batched policies (the model's Decision Transformers).
    pub fn flush(&self) {
        if let Some(m) = &self.model {
            m.flush();
        }
    }

    /// Built-in policies only.
    pub fn builtin(pursuer: BuiltinPolicy, evader: BuiltinPolicy) -> Self {
        Self { pursuer: pursuer.into(), evader: evader.into(), model: None }
    }

    /// One policy per vehicle of `env` for the episode with seed `seed`.
    pub fn build(&self, env: &Env, seed: u64) -> Result<Vec<Box<dyn Policy + Send>>, String> {
        let mut count = [0usize; 2];
        (0..env.n_agents())
            .map(|i| {
                let role = env.role(i);
                let r = usize::from(role == Role::Evader);
                let k = count[r];
                count[r] += 1;
                let choice = if role == Role::Pursuer { self.pursuer } else { self.evader };
                let built: Box<dyn Policy + Send> = match choice {
                    PolicyChoice::Scripted => BuiltinPolicy::Scripted.build(role, 0),
                    PolicyChoice::Random => BuiltinPolicy::Random.build(role, policy_seed(seed, i)),
                    which => {
                        let m = self
                            .model
                            .as_ref()
                            .ok_or_else(|| format!("policy '{}' needs a `model` input", which.name()))?;
                        m.policy(which, role, k, env.obs_size(role))?
                    }
                };
                let mut built = built;
                built.reset(seed);
                Ok(built)
            })
            .collect()
    }
}

/// Seed of agent `i`'s random policy in the episode with seed `s`.
pub fn policy_seed(s: u64, i: usize) -> u64 {
    s.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(i as u64 + 1)
}

/// The inputs a game stage's resolved params need: `scenario`, and `model` when a role plays
/// a trained policy.
pub fn required_inputs(params: &serde_json::Value) -> Vec<&'static str> {
    let trained = |v: &serde_json::Value| v.as_str().is_some_and(|n| PolicyChoice::parse(n).needs_model());
    let evader = if params["evader_policy"].is_null() { &params["policy"] } else { &params["evader_policy"] };
    if trained(&params["policy"]) || trained(evader) {
        vec!["scenario", "model"]
    } else {
        vec!["scenario"]
    }
}
