//! An ensemble of MLPs of the same sizes as batched matrix products (the twin critics, the
//! MAISAC ensemble's actors and critics).

use tch::{nn, Tensor};

/// Several MLPs of the same sizes as one ensemble: every layer is a batched matrix product
/// over a leading member dimension, so all members run in the same kernels (the same
/// functions as separate networks, in fewer calls). The twin critics are a stack of two.
pub struct Stack {
    layers: Vec<(Tensor, Tensor)>,
}

/// The twin critics.
pub(crate) type TwinCritic = Stack;

impl Stack {
    /// `members` MLPs of `sizes` (the input first), with PyTorch's default for nn.Linear:
    /// weights and biases U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
    pub fn new(p: &nn::Path, members: i64, sizes: &[i64]) -> Self {
        Self::with_bounds(p, members, sizes, 1.0)
    }

    /// [`Stack::new`] with tch's default for `nn::linear` instead (the actors' initialisation):
    /// weights U(-sqrt(6/fan_in), sqrt(6/fan_in)), biases U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
    pub fn like_linear(p: &nn::Path, members: i64, sizes: &[i64]) -> Self {
        Self::with_bounds(p, members, sizes, 6f64.sqrt())
    }

    fn with_bounds(p: &nn::Path, members: i64, sizes: &[i64], weight_gain: f64) -> Self {
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let bound = 1.0 / (w[0] as f64).sqrt();
                let wb = weight_gain * bound;
                (
                    p.var(&format!("w{k}"), &[members, w[0], w[1]], nn::Init::Uniform { lo: -wb, up: wb }),
                    p.var(&format!("b{k}"), &[members, 1, w[1]], nn::Init::Uniform { lo: -bound, up: bound }),
                )
            })
            .collect();
        Self { layers }
    }

    /// Every member on the same input [B, in] (expanded), or each on its own [members, B, in];
    /// gives [members, B, out].
    pub fn forward(&self, x: &Tensor) -> Tensor {
        let n = self.layers.len();
        let mut h = if x.dim() == 2 {
            let m = self.layers[0].0.size()[0];
            x.unsqueeze(0).expand([m, -1, -1], false)
        } else {
            x.shallow_clone()
        };
        for (k, (w, b)) in self.layers.iter().enumerate() {
            h = b.baddbmm(&h, w, 1.0, 1.0);
            if k + 1 < n {
                h = crate::relu(h);
            }
        }
        h
    }

    /// A copy of the weights, detached from every graph and optimiser (it acts as `self` did
    /// when copied, bit for bit: the same kernels on the same layouts).
    pub(crate) fn detached_copy(&self) -> Stack {
        Stack { layers: self.layers.iter().map(|(w, b)| (w.detach().copy(), b.detach().copy())).collect() }
    }

    /// Overwrite the weights of a [`Stack::detached_copy`] with `from`'s.
    pub(crate) fn copy_from(&mut self, from: &Stack) {
        tch::no_grad(|| {
            for ((w, b), (fw, fb)) in self.layers.iter_mut().zip(&from.layers) {
                w.copy_(fw);
                b.copy_(fb);
            }
        });
    }

    /// Member `i` as the tensors of an `nn::linear` MLP under `prefix` (`prefix.layer<k>.weight`
    /// [out, in] and `.bias` [out]), the layout [`Actor::load`] reads.
    pub fn member_tensors(&self, i: i64, prefix: &str) -> Vec<(String, Tensor)> {
        let mut v = Vec::new();
        for (k, (w, b)) in self.layers.iter().enumerate() {
            v.push((format!("{prefix}.layer{k}.weight"), w.get(i).transpose(0, 1).contiguous()));
            v.push((format!("{prefix}.layer{k}.bias"), b.get(i).flatten(0, -1).contiguous()));
        }
        v
    }
}
