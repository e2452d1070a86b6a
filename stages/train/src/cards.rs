//! What `model.json` of an offline stage and of a distillation hold, apart from the stages
//! that write them, so that the trained-policy loader (`crate::policy`) reads them without
//! importing the stages.

use mmots_kinds::distill::StudentInit;
use mmots_learn::offline::Normaliser;
use mmots_sim::Role;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::learners::Settings;
use crate::pick::SelectionCard;

/// What `model.json` of an offline stage holds (as [`crate::policy::Card::Offline`], with the
/// type tag `offline`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OfflineCard {
    /// The learner and its settings (`algo` names the learner).
    pub settings: Settings,
    /// Trained vehicles in order: name and role.
    pub agents: Vec<(String, Role)>,
    /// Observation size per vehicle.
    pub obs_dims: Vec<usize>,
    /// Observation statistics per vehicle.
    pub norms: Vec<Normaliser>,
    /// Best episode return per vehicle in the data.
    pub best_returns: Vec<f64>,
    /// MAIDT: the target return per vehicle (empty for the others).
    pub target_returns: Vec<f64>,
    /// Where the data came from (the rollout's `dataset.json`).
    pub data: Value,
    /// Where the second data set came from (`extra_data`), when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra_data: Option<Value>,
    /// How the written model was picked, when it was picked by playing (`select`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub selection: Option<SelectionCard>,
}

/// What a distilled model's card records of the distillation (`model.json`'s `distilled`). It
/// names no input instance: an output is a function of the stage's key alone, and the key has
/// the inputs' contents, not their ids.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DistillCard {
    /// DAgger rounds.
    pub rounds: u32,
    /// Games a round for each number of pursuers, and those numbers.
    pub episodes: u32,
    /// Numbers of pursuers of the games.
    pub pursuers: Vec<usize>,
    /// Game g of round r used the stage seed + this + 10 000 r + g.
    pub seed_offset: u64,
    /// The draw (absent: the stage seed's; k: every seed moved by k x 100 000 000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reroll: Option<u32>,
    /// Rows each distilled pursuer was fitted on at the end (a corrected row counted as often
    /// as it entered).
    pub samples: Vec<usize>,
    /// Times a row the filter corrected entered the set (absent: once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corrected_weight: Option<u32>,
    /// The games that started with the pursuers near each other (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub near_teammates: Option<mmots_kinds::distill::NearTeammates>,
    /// The distance beyond which the scripted pursuer taught (absent: the expert taught
    /// everywhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub far_teacher: Option<mmots_kinds::distill::FarTeacher>,
    /// With `far_teacher`: the share of the pursuer steps of all rounds that the scripted
    /// pursuer taught.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub far_share: Option<f64>,
    /// The floor of the far pursuers' speed command and from how far (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub far_speed: Option<mmots_kinds::distill::FarSpeed>,
    /// With `far_speed`: the share of the pursuer steps of all rounds whose teacher speed
    /// command the floor raised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floored_share: Option<f64>,
    /// The students' hidden width (absent: the students were copies of the teachers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub student_hidden: Option<i64>,
    /// With `student_hidden`: `widened` when the students started as the widened teachers
    /// (absent: a fresh initialisation, or copies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub student_init: Option<StudentInit>,
    /// The weight of the barrier term in the fit (absent: the squared error alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub barrier_weight: Option<f64>,
}
