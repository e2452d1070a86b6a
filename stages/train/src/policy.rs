//! Trained policies for rollouts and evaluations: the `model` input of a game stage opened, a
//! MAISAC run's checkpoint (its expert or its suboptimal policy) or an offline stage's model
//! (MAIDT, BC or CQL), as the game crate's [`TrainedModel`]; [`Loader`] is the
//! [`ModelLoader`] the worker's game kinds get.
//!
//! A trained model has one actor per trained vehicle. Vehicle k of a role uses the actor of
//! trained vehicle k mod n of that role, so four pursuers can run from a model trained with two
//! (the paper's scalability claim): pursuers 0 and 2 share one actor, 1 and 3 the other.

use std::path::PathBuf;
use std::sync::Arc;

use mmots_game::policy::{ModelLoader, PolicyChoice, TrainedModel};
use mmots_learn::maisac::SacPolicy;
use mmots_learn::sac::Actor;
use mmots_pipeline::{InputArtifact, StageError};
use mmots_sim::policy::Policy;
use mmots_sim::Role;

use crate::batched::{lock, DtCache};
pub use crate::batched::{DtBatch, SharedDt};
use crate::cards::OfflineCard;
use serde::{Deserialize, Serialize};

/// Opens `model` inputs as [`Model`]s.
#[derive(Debug, Clone, Copy, Default)]
pub struct Loader;

impl ModelLoader for Loader {
    fn open(&self, art: &InputArtifact) -> Result<Arc<dyn TrainedModel>, StageError> {
        Ok(Arc::new(Model::open(art)?))
    }
}

impl TrainedModel for Model {
    /// The policy `which` for vehicle k of `role`.
    fn policy(
        &self,
        which: PolicyChoice,
        role: Role,
        k: usize,
        obs_dim: usize,
    ) -> Result<Box<dyn Policy + Send>, String> {
        let t = self.pick(role, k, obs_dim)?;
        let offline = |c: &OfflineCard| which == c.settings.algo().policy();
        let maisac = mmots_kinds::maisac::POLICIES.contains(&which.name());
        match (&self.card, maisac) {
            (Card::Maisac(c), true) if which == mmots_kinds::maisac::EXPERT_POLICY && c.expert.is_none() => {
                Err(format!(
                    "policy 'expert' needs a whole training; model {} stopped at its suboptimal checkpoint \
                 (`stop: suboptimal`) and has no expert",
                    self.instance
                ))
            }
            (Card::Maisac(c), true) => {
                let file = format!("{}-{}.safetensors", which.name(), c.agents[t].0);
                let hidden = c.actor_hidden(which == mmots_kinds::maisac::EXPERT_POLICY, role);
                let actor =
                    Actor::load(self.path(&file)?, obs_dim as i64, 2, hidden).map_err(|e| format!("{file}: {e}"))?;
                Ok(Box::new(SacPolicy::new(actor)))
            }
            (Card::Offline(c), _) if offline(c) => {
                let file = format!("{}-{}.safetensors", c.settings.algo().name(), c.agents[t].0);
                let target = c.target_returns.get(t).copied();
                c.settings.learner().policy(self.path(&file)?, obs_dim, c.norms[t].clone(), target, &self.dts)
            }
            (Card::Maisac(_), false) => Err(format!(
                "policy '{}' needs an offline model; model {} is a MAISAC run",
                which.name(),
                self.instance
            )),
            (Card::Offline(c), _) => Err(format!(
                "policy '{}' does not fit model {}, an offline model trained by {}",
                which.name(),
                self.instance,
                c.settings.algo().name()
            )),
        }
    }

    /// Compute every queued request of every Decision Transformer of this model.
    fn flush(&self) {
        for dt in lock(&self.dts).values() {
            lock(dt).flush();
        }
    }

    fn training(&self, which: PolicyChoice) -> Option<(u32, f64)> {
        let card = self.maisac()?;
        match which {
            w if w == mmots_kinds::maisac::EXPERT_POLICY => card.expert,
            w if w == mmots_kinds::maisac::SUBOPTIMAL_POLICY => Some(card.suboptimal),
            _ => None,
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
    /// Hidden width of the expert's pursuer actors where it is not `hidden` (a `distill`
    /// stage's students with `student_hidden`; absent: `hidden`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expert_hidden: Option<i64>,
    /// Episode whose checkpoint is the expert, and its total pursuer reward (none: a training
    /// with `stop: suboptimal`, which has no expert).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expert: Option<(u32, f64)>,
    /// Episode whose checkpoint is the suboptimal policy, and its total pursuer reward.
    pub suboptimal: (u32, f64),
    /// How the expert was picked, when it was picked by playing (`select`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection: Option<crate::pick::SelectionCard>,
    /// How the expert's actors were distilled from its filtered commands, when they were
    /// (a `distill` stage's model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distilled: Option<Box<crate::cards::DistillCard>>,
}

impl ModelCard {
    /// The hidden width of an actor of the model: the expert's pursuers may have their own
    /// (`expert_hidden`), every other actor has `hidden`.
    pub fn actor_hidden(&self, expert: bool, role: Role) -> i64 {
        match self.expert_hidden {
            Some(h) if expert && role == Role::Pursuer => h,
            _ => self.hidden,
        }
    }
}

/// What `model.json` holds: a MAISAC run's card or an offline stage's, told apart by its
/// `type` tag (`maisac`, `offline`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Card {
    /// From a `maisac` stage.
    Maisac(ModelCard),
    /// From an `offline` stage.
    Offline(Box<OfflineCard>),
}

/// A trained model as an input of a stage.
#[derive(Clone)]
pub struct Model {
    card: Card,
    instance: String,
    files: std::collections::BTreeMap<String, PathBuf>,
    /// Each Decision Transformer loaded once, shared by every vehicle that acts with it.
    dts: DtCache,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model").field("card", &self.card).field("instance", &self.instance).finish()
    }
}

impl Model {
    /// Read the card of a model artifact.
    pub fn open(art: &InputArtifact) -> Result<Self, StageError> {
        let name = mmots_kinds::maisac::MODEL_CARD.name;
        let v: serde_json::Value = art.read_json(name)?;
        let file = art.file(name)?.display().to_string();
        let bad = |m: String| StageError::new(format!("{name} of {}: {m}", art.instance)).in_file(&file);
        if v.get("type").is_none() {
            return Err(bad("no `type` tag: a card of before key format 2 (rerun the stage that wrote it)".into()));
        }
        let card: Card = serde_json::from_value(v).map_err(|e| bad(e.to_string()))?;
        Ok(Self { card, instance: art.instance.clone(), files: art.files.clone(), dts: Default::default() })
    }

    /// An offline model from its card and its files (name to path), as `instance` names it:
    /// a candidate of an offline stage's `select` before it is an artifact.
    pub fn offline(card: OfflineCard, instance: &str, files: std::collections::BTreeMap<String, PathBuf>) -> Self {
        Self { card: Card::Offline(Box::new(card)), instance: instance.to_string(), files, dts: Default::default() }
    }

    /// The card.
    pub fn card(&self) -> &Card {
        &self.card
    }

    /// The MAISAC card, if it is one.
    pub fn maisac(&self) -> Option<&ModelCard> {
        match &self.card {
            Card::Maisac(c) => Some(c),
            Card::Offline(_) => None,
        }
    }

    /// The trained vehicle whose model vehicle k of `role` uses (k mod the trained count).
    fn pick(&self, role: Role, k: usize, obs_dim: usize) -> Result<usize, String> {
        let (agents, dims) = match &self.card {
            Card::Maisac(c) => (&c.agents, &c.obs_dims),
            Card::Offline(c) => (&c.agents, &c.obs_dims),
        };
        let trained: Vec<usize> = (0..agents.len()).filter(|&i| agents[i].1 == role).collect();
        if trained.is_empty() {
            return Err(format!("model {} has no trained {}", self.instance, role.as_str()));
        }
        let t = trained[k % trained.len()];
        if dims[t] != obs_dim {
            return Err(format!(
                "{} was trained on observations of {} values, this scenario gives {obs_dim}",
                agents[t].0, dims[t]
            ));
        }
        Ok(t)
    }

    fn path(&self, file: &str) -> Result<&std::path::Path, String> {
        self.files.get(file).map(PathBuf::as_path).ok_or_else(|| format!("model {} has no file {file}", self.instance))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn artifact(dir: &std::path::Path, card: &str) -> InputArtifact {
        let f = dir.join("model.json");
        std::fs::write(&f, card).unwrap();
        InputArtifact {
            instance: "train".into(),
            stage: "train".into(),
            axes: Vec::new(),
            key: "k".into(),
            datasets: Vec::new(),
            files: [("model.json".to_string(), f)].into(),
        }
    }

    #[test]
    fn a_model_card_is_read_by_its_type_tag_and_one_without_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let card = ModelCard {
            agents: vec![("pursuer_0".into(), Role::Pursuer)],
            obs_dims: vec![3],
            hidden: 8,
            expert_hidden: None,
            expert: Some((4, 1.5)),
            suboptimal: (1, -2.0),
            selection: None,
            distilled: None,
        };
        let text = serde_json::to_string(&Card::Maisac(card.clone())).unwrap();
        assert!(text.contains(r#""type":"maisac""#), "{text}");
        let m = Model::open(&artifact(dir.path(), &text)).unwrap();
        assert_eq!(m.maisac(), Some(&card));
        // A card of before key format 2 (no tag) and one of an unknown type: errors that name
        // the file and say what is wrong.
        let old = serde_json::to_string(&card).unwrap();
        let e = Model::open(&artifact(dir.path(), &old)).unwrap_err();
        assert!(e.to_string().contains("model.json") && e.message.contains("no `type` tag"), "{e}");
        let e = Model::open(&artifact(dir.path(), r#"{"type": "dqn"}"#)).unwrap_err();
        assert!(e.message.contains("unknown variant `dqn`"), "{e}");
    }
}
