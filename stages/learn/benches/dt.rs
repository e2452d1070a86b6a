//! Decision Transformer training steps per second at the sizes (K = 20, width 128,
//! 3 layers, 1 head, batch 64; 23 inputs, 2 actions, timestep embedding of 6001), one thread:
//! forward, masked loss, backward, gradient clip and AdamW step. `scripts/bench-learn` runs it
//! beside the same step in PyTorch. Two variants: the default forward (the last block only for
//! the state tokens that the loss reads) and the full one (every token through every block,
//! as PyTorch's reference does).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mmots_learn::dt::{DecisionTransformer, DtConfig, SegmentSampler};
use mmots_learn::offline::{OfflineData, Trajectory};
use rand::{Rng, SeedableRng};

fn bench(c: &mut Criterion) {
    let (obs, act) = (23usize, 2usize);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let trajectories = (0..20)
        .map(|_| {
            let len = 500;
            let mut t = Trajectory::default();
            for i in 0..len {
                t.obs.extend((0..obs).map(|_| rng.random_range(-1.0..1.0f32)));
                t.act.extend((0..act).map(|_| rng.random_range(-1.0..1.0f32)));
                t.rew.push(1.0);
                t.rtg.push((len - i) as f32);
            }
            t
        })
        .collect();
    let data = OfflineData { obs_dim: obs, act_dim: act, trajectories };
    let cfg = DtConfig {
        dropout: std::env::var("DT_DROPOUT").ok().and_then(|v| v.parse().ok()).unwrap_or(0.1),
        ..DtConfig::default()
    };
    let dt = mmots_learn::seeded(0, || DecisionTransformer::new(obs, act, cfg, data.normaliser()));
    let mut opt = dt.optimizer().unwrap();
    let mut sampler = SegmentSampler::new(&data, &dt.norm, cfg.context as usize, cfg.rtg_scale, 0).unwrap();
    let mut g = c.benchmark_group("dt");
    g.sample_size(20);
    g.bench_function("step_k20_width128_layers3_batch64", |b| {
        b.iter(|| {
            let seg = sampler.sample(cfg.batch);
            // Inside `seeded`, as in training: every dropout reseeds torch's generator.
            black_box(mmots_learn::seeded(0, || dt.step(&mut opt, &seg)))
        })
    });
    g.bench_function("step_full_last_block", |b| {
        b.iter(|| {
            let seg = sampler.sample(cfg.batch);
            black_box(mmots_learn::seeded(0, || dt.step_with(&mut opt, &seg, true)))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
