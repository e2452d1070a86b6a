//! The `distill` stage (not in the paper; a training lever of issue 13, docs/model.md,
//! "Distilling the safety filter into the expert"): the safety filter taught to a MAISAC
//! expert's actors by imitation, so that the actor's own mean action keeps the clearance the
//! filter keeps, with no filter at play time.
//!
//! The teacher is the `model` input's expert with the CBF-QP filter on its commands; the
//! student starts as the expert's actors and is fitted (squared error of its mean action) to
//! what the teacher does in the states the games visit. DAgger (Ross, Gordon and Bagnell 2011):
//! round 0 plays the teacher, every later round the student as it is (unfiltered), and every
//! round adds the teacher's actions in the states visited to the set the student is fitted on.
//! The games are the data-collection game of the `scenario` input against the scripted evader,
//! with each number of pursuers of `pursuers`, on seeds of their own (game g of round r: the
//! stage seed + [`DISTILL_SEED_OFFSET`] + 10 000 r + g). Writes the student as the expert of a
//! MAISAC model (`model.json`, `expert-*.safetensors`, the input's `suboptimal-*.safetensors`
//! as they were) and `distill.csv`, a row a round. `corrected_weight` k puts a row whose
//! teacher command the filter changed k times into the set (an importance weight on the
//! states near hazards); `near_teammates` adds games that start with the pursuers near each
//! other; `far_teacher` makes the scripted pursuer the teacher of a pursuer far from the
//! evader; `far_speed` raises the expert's speed command of a pursuer far from the evader to
//! a floor before the filter; `student_hidden` fits students of another width (fresh, or the
//! expert's actors widened: `student_init`); `barrier_weight` adds to the fit a cost on the
//! student's actions that leave the filter's half-planes; `reroll` draws the same
//! distillation again from other seeds. With `rounds: 0` the model passes through
//! unchanged (the `paper` profile's setting).
//!
//! This is the kind's contract, without libtorch; the run is `mmots_train::distill`'s.

use mmots_pipeline::{InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::maisac::{Run, EXPERT, MODEL_CARD};

/// The suboptimal actors of the input, copied (so that the model is whole).
pub const SUBOPTIMAL: OutputSpec = OutputSpec::file("suboptimal-*.safetensors");
/// A row a round: its games, what the filter corrected, and the fit.
pub const DISTILL_CSV: OutputSpec = OutputSpec::file("distill.csv");

/// Game g of round r starts from the stage seed + this + 10 000 r + g: apart from the
/// rollouts' (from 0), the evaluations' (1 000 000), the selections' (2 000 000) and the
/// validation games of experiment specs (3 000 000).
pub const DISTILL_SEED_OFFSET: u64 = 4_000_000;

/// Parameters of a `distill` stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistillParams {
    /// DAgger rounds (the first plays the teacher); 0: no distillation, the model passes
    /// through as it is (its files byte for byte), which is how a profile turns it off.
    #[serde(default = "d_rounds")]
    pub rounds: u32,
    /// Games a round for each number of pursuers.
    #[serde(default = "d_episodes")]
    pub episodes: u32,
    /// Numbers of pursuers of the games.
    #[serde(default = "d_pursuers")]
    pub pursuers: Vec<usize>,
    /// Step limit of the games (default: the scenario's).
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// Gradient steps of the fit after each round.
    #[serde(default = "d_steps")]
    pub steps: u32,
    /// Minibatch of the fit.
    #[serde(default = "d_batch")]
    pub batch: usize,
    /// Adam's learning rate of the fit.
    #[serde(default = "d_lr")]
    pub lr: f64,
    /// The teacher's filter (default: the evaluations' `filter: true`).
    #[serde(default)]
    pub filter: mmots_safety::FilterConfig,
    /// Times a row enters the fitted set when the filter changed the teacher's command there
    /// (the states near a hazard, where the student's error costs eq 18's penalty); the other
    /// rows enter once. 1 (the default, left out of the key): every row once.
    #[serde(default = "d_corrected_weight")]
    pub corrected_weight: u32,
    /// More games a round, for each number of pursuers of `pursuers` above 1, that start with
    /// the pursuers near each other (`spawn.pursuer_spread` of the scenario), so that the set
    /// holds the states where teammates meet. None (the default, left out of the key): none.
    #[serde(default)]
    pub near_teammates: Option<NearTeammates>,
    /// The teacher of a pursuer farther than this from the evader (m) is the scripted
    /// pursuer (its potential field goes round the vortices' and the obstacles' keep-out
    /// rings), filtered as the expert is; within it, the expert. The expert slows, without
    /// turning, when the evader is far and a vortex's danger region lies ahead
    /// (docs/model.md, "Stage-2 training games that start far, why a far pursuer slows, and a
    /// scripted teacher for it"; not adopted). None (the default, left out of the key): the
    /// expert everywhere.
    #[serde(default)]
    pub far_teacher: Option<FarTeacher>,
    /// The teacher's speed command of a pursuer farther than `distance` from the evader (m) is
    /// raised to at least `min` (m/s) before the filter; its turn command stays the expert's.
    /// The far pursuers slow before a vortex's danger region instead of going round it, and
    /// drift into an obstacle's 15 m; with the floor the filter's rows (which keep clear of the
    /// danger region too) do the going round (docs/model.md, "Stage-2 training games that start
    /// far, ..."; not adopted: the stalls go, the costly games do not). None (the default, left
    /// out of the key): the expert's command as it is. Not with `far_teacher`.
    #[serde(default)]
    pub far_speed: Option<FarSpeed>,
    /// The students' hidden width: fresh actors of this width (seeded from the stage seed),
    /// fitted from round 0's set on, instead of copies of the expert's actors (the
    /// training's `hidden`). A student of another width is written as the model's expert, and
    /// the card's `expert_hidden` says its width (docs/model.md, "Wider students": 256 sums
    /// more over four validation sets, but not on the fourth, and was not adopted). None (the
    /// default, left out of the key): the copies.
    #[serde(default)]
    pub student_hidden: Option<i64>,
    /// With `student_hidden`: how the students start. `fresh` (the default, left out of the
    /// key): a fresh initialisation; `widened`: the expert's actor widened to that width, acting
    /// as the expert does until the fit moves it (Net2WiderNet with zero outgoing weights for
    /// the new units; the width must be at least the expert's).
    #[serde(default)]
    pub student_init: StudentInit,
    /// The weight of a barrier term in the fit, beside the squared error: in every row the
    /// filter's barrier rows at that state (the half-planes of commands that keep the CBF
    /// conditions, eq 17b's clearance among them), moved out where needed so that the
    /// teacher's action keeps them, the [`BARRIER_ROWS`] nearest it; the student pays the
    /// squared distance by which its mean action leaves each (in the normalised action
    /// space). The squared error pulls the student's errors to either side of the teacher's
    /// action alike; this term makes an error towards the hazard cost more than one away from
    /// it (docs/model.md, "A barrier term in the fit"; weight 1 passed its rule and is the
    /// quick profile's since 2026-12-21). 0 (the default, left out of the key): the squared
    /// error alone.
    #[serde(default)]
    pub barrier_weight: f64,
    /// Another draw of the same distillation: every seed of its games, its fits and its fresh
    /// students moves by this times [`REROLL_STRIDE`], so that the spread of one setting's
    /// students (from one expert) can be measured beside the difference a lever makes
    /// (docs/model.md, "How far apart two draws of one distillation are"). 0 (the default,
    /// left out of the key): the stage seed's draw.
    #[serde(default)]
    pub reroll: u32,
}

/// The distillation's settings with a default that enter its key even at it (those of before
/// the key was declared, with everything below them); any other enters only away from its
/// default.
const KEY: &[&str] = &["rounds", "episodes", "pursuers", "steps", "batch", "lr", "filter"];

/// `reroll` k moves the distillation's seeds by k times this: apart from every other band
/// (validation games of experiment specs lie below 100 000 000).
pub const REROLL_STRIDE: u64 = 100_000_000;

/// The half-planes a row keeps for `barrier_weight`: the filter's rows nearest the teacher's
/// action.
pub const BARRIER_ROWS: usize = 4;

/// `student_init`: how students of `student_hidden` units start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudentInit {
    /// A fresh initialisation.
    #[default]
    Fresh,
    /// The expert's actor widened, acting as it does.
    Widened,
}

/// `far_speed`: from how far, and to what speed, the teacher's speed command is raised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FarSpeed {
    /// Distance from the evader (m) beyond which the floor applies.
    pub distance: f64,
    /// The floor of the speed command (m/s); at most the pursuers' top speed (checked when the
    /// stage runs, against the scenario's limits).
    pub min: f64,
}

/// `far_teacher`: from how far the scripted pursuer teaches.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FarTeacher {
    /// Distance from the evader (m) beyond which the scripted pursuer is the teacher.
    pub distance: f64,
}

/// `near_teammates`: how many such games, and how near the pursuers start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearTeammates {
    /// Games a round for each number of pursuers above 1; game g of round r starts from the
    /// stage seed + [`DISTILL_SEED_OFFSET`] + 10 000 r + `episodes` + g.
    pub episodes: u32,
    /// Pursuer i > 0 starts at least this far from the pursuers before it (m).
    pub min: f64,
    /// and at most this far from pursuer i - 1 (m).
    pub max: f64,
}

impl DistillParams {
    /// The numbers of pursuers of the near-teammate games (those of `pursuers` above 1).
    pub fn near_pursuers(&self) -> Vec<usize> {
        match self.near_teammates {
            Some(_) => self.pursuers.iter().copied().filter(|&n| n > 1).collect(),
            None => Vec::new(),
        }
    }

    /// Games a round, all kinds together.
    pub fn games_a_round(&self) -> u64 {
        let near = self.near_teammates.map_or(0, |t| t.episodes as u64 * self.near_pursuers().len() as u64);
        self.episodes as u64 * self.pursuers.len() as u64 + near
    }
}

fn d_rounds() -> u32 {
    5
}
fn d_episodes() -> u32 {
    10
}
fn d_pursuers() -> Vec<usize> {
    vec![1, 2, 3, 4]
}
fn d_steps() -> u32 {
    3000
}
fn d_batch() -> usize {
    256
}
fn d_lr() -> f64 {
    3e-4
}
fn d_corrected_weight() -> u32 {
    1
}

/// Parse and check a `distill` stage's params.
pub fn parse(params: &Value) -> Result<DistillParams, ParamError> {
    let p: DistillParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    let bad = |k: &str, m: String| Err(ParamError::new(k, m));
    if p.rounds > 100 {
        return bad("rounds", format!("expected 0..=100, found {}", p.rounds));
    }
    if !(1..=10_000).contains(&p.episodes) {
        return bad("episodes", format!("expected 1..=10000, found {}", p.episodes));
    }
    if p.pursuers.is_empty() {
        return bad("pursuers", "expected at least one number of pursuers".into());
    }
    if let Some((i, n)) = p.pursuers.iter().enumerate().find(|(_, n)| !(1..=16).contains(*n)) {
        return bad(&format!("pursuers[{i}]"), format!("expected 1..=16, found {n}"));
    }
    if p.max_steps == Some(0) {
        return bad("max_steps", "expected at least 1".into());
    }
    if !(1..=1_000_000).contains(&p.steps) {
        return bad("steps", format!("expected 1..=1000000, found {}", p.steps));
    }
    if !(1..=65_536).contains(&p.batch) {
        return bad("batch", format!("expected 1..=65536, found {}", p.batch));
    }
    if !(p.lr > 0.0 && p.lr <= 1.0) {
        return bad("lr", format!("expected a number in (0, 1], found {}", p.lr));
    }
    if !(1..=1000).contains(&p.corrected_weight) {
        return bad("corrected_weight", format!("expected 1..=1000, found {}", p.corrected_weight));
    }
    if let Some(t) = p.near_teammates {
        if !(1..=10_000 - p.episodes).contains(&t.episodes) {
            return bad(
                "near_teammates.episodes",
                format!(
                    "expected 1..={} (10 000 games a round with `episodes`), found {}",
                    10_000 - p.episodes,
                    t.episodes
                ),
            );
        }
        if !(t.min.is_finite() && t.min > 0.0) {
            return bad("near_teammates.min", format!("expected a distance > 0 m, found {}", t.min));
        }
        if !(t.max.is_finite() && t.max >= t.min) {
            return bad("near_teammates.max", format!("expected a distance >= min ({} m), found {}", t.min, t.max));
        }
        if p.near_pursuers().is_empty() {
            return bad("near_teammates", "`pursuers` has no number above 1: no game has teammates".into());
        }
    }
    if let Some(f) = p.far_teacher {
        if !(f.distance.is_finite() && f.distance > 0.0 && f.distance <= 10_000.0) {
            return bad("far_teacher.distance", format!("expected a distance in (0, 10000] m, found {}", f.distance));
        }
    }
    if let Some(f) = p.far_speed {
        if p.far_teacher.is_some() {
            return bad("far_speed", "cannot be used with `far_teacher` (which replaces the far teacher)".into());
        }
        if !(f.distance.is_finite() && f.distance > 0.0 && f.distance <= 10_000.0) {
            return bad("far_speed.distance", format!("expected a distance in (0, 10000] m, found {}", f.distance));
        }
        if !(f.min.is_finite() && f.min > 0.0) {
            return bad("far_speed.min", format!("expected a speed > 0 m/s, found {}", f.min));
        }
    }
    if let Some(h) = p.student_hidden {
        if !(1..=4096).contains(&h) {
            return bad("student_hidden", format!("expected 1..=4096, found {h}"));
        }
    } else if p.student_init != StudentInit::Fresh {
        return bad("student_init", "needs `student_hidden`, the width to start the students at".into());
    }
    if p.reroll > 1000 {
        return bad("reroll", format!("expected 0..=1000, found {}", p.reroll));
    }
    if !(p.barrier_weight.is_finite() && (0.0..=1e6).contains(&p.barrier_weight)) {
        return bad("barrier_weight", format!("expected a number in [0, 1000000], found {}", p.barrier_weight));
    }
    p.filter.check().map_err(|(k, m)| ParamError::new(format!("filter.{k}"), m))?;
    Ok(p)
}

/// The `distill` kind.
#[derive(Clone, Copy, Default)]
pub struct DistillKind {
    /// The distillation (none: isolated, it runs in the worker).
    pub run: Option<Run<DistillParams>>,
}

impl StageKind for DistillKind {
    /// Minutes at the quick profile's size: games with the filter and small fits.
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "4h")
    }
    fn name(&self) -> &'static str {
        "distill"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[MODEL_CARD, EXPERT, SUBOPTIMAL, DISTILL_CSV]
    }
    fn version(&self) -> u32 {
        // 2: `model.json`'s `distilled` no longer names the teacher's instance (a cached
        //    output named the id of the spec that first computed it).
        2
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "model", all: false, optional: false },
            InputSpec { name: "scenario", all: false, optional: false },
        ]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        Ok(mmots_pipeline::key_params(&parse(params)?, KEY))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn work_units(&self, params: &Value) -> u64 {
        match parse(params) {
            Ok(p) => (p.rounds as u64 * p.games_a_round()).max(1),
            Err(_) => 1,
        }
    }
    fn isolated(&self, _: &Value) -> bool {
        self.run.is_none()
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let run = self.run.ok_or("distill runs in the worker process (this one has no libtorch)")?;
        let p = parse(ctx.params)?;
        run(&p, ctx)
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    #[test]
    fn bad_params_name_their_key() {
        for (params, path) in [
            (json!({"rounds": 101}), "rounds"),
            (json!({"pursuers": [1, 0]}), "pursuers[1]"),
            (json!({"pursuers": []}), "pursuers"),
            (json!({"lr": 0.0}), "lr"),
            (json!({"steps": 0}), "steps"),
            (json!({"filter": {"gain": -1.0}}), "filter.gain"),
            (json!({"corrected_weight": 0}), "corrected_weight"),
            (json!({"near_teammates": {"episodes": 0, "min": 8, "max": 25}}), "near_teammates.episodes"),
            (json!({"near_teammates": {"episodes": 9991, "min": 8, "max": 25}}), "near_teammates.episodes"),
            (json!({"near_teammates": {"episodes": 5, "min": -1, "max": 25}}), "near_teammates.min"),
            (json!({"near_teammates": {"episodes": 5, "min": 8, "max": 7}}), "near_teammates.max"),
            (json!({"near_teammates": {"episodes": 5, "min": 8, "max": 25}, "pursuers": [1]}), "near_teammates"),
            (json!({"far_teacher": {"distance": 0}}), "far_teacher.distance"),
            (json!({"far_teacher": {"distance": -5}}), "far_teacher.distance"),
            (json!({"far_speed": {"distance": 0, "min": 2}}), "far_speed.distance"),
            (json!({"far_speed": {"distance": 200, "min": 0}}), "far_speed.min"),
            (json!({"far_speed": {"distance": 200, "min": 2}, "far_teacher": {"distance": 200}}), "far_speed"),
            (json!({"student_hidden": 0}), "student_hidden"),
            (json!({"student_hidden": 5000}), "student_hidden"),
            (json!({"student_init": "widened"}), "student_init"),
            (json!({"barrier_weight": -1.0}), "barrier_weight"),
            (json!({"barrier_weight": 2e6}), "barrier_weight"),
            (json!({"reroll": 1001}), "reroll"),
        ] {
            let e = super::parse(&params).unwrap_err();
            assert_eq!(e.path, path, "{params}: {}", e.message);
        }
        let e = super::parse(&json!({"round": 3})).unwrap_err();
        assert!(e.message.contains("round"), "{}", e.message);
        let p = super::parse(&json!({})).unwrap();
        assert_eq!((p.rounds, p.episodes, p.pursuers.len(), p.steps), (5, 10, 4, 3000));
        // The default weight is left out of the resolved params, so keys from before it stay.
        let resolved = mmots_pipeline::key_params(&p, super::KEY);
        assert!(resolved.get("corrected_weight").is_none(), "{resolved}");
        assert!(resolved.get("near_teammates").is_none(), "{resolved}");
        assert!(resolved.get("far_teacher").is_none(), "{resolved}");
        assert!(resolved.get("far_speed").is_none(), "{resolved}");
        assert!(resolved.get("student_hidden").is_none(), "{resolved}");
        assert!(resolved.get("student_init").is_none(), "{resolved}");
        assert!(resolved.get("barrier_weight").is_none(), "{resolved}");
        assert!(resolved.get("reroll").is_none(), "{resolved}");
        let b = serde_json::to_value(super::parse(&json!({"barrier_weight": 10})).unwrap()).unwrap();
        assert_eq!(b["barrier_weight"], 10.0, "{b}");
        let e = super::parse(&json!({"student_hidden": 256, "student_init": "copied"})).unwrap_err();
        assert!(e.message.contains("widened"), "{}", e.message);
        let e = super::parse(&json!({"far_speed": {"distance": 200}})).unwrap_err();
        assert!(e.message.contains("min"), "{}", e.message);
        let e = super::parse(&json!({"far_teacher": {"distance": 200, "policy": "scripted"}})).unwrap_err();
        assert!(e.message.contains("policy"), "{}", e.message);
        let e = super::parse(&json!({"near_teammates": {"episodes": 5, "min": 8}})).unwrap_err();
        assert!(e.message.contains("max"), "{}", e.message);
        let t = super::parse(&json!({"near_teammates": {"episodes": 5, "min": 8, "max": 25}})).unwrap();
        assert_eq!((t.near_pursuers(), t.games_a_round()), (vec![2, 3, 4], 40 + 15));
        let w = serde_json::to_value(super::parse(&json!({"corrected_weight": 4})).unwrap()).unwrap();
        assert_eq!(w["corrected_weight"], 4, "{w}");
    }
}
