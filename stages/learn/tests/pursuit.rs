//! A fast version of the competent-expert criterion (issue 13) on a small game: MAISAC with the
//! quick profile's training levers (the extended observation, the training weights, the safety
//! potential, 8 games side by side with 2 in stage 2, utd 0.125) learns to capture in the
//! stage-2 game, and the learner as it was before them (eq 14's observation, the paper's
//! weights with delta_E1 0.2, one game, one update per step: the same number of updates) does
//! not. Three training seeds, two of which must pass, thresholds with a margin. About 3.5
//! minutes in the reproducible mode on a 2-core machine (197 s alone).
//!
//! The small game: a 200 m square with one obstacle and no current, two pursuers; training in
//! stage 1 (each pursuer its own 1 m/s evader, 300 steps), evaluation in stage 2 (both on one
//! 2 m/s evader, 400 steps) on seeds of its own, by the actors' mean actions, with Table I's
//! reward weights.

use mmots_learn::maisac::{to_command, train, MaisacConfig, Shaping};
use mmots_learn::sac::SacConfig;
use mmots_sim::{BuiltinPolicy, Env, Observation, Obstacle, ScenarioConfig};

fn game(stage: u8, observation: Observation) -> ScenarioConfig {
    let mut c = ScenarioConfig::preset("simple", stage, 2).unwrap();
    c.area = [200.0, 200.0];
    c.obstacles = vec![Obstacle { x: 100.0, y: 100.0, radius: 12.0 }];
    c.vortices.clear();
    c.spawn.min_separation = 40.0;
    c.observation = observation;
    c
}

/// (capture rate, mean total pursuer reward, contact ends a game) over `games` stage-2 games.
fn evaluate(learners: &mmots_learn::maisac::Learners, observation: Observation, games: u64) -> (f64, f64, f64) {
    let mut c = game(2, observation);
    c.max_steps = 400;
    let mut env = Env::new(c).unwrap();
    let actors: Vec<_> = (0..2).map(|i| learners.actor(i).unwrap()).collect();
    let mut evader = BuiltinPolicy::Scripted.build(mmots_sim::Role::Evader, 0);
    let (mut caught, mut reward, mut contacts) = (0u32, 0.0, 0u32);
    for g in 0..games {
        let seed = 5_000_000 + g;
        env.reset_in_place(seed).unwrap();
        evader.reset(seed);
        let mut got = false;
        while env.running() {
            let mut acts = vec![mmots_sim::Action::default(); 3];
            for (i, a) in acts.iter_mut().enumerate() {
                if env.active(i) {
                    *a = if i < 2 {
                        to_command(&actors[i].act(env.obs(i)), env.limits(env.role(i)))
                    } else {
                        evader.act(&env, i)
                    };
                }
            }
            let active: Vec<bool> = (0..2).map(|i| env.active(i)).collect();
            env.step_in_place(&acts).unwrap();
            for (i, _) in active.iter().enumerate().filter(|(_, a)| **a) {
                reward += env.rewards()[i];
                got |= env.infos()[i].captures > 0;
                let end = env.infos()[i].end.map(|e| e.as_str());
                contacts += u32::from(matches!(end, Some("collision" | "boundary" | "vortex")));
            }
        }
        caught += u32::from(got);
    }
    let n = games as f64;
    (caught as f64 / n, reward / n, contacts as f64 / n)
}

/// Train on seed `seed`: with the levers, or as before them (the same number of updates).
fn run(seed: u64, levers: bool) -> (f64, f64, f64) {
    let observation = if levers { Observation::Extended } else { Observation::Paper };
    let mut c = game(1, observation);
    c.max_steps = 300;
    if levers {
        c.reward.w_approach = 20.0;
        c.reward.w_collision = 0.1;
        c.reward.w_vortex = 0.1;
    } else {
        c.reward.w_approach = 0.2;
    }
    let mut env = Env::new(c).unwrap();
    let base = MaisacConfig {
        sac: SacConfig { hidden: 64, ..SacConfig::default() },
        warmup: 2000,
        batch: 64,
        replay: 100_000,
        learn_evaders: false,
        ..MaisacConfig::default()
    };
    let cfg = if levers {
        MaisacConfig {
            episodes: 320,
            games: 8,
            utd: 0.125,
            stage2_games: 2,
            shaping: Shaping { safety: 400.0, safety_range: 30.0, ..Shaping::default() },
            ..base
        }
    } else {
        MaisacConfig { episodes: 40, ..base }
    };
    let (learners, _) = train(&mut env, &cfg, seed, |_, _| Ok(())).unwrap();
    evaluate(&learners, observation, 50)
}

#[test]
fn the_levers_make_a_pursuer_that_captures_and_the_paper_learner_does_not() {
    let seeds = [11u64, 12, 13];
    let with: Vec<_> = seeds.iter().map(|&s| run(s, true)).collect();
    let without: Vec<_> = seeds.iter().map(|&s| run(s, false)).collect();
    eprintln!("with the levers (capture rate, reward, contact ends): {with:?}");
    eprintln!("before them: {without:?}");
    // Measured here (reproducible mode): with 1.00 / 0.74 / 0.76 captures and 0.02-0.14 contact
    // ends a game, before 0.14 / 0.00 / 0.04; the bar sits between, with room on both sides.
    let good = with.iter().filter(|(cap, _, contact)| *cap >= 0.35 && *contact <= 0.3).count();
    let bad = without.iter().filter(|(cap, _, _)| *cap < 0.35).count();
    assert!(good >= 2, "the levers gave a capturing, safe pursuer in {good} of 3 seeds: {with:?}");
    assert!(bad >= 2, "the learner before the levers captured in {without:?}");
}
