//! The Decision Transformer of one vehicle (paper section V-C, eqs 34-37; Chen et al. 2021).
//! A trajectory is a sequence of tokens (return-to-go, state, action) per step, each embedded
//! by its own linear map plus a learned timestep embedding; a causal GPT of `layers` blocks
//! reads the last K steps (3K tokens) and predicts each action from its state token. The loss
//! (eq 37) is the mean squared error of the predicted actions over real positions only: a
//! segment shorter than K is padded on the left, and padding is masked out of attention and
//! loss. Observations are normalised with statistics stored in the model, returns-to-go
//! divided by `rtg_scale`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use crate::offline::{LossCurve, Normaliser, OfflineData};

/// The GELU of the blocks' MLP: GPT-2's tanh approximation (the default, as the Decision
/// Transformer's GPT-2 has it) or the exact one, 0.5 x (1 + erf(x / sqrt 2)). The two differ
/// by less than 1e-3 everywhere; in the reproducible numeric mode (ATen's baseline kernels)
/// the tanh one costs about a third of a training step at the quick profile's size
/// (`cargo bench -p mmots-learn --bench dt -- step_quick`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gelu {
    /// 0.5 x (1 + tanh(sqrt(2 / pi) (x + 0.044715 x^3))).
    #[default]
    Tanh,
    /// 0.5 x (1 + erf(x / sqrt 2)).
    Exact,
}

impl Gelu {
    /// Whether it is the default (left out of a model card, so that cards of before read and
    /// write the same).
    pub fn is_tanh(&self) -> bool {
        *self == Gelu::Tanh
    }

    /// libtorch's name of it.
    fn approximate(self) -> &'static str {
        match self {
            Gelu::Tanh => "tanh",
            Gelu::Exact => "none",
        }
    }
}

/// Settings of a Decision Transformer (the defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DtConfig {
    /// Context length K in steps (20).
    pub context: i64,
    /// Embedding width (128).
    pub width: i64,
    /// Transformer blocks (3).
    pub layers: i64,
    /// Attention heads (1).
    pub heads: i64,
    /// Dropout (0.1).
    pub dropout: f64,
    /// AdamW learning rate (1e-4).
    pub lr: f64,
    /// AdamW weight decay (1e-4).
    pub weight_decay: f64,
    /// Linear learning-rate warm-up steps.
    pub warmup: u32,
    /// Gradient-norm clip (0.25).
    pub clip: f64,
    /// Batch size in segments (64).
    pub batch: usize,
    /// Gradient steps.
    pub steps: u32,
    /// Returns-to-go are divided by this.
    pub rtg_scale: f64,
    /// Largest timestep the embedding knows (later steps use the last entry).
    pub max_timestep: i64,
    /// The blocks' GELU.
    #[serde(default, skip_serializing_if = "Gelu::is_tanh")]
    pub gelu: Gelu,
}

impl Default for DtConfig {
    fn default() -> Self {
        Self {
            context: 20,
            width: 128,
            layers: 3,
            heads: 1,
            dropout: 0.1,
            lr: 1e-4,
            weight_decay: 1e-4,
            warmup: 1000,
            clip: 0.25,
            batch: 64,
            steps: 5000,
            rtg_scale: 1000.0,
            max_timestep: 6000,
            gelu: Gelu::Tanh,
        }
    }
}

struct Block {
    ln1: nn::LayerNorm,
    qkv: nn::Linear,
    proj: nn::Linear,
    ln2: nn::LayerNorm,
    fc: nn::Linear,
    out: nn::Linear,
}

/// The network of one vehicle's Decision Transformer.
pub struct DecisionTransformer {
    /// Its settings.
    pub cfg: DtConfig,
    obs_dim: i64,
    act_dim: i64,
    vs: nn::VarStore,
    embed_t: nn::Embedding,
    embed_r: nn::Linear,
    embed_s: nn::Linear,
    embed_a: nn::Linear,
    ln_in: nn::LayerNorm,
    blocks: Vec<Block>,
    ln_out: nn::LayerNorm,
    head: nn::Linear,
    /// Observation normaliser.
    pub norm: Normaliser,
}

/// A batch of segments: returns-to-go [B, K, 1], states [B, K, d], actions [B, K, A],
/// timesteps [B, K] and the mask of real positions [B, K].
pub struct Segments {
    /// Scaled returns-to-go.
    pub rtg: Tensor,
    /// Normalised states.
    pub obs: Tensor,
    /// Actions.
    pub act: Tensor,
    /// Timesteps (int64).
    pub t: Tensor,
    /// 1 at real positions, 0 at padding.
    pub mask: Tensor,
}

impl DecisionTransformer {
    /// Fresh network (seed torch first for reproducible weights).
    pub fn new(obs_dim: usize, act_dim: usize, cfg: DtConfig, norm: Normaliser) -> Self {
        crate::draw(|| Self::build(obs_dim, act_dim, cfg, norm, false))
    }

    fn build(obs_dim: usize, act_dim: usize, cfg: DtConfig, norm: Normaliser, zeros: bool) -> Self {
        let lc = || crate::linear_config(zeros);
        let vs = nn::VarStore::new(tch::Device::Cpu);
        let p = vs.root();
        let (h, d, a) = (cfg.width, obs_dim as i64, act_dim as i64);
        let lin = |name: &str, i: i64, o: i64| nn::linear(&p / name, i, o, lc());
        let ln = |name: &str| nn::layer_norm(&p / name, vec![h], Default::default());
        let blocks = (0..cfg.layers)
            .map(|k| {
                let q = &p / format!("block{k}");
                Block {
                    ln1: nn::layer_norm(&q / "ln1", vec![h], Default::default()),
                    qkv: nn::linear(&q / "qkv", h, 3 * h, lc()),
                    proj: nn::linear(&q / "proj", h, h, lc()),
                    ln2: nn::layer_norm(&q / "ln2", vec![h], Default::default()),
                    fc: nn::linear(&q / "fc", h, 4 * h, lc()),
                    out: nn::linear(&q / "out", 4 * h, h, lc()),
                }
            })
            .collect();
        Self {
            cfg,
            obs_dim: d,
            act_dim: a,
            embed_t: nn::embedding(
                &p / "embed_t",
                cfg.max_timestep + 1,
                h,
                if zeros {
                    nn::EmbeddingConfig { ws_init: nn::Init::Const(0.0), ..Default::default() }
                } else {
                    Default::default()
                },
            ),
            embed_r: lin("embed_r", 1, h),
            embed_s: lin("embed_s", d, h),
            embed_a: lin("embed_a", a, h),
            ln_in: ln("ln_in"),
            blocks,
            ln_out: ln("ln_out"),
            head: lin("head", h, a),
            norm,
            vs,
        }
    }

    /// Predicted actions [B, K, A] for a batch of segments (eq 36).
    pub fn forward(&self, s: &Segments, train: bool) -> Tensor {
        self.forward_with(s, train, false)
    }

    /// [`Self::forward`], computing every token through the last block when `full`. By default
    /// the last block computes queries, the attention output and the MLP for the state tokens
    /// only, since only they are read (the return and action tokens of the last block feed
    /// nothing): the same function, in a fifth less time (`benches/dt.rs`).
    // `x = x + ...` on purpose: tch's `+=` adds in place, which would overwrite a tensor that
    // autograd saved for the backward pass.
    #[allow(clippy::assign_op_pattern)]
    pub fn forward_with(&self, s: &Segments, train: bool, full: bool) -> Tensor {
        let (b, k) = (s.obs.size()[0], s.obs.size()[1]);
        let h = self.cfg.width;
        let p = self.cfg.dropout;
        let te = self.embed_t.forward(&s.t.clamp(0, self.cfg.max_timestep));
        let r = self.embed_r.forward(&s.rtg) + &te;
        let st = self.embed_s.forward(&s.obs) + &te;
        let ac = self.embed_a.forward(&s.act) + &te;
        // (R_1, s_1, a_1, R_2, ...): [B, K, 3, h] -> [B, 3K, h].
        let x = Tensor::stack(&[r, st, ac], 2).reshape([b, 3 * k, h]);
        let mut x = crate::dropout(self.ln_in.forward(&x), p, train);
        // Causal mask and key padding, as one additive mask [B, 1, 3K, 3K].
        let keys = s.mask.unsqueeze(2).expand([b, k, 3], false).reshape([b, 1, 1, 3 * k]);
        let causal = Tensor::ones([3 * k, 3 * k], (Kind::Float, tch::Device::Cpu)).tril(0).view([1, 1, 3 * k, 3 * k]);
        let bias = (causal * keys - 1.0) * 1e9;
        let nh = self.cfg.heads;
        let hd = h / nh;
        let scale = 1.0 / (hd as f64).sqrt();
        let n = self.blocks.len();
        for (i, blk) in self.blocks.iter().enumerate() {
            let y = blk.ln1.forward(&x);
            if i + 1 == n && !full {
                // Keys and values of every token, queries of the state tokens only.
                let (w, bi) = (&blk.qkv.ws, blk.qkv.bs.as_ref().expect("qkv has a bias"));
                let kv = y.matmul(&w.narrow(0, h, 2 * h).tr()) + bi.narrow(0, h, 2 * h);
                let kv = kv.view([b, 3 * k, 2, nh, hd]).permute([2, 0, 3, 1, 4]);
                let ys = y.view([b, k, 3, h]).select(2, 1);
                let q = (ys.matmul(&w.narrow(0, 0, h).tr()) + bi.narrow(0, 0, h)).view([b, k, nh, hd]).transpose(1, 2);
                let bias_s = bias.view([b, 1, k, 3, 3 * k]).select(3, 1);
                let att = q.matmul(&kv.get(0).transpose(-2, -1)) * scale + bias_s;
                let att = crate::dropout(att.softmax(-1, Kind::Float), p, train);
                let y = att.matmul(&kv.get(1)).transpose(1, 2).reshape([b, k, h]);
                let xs = x.view([b, k, 3, h]).select(2, 1) + crate::dropout(blk.proj.forward(&y), p, train);
                let y = blk.out.forward(&blk.fc.forward(&blk.ln2.forward(&xs)).gelu(self.cfg.gelu.approximate()));
                let xs = xs + crate::dropout(y, p, train);
                return self.head.forward(&self.ln_out.forward(&xs)).tanh();
            }
            let qkv = blk.qkv.forward(&y).view([b, 3 * k, 3, nh, hd]).permute([2, 0, 3, 1, 4]);
            let att = qkv.get(0).matmul(&qkv.get(1).transpose(-2, -1)) * scale + &bias;
            let att = crate::dropout(att.softmax(-1, Kind::Float), p, train);
            let y = att.matmul(&qkv.get(2)).permute([0, 2, 1, 3]).reshape([b, 3 * k, h]);
            x = x + crate::dropout(blk.proj.forward(&y), p, train);
            let y = blk.out.forward(&blk.fc.forward(&blk.ln2.forward(&x)).gelu(self.cfg.gelu.approximate()));
            x = x + crate::dropout(y, p, train);
        }
        let x = self.ln_out.forward(&x).view([b, k, 3, h]).select(2, 1);
        self.head.forward(&x).tanh()
    }

    /// Eq 37: mean squared action error over the real positions.
    pub fn loss(&self, s: &Segments, train: bool) -> Tensor {
        self.loss_with(s, train, false)
    }

    fn loss_with(&self, s: &Segments, train: bool, full: bool) -> Tensor {
        let pred = self.forward_with(s, train, full);
        let err = (pred - &s.act).pow_tensor_scalar(2).sum_dim_intlist([2i64].as_slice(), false, Kind::Float);
        (err * &s.mask).sum(Kind::Float) / (s.mask.sum(Kind::Float) * self.act_dim as f64)
    }

    /// Train on `data` (torch seeded with `seed`, single thread); returns the model and its
    /// loss curve every 50 steps (Fig 8). `progress` sees (step, loss, the network) every 50
    /// steps, so that a caller can keep candidates (`select` of the `offline` stage).
    pub fn train(
        data: &OfflineData,
        cfg: &DtConfig,
        seed: u64,
        progress: impl FnMut(u32, f64, &Self) -> Result<(), String>,
    ) -> Result<(Self, LossCurve), String> {
        crate::seeded(seed, || Self::train_seeded(data, cfg, seed, progress))
    }

    fn train_seeded(
        data: &OfflineData,
        cfg: &DtConfig,
        seed: u64,
        mut progress: impl FnMut(u32, f64, &Self) -> Result<(), String>,
    ) -> Result<(Self, LossCurve), String> {
        let dt = Self::new(data.obs_dim, data.act_dim, *cfg, data.normaliser());
        let mut opt = crate::optim::Adam::adamw(&dt.vs, cfg.lr, cfg.weight_decay).map_err(|e| e.to_string())?;
        let mut sampler = SegmentSampler::new(data, &dt.norm, cfg.context as usize, cfg.rtg_scale, seed)?;
        let mut curve = LossCurve::default();
        let mut acc = (0.0, 0);
        for step in 0..cfg.steps {
            opt.set_lr(cfg.lr * ((step + 1) as f64 / cfg.warmup.max(1) as f64).min(1.0));
            let seg = sampler.sample(cfg.batch);
            let loss = dt.loss(&seg, true);
            opt.backward_step_clip_norm(&loss, cfg.clip);
            let l = loss.double_value(&[]);
            curve.push(step + 1, l, 50, &mut acc);
            if (step + 1) % 50 == 0 {
                progress(step + 1, l, &dt)?;
            }
        }
        Ok((dt, curve))
    }

    /// One training step on a sampled batch (for benchmarks): returns the loss.
    pub fn step(&self, opt: &mut crate::optim::Adam, seg: &Segments) -> f64 {
        self.step_with(opt, seg, false)
    }

    /// [`Self::step`] with every token through the last block when `full`.
    pub fn step_with(&self, opt: &mut crate::optim::Adam, seg: &Segments, full: bool) -> f64 {
        let loss = self.loss_with(seg, true, full);
        opt.backward_step_clip_norm(&loss, self.cfg.clip);
        loss.double_value(&[])
    }

    /// An AdamW optimiser of this network with its settings (the fused one of
    /// [`crate::optim`]).
    pub fn optimizer(&self) -> Result<crate::optim::Adam, tch::TchError> {
        crate::optim::Adam::adamw(&self.vs, self.cfg.lr, self.cfg.weight_decay)
    }

    /// Load weights saved by [`Network::save`](crate::Network::save).
    pub fn load(
        path: &std::path::Path,
        obs_dim: usize,
        act_dim: usize,
        cfg: DtConfig,
        norm: Normaliser,
    ) -> Result<Self, tch::TchError> {
        let mut dt = Self::build(obs_dim, act_dim, cfg, norm, true);
        crate::Network::fill_from(&mut dt, path)?;
        Ok(dt)
    }
}

/// Draws training segments: a trajectory with probability proportional to its length, then a
/// start uniformly within it; the segment runs for up to K steps and is padded on the left.
pub struct SegmentSampler {
    trajs: Vec<(Vec<f32>, Vec<f32>, Vec<f32>)>,
    cum: Vec<usize>,
    obs_dim: usize,
    act_dim: usize,
    k: usize,
    rng: ChaCha8Rng,
}

impl SegmentSampler {
    /// Over `data`, with observations normalised by `norm` and returns-to-go divided by
    /// `rtg_scale`.
    pub fn new(data: &OfflineData, norm: &Normaliser, k: usize, rtg_scale: f64, seed: u64) -> Result<Self, String> {
        let d = data.obs_dim;
        let mut trajs = Vec::new();
        let mut cum = Vec::new();
        let mut total = 0;
        for t in data.trajectories.iter().filter(|t| !t.is_empty()) {
            let mut obs = t.obs.clone();
            for o in obs.chunks_exact_mut(d) {
                norm.apply(o);
            }
            let rtg = t.rtg.iter().map(|&r| (r as f64 / rtg_scale) as f32).collect();
            trajs.push((obs, t.act.clone(), rtg));
            total += t.len();
            cum.push(total);
        }
        if total == 0 {
            return Err("the data set has no step".into());
        }
        Ok(Self { trajs, cum, obs_dim: d, act_dim: data.act_dim, k, rng: ChaCha8Rng::seed_from_u64(seed) })
    }

    /// `n` segments.
    pub fn sample(&mut self, n: usize) -> Segments {
        let (d, a, k) = (self.obs_dim, self.act_dim, self.k);
        let mut rtg = vec![0f32; n * k];
        let mut obs = vec![0f32; n * k * d];
        let mut act = vec![0f32; n * k * a];
        let mut ts = vec![0i64; n * k];
        let mut mask = vec![0f32; n * k];
        let total = *self.cum.last().expect("not empty");
        for j in 0..n {
            let pick = self.rng.random_range(0..total);
            let ti = self.cum.partition_point(|&c| c <= pick);
            let (o, ac, r) = &self.trajs[ti];
            let len = r.len();
            let start = self.rng.random_range(0..len);
            let m = (len - start).min(k);
            let pad = k - m;
            for i in 0..m {
                let (src, dst) = (start + i, j * k + pad + i);
                rtg[dst] = r[src];
                obs[dst * d..(dst + 1) * d].copy_from_slice(&o[src * d..(src + 1) * d]);
                act[dst * a..(dst + 1) * a].copy_from_slice(&ac[src * a..(src + 1) * a]);
                ts[dst] = src as i64;
                mask[dst] = 1.0;
            }
        }
        let (n, k) = (n as i64, k as i64);
        Segments {
            rtg: Tensor::from_slice(&rtg).view([n, k, 1]),
            obs: Tensor::from_slice(&obs).view([n, k, d as i64]),
            act: Tensor::from_slice(&act).view([n, k, a as i64]),
            t: Tensor::from_slice(&ts).view([n, k]),
            mask: Tensor::from_slice(&mask).view([n, k]),
        }
    }
}

/// Acting with a Decision Transformer (eq 36 at test time): it keeps the last K steps and
/// conditions on a target return that falls by each reward received.
pub struct DtActor {
    dt: DecisionTransformer,
    state: DtState,
}

impl DtActor {
    /// An actor conditioned on `target` (unscaled).
    pub fn new(dt: DecisionTransformer, target: f64) -> Self {
        let state = DtState::new(&dt, target);
        Self { dt, state }
    }

    /// Start a new episode.
    pub fn reset(&mut self) {
        self.state.reset();
    }

    /// The action for the raw observation `obs`, after `reward` was received for the previous
    /// action (0 at the first step).
    pub fn act(&mut self, obs: &[f32], reward: f64) -> Vec<f32> {
        let row = self.state.push(&self.dt, obs, reward);
        let a = self.dt.act_rows(std::slice::from_ref(&row)).swap_remove(0);
        self.state.record(&a);
        a
    }
}

/// One vehicle's context for acting with a shared Decision Transformer: its last K steps and
/// the return still to come. [`DtState::push`] gives the row to compute (with any other
/// vehicles' rows, in one [`DecisionTransformer::act_rows`]), [`DtState::record`] keeps the
/// action computed for it.
#[derive(Debug, Clone)]
pub struct DtState {
    target: f64,
    rtg: f64,
    hist: std::collections::VecDeque<(f32, Vec<f32>, Vec<f32>, i64)>,
    t: i64,
}

/// One context as the network reads it: K steps, left-padded, with the padding masked.
#[derive(Debug, Clone)]
pub struct DtRow {
    rtg: Vec<f32>,
    obs: Vec<f32>,
    act: Vec<f32>,
    ts: Vec<i64>,
    mask: Vec<f32>,
}

impl DtState {
    /// A fresh context conditioned on `target` (unscaled).
    pub fn new(_dt: &DecisionTransformer, target: f64) -> Self {
        Self { target, rtg: target, hist: Default::default(), t: 0 }
    }

    /// Start a new episode.
    pub fn reset(&mut self) {
        self.rtg = self.target;
        self.hist.clear();
        self.t = 0;
    }

    /// Take in the raw observation `obs` after `reward` was received for the previous action
    /// (0 at the first step); the row whose last position's action is wanted.
    pub fn push(&mut self, dt: &DecisionTransformer, obs: &[f32], reward: f64) -> DtRow {
        if self.t > 0 {
            self.rtg -= reward;
        }
        let mut o = obs.to_vec();
        dt.norm.apply(&mut o);
        let a = dt.act_dim as usize;
        let k = dt.cfg.context as usize;
        if self.hist.len() == k {
            self.hist.pop_front();
        }
        self.hist.push_back(((self.rtg / dt.cfg.rtg_scale) as f32, o, vec![0.0; a], self.t));
        let d = dt.obs_dim as usize;
        let pad = k - self.hist.len();
        let mut row = DtRow {
            rtg: vec![0f32; k],
            obs: vec![0f32; k * d],
            act: vec![0f32; k * a],
            ts: vec![0i64; k],
            mask: vec![0f32; k],
        };
        for (i, (r, s, ac, t)) in self.hist.iter().enumerate() {
            let p = pad + i;
            row.rtg[p] = *r;
            row.obs[p * d..(p + 1) * d].copy_from_slice(s);
            row.act[p * a..(p + 1) * a].copy_from_slice(ac);
            row.ts[p] = *t;
            row.mask[p] = 1.0;
        }
        row
    }

    /// Keep the action computed for the last pushed step.
    pub fn record(&mut self, action: &[f32]) {
        self.hist.back_mut().expect("a step was pushed").2 = action.to_vec();
        self.t += 1;
    }
}

impl DecisionTransformer {
    /// The action at the last position of each row, all rows in one forward pass (eq 36).
    pub fn act_rows(&self, rows: &[DtRow]) -> Vec<Vec<f32>> {
        let (b, k) = (rows.len() as i64, self.cfg.context);
        let (d, a) = (self.obs_dim, self.act_dim);
        let cat_f = |f: fn(&DtRow) -> &Vec<f32>| rows.iter().flat_map(|r| f(r).iter().copied()).collect::<Vec<f32>>();
        let ts: Vec<i64> = rows.iter().flat_map(|r| r.ts.iter().copied()).collect();
        let seg = Segments {
            rtg: Tensor::from_slice(&cat_f(|r| &r.rtg)).view([b, k, 1]),
            obs: Tensor::from_slice(&cat_f(|r| &r.obs)).view([b, k, d]),
            act: Tensor::from_slice(&cat_f(|r| &r.act)).view([b, k, a]),
            t: Tensor::from_slice(&ts).view([b, k]),
            mask: Tensor::from_slice(&cat_f(|r| &r.mask)).view([b, k]),
        };
        let out = tch::no_grad(|| self.forward(&seg, false));
        let last = out.select(1, k - 1).contiguous();
        let flat: Vec<f32> = Vec::try_from(last.view([-1])).expect("float tensor");
        flat.chunks(a as usize).map(<[f32]>::to_vec).collect()
    }
}

impl crate::Network for DecisionTransformer {
    fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }
    fn var_store_mut(&mut self) -> &mut nn::VarStore {
        &mut self.vs
    }
}
