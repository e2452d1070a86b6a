//! Agent-steps per second of the 5-vehicle scene (4 pursuers, 1 evader, simple scenario),
//! kinematic and Fossen, single environment and a batch of 64, on one thread. Run with
//! `cargo bench -p mmots-sim --bench env`; the throughput lines are agent-steps per second.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use mmots_sim::{Action, BatchEnv, DynamicsMode, Env, ScenarioConfig};

const STEPS: usize = 1000;

fn scene(mode: DynamicsMode) -> ScenarioConfig {
    let mut c = ScenarioConfig::preset("simple", 2, 4).unwrap();
    c.dynamics.mode = mode;
    c
}

/// A cheap command pattern, so that the policy costs nothing next to the step.
fn command(t: usize, i: usize) -> Action {
    Action::new(1.0 + (i % 3) as f64 * 0.5, if (t / 40 + i).is_multiple_of(2) { 0.3 } else { -0.3 })
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("env_step");
    for (name, mode) in [("kinematic", DynamicsMode::Kinematic), ("fossen", DynamicsMode::Fossen)] {
        let mut env = Env::new(scene(mode)).unwrap();
        let n = env.n_agents();
        let mut seed = 0;
        env.reset_in_place(seed).unwrap();
        g.throughput(Throughput::Elements((STEPS * n) as u64));
        g.bench_function(BenchmarkId::new(name, "single"), |b| {
            let mut acts = vec![Action::default(); n];
            b.iter(|| {
                for t in 0..STEPS {
                    if !env.running() {
                        seed += 1;
                        env.reset_in_place(seed).unwrap();
                    }
                    for (i, a) in acts.iter_mut().enumerate() {
                        *a = command(t, i);
                    }
                    env.step_in_place(&acts).unwrap();
                }
                black_box(env.obs_flat()[0])
            })
        });

        let envs = 64;
        let mut batch = BatchEnv::new(scene(mode), envs, 0).unwrap();
        let steps = STEPS / 10;
        g.throughput(Throughput::Elements((steps * envs * n) as u64));
        g.bench_function(BenchmarkId::new(name, "batch64"), |b| {
            let mut acts = vec![Action::default(); envs * n];
            b.iter(|| {
                for t in 0..steps {
                    for (k, a) in acts.iter_mut().enumerate() {
                        *a = command(t, k % n);
                    }
                    batch.step(&acts).unwrap();
                    batch.restart_finished().unwrap();
                }
                black_box(batch.rewards()[0])
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
