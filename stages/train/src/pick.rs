//! The games a `select` plays its candidates in: the `selection` input's scenario with each
//! number of pursuers of `select.pursuers`, against the scripted evader, on seeds of their own
//! (game i: the stage seed + [`SELECTION_SEED_OFFSET`] + i, the same for every candidate and
//! every number of pursuers), apart from the rollouts' (from 0) and the evaluations' (from
//! 1 000 000). MAISAC's expert and an offline stage's model are picked in them.

use std::sync::Arc;

use mmots_game::episode::run_episodes;
use mmots_game::policy::{PolicyChoice, PolicySet, TrainedModel};
use mmots_kinds::maisac::{Selection, SELECTION_SEED_OFFSET};
use mmots_pipeline::{StageContext, StageError};
use mmots_sim::{Env, ScenarioConfig};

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

impl SelectionGames {
    /// The games of `sel` in the scenario of input `input`.
    pub fn new(ctx: &StageContext<'_>, input: &str, sel: &Selection) -> Result<Self, StageError> {
        let base = mmots_game::scenario::read_scenario_from(ctx, input)?;
        let configs = sel
            .pursuers
            .iter()
            .map(|&np| {
                let mut cfg = base.clone();
                cfg.pursuers = np;
                if let Some(m) = sel.max_steps {
                    cfg.max_steps = m;
                }
                cfg.validate().map_err(|e| format!("select: {e}"))?;
                Ok(cfg)
            })
            .collect::<Result<_, String>>()?;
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
