//! Learners on libtorch through `tch` (paper section V). This crate and the binary are the
//! only ones that link libtorch; the simulator and the pipeline build without it.
//!
//! So far: deterministic set-up, the MLP of the SAC, BC and CQL networks, a replay buffer, SAC
//! for one vehicle, and MAISAC (one SAC per vehicle) with checkpoints and a policy that drives a
//! vehicle from a saved actor.

pub mod maisac;
pub mod replay;
pub mod sac;

use tch::nn::{self, Module};

/// Seed torch and fix its thread count, so that the same seed gives the same weights on CPU.
pub fn deterministic(seed: i64, threads: i32) {
    tch::manual_seed(seed);
    tch::set_num_threads(threads);
}

/// A multilayer perceptron with ReLU between layers (`sizes[0]` in, `sizes.last()` out).
pub fn mlp(vs: &nn::Path, sizes: &[i64]) -> nn::Sequential {
    let mut seq = nn::seq();
    for (k, w) in sizes.windows(2).enumerate() {
        seq = seq.add(nn::linear(vs / format!("layer{k}"), w[0], w[1], Default::default()));
        if k + 2 < sizes.len() {
            seq = seq.add_fn(|x| x.relu());
        }
    }
    seq
}

/// Mean squared error of `net` on `(x, y)`.
pub fn mse(net: &impl Module, x: &tch::Tensor, y: &tch::Tensor) -> tch::Tensor {
    (net.forward(x) - y).pow_tensor_scalar(2).mean(tch::Kind::Float)
}
