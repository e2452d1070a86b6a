//! SAC updates per second at the paper's sizes (twin 256-256 critics, batch 256; 23 inputs,
//! 2 actions), one thread. `scripts/bench-learn` runs it beside the same update in PyTorch.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mmots_learn::ensemble::SacEnsemble;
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
            // Inside `seeded`, as in training: the actor's noise reseeds torch's generator.
            black_box(mmots_learn::seeded(0, || sac.update(&batch)))
        })
    });
    // Two vehicles: two separate updates against one update of the two as an ensemble, at
    // the paper's size and at the quick profile's (hidden 64, batch 64).
    for (hidden, bs) in [(256i64, 256usize), (64, 64)] {
        let cfg = SacConfig { hidden, ..SacConfig::default() };
        let mut two: Vec<Sac> = (0..2).map(|_| Sac::new(obs as i64, act as i64, cfg).unwrap()).collect();
        g.bench_function(format!("two_separate_hidden{hidden}_batch{bs}"), |b| {
            b.iter(|| {
                for s in two.iter_mut() {
                    let batch = buf.sample(bs);
                    black_box(mmots_learn::seeded(0, || s.update(&batch)));
                }
            })
        });
        let mut ens = SacEnsemble::new(2, obs as i64, act as i64, cfg).unwrap();
        g.bench_function(format!("two_as_ensemble_hidden{hidden}_batch{bs}"), |b| {
            b.iter(|| {
                let batches = [buf.sample(bs), buf.sample(bs)];
                mmots_learn::seeded(0, || ens.update(&batches));
            })
        });
    }
    // The optimiser alone on the twin critics' parameters (2 x (25x256, 256x256, 256x1) with
    // biases): the fused Adam of `mmots_learn::optim` against libtorch's, which tch wraps.
    for fused in [true, false] {
        let vs = tch::nn::VarStore::new(tch::Device::Cpu);
        let twin = mmots_learn::sac::Stack::new(&(vs.root() / "twin"), 2, &[25, 256, 256, 1]);
        let x = mmots_learn::seeded(0, || mmots_learn::draw(|| tch::Tensor::randn([256, 25], tch::kind::FLOAT_CPU)));
        let loss = || twin.forward(&x).mean(tch::Kind::Float);
        if fused {
            let mut opt = mmots_learn::optim::Adam::new(&vs, 3e-4).unwrap();
            g.bench_function("adam_step_fused_twin256", |b| b.iter(|| opt.backward_step(&loss())));
            g.bench_function("adam_only_fused_twin256", |b| b.iter(|| opt.step()));
        } else {
            use tch::nn::OptimizerConfig;
            let mut opt = tch::nn::Adam::default().build(&vs, 3e-4).unwrap();
            g.bench_function("adam_step_libtorch_twin256", |b| b.iter(|| opt.backward_step(&loss())));
            g.bench_function("adam_only_libtorch_twin256", |b| b.iter(|| opt.step()));
            g.bench_function("fwd_bwd_twin256", |b| {
                b.iter(|| {
                    opt.zero_grad();
                    loss().backward()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
