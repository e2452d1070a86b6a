//! The `maisac` stage (paper section V-B, Algorithm 1 lines 1-17): one SAC per vehicle in the
//! stage-1 game (by default 2 pursuers each chasing its own slow evader, which respawns on
//! capture). Writes the per-episode rewards (`history.csv`, for Figs 3-6), the expert
//! checkpoint (the episode with the highest total pursuer reward, as in the paper), the
//! suboptimal one (the checkpoint after episode floor(suboptimal_at x (episodes - 1)), early in
//! training; default 20 %), one safetensors file per vehicle each, and `model.json`.
//!
//! With `select`, the expert is instead the candidate checkpoint (every `every`-th episode,
//! and every episode that sets a new training record) that scores best (`score`: the mean
//! pursuer reward, or the capture rate) over `episodes` games of the data-collection game for
//! each number of pursuers in `pursuers` (the `selection` input's scenario against the
//! scripted evader), played on seeds of their own; `selection.csv` lists the candidates.
//!
//! This is the kind's contract, without libtorch: its parameters (parsed and checked once
//! here), inputs, version and resources. The training itself is the `run` function the
//! training crate gives it (`mmots_train`), in the worker process; without one its instances
//! are isolated.

use mmots_pipeline::{InputSpec, OutputSpec, ParamError, StageContext, StageError, StageKind, StageOutput};
use mmots_sim::shaping::Shaping;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The reward of every training episode (Figs 3-6), one row an episode.
pub const HISTORY: OutputSpec = OutputSpec::file("history.csv");
/// The model card: the trained vehicles, their observation sizes, the expert's and the
/// suboptimal checkpoint's episodes and rewards.
pub const MODEL_CARD: OutputSpec = OutputSpec::file("model.json");
/// The policies a MAISAC run's model holds: its expert and its suboptimal checkpoint.
pub const POLICIES: [&str; 2] = ["expert", "suboptimal"];
/// The expert checkpoint's policy.
pub const EXPERT_POLICY: mmots_game::policy::PolicyChoice = mmots_game::policy::PolicyChoice::Trained(POLICIES[0]);
/// The suboptimal checkpoint's policy.
pub const SUBOPTIMAL_POLICY: mmots_game::policy::PolicyChoice = mmots_game::policy::PolicyChoice::Trained(POLICIES[1]);

/// The expert's actor, one file a trained vehicle (none with `stop: suboptimal`).
pub const EXPERT: OutputSpec = OutputSpec::optional("expert-*.safetensors");
/// The suboptimal checkpoint's actor, one file a trained vehicle.
pub const SUBOPTIMAL: OutputSpec = OutputSpec::file("suboptimal-*.safetensors");
/// The candidates played when the expert is picked by playing (`select`).
pub const SELECTION_CSV: OutputSpec = OutputSpec::optional("selection.csv");
/// IPPO's final weights, one file a vehicle.
pub const PPO: OutputSpec = OutputSpec::file("ppo-*.safetensors");

/// What runs a kind's instance once its params are parsed: the training crate's code.
pub type Run<P> = fn(&P, &StageContext<'_>) -> Result<StageOutput, StageError>;

/// Declares a training's params: the settings of the game and the networks that MAISAC and
/// IPPO share (declared once here, documented once), then the learner's own fields. The struct
/// stays flat, so `deny_unknown_fields` refuses an unknown key and names every accepted one.
macro_rules! training_params {
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$fmeta:meta])* pub $field:ident: $ty:ty,)* }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            /// Replicate index: trainings that differ only in it use different seeds (spec seed + 7919
            /// x replicate), so a sweep over it gives independent runs that one report can gather
            /// (a sweep over `seed` gives each its own report).
            #[serde(default)]
            pub replicate: u32,
            /// Training episodes (Table I: 140).
            pub episodes: u32,
            /// Hidden width (Table I: 256).
            #[serde(default = "d_hidden")]
            pub hidden: i64,
            /// Learning rate (Table I: 3e-4).
            #[serde(default = "d_lr")]
            pub lr: f64,
            /// Reward multiplier before the learner sees a reward.
            #[serde(default = "d_scale")]
            pub reward_scale: f64,
            /// Pursuers, each with its own evader in stage 1 (Table I: 2).
            #[serde(default = "d_pursuers")]
            pub pursuers: usize,
            /// Stage of the game (default 1).
            #[serde(default = "d_stage")]
            pub stage: u8,
            /// Step limit (default: the scenario's; Table I: 6000).
            #[serde(default)]
            pub max_steps: Option<u32>,
            /// Largest evader speed (stage 1's evaders are slow; default 1 m/s).
            #[serde(default = "d_evader")]
            pub evader_v_max: f64,
            $($(#[$fmeta])* pub $field: $ty,)*
        }
    };
}

/// The settings every training has, with a default, that enter its key even at it.
macro_rules! common_key {
    ($($more:literal),*) => {
        &["replicate", "hidden", "lr", "reward_scale", "pursuers", "stage", "max_steps", "evader_v_max" $(, $more)*]
    };
}

/// MAISAC's settings with a default that enter its key even at it (those of before the key
/// was declared, with everything below them); any other enters only away from its default.
const MAISAC_KEY: &[&str] = common_key!(
    "warmup",
    "batch",
    "replay",
    "suboptimal_at",
    "learn_evaders",
    "select.pursuers",
    "select.max_steps",
    "shaping.pursuit",
    "shaping.pursuit_range",
    "shaping.safety",
    "shaping.safety_range",
    "shaping.current",
    "shaping.contact",
    "shaping.penalty_ramp",
    "shield.execute",
    "shield.filter"
);

/// IPPO's, the same way.
const IPPO_KEY: &[&str] = common_key!("horizon", "epochs", "minibatch");

training_params! {
    /// Parameters of a MAISAC run.
    pub struct MaisacParams {
        /// Random-action steps before learning starts.
        #[serde(default = "d_warmup")]
        pub warmup: usize,
        /// Batch size (Table I: 256).
        #[serde(default = "d_batch")]
        pub batch: usize,
        /// Replay capacity per vehicle (Table I: 5e5).
        #[serde(default = "d_replay")]
        pub replay: usize,
        /// Where in training the suboptimal checkpoint is taken, as a fraction of the episodes.
        #[serde(default = "d_sub")]
        pub suboptimal_at: f64,
        /// Whether the evaders learn too (default, as in the paper); when false they play the
        /// scripted evader and the model holds the pursuers only.
        #[serde(default = "d_true")]
        pub learn_evaders: bool,
        /// Pick the expert by playing candidate checkpoints (default: by training reward, as in
        /// the paper).
        #[serde(default)]
        pub select: Option<Selection>,
        /// Games played side by side with one actor pass (default 1, the paper's).
        #[serde(default = "d_games")]
        pub games: usize,
        /// Updates of every vehicle per environment step of one game (default 1, the paper's).
        #[serde(default = "d_utd")]
        pub utd: f64,
        /// How many of the `games` are stage-2 games of the training scenario (all pursuers on one
        /// evader of `stage2_evader_v_max`; default 0). Needs `learn_evaders: false`.
        #[serde(default)]
        pub stage2_games: usize,
        /// Largest speed of the stage-2 games' evader (default 2 m/s, the data sets' game).
        #[serde(default = "d_evader2")]
        pub stage2_evader_v_max: f64,
        /// Pursuers of the stage-2 games (default: `pursuers`, the training's). With more, pursuer
        /// k is driven by trained pursuer k mod `pursuers` and its transitions go to that
        /// pursuer's buffer, the map the evaluations use (docs/model.md, "Training levers").
        #[serde(default)]
        pub stage2_pursuers: Option<usize>,
        /// Least distance (m) between the evader and every pursuer at the start of a stage-2
        /// game (default: the training scenario's `spawn.min_separation`). The evaluations and
        /// the data sets start at least 100 m apart (`simple`), so the stage-2 games can start
        /// farther than the training's 40 m (docs/model.md, "Stage-2 training games that start
        /// far, why a far pursuer slows, and a scripted teacher for it"; not adopted).
        #[serde(default)]
        pub stage2_separation: Option<f64>,
        /// Training-only reward terms ([`Shaping`]; default none: eq 22 as the paper has it;
        /// docs/model.md, "Training levers"). Histories, data sets and evaluations keep eq 22's.
        #[serde(default)]
        pub shaping: Shaping,
        /// The CBF-QP safety filter in training ([`ShieldParams`]; default none, the paper's
        /// training; docs/model.md, "A safety filter in training").
        #[serde(default)]
        pub shield: Option<ShieldParams>,
        /// Where the training stops early ([`Stop`]; default: it trains every episode).
        #[serde(default)]
        pub stop: Option<Stop>,
    }
}

impl MaisacParams {
    /// The episode after which the suboptimal checkpoint is taken.
    pub fn suboptimal_episode(&self) -> u32 {
        (self.suboptimal_at * (self.episodes - 1) as f64).floor() as u32
    }

    /// Episodes this stage plays: all of them, or with `stop` up to the end of the round of
    /// `games` that holds the suboptimal episode.
    pub fn trained_episodes(&self) -> u32 {
        match self.stop {
            None => self.episodes,
            Some(Stop::Suboptimal) => {
                let g = self.games.max(1) as u32;
                self.episodes.min((self.suboptimal_episode() / g + 1) * g)
            }
        }
    }
}

/// The `stop` parameter: a training that ends early and writes only what it has by then.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// Stop after the round of games that holds the suboptimal checkpoint's episode and write
    /// that checkpoint alone (its actors, `model.json` with no expert, and `history.csv` up to
    /// the stop); no candidate is played. Every weight up to there is the whole training's, so
    /// a stage `like` the training with `stop: suboptimal` gives the suboptimal checkpoint's
    /// bytes early, and what reads it can run while the training goes on (quick.yaml's
    /// `train-suboptimal`).
    Suboptimal,
}

/// The `shield` parameter: every learner's command passes through the CBF-QP filter
/// (`filter`, the evaluations' settings by default) while it trains; the learner pays `penalty`
/// times the squared correction in its normalised action space, and with `execute` the game
/// plays the filtered command. The expert's selection, the data sets and the evaluations play
/// the learner unfiltered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShieldParams {
    /// Weight of the squared correction (unscaled training reward; 0: none).
    pub penalty: f64,
    /// Whether the training games play the filtered command (default: the learner's own).
    #[serde(default)]
    pub execute: bool,
    /// The filter's settings (default: the evaluations' `filter: true`).
    #[serde(default)]
    pub filter: mmots_safety::FilterConfig,
}

fn d_games() -> usize {
    1
}
fn d_utd() -> f64 {
    1.0
}
fn d_evader2() -> f64 {
    2.0
}

/// How a checkpoint is picked by playing (the `select` parameter of `maisac`, for its expert,
/// and of `offline`, for the model it writes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Every `every`-th checkpoint is a candidate: episodes of `maisac` (besides every training
    /// record), gradient steps of `offline` (a multiple of 50; the last step is one too).
    pub every: u32,
    /// Games each candidate plays.
    pub episodes: u32,
    /// Numbers of pursuers: each candidate plays `episodes` games with each (default [2], the
    /// data sets' number); the score is taken over all of them.
    #[serde(default = "d_select_pursuers")]
    pub pursuers: Vec<usize>,
    /// Step limit of those games (default: the scenario's).
    #[serde(default)]
    pub max_steps: Option<u32>,
    /// What ranks the candidates (default: the mean pursuer reward).
    #[serde(default, skip_serializing_if = "Score::is_reward")]
    pub score: Score,
}

/// What ranks the candidates of a selection.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Score {
    /// The mean total pursuer reward a game (eq 22, the evaluation's weights).
    #[default]
    Reward,
    /// The share of games that end in a capture; ties go to the higher mean reward.
    Capture,
}

impl Score {
    fn is_reward(&self) -> bool {
        *self == Score::Reward
    }

    /// Whether a candidate scoring (capture rate, mean reward) `a` ranks above `b`.
    pub fn better(self, a: (f64, f64), b: (f64, f64)) -> bool {
        match self {
            Score::Reward => a.1 > b.1,
            Score::Capture => a.0 > b.0 || (a.0 == b.0 && a.1 > b.1),
        }
    }
}

impl Selection {
    /// Check ranges; errors name the key below `params` (`select.every`, ...).
    pub fn check(&self) -> Result<(), ParamError> {
        first_failure([
            ("select.every", (1..=100_000).contains(&self.every), format!("expected 1..=100000, found {}", self.every)),
            (
                "select.episodes",
                (1..=10_000).contains(&self.episodes),
                format!("expected 1..=10000, found {}", self.episodes),
            ),
            (
                "select.pursuers",
                !self.pursuers.is_empty() && self.pursuers.iter().all(|n| (1..=16).contains(n)),
                format!("expected a list of numbers in 1..=16, found {:?}", self.pursuers),
            ),
            ("select.max_steps", self.max_steps != Some(0), "expected at least 1".to_string()),
        ])
    }
}

/// Seeds of the selection games: game i uses the stage seed + this + i, apart from the
/// evaluations' (`evaluate::SEED_OFFSET`) and the rollouts' (from 0).
pub const SELECTION_SEED_OFFSET: u64 = 2_000_000;

fn d_warmup() -> usize {
    1000
}
fn d_batch() -> usize {
    256
}
fn d_replay() -> usize {
    500_000
}
fn d_hidden() -> i64 {
    256
}
fn d_lr() -> f64 {
    3e-4
}
fn d_scale() -> f64 {
    0.01
}
fn d_pursuers() -> usize {
    2
}
fn d_select_pursuers() -> Vec<usize> {
    vec![2]
}
fn d_stage() -> u8 {
    1
}
fn d_evader() -> f64 {
    1.0
}
fn d_sub() -> f64 {
    0.2
}
fn d_true() -> bool {
    true
}

/// The checks that MAISAC and IPPO share: the game they train in and the common settings.
#[allow(clippy::too_many_arguments)]
fn check_training(
    episodes: u32,
    hidden: i64,
    lr: f64,
    reward_scale: f64,
    pursuers: usize,
    stage: u8,
    evader_v_max: f64,
) -> Result<(), ParamError> {
    let checks: [(&str, bool, String); 7] = [
        ("episodes", (1..=100_000).contains(&episodes), format!("expected 1..=100000, found {episodes}")),
        ("hidden", (1..=4096).contains(&hidden), format!("expected 1..=4096, found {hidden}")),
        ("lr", lr.is_finite() && lr > 0.0 && lr < 1.0, format!("expected 0 < lr < 1, found {lr}")),
        (
            "reward_scale",
            reward_scale.is_finite() && reward_scale > 0.0,
            format!("expected a positive number, found {reward_scale}"),
        ),
        ("pursuers", (1..=16).contains(&pursuers), format!("expected 1..=16, found {pursuers}")),
        ("stage", (1..=2).contains(&stage), format!("expected 1 or 2, found {stage}")),
        (
            "evader_v_max",
            evader_v_max.is_finite() && evader_v_max > 0.0 && evader_v_max <= 20.0,
            format!("expected 0 < v <= 20 m/s, found {evader_v_max}"),
        ),
    ];
    first_failure(checks)
}

/// The first failed check as an error naming its key.
fn first_failure<const N: usize>(checks: [(&str, bool, String); N]) -> Result<(), ParamError> {
    match checks.into_iter().find(|c| !c.1) {
        Some((k, _, msg)) => Err(ParamError::new(k, msg)),
        None => Ok(()),
    }
}

/// Parse and check a `maisac` stage's params; errors name the key below `params`.
pub fn parse(params: &Value) -> Result<MaisacParams, ParamError> {
    let p: MaisacParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    check_training(p.episodes, p.hidden, p.lr, p.reward_scale, p.pursuers, p.stage, p.evader_v_max)?;
    first_failure([
        ("batch", (1..=65_536).contains(&p.batch), format!("expected 1..=65536, found {}", p.batch)),
        ("replay", p.replay >= p.batch && p.replay <= 50_000_000, format!("expected batch..=5e7, found {}", p.replay)),
        ("suboptimal_at", (0.0..=1.0).contains(&p.suboptimal_at), format!("expected 0..=1, found {}", p.suboptimal_at)),
        ("games", (1..=256).contains(&p.games), format!("expected 1..=256, found {}", p.games)),
        ("utd", p.utd.is_finite() && p.utd > 0.0 && p.utd <= 64.0, format!("expected 0 < utd <= 64, found {}", p.utd)),
    ])?;
    p.shaping.check().map_err(|(k, m)| ParamError::new(format!("shaping.{k}"), m))?;
    if let Some(sh) = &p.shield {
        if !(sh.penalty.is_finite() && sh.penalty >= 0.0) {
            return Err(ParamError::new("shield.penalty", format!("expected a number >= 0, found {}", sh.penalty)));
        }
        sh.filter.check().map_err(|(k, m)| ParamError::new(format!("shield.filter.{k}"), m))?;
    }
    first_failure([
        (
            "stage2_games",
            p.stage2_games <= p.games && (p.stage2_games == 0 || !p.learn_evaders),
            format!("expected at most `games` ({}), with learn_evaders: false; found {}", p.games, p.stage2_games),
        ),
        (
            "stage2_pursuers",
            p.stage2_pursuers.is_none_or(|k| k >= p.pursuers && k <= 16 && p.stage2_games > 0),
            format!(
                "expected {}..=16 (at least the training's pursuers), with stage2_games above 0; found {} with \
                 stage2_games {}",
                p.pursuers,
                p.stage2_pursuers.unwrap_or(0),
                p.stage2_games
            ),
        ),
        (
            "stage2_separation",
            p.stage2_separation.is_none_or(|s| s.is_finite() && s > 0.0 && s <= 400.0 && p.stage2_games > 0),
            format!(
                "expected 0 < m <= 400, with stage2_games above 0; found {} with stage2_games {}",
                p.stage2_separation.unwrap_or(0.0),
                p.stage2_games
            ),
        ),
        (
            "stage2_evader_v_max",
            p.stage2_evader_v_max.is_finite() && p.stage2_evader_v_max > 0.0 && p.stage2_evader_v_max <= 20.0,
            format!("expected 0 < v <= 20 m/s, found {}", p.stage2_evader_v_max),
        ),
    ])?;
    if let Some(sel) = &p.select {
        sel.check()?;
    }
    Ok(p)
}

/// The `maisac` kind.
#[derive(Clone, Copy, Default)]
pub struct MaisacKind {
    /// The training (none: isolated, it runs in the worker).
    pub run: Option<Run<MaisacParams>>,
}

impl StageKind for MaisacKind {
    /// A training: Table I's scale runs for hours (the `paper` profile sets its own).
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "24h")
    }
    fn name(&self) -> &'static str {
        "maisac"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[HISTORY, MODEL_CARD, EXPERT, SUBOPTIMAL, SELECTION_CSV]
    }
    fn version(&self) -> u32 {
        // 2: one actor pass over (s, s') per update and the soft update as a lerp.
        // 3: torch's draws seeded per draw (`mmots_learn::draw`), so trainings run at once.
        // 4: the vehicles of a role as one batched ensemble, every one updated every step.
        // 5: the fused Adam (`mmots_learn::optim`); `select.pursuers` a list.
        // 6: history.csv has captures, penalty steps, contact ends and the reward by term;
        //    `games`, `utd` and `shaping`.
        // 7: history.csv says the stage of each game (`stage2_games`).
        // 8: with several games, the step runs beside the updates, which draw before it.
        // 9: model.json carries its type tag (`"type": "maisac"`); its `selection` is the
        //    offline stage's record (score, candidates, picked, capture, reward).
        // 10: with several games, the games (their act pass included) run on a thread of
        //    their own in blocks, acting with a copy of the actors, beside the updates of the
        //    block before (`mmots_learn::maisac`'s run.rs).
        10
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[
            InputSpec { name: "scenario", all: false, optional: false },
            InputSpec { name: "selection", all: false, optional: true },
        ]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        Ok(mmots_pipeline::key_params(&parse(params)?, MAISAC_KEY))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn required_inputs(&self, params: &Value) -> Vec<&'static str> {
        if params.get("select").is_some_and(|v| !v.is_null()) {
            vec!["scenario", "selection"]
        } else {
            vec!["scenario"]
        }
    }
    fn work_units(&self, params: &Value) -> u64 {
        match parse(params) {
            Ok(p) => p.trained_episodes() as u64,
            Err(_) => params["episodes"].as_u64().unwrap_or(1),
        }
    }
    fn isolated(&self, _: &Value) -> bool {
        self.run.is_none()
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let run = self.run.ok_or("maisac runs in the worker process (this one has no libtorch)")?;
        let p = parse(ctx.params)?;
        run(&p, ctx)
    }
}

training_params! {
    /// Parameters of an IPPO run (the baseline of Fig 3): the game of a MAISAC run and PPO's
    /// own settings.
    pub struct IppoParams {
        /// Steps of one vehicle per rollout.
        #[serde(default = "d_horizon")]
        pub horizon: usize,
        /// Epochs per rollout.
        #[serde(default = "d_epochs")]
        pub epochs: usize,
        /// Minibatch size.
        #[serde(default = "d_minibatch")]
        pub minibatch: usize,
    }
}

fn d_horizon() -> usize {
    2048
}
fn d_epochs() -> usize {
    10
}
fn d_minibatch() -> usize {
    64
}

/// Parse and check an `ippo` stage's params.
pub fn parse_ippo(params: &Value) -> Result<IppoParams, ParamError> {
    let p: IppoParams = serde_json::from_value(params.clone()).map_err(ParamError::from_serde)?;
    check_training(p.episodes, p.hidden, p.lr, p.reward_scale, p.pursuers, p.stage, p.evader_v_max)?;
    first_failure([
        ("horizon", (1..=1_000_000).contains(&p.horizon), format!("expected 1..=1000000, found {}", p.horizon)),
        ("epochs", (1..=1000).contains(&p.epochs), format!("expected 1..=1000, found {}", p.epochs)),
        ("minibatch", (1..=65_536).contains(&p.minibatch), format!("expected 1..=65536, found {}", p.minibatch)),
    ])?;
    Ok(p)
}

/// The `ippo` kind: one PPO per vehicle in the game of a MAISAC run; writes `history.csv` in
/// the same format as `maisac` (for Fig 3) and the final weights per vehicle.
#[derive(Clone, Copy, Default)]
pub struct IppoKind {
    /// The training (none: isolated, it runs in the worker).
    pub run: Option<Run<IppoParams>>,
}

impl StageKind for IppoKind {
    /// A training, like MAISAC's.
    fn resources(&self) -> mmots_pipeline::resources::Resources {
        mmots_pipeline::resources::Resources::sized(1, "4G", "24h")
    }
    fn name(&self) -> &'static str {
        "ippo"
    }
    fn outputs(&self) -> &'static [OutputSpec] {
        &[HISTORY, PPO]
    }
    fn version(&self) -> u32 {
        // 2: torch's draws seeded per draw (`mmots_learn::draw`).
        // 3: history.csv has captures, penalty steps, contact ends and the reward by term.
        // 4: the fused Adam (`mmots_learn::optim`), as MAISAC's and the offline learners'
        //    (libtorch's Adam: experiments/paper/fig3.lock's IPPO gave other bytes on an AMD
        //    EPYC than on the Intel Xeon that made it).
        4
    }
    fn code(&self) -> &'static str {
        crate::CODE
    }
    fn inputs(&self) -> &'static [InputSpec] {
        &[InputSpec { name: "scenario", all: false, optional: false }]
    }
    fn resolve(&self, params: &Value) -> Result<Value, ParamError> {
        Ok(mmots_pipeline::key_params(&parse_ippo(params)?, IPPO_KEY))
    }
    fn numeric(&self, _: &Value) -> bool {
        true
    }
    fn work_units(&self, params: &Value) -> u64 {
        params["episodes"].as_u64().unwrap_or(1)
    }
    fn isolated(&self, _: &Value) -> bool {
        self.run.is_none()
    }
    fn run(&self, ctx: &StageContext<'_>) -> Result<StageOutput, StageError> {
        let run = self.run.ok_or("ippo runs in the worker process (this one has no libtorch)")?;
        let p = parse_ippo(ctx.params)?;
        run(&p, ctx)
    }
}
