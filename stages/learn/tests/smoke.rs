//! The libtorch route works: one optimiser step on a small network lowers its loss, and the
//! same seed gives the same weights.

use mmots_learn::{deterministic, mlp, mse};
use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

/// Torch's generator is global: tests that seed it must not overlap.
static TORCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_step(seed: i64) -> (f64, f64, Vec<f32>) {
    let _guard = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    deterministic(seed, 1);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = mlp(&vs.root(), &[4, 32, 32, 2]);
    let x = Tensor::randn([128, 4], (Kind::Float, Device::Cpu));
    let y = (&x * 0.5).sum_dim_intlist([1i64].as_slice(), true, Kind::Float).repeat([1, 2]);
    let mut opt = nn::Adam::default().build(&vs, 1e-2).unwrap();
    let before = mse(&net, &x, &y);
    opt.backward_step(&before);
    let after = mse(&net, &x, &y).double_value(&[]);
    let mut weights = Vec::new();
    let mut vars: Vec<_> = vs.variables().into_iter().collect();
    vars.sort_by(|a, b| a.0.cmp(&b.0));
    for (_, t) in vars {
        weights.extend(Vec::<f32>::try_from(t.flatten(0, -1)).unwrap());
    }
    (before.double_value(&[]), after, weights)
}

#[test]
fn one_adam_step_lowers_the_loss() {
    let (before, after, _) = one_step(0);
    assert!(after < before, "loss {before} -> {after}");
}

#[test]
fn same_seed_same_weights() {
    let (_, _, a) = one_step(3);
    let (_, _, b) = one_step(3);
    let (_, _, c) = one_step(4);
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_ne!(a, c);
}
