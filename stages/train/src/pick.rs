//! The games a `select` plays its candidates in: the `selection` input's scenario with each
//! number of pursuers of `select.pursuers`, against the scripted evader, on seeds of their own
//! (game i: the stage seed + [`SELECTION_SEED_OFFSET`] + i, the same for every candidate and
//! every number of pursuers), apart from the rollouts' (from 0) and the evaluations' (from
//! 1 000 000). MAISAC's expert is picked in them by `Picker` as the training goes, an offline
//! stage's model among the networks it kept (`offline::run_offline`) with
//! [`SelectionGames::play`]; both play on a thread of their own beside the training.

use std::sync::Arc;

use mmots_game::episode::run_episodes;
use mmots_game::policy::{PolicyChoice, PolicySet, TrainedModel};
use std::fmt::Write;

use mmots_kinds::maisac::{Score, Selection, SELECTION_SEED_OFFSET};
use mmots_pipeline::{StageContext, StageError};
use mmots_sim::{Env, ScenarioConfig};

use crate::resume::Tried;

/// Games played side by side (a Decision Transformer computes all its vehicles at once).
const BATCH: usize = 64;

/// The selection games of one stage.
pub struct SelectionGames {
    /// One scenario per number of pursuers, in `select.pursuers` order.
    pub configs: Vec<ScenarioConfig>,
    /// Games per number of pursuers.
    pub episodes: u32,
    /// Seed of game 0.
    pub seed: u64,
}

/// What a candidate scored: the share of games with a capture and the mean total pursuer
/// reward a game, over every game of every number of pursuers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scored {
    /// Share of games that ended in a capture.
    pub capture: f64,
    /// Mean total pursuer reward a game (eq 22 with the scenario's weights).
    pub reward: f64,
}

/// What a model card records of a selection by playing (`select`), MAISAC's and the offline
/// stage's alike.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SelectionCard {
    /// Games per candidate and number of pursuers.
    pub episodes: u32,
    /// Numbers of pursuers in those games (`episodes` games with each).
    pub pursuers: Vec<usize>,
    /// Game i used the stage seed + this + i.
    pub seed_offset: u64,
    /// What ranked the candidates.
    pub score: Score,
    /// The candidates played: MAISAC's training episodes, an offline stage's gradient steps.
    pub candidates: Vec<u32>,
    /// The candidate written (MAISAC: the expert).
    pub picked: u32,
    /// Its share of selection games with a capture.
    pub capture: f64,
    /// Its mean total pursuer reward a selection game.
    pub reward: f64,
}

impl SelectionGames {
    /// The games of `sel` in the scenario of input `input`.
    pub fn new(ctx: &StageContext<'_>, input: &str, sel: &Selection) -> Result<Self, StageError> {
        let base = mmots_game::scenario::read_scenario_from(ctx, input)?;
        let configs = with_pursuers(&base, &sel.pursuers, sel.max_steps).map_err(|e| format!("select: {e}"))?;
        Ok(Self { configs, episodes: sel.episodes, seed: ctx.seed.wrapping_add(SELECTION_SEED_OFFSET) })
    }

    /// Play `policy` of `model` for the pursuers (the scripted evader against them) in every
    /// game; `cancelled` is asked between batches.
    pub fn play(
        &self,
        model: Arc<dyn TrainedModel>,
        policy: PolicyChoice,
        cancelled: &dyn Fn() -> bool,
    ) -> Result<Scored, String> {
        let set = PolicySet { pursuer: policy, evader: PolicyChoice::Scripted, model: Some(model) };
        let (mut captured, mut reward, mut games) = (0u64, 0.0, 0u64);
        for cfg in &self.configs {
            let np = cfg.pursuers;
            let env = Env::new(cfg.clone()).map_err(|e| format!("select: {e}"))?;
            for first in (0..self.episodes as usize).step_by(BATCH) {
                if cancelled() {
                    return Err("cancelled".into());
                }
                let here = (self.episodes as usize - first).min(BATCH);
                let seeds: Vec<u64> = (0..here).map(|g| self.seed.wrapping_add((first + g) as u64)).collect();
                let mut envs: Vec<Env> = (0..here).map(|_| env.clone()).collect();
                let mut pols = seeds.iter().map(|&s| set.build(&env, s)).collect::<Result<Vec<_>, _>>()?;
                let sums = run_episodes(&mut envs, &mut pols, &seeds, &|| set.flush())
                    .map_err(|e| format!("select: games with {np} pursuers (seeds from {}): {e}", seeds[0]))?;
                for s in sums {
                    captured += u64::from(s.captures[..np].iter().sum::<u32>() > 0);
                    reward += s.rewards[..np].iter().sum::<f64>();
                    games += 1;
                }
            }
        }
        let n = games.max(1) as f64;
        Ok(Scored { capture: captured as f64 / n, reward: reward / n })
    }
}

/// `base` with each number of pursuers of `pursuers` (and the step limit `max_steps`, when
/// given), each validated: the games of a selection and of `distill`.
pub(crate) fn with_pursuers(
    base: &ScenarioConfig,
    pursuers: &[usize],
    max_steps: Option<u32>,
) -> Result<Vec<ScenarioConfig>, String> {
    pursuers
        .iter()
        .map(|&np| {
            let mut cfg = base.clone();
            cfg.pursuers = np;
            if let Some(m) = max_steps {
                cfg.max_steps = m;
            }
            cfg.validate().map_err(|e| e.to_string())?;
            Ok(cfg)
        })
        .collect()
}

/// A game of `cfg` and the scripted policy of every vehicle after its pursuers (for
/// [`play_game`]).
pub(crate) type ScriptedGame = (Env, Vec<Box<dyn mmots_sim::Policy + Send>>);

/// The game of `cfg` with scripted evaders.
pub(crate) fn scripted_game(cfg: ScenarioConfig) -> Result<ScriptedGame, String> {
    let np = cfg.pursuers;
    let env = Env::new(cfg).map_err(|e| e.to_string())?;
    let evader = (np..env.n_agents()).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(env.role(i), 0)).collect();
    Ok((env, evader))
}

/// One game of `env` from `seed` against its scripted `evader` (a policy per vehicle after
/// the pursuers): `pursuer(env, i)` commands pursuer i at every step it is active, and
/// `stepped(env)` sees the game after every step. Whether a pursuer captured. The games of
/// MAISAC's selection and of `distill`.
pub(crate) fn play_game(
    env: &mut Env,
    evader: &mut [Box<dyn mmots_sim::Policy + Send>],
    seed: u64,
    mut pursuer: impl FnMut(&Env, usize) -> mmots_sim::Action,
    mut stepped: impl FnMut(&Env),
) -> Result<bool, mmots_sim::Error> {
    let np = env.config().pursuers;
    let mut acts = vec![mmots_sim::Action::default(); env.n_agents()];
    env.reset_in_place(seed)?;
    for e in evader.iter_mut() {
        e.reset(seed);
    }
    let mut caught = false;
    while env.running() {
        for (i, act) in acts.iter_mut().enumerate() {
            if env.active(i) {
                *act = if i < np { pursuer(env, i) } else { evader[i - np].act(env, i) };
            }
        }
        env.step_in_place(&acts)?;
        caught |= env.infos()[..np].iter().any(|f| f.captures > 0);
        stepped(env);
    }
    Ok(caught)
}

/// Plays candidate checkpoints in the data-collection game and keeps the best (`select`).
pub(crate) struct Picker<'s> {
    pub(crate) sel: &'s Selection,
    /// One game per number of pursuers, with its scripted evaders.
    pub(crate) games: Vec<ScriptedGame>,
    pub(crate) seed: u64,
    /// (episode, training reward, mean selection reward, selection capture rate) per
    /// candidate, in training order.
    pub(crate) tried: Tried,
    pub(crate) best: Option<usize>,
}

impl<'s> Picker<'s> {
    pub(crate) fn new(ctx: &StageContext<'_>, sel: &'s Selection) -> Result<Self, StageError> {
        let sg = SelectionGames::new(ctx, "selection", sel)?;
        let games = sg.configs.into_iter().map(scripted_game).collect::<Result<_, String>>()?;
        Ok(Self { sel, games, seed: sg.seed, tried: vec![], best: None })
    }

    /// Play the pursuers' actors (pursuer k drives with actor k mod their number, by its mean
    /// action) against the scripted evader; true when they are the best so far. Game g of
    /// every number of pursuers starts from the same seed.
    pub(crate) fn try_candidate(
        &mut self,
        episode: u32,
        training_reward: f64,
        actors: &[mmots_learn::sac::Actor],
    ) -> Result<bool, String> {
        let trained_pursuers = actors.len();
        let mut total = 0.0;
        let mut captured = 0u32;
        for (env, evader) in self.games.iter_mut() {
            let np = env.config().pursuers;
            for g in 0..self.sel.episodes {
                let seed = self.seed.wrapping_add(g as u64);
                // The stand-alone actor, as the rollouts and evaluations load it.
                let act = |env: &Env, i: usize| {
                    let a = actors[i % trained_pursuers].act(env.obs(i));
                    mmots_learn::maisac::to_command(&a, env.limits(env.role(i)))
                };
                let caught = play_game(env, evader, seed, act, |env| total += env.rewards()[..np].iter().sum::<f64>())
                    .map_err(|e| format!("select: game {g} with {np} pursuers (seed {seed}): {e}"))?;
                captured += u32::from(caught);
            }
        }
        let games = (self.sel.episodes as usize * self.games.len()) as f64;
        let (score, capture) = (total / games, captured as f64 / games);
        self.tried.push((episode, training_reward, score, capture));
        let better = self.best.is_none_or(|b| {
            let t = self.tried[b];
            self.sel.score.better((capture, score), (t.3, t.2))
        });
        if better {
            self.best = Some(self.tried.len() - 1);
        }
        Ok(better)
    }

    /// The candidates; their capture rates too when they rank them (the file of a selection
    /// by reward is what it was before `score`).
    pub(crate) fn csv(&self) -> String {
        let by_capture = self.sel.score == Score::Capture;
        let mut s = String::from("episode,training_reward,selection_reward");
        s.push_str(if by_capture { ",selection_capture\n" } else { "\n" });
        for (e, t, r, c) in &self.tried {
            let _ = write!(s, "{e},{t:.6},{r:.6}");
            if by_capture {
                let _ = write!(s, ",{c:.6}");
            }
            s.push('\n');
        }
        s
    }

    /// The expert (episode, training reward) and the card's record of the selection.
    pub(crate) fn finish(self) -> ((u32, f64), Option<SelectionCard>) {
        let b = self.best.expect("the first episode is a candidate");
        let (e, t, r, c) = self.tried[b];
        let card = SelectionCard {
            episodes: self.sel.episodes,
            pursuers: self.sel.pursuers.clone(),
            seed_offset: SELECTION_SEED_OFFSET,
            score: self.sel.score,
            candidates: self.tried.iter().map(|t| t.0).collect(),
            picked: e,
            capture: c,
            reward: r,
        };
        ((e, t), Some(card))
    }
}
