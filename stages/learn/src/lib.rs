//! Learners on libtorch through `tch` (paper section V). This crate and the binary are the
//! only ones that link libtorch; the simulator and the pipeline build without it.
//!
//! Online: SAC for one vehicle and MAISAC (one SAC per vehicle), IPPO (one PPO per vehicle).
//! Offline, on one vehicle's data set: the Decision Transformer of MAIDT, behaviour cloning
//! and CQL.

pub use tch::TchError;

pub mod bc;
pub mod checkpoint;
pub mod cql;
pub mod dt;
pub mod ensemble;
pub mod maisac;
pub mod offline;
pub mod optim;
pub mod ppo;
pub mod replay;
pub mod sac;
mod sac_core;
pub mod stack;

use tch::nn::{self, Module};

/// Seed torch and fix its thread count, so that the same seed gives the same weights on CPU.
/// Torch's generator is global to the process: code that must be reproducible while other
/// threads use torch runs inside [`seeded`].
pub fn deterministic(seed: i64, threads: i32) {
    tch::manual_seed(seed);
    tch::set_num_threads(threads);
}

static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

thread_local! {
    /// The seed of the training this thread runs inside [`seeded`], and its draws so far.
    static DRAWS: std::cell::Cell<Option<(u64, u64)>> = const { std::cell::Cell::new(None) };
}

/// Run `f`, a training, with torch on one thread and its random draws tied to `seed`: every
/// draw it makes through [`draw`] (initialisation, noise, dropout) gets torch's generator
/// seeded from (`seed`, the draw's number), so two trainings on two threads of one process
/// (the pipeline runs stages on several) neither share nor reorder draws, and both run at
/// once. Nests: an inner call has its own draws and the outer ones resume after it.
pub fn seeded<T>(seed: u64, f: impl FnOnce() -> T) -> T {
    tch::set_num_threads(1);
    let outer = DRAWS.with(|d| d.replace(Some((seed, 0))));
    let out = f();
    DRAWS.with(|d| d.set(outer));
    out
}

/// Run `f`, which draws from torch's generator (an initialisation, `randn`, `dropout`),
/// holding the process-wide lock of that generator. Inside [`seeded`] the generator is first
/// seeded from the training's seed and the number of this draw (a SplitMix64 mix); outside, it
/// draws on from wherever the generator is (single-threaded code after [`deterministic`]).
pub fn draw<T>(f: impl FnOnce() -> T) -> T {
    let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((seed, n)) = DRAWS.with(|d| d.get()) {
        DRAWS.with(|d| d.set(Some((seed, n + 1))));
        tch::manual_seed(splitmix(seed ^ splitmix(n)) as i64);
    }
    f()
}

/// The draws made so far by the training this thread runs inside [`seeded`] (for a
/// checkpoint); `None` outside one.
pub fn draws_so_far() -> Option<u64> {
    DRAWS.with(|d| d.get()).map(|(_, n)| n)
}

/// Run `f` with this thread's draws numbered on `stream` (a seed and the draws made on it so
/// far), which it advances: a thread that acts beside a training's updates (its games'
/// thread) draws on a stream of its own, so that neither's draws depend on the other's timing.
pub fn on_stream<T>(stream: &mut (u64, u64), f: impl FnOnce() -> T) -> T {
    let outer = DRAWS.with(|d| d.replace(Some(*stream)));
    let out = f();
    if let Some(s) = DRAWS.with(|d| d.replace(outer)) {
        *stream = s;
    }
    out
}

/// Go on from draw `n` of the training this thread runs inside [`seeded`] (a resumed
/// checkpoint); no effect outside one.
pub fn resume_draws(n: u64) {
    DRAWS.with(|d| {
        if let Some((seed, _)) = d.get() {
            d.set(Some((seed, n)));
        }
    });
}

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Dropout with probability `p` when `train` (a draw, see [`draw`]); `x` itself otherwise.
pub fn dropout(x: tch::Tensor, p: f64, train: bool) -> tch::Tensor {
    if train && p > 0.0 {
        draw(|| x.dropout(p, true))
    } else {
        x
    }
}

/// A multilayer perceptron with ReLU between layers (`sizes[0]` in, `sizes.last()` out).
pub fn mlp(vs: &nn::Path, sizes: &[i64]) -> nn::Sequential {
    mlp_init(vs, sizes, false)
}

/// The configuration of a linear layer: PyTorch's default initialisation, or zeros for a
/// network whose weights are about to be loaded (which then draws nothing from torch's
/// global generator, so loading a model never disturbs a training elsewhere in the process).
pub fn linear_config(zeros: bool) -> nn::LinearConfig {
    if zeros {
        nn::LinearConfig { ws_init: nn::Init::Const(0.0), bs_init: Some(nn::Init::Const(0.0)), bias: true }
    } else {
        Default::default()
    }
}

/// [`mlp`], with zero weights when `zeros` (see [`linear_config`]).
pub fn mlp_init(vs: &nn::Path, sizes: &[i64], zeros: bool) -> nn::Sequential {
    let mut seq = nn::seq();
    for (k, w) in sizes.windows(2).enumerate() {
        seq = seq.add(nn::linear(vs / format!("layer{k}"), w[0], w[1], linear_config(zeros)));
        if k + 2 < sizes.len() {
            seq = seq.add_fn(|x| relu(x.shallow_clone()));
        }
    }
    seq
}

/// A var store's variables sorted by name: the order checkpoints and target pairs use, so it
/// does not depend on the store's hash map.
pub(crate) fn sorted_vars(vs: &tch::nn::VarStore) -> Vec<(String, tch::Tensor)> {
    let mut v: Vec<(String, tch::Tensor)> = vs.variables().into_iter().collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

/// ReLU, the same values and gradients as `x.relu()` for every finite input (a negative one
/// gives -0 for +0, which no sum or product downstream tells apart from +0; only at -inf or
/// NaN, where the loss is no number already, do they differ). In a graph it is `x` times the
/// mask of `x > 0`, taken without gradient: its backward is then one multiply. ATen's
/// `threshold_backward`, ReLU's own backward, was 17.5 % of the samples in a `perf record` of
/// the quick-size ensemble update (`cargo bench -p mmots-learn --bench sac --
/// two_as_ensemble_hidden64`, the reproducible mode), and the update bench went from about
/// 2.3-2.4 ms to 1.9 ms with this (docs/guide.md). Without a graph (acting, targets) it is
/// `relu_`, in place.
pub fn relu(x: tch::Tensor) -> tch::Tensor {
    if x.requires_grad() {
        let mask = tch::no_grad(|| x.gt_scalar_out(&x.empty_like(), 0.0));
        x * mask
    } else {
        let mut x = x;
        x.relu_()
    }
}

/// Mean squared error of `net` on `(x, y)`.
pub fn mse(net: &impl Module, x: &tch::Tensor, y: &tch::Tensor) -> tch::Tensor {
    (net.forward(x) - y).pow_tensor_scalar(2).mean(tch::Kind::Float)
}

/// A network that keeps its weights in one [`nn::VarStore`] and is saved as one safetensors
/// file: the Decision Transformer, BC. Saving, loading back and comparing weights are the same
/// for every such network.
pub trait Network {
    /// Its weights.
    fn var_store(&self) -> &nn::VarStore;
    /// Its weights, to fill.
    fn var_store_mut(&mut self) -> &mut nn::VarStore;
    /// Write the weights to `path` (safetensors).
    fn save(&self, path: &std::path::Path) -> Result<(), tch::TchError> {
        self.var_store().save(path)
    }
    /// Fill the weights from a file written by [`Network::save`] into a network of the same
    /// sizes, checking every name and shape.
    fn fill_from(&mut self, path: &std::path::Path) -> Result<(), tch::TchError> {
        load_safetensors(self.var_store_mut(), path)
    }
    /// Every weight, sorted by name.
    fn weights(&self) -> Vec<f32> {
        flat_weights(&[self.var_store()])
    }
}

/// Copy the tensors of a safetensors file into `vs`, checking every name and shape.
pub fn load_safetensors(vs: &mut nn::VarStore, path: &std::path::Path) -> Result<(), tch::TchError> {
    let saved: std::collections::HashMap<String, tch::Tensor> =
        tch::Tensor::read_safetensors(path)?.into_iter().collect();
    fill(vs, &saved, &path.display().to_string())
}

/// Copy the tensors of `saved` into `vs` by name, checking every name and shape (errors start
/// with `what`), then freeze `vs`.
pub fn fill(
    vs: &mut nn::VarStore,
    saved: &std::collections::HashMap<String, tch::Tensor>,
    what: &str,
) -> Result<(), tch::TchError> {
    tch::no_grad(|| -> Result<(), tch::TchError> {
        for (name, mut var) in vs.variables() {
            let src =
                saved.get(&name).ok_or_else(|| tch::TchError::FileFormat(format!("{what}: no tensor '{name}'")))?;
            if src.size() != var.size() {
                return Err(tch::TchError::Shape(format!(
                    "{what}: {name}: saved {:?}, expected {:?}",
                    src.size(),
                    var.size()
                )));
            }
            var.copy_(src);
        }
        Ok(())
    })?;
    vs.freeze();
    Ok(())
}

/// Every weight of the stores, each sorted by name, flattened.
pub fn flat_weights(stores: &[&nn::VarStore]) -> Vec<f32> {
    let mut out = Vec::new();
    for vs in stores {
        for (_, t) in sorted_vars(vs) {
            out.extend(Vec::<f32>::try_from(t.flatten(0, -1)).expect("float tensor"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use tch::{Kind, Tensor};

    fn bits(t: &Tensor) -> Vec<u32> {
        Vec::<f32>::try_from(t.flatten(0, -1)).unwrap().iter().map(|x| x.to_bits()).collect()
    }

    /// [`super::relu`] in a graph gives `relu`'s values and its gradient bit for bit for every
    /// finite input, zeros of both signs, subnormals and the extremes included, up to the sign
    /// of a zero; without a graph, `relu`'s values exactly.
    #[test]
    fn relu_by_mask_is_relu_and_its_backward() {
        let mut v: Vec<f32> = (0..997).map(|i| ((i * 7919) % 2003) as f32 / 100.0 - 10.0).collect();
        v.extend([0.0, -0.0, 1e-40, -1e-40, f32::MAX, f32::MIN]);
        let g: Vec<f32> = (0..v.len()).map(|i| ((i * 104_729) % 1009) as f32 / 50.0 - 10.0).collect();
        let g = Tensor::from_slice(&g);
        let grads = |f: &dyn Fn(Tensor) -> Tensor| {
            let x = Tensor::from_slice(&v).set_requires_grad(true);
            let y = f(x.shallow_clone());
            (&y * &g).sum(Kind::Float).backward();
            (y.detach(), x.grad())
        };
        let (y_ours, g_ours) = grads(&super::relu);
        let (y_torch, g_torch) = grads(&|x| x.relu());
        let same = |a: &Tensor, b: &Tensor| {
            let zero = |x: u32| x & 0x7fff_ffff == 0;
            bits(a).iter().zip(bits(b)).all(|(&p, q)| p == q || (zero(p) && zero(q)))
        };
        assert!(same(&y_ours, &y_torch), "values");
        assert!(same(&g_ours, &g_torch), "gradients");
        let plain = tch::no_grad(|| super::relu(Tensor::from_slice(&v)));
        assert_eq!(bits(&plain), bits(&Tensor::from_slice(&v).relu()));
    }
}
