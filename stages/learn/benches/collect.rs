//! MAISAC training at the quick profile's network size (hidden 64, batch 64; two pursuers of
//! the stage-1 game with the extended observation in an open square, 8 episodes of 250
//! steps: 2000 steps of all games together), one thread: the paper's loop (one game, one
//! update of every vehicle per step) against 8 games side by side with one update per 4, per
//! 8 and per 16 steps of a game (the quick profile's). Each iteration is a whole training, so its
//! time gives both rates: environment steps per second (2000 / time) and updates per second
//! ((2000 - 64) x utd / time, the first 64 steps being the warm-up).
//! `scripts/bench-learn collect` runs it.

use criterion::{criterion_group, criterion_main, Criterion};
use mmots_learn::maisac::{train, MaisacConfig};
use mmots_learn::sac::SacConfig;
use mmots_sim::{Env, Observation, ScenarioConfig};

fn bench(c: &mut Criterion) {
    mmots_learn::deterministic(0, 1);
    let mut scen = ScenarioConfig::preset("simple", 1, 2).unwrap();
    scen.max_steps = 250;
    scen.observation = Observation::Extended;
    // An open 2 km square, so that no episode ends before its 250 steps: every iteration is
    // exactly 2000 environment steps.
    scen.area = [2000.0, 2000.0];
    scen.obstacles.clear();
    scen.vortices.clear();
    let mut g = c.benchmark_group("collect");
    g.sample_size(10);
    for (games, utd) in [(1usize, 1.0f64), (8, 0.25), (8, 0.125), (8, 0.0625)] {
        let cfg = MaisacConfig {
            sac: SacConfig { hidden: 64, ..SacConfig::default() },
            episodes: 8,
            warmup: 64,
            batch: 64,
            replay: 100_000,
            learn_evaders: false,
            games,
            utd,
            ..MaisacConfig::default()
        };
        g.bench_function(format!("train_2000_steps_games{games}_utd{utd}"), |b| {
            b.iter(|| {
                let mut env = Env::new(scen.clone()).unwrap();
                train(&mut env, &cfg, 0, |_, _| Ok(())).unwrap();
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
