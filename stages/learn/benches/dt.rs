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
    // Acting, at the quick profile's size (K 10, width 64, 2 blocks, 38 inputs): 64 vehicles'
    // contexts one at a time against one batched pass (what an evaluation of 64 games side by
    // side does each step).
    let small = DtConfig { context: 10, width: 64, layers: 2, ..DtConfig::default() };
    let d38 = 38usize;
    let data38 = OfflineData {
        obs_dim: d38,
        act_dim: act,
        trajectories: vec![Trajectory {
            obs: (0..d38 * 20).map(|_| rng.random_range(-1.0..1.0f32)).collect(),
            act: vec![0.0; act * 20],
            rew: vec![1.0; 20],
            rtg: (0..20).map(|i| (20 - i) as f32).collect(),
            ..Trajectory::default()
        }],
    };
    let dt_small = mmots_learn::seeded(1, || DecisionTransformer::new(d38, act, small, data38.normaliser()));
    let rows: Vec<_> = (0..64)
        .map(|v| {
            let mut st = mmots_learn::dt::DtState::new(&dt_small, 900.0);
            let mut row = None;
            for _ in 0..=(v % 12) {
                let o: Vec<f32> = (0..d38).map(|_| rng.random_range(-1.0..1.0f32)).collect();
                row = Some(st.push(&dt_small, &o, 0.0));
                st.record(&[0.0, 0.0]);
            }
            row.expect("one step at least")
        })
        .collect();
    // A training step at the quick profile's size (K 10, width 64, 2 blocks, batch 32, 38
    // inputs, 1000-step games): what each of the main job's two MAIDT stages runs 12 000 times.
    let quick = DtConfig { batch: 32, ..small };
    let data_quick = OfflineData {
        obs_dim: d38,
        act_dim: act,
        trajectories: (0..20)
            .map(|_| Trajectory {
                obs: (0..d38 * 1000).map(|_| rng.random_range(-1.0..1.0f32)).collect(),
                act: (0..act * 1000).map(|_| rng.random_range(-1.0..1.0f32)).collect(),
                rew: vec![1.0; 1000],
                rtg: (0..1000).map(|i| (1000 - i) as f32).collect(),
                ..Trajectory::default()
            })
            .collect(),
    };
    let dt_quick = mmots_learn::seeded(2, || DecisionTransformer::new(d38, act, quick, data_quick.normaliser()));
    let mut opt_quick = dt_quick.optimizer().unwrap();
    let mut sampler_quick =
        SegmentSampler::new(&data_quick, &dt_quick.norm, quick.context as usize, quick.rtg_scale, 0).unwrap();
    g.bench_function("step_quick_k10_width64_layers2_batch32", |b| {
        b.iter(|| {
            let seg = sampler_quick.sample(quick.batch);
            black_box(mmots_learn::seeded(0, || dt_quick.step(&mut opt_quick, &seg)))
        })
    });
    let quick_exact = DtConfig { gelu: mmots_learn::dt::Gelu::Exact, ..quick };
    let dt_exact = mmots_learn::seeded(2, || DecisionTransformer::new(d38, act, quick_exact, data_quick.normaliser()));
    let mut opt_exact = dt_exact.optimizer().unwrap();
    g.bench_function("step_quick_k10_width64_layers2_batch32_exact_gelu", |b| {
        b.iter(|| {
            let seg = sampler_quick.sample(quick.batch);
            black_box(mmots_learn::seeded(0, || dt_exact.step(&mut opt_exact, &seg)))
        })
    });
    g.bench_function("act_k10_width64_64_contexts_one_by_one", |b| {
        b.iter(|| {
            for r in &rows {
                black_box(dt_small.act_rows(std::slice::from_ref(r)));
            }
        })
    });
    g.bench_function("act_k10_width64_64_contexts_batched", |b| b.iter(|| black_box(dt_small.act_rows(&rows))));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
