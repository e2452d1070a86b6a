//! Adam (Kingma and Ba 2015), for SAC (section V-B), and AdamW (Loshchilov and Hutter 2019),
//! for MAIDT (Algorithm 1 line 22 names Adam; see docs/model.md), as one fused pass over each
//! parameter tensor. libtorch's Adam, which `tch::nn::Adam` wraps, makes eight passes per
//! tensor (two for each moment, square root, division, epsilon, the step) with temporaries;
//! tch exposes neither PyTorch's fused nor its multi-tensor kernel. Here each element's
//! moments and step are computed together, with PyTorch's formula and defaults (betas 0.9 and
//! 0.999, eps 1e-8, bias-corrected, per-tensor step count; AdamW's decay decoupled, applied
//! before the step), gradient-norm clipping scales the gradient inside the same pass, and the
//! moments are kept out of the subnormal range (see `fused`). `scripts/bench-learn` measures it
//! against libtorch's.

use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

/// Adam or AdamW over the trainable variables of one `VarStore`.
pub struct Adam {
    params: Vec<Slot>,
    lr: f64,
    weight_decay: f64,
    /// Used only to drop the gradients (libtorch's `zero_grad` sets them to none, so that the
    /// next backward writes them instead of adding to zeros).
    clear: nn::Optimizer,
}

struct Slot {
    param: Tensor,
    m: Vec<f32>,
    v: Vec<f32>,
    steps: i32,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPS: f64 = 1e-8;

impl Adam {
    /// Adam at learning rate `lr` over every trainable variable of `vs`, which must be f32
    /// tensors on the CPU (every network of this crate is).
    pub fn new(vs: &nn::VarStore, lr: f64) -> Result<Self, tch::TchError> {
        Self::adamw(vs, lr, 0.0)
    }

    /// AdamW: [`Adam::new`] with decoupled weight decay `weight_decay` (p <- p (1 - lr wd)
    /// before each step), on every parameter.
    pub fn adamw(vs: &nn::VarStore, lr: f64, weight_decay: f64) -> Result<Self, tch::TchError> {
        let params = vs
            .trainable_variables()
            .into_iter()
            .map(|param| {
                if param.device() != Device::Cpu || param.kind() != Kind::Float || !param.is_contiguous() {
                    return Err(tch::TchError::Kind(format!(
                        "fused Adam needs contiguous f32 CPU parameters, found {:?} {:?} on {:?}",
                        param.kind(),
                        param.size(),
                        param.device()
                    )));
                }
                let n = param.numel();
                Ok(Slot { param, m: vec![0.0; n], v: vec![0.0; n], steps: 0 })
            })
            .collect::<Result<_, _>>()?;
        let clear = nn::Sgd::default().build(vs, 0.0)?;
        Ok(Self { params, lr, weight_decay, clear })
    }

    /// The moments and step counts (what [`Adam::load_state`] reads back).
    pub(crate) fn put_state(&self, w: &mut crate::checkpoint::Writer) {
        w.u64(self.params.len() as u64);
        for s in &self.params {
            w.u64(s.steps as u64);
            w.f32s(&s.m);
            w.f32s(&s.v);
        }
    }

    /// Restore what [`Adam::put_state`] wrote (for the same parameters).
    pub(crate) fn get_state(&mut self, r: &mut crate::checkpoint::Reader<'_>) -> Result<(), String> {
        let n = r.u64()? as usize;
        if n != self.params.len() {
            return Err(format!("Adam state of {n} tensors, expected {}", self.params.len()));
        }
        for s in &mut self.params {
            s.steps = i32::try_from(r.u64()?).map_err(|_| "Adam step count out of range".to_string())?;
            r.f32s_into(&mut s.m)?;
            r.f32s_into(&mut s.v)?;
        }
        Ok(())
    }

    /// Set the learning rate (a warm-up schedule).
    pub fn set_lr(&mut self, lr: f64) {
        self.lr = lr;
    }

    /// Drop the gradients, back-propagate `loss`, take one step.
    pub fn backward_step(&mut self, loss: &Tensor) {
        self.clear.zero_grad();
        loss.backward();
        self.step();
    }

    /// [`Adam::backward_step`] with the gradients scaled so that their global 2-norm is at
    /// most `max_norm` (as `torch.nn.utils.clip_grad_norm_`: by max_norm / (norm + 1e-6) when
    /// that is below 1), the scaling done inside the step's pass.
    pub fn backward_step_clip_norm(&mut self, loss: &Tensor, max_norm: f64) {
        self.clear.zero_grad();
        loss.backward();
        let mut sq = 0.0f64;
        for s in &self.params {
            if let Some(grad) = s.grad() {
                sq += floats(&grad, s.m.len()).iter().map(|&x| x as f64 * x as f64).sum::<f64>();
            }
        }
        let coef = max_norm / (sq.sqrt() + 1e-6);
        self.step_scaled(coef.min(1.0) as f32);
    }

    /// One Adam step on every parameter that has a gradient (as PyTorch, a parameter without
    /// one keeps its moments and its step count).
    pub fn step(&mut self) {
        self.step_scaled(1.0);
    }

    fn step_scaled(&mut self, scale: f32) {
        let decay = (1.0 - self.lr * self.weight_decay) as f32;
        for s in self.params.iter_mut() {
            let Some(grad) = s.grad() else { continue };
            s.steps += 1;
            let t = s.steps;
            let step_size = (self.lr / (1.0 - BETA1.powi(t))) as f32;
            let bc2_sqrt = (1.0 - BETA2.powi(t)).sqrt() as f32;
            let n = s.m.len();
            // SAFETY: the parameter was checked in `new` to be a contiguous f32 CPU tensor of
            // `n` elements, so its data pointer addresses `n` valid floats. It is a leaf that
            // no other tensor views while the step runs (the step runs between backward
            // passes, on this thread), and a gradient never shares its parameter's storage,
            // so this slice and the gradient's do not overlap.
            let p = unsafe { std::slice::from_raw_parts_mut(s.param.data_ptr() as *mut f32, n) };
            fused(p, floats(&grad, n), &mut s.m, &mut s.v, Coefs { scale, decay, step_size, bc2_sqrt });
        }
    }
}

impl Slot {
    /// The parameter's gradient as a contiguous f32 tensor of its size, or None before any.
    fn grad(&self) -> Option<Tensor> {
        let grad = self.param.grad();
        if !grad.defined() {
            return None;
        }
        let grad = if grad.is_contiguous() { grad } else { grad.contiguous() };
        assert_eq!(grad.kind(), Kind::Float, "fused Adam: gradient of kind {:?}", grad.kind());
        assert_eq!(grad.numel(), self.m.len(), "fused Adam: gradient and parameter sizes differ");
        Some(grad)
    }
}

/// The `n` values of a gradient from [`Slot::grad`].
fn floats(grad: &Tensor, n: usize) -> &[f32] {
    assert!(grad.device() == Device::Cpu && grad.numel() == n, "fused Adam: gradient off the CPU or of another size");
    // SAFETY: a contiguous f32 CPU tensor of `n` elements (checked in `Slot::grad` and above);
    // the slice borrows the tensor handle, which keeps the storage alive.
    unsafe { std::slice::from_raw_parts(grad.data_ptr() as *const f32, n) }
}

/// PyTorch's single-tensor Adam for one tensor: m <- m + (1 - b1) (g - m) (its `lerp_`),
/// v <- b2 v + (1 - b2) g^2, p <- p - step_size m / (sqrt(v) / sqrt(1 - b2^t) + eps), kept out
/// of the subnormal range, where every float operation on this machine costs about twenty
/// times more (measured: libtorch's Adam on the twin critics took 1.5 ms a step, most of it
/// there). Gradients below 1e-17 do not enter v (their squares would be subnormal), moments
/// below 1e-30 are zero (the step they would make is below 1e-25 at lr 3e-4, beneath the
/// rounding of any weight above 1e-18), and the step divides before it scales.
fn fused(p: &mut [f32], g: &[f32], m: &mut [f32], v: &mut [f32], c: Coefs) {
    let (b1c, b2, b2c, eps) = ((1.0 - BETA1) as f32, BETA2 as f32, (1.0 - BETA2) as f32, EPS as f32);
    let Coefs { scale, decay, step_size, bc2_sqrt } = c;
    for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
        let g = g * scale;
        let g = if g.abs() < f32::MIN_POSITIVE { 0.0 } else { g };
        let gs = if g.abs() < 1e-17 { 0.0 } else { g };
        let mm = *m + b1c * (g - *m);
        *m = if mm.abs() < TINY { 0.0 } else { mm };
        let vv = b2 * *v + b2c * gs * gs;
        *v = if vv < TINY { 0.0 } else { vv };
        *p = *p * decay - *m / (v.sqrt() / bc2_sqrt + eps) * step_size;
    }
}

/// The per-step factors of [`fused`]: gradient scale (clipping), weight decay factor
/// 1 - lr wd, lr / (1 - b1^t), sqrt(1 - b2^t).
#[derive(Clone, Copy)]
struct Coefs {
    scale: f32,
    decay: f32,
    step_size: f32,
    bc2_sqrt: f32,
}

/// Moments below this are zero (see [`fused`]).
const TINY: f32 = 1e-30;

#[cfg(test)]
mod tests {
    use super::*;

    fn start() -> (nn::VarStore, Tensor) {
        let vs = nn::VarStore::new(Device::Cpu);
        let mut w = vs.root().var("w", &[7, 5], nn::Init::Const(0.0));
        tch::no_grad(|| w.copy_(&(Tensor::arange(35, (Kind::Float, Device::Cpu)).view([7, 5]) * 0.1 - 1.0)));
        (vs, w)
    }

    fn loss(w: &Tensor) -> Tensor {
        let x = Tensor::arange(5, (Kind::Float, Device::Cpu)).view([5, 1]) * 0.3;
        (w.matmul(&x).sin() + w.pow_tensor_scalar(2)).sum(Kind::Float)
    }

    /// The fused step follows libtorch's Adam to float rounding over many steps.
    #[test]
    fn fused_adam_follows_libtorch_adam() {
        let ((vs_a, w_a), (vs_b, w_b)) = (start(), start());
        let mut ours = Adam::new(&vs_a, 1e-2).unwrap();
        let mut theirs = nn::Adam::default().build(&vs_b, 1e-2).unwrap();
        for _ in 0..200 {
            ours.backward_step(&loss(&w_a));
            theirs.backward_step(&loss(&w_b));
        }
        let diff = (&w_a - &w_b).abs().max().double_value(&[]);
        assert!(diff < 1e-5, "largest difference {diff}");
        let moved = (&w_a - start().1).abs().max().double_value(&[]);
        assert!(moved > 0.1, "the weights moved by only {moved}");
    }

    /// AdamW with gradient-norm clipping and a changing learning rate follows libtorch's AdamW
    /// with tch's clipping; the clip is active (the gradient norm is above it).
    #[test]
    fn fused_adamw_with_clipping_follows_libtorch() {
        let ((vs_a, w_a), (vs_b, w_b)) = (start(), start());
        let mut ours = Adam::adamw(&vs_a, 1e-2, 0.1).unwrap();
        let mut theirs = nn::AdamW::default().wd(0.1).build(&vs_b, 1e-2).unwrap();
        let (_, w) = start();
        loss(&w).backward();
        assert!(w.grad().norm().double_value(&[]) > 1.0, "the clip would not act");
        for step in 0..200 {
            let lr = 1e-2 * ((step + 1) as f64 / 50.0).min(1.0);
            ours.set_lr(lr);
            theirs.set_lr(lr);
            ours.backward_step_clip_norm(&loss(&w_a), 0.25);
            theirs.backward_step_clip_norm(&loss(&w_b), 0.25);
        }
        let diff = (&w_a - &w_b).abs().max().double_value(&[]);
        // Near the optimum the clipped steps change sign from step to step, which amplifies the
        // rounding of the norm (summed in f64 here, in f32 there); a missing decay or clip
        // would differ by the order of lr x steps, 1e-2 and more.
        assert!(diff < 1e-4, "largest difference {diff}");
        let moved = (&w_a - start().1).abs().max().double_value(&[]);
        assert!(moved > 0.1, "the weights moved by only {moved}");
    }
}
