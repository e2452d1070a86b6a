//! SAC updates per second at the paper's sizes (twin 256-256 critics, batch 256; 23 inputs,
//! 2 actions), one thread. `scripts/bench-learn` runs it beside the same update in PyTorch.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mmots_learn::replay::Replay;
use mmots_learn::sac::{Sac, SacConfig};
use rand::{Rng, SeedableRng};

fn bench(c: &mut Criterion) {
    mmots_learn::deterministic(0, 1);
    let (obs, act) = (23usize, 2usize);
    let mut sac = Sac::new(obs as i64, act as i64, SacConfig::default()).unwrap();
    let mut buf = Replay::new(10_000, obs, act, 0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for _ in 0..10_000 {
        let o: Vec<f32> = (0..obs).map(|_| rng.random_range(-1.0..1.0)).collect();
        let n: Vec<f32> = (0..obs).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..act).map(|_| rng.random_range(-1.0..1.0)).collect();
        buf.push(&o, &a, rng.random_range(-1.0..1.0), &n, rng.random_bool(0.01));
    }
    let mut g = c.benchmark_group("sac");
    g.sample_size(30);
    g.bench_function("update_hidden256_batch256", |b| {
        b.iter(|| {
            let batch = buf.sample(256);
            black_box(sac.update(&batch))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
