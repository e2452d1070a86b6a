//! Which policy drives each vehicle of a rollout or an evaluation: a built-in one, or a
//! checkpoint of a MAISAC run (its expert or its suboptimal policy).
//!
//! A trained model has one actor per trained vehicle. Vehicle k of a role uses the actor of
//! trained vehicle k mod n of that role, so four pursuers can run from a model trained with two
//! (the paper's scalability claim): pursuers 0 and 2 share one actor, 1 and 3 the other.

use std::path::PathBuf;

use mmots_learn::maisac::SacPolicy;
use mmots_learn::sac::Actor;
use mmots_pipeline::InputArtifact;
use mmots_sim::policy::Policy;
use mmots_sim::{BuiltinPolicy, Env, Role};
use serde::{Deserialize, Serialize};

/// A policy for one role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolicyChoice {
    /// The scripted pursuer or evader.
    Scripted,
    /// Uniform random commands.
    Random,
    /// The best checkpoint of the `model` input (highest total pursuer reward).
    Expert,
    /// The early checkpoint of the `model` input.
    Suboptimal,
}

impl PolicyChoice {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            PolicyChoice::Scripted => "scripted",
            PolicyChoice::Random => "random",
            PolicyChoice::Expert => "expert",
            PolicyChoice::Suboptimal => "suboptimal",
        }
    }

    /// Whether it needs a trained model.
    pub fn needs_model(self) -> bool {
        matches!(self, PolicyChoice::Expert | PolicyChoice::Suboptimal)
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

/// What a MAISAC stage writes in `model.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelCard {
    /// Trained vehicles in order: name and role.
    pub agents: Vec<(String, Role)>,
    /// Observation size per trained vehicle.
    pub obs_dims: Vec<usize>,
    /// Hidden width of the actors.
    pub hidden: i64,
    /// Episode whose checkpoint is the expert, and its total pursuer reward.
    pub expert: (u32, f64),
    /// Episode whose checkpoint is the suboptimal policy, and its total pursuer reward.
    pub suboptimal: (u32, f64),
}

/// A trained model as an input of a stage.
#[derive(Debug, Clone)]
pub struct Model {
    card: ModelCard,
    files: std::collections::BTreeMap<String, PathBuf>,
}

impl Model {
    /// Read the card of a model artifact.
    pub fn open(art: &InputArtifact) -> Result<Self, String> {
        let p = art.file("model.json")?;
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let card = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
        Ok(Self { card, files: art.files.clone() })
    }

    /// The card.
    pub fn card(&self) -> &ModelCard {
        &self.card
    }

    fn actor(&self, which: PolicyChoice, role: Role, k: usize, obs_dim: usize) -> Result<Actor, String> {
        let trained: Vec<usize> = (0..self.card.agents.len()).filter(|&i| self.card.agents[i].1 == role).collect();
        if trained.is_empty() {
            return Err(format!("the model has no trained {}", role.as_str()));
        }
        let t = trained[k % trained.len()];
        let name = &self.card.agents[t].0;
        if self.card.obs_dims[t] != obs_dim {
            return Err(format!(
                "{name} was trained on observations of {} values, this scenario gives {obs_dim}",
                self.card.obs_dims[t]
            ));
        }
        let file = format!("{}-{name}.safetensors", which.name());
        let path = self.files.get(&file).ok_or_else(|| format!("the model has no file {file}"))?;
        Actor::load(path, obs_dim as i64, 2, self.card.hidden).map_err(|e| format!("{file}: {e}"))
    }
}

/// The policies of both roles, and the model the trained ones come from.
#[derive(Debug, Clone)]
pub struct PolicySet {
    /// The pursuers' policy.
    pub pursuer: PolicyChoice,
    /// The evaders' policy.
    pub evader: PolicyChoice,
    /// The trained model, when a choice needs one.
    pub model: Option<Model>,
}

impl PolicySet {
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
                        Box::new(SacPolicy::new(m.actor(which, role, k, env.obs_size(role))?))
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
    let trained = |v: &serde_json::Value| matches!(v.as_str(), Some("expert" | "suboptimal"));
    let evader = if params["evader_policy"].is_null() { &params["policy"] } else { &params["evader_policy"] };
    if trained(&params["policy"]) || trained(evader) {
        vec!["scenario", "model"]
    } else {
        vec!["scenario"]
    }
}
