//! TR²-GPT2: plan tokens then k student frames through pre-LN GPT-2 blocks
//! (causal + key mask, no positional embeddings), with an exact prefix cache.
//!
//! Because the plan comes first under a causal mask, each layer's plan keys and
//! values depend on the plan alone. [`Gpt2::prefill`] computes them once per
//! plan; [`Gpt2::step`] then runs only the k student tokens against them. The
//! same `step` serves training, where one prefix per distinct plan is shared by
//! every sample of a minibatch that follows that plan (gradients flow through
//! the shared prefix into the plan encoder and the blocks).

use burn::module::Module;
use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::activation::{gelu, sigmoid, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};

use super::{Activation, InputNorm, ModelConfig};

/// Additive attention bias of masked keys: exp underflows to exactly 0 in f32.
const MASKED: f32 = -1.0e9;

/// One pre-LN GPT-2 block: `x + attn(ln1(x))`, then `x + mlp(ln2(x))`.
#[derive(Module, Debug)]
pub struct Block {
    ln1: LayerNorm,
    qkv: Linear,
    proj: Linear,
    ln2: LayerNorm,
    fc: Linear,
    fc_out: Linear,
    heads: usize,
    #[module(skip)]
    activation: Activation,
}

impl Block {
    fn new(e: usize, heads: usize, activation: Activation, device: &Device) -> Self {
        Self {
            ln1: LayerNormConfig::new(e).with_epsilon(1e-5).init(device),
            qkv: LinearConfig::new(e, 3 * e).init(device),
            proj: LinearConfig::new(e, e).init(device),
            ln2: LayerNormConfig::new(e).with_epsilon(1e-5).init(device),
            fc: LinearConfig::new(e, 4 * e).init(device),
            fc_out: LinearConfig::new(4 * e, e).init(device),
            heads,
            activation,
        }
    }

    /// Splits `[B, T, E]` into per-head queries, keys and values `[B, H, T, E/H]`.
    ///
    /// The fused `qkv` weight is sliced, not its output: three `[E, E]` products on the flattened
    /// tokens cost what one `[E, 3E]` does, and the backward pass then slices the small weight
    /// instead of padding each output's gradient back to `3E` columns.
    fn qkv(&self, x: Tensor<3>) -> [Tensor<4>; 3] {
        let [b, t, e] = x.dims();
        let hd = e / self.heads;
        let x = self.ln1.forward(x).reshape([b * t, e]);
        let (w, bias) = (self.qkv.weight.val(), self.qkv.bias.as_ref().map(|b| b.val()));
        [0, 1, 2].map(|i| {
            let mut y = x.clone().matmul(w.clone().narrow(1, i * e, e));
            if let Some(bias) = &bias {
                y = y + bias.clone().narrow(0, i * e, e).unsqueeze_dim(0);
            }
            y.reshape([b, t, self.heads, hd]).swap_dims(1, 2)
        })
    }

    /// Attention of `q [B, H, Tq, hd]` over `k, v [B, H, Tk, hd]` with additive `bias [B, 1, Tq, Tk]`.
    /// Returns the output `[B, Tq, E]` and the weights `[B, H, Tq, Tk]`.
    fn attend(&self, q: Tensor<4>, k: Tensor<4>, v: Tensor<4>, bias: Tensor<4>) -> (Tensor<3>, Tensor<4>) {
        let [b, h, tq, hd] = q.dims();
        let scores = q.matmul(k.swap_dims(2, 3)).div_scalar((hd as f32).sqrt()) + bias;
        let weights = softmax(scores, 3);
        let out = weights.clone().matmul(v).swap_dims(1, 2).reshape([b, tq, h * hd]);
        (linear(&self.proj, out), weights)
    }

    /// Student attention when samples share plans: queries `q [N, H, k, hd]` over their plan's
    /// cached `kc, vc [U, H, L, hd]` and their own student keys `ks, vs [N, H, k, hd]`.
    /// `bias` is `[N, 1, k, L + k]`. Returns the output `[N, k, E]` and weights `[N, H, k, L + k]`.
    ///
    /// Rather than copying each plan's keys to every sample that follows it (a large gather,
    /// and a larger scatter in the backward pass), the queries are grouped by plan, so each
    /// plan's keys meet all of its samples' queries in one matmul; only queries, scores and
    /// weights (far smaller than the keys) move between layouts.
    fn attend_grouped(
        &self,
        q: Tensor<4>,
        kv: [Tensor<4>; 4],
        bias: Tensor<4>,
        groups: &Groups,
    ) -> (Tensor<3>, Tensor<4>) {
        let [kc, vc, ks, vs] = kv;
        let [n, h, k, hd] = q.dims();
        let [u, _, l, _] = kc.dims();
        let w = groups.width;
        let qg = groups.group(q.clone()).reshape([u, w, h, k, hd]).swap_dims(1, 2).reshape([u, h, w * k, hd]);
        let plan_scores = qg.matmul(kc.swap_dims(2, 3)).reshape([u, h, w, k, l]).swap_dims(1, 2);
        let plan_scores: Tensor<4> = groups.ungroup(plan_scores.reshape([u * w, h * k * l])).reshape([n, h, k, l]);
        // Each sample's k×k block against its own frames, as broadcast products (tiny per sample).
        let own_scores: Tensor<4> =
            (q.reshape([n, h, k, 1, hd]) * ks.reshape([n, h, 1, k, hd])).sum_dim(4).reshape([n, h, k, k]);
        let scores = Tensor::cat(vec![plan_scores, own_scores], 3).div_scalar((hd as f32).sqrt()) + bias;
        let weights = softmax(scores, 3);
        let wp = groups.group(weights.clone().narrow(3, 0, l)).reshape([u, w, h, k, l]).swap_dims(1, 2).reshape([
            u,
            h,
            w * k,
            l,
        ]);
        let out_plan = wp.matmul(vc).reshape([u, h, w, k, hd]).swap_dims(1, 2).reshape([u * w, h * k * hd]);
        let out_plan: Tensor<4> = groups.ungroup(out_plan).reshape([n, h, k, hd]);
        let wo = weights.clone().narrow(3, l, k);
        let out_own: Tensor<4> =
            (wo.reshape([n, h, k, k, 1]) * vs.reshape([n, h, 1, k, hd])).sum_dim(3).reshape([n, h, k, hd]);
        let out = (out_plan + out_own).swap_dims(1, 2).reshape([n, k, h * hd]);
        (linear(&self.proj, out), weights)
    }

    fn mlp(&self, x: Tensor<3>) -> Tensor<3> {
        let h = linear(&self.fc, self.ln2.forward(x));
        let h = match self.activation {
            Activation::GeluErf => gelu(h),
            Activation::GeluNew => gelu_new(h),
        };
        linear(&self.fc_out, h)
    }
}

/// HF's `gelu_new` as `x·σ(2·√(2/π)·(x + 0.044715x³))`, since `(1 + tanh z)/2 = σ(2z)`.
pub fn gelu_new<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    const A: f32 = 1.595_769; // 2·√(2/π)
    const B: f32 = 0.071_354_8; // 2·√(2/π)·0.044715
    let z = x.clone() * (x.clone().powi_scalar(2) * B + A);
    x * sigmoid(z)
}

/// `layer` applied to every token of `[B, T, I]`, as one `[B·T, I]` product: burn multiplies a
/// 3-D input by a 2-D weight as B separate small products.
fn linear(layer: &Linear, x: Tensor<3>) -> Tensor<3> {
    let [b, t, i] = x.dims();
    let y = layer.forward(x.reshape([b * t, i]));
    let o = y.dims()[1];
    y.reshape([b, t, o])
}

/// The plan tokens of a batch: `U` distinct plans, padded to the longest of them.
#[derive(Clone, Debug)]
pub struct PlanBatch {
    /// `[U, L, P]` token values.
    pub values: Tensor<3>,
    /// `[U, L]` timestep ids.
    pub timesteps: Tensor<2, Int>,
    /// Valid length of each plan (the first `len` tokens are valid).
    pub lens: Vec<usize>,
}

impl PlanBatch {
    /// Packs plans (each a list of `P`-dim states) into one right-padded batch of length
    /// `max(pad_to, longest plan)`; `pad_to = 0` gives a ragged batch padded only to its longest plan.
    pub fn new(plans: &[&[Vec<f32>]], pad_to: usize, device: &Device) -> Self {
        let p = plans.iter().find_map(|pl| pl.first()).map_or(0, Vec::len);
        let l = plans.iter().map(|pl| pl.len()).max().unwrap_or(0).max(pad_to).max(1);
        let mut values = vec![0.0f32; plans.len() * l * p];
        let mut ts = vec![0i64; plans.len() * l];
        for (u, plan) in plans.iter().enumerate() {
            for (i, s) in plan.iter().enumerate() {
                values[(u * l + i) * p..(u * l + i + 1) * p].copy_from_slice(s);
                ts[u * l + i] = i as i64;
            }
        }
        Self {
            values: Tensor::from_data(TensorData::new(values, [plans.len(), l, p]), device),
            timesteps: Tensor::from_data(TensorData::new(ts, [plans.len(), l]), device),
            lens: plans.iter().map(|pl| pl.len()).collect(),
        }
    }

    /// Padded length L.
    pub fn max_len(&self) -> usize {
        self.values.dims()[1]
    }
}

/// Student frames of `N` samples and which plan each one follows.
#[derive(Clone, Debug)]
pub struct FrameBatch {
    /// `[N, k, F]` frames, oldest first.
    pub frames: Tensor<3>,
    /// `[N, k]` validity of each frame (host copy; the last frame is always valid).
    pub mask: Vec<bool>,
    /// `[N]` index into the plan batch of each sample's plan.
    pub plan_of: Vec<usize>,
}

impl FrameBatch {
    /// Packs `N` samples of `k` frames of `F` values each.
    pub fn new(frames: Vec<f32>, mask: Vec<bool>, plan_of: Vec<usize>, k: usize, device: &Device) -> Self {
        let n = plan_of.len();
        let f = frames.len().checked_div(n * k).unwrap_or(0);
        Self { frames: Tensor::from_data(TensorData::new(frames, [n, k, f]), device), mask, plan_of }
    }
}

/// Per-layer plan keys and values `[U, H, L, hd]`: everything the student tokens need of the plan.
#[derive(Clone, Debug)]
pub struct KvCache {
    layers: Vec<(Tensor<4>, Tensor<4>)>,
    lens: Vec<usize>,
}

impl KvCache {
    /// Number of plans cached.
    pub fn plans(&self) -> usize {
        self.lens.len()
    }

    /// Valid length of each cached plan.
    pub fn lens(&self) -> &[usize] {
        &self.lens
    }
}

/// Samples grouped by the plan they follow: group `u` holds slots `u·width .. (u+1)·width`.
struct Groups {
    width: usize,
    /// For each grouped slot, the sample it holds (empty slots repeat a sample and are never read back).
    gather: Tensor<1, Int>,
    /// For each sample, its grouped slot.
    scatter: Tensor<1, Int>,
}

impl Groups {
    fn new(plan_of: &[usize], plans: usize, device: &Device) -> Self {
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); plans];
        for (s, &p) in plan_of.iter().enumerate() {
            members[p].push(s);
        }
        let width = members.iter().map(Vec::len).max().unwrap_or(1).max(1);
        let mut gather = vec![0i64; plans * width];
        let mut scatter = vec![0i64; plan_of.len()];
        for (p, m) in members.iter().enumerate() {
            for (slot, &s) in m.iter().enumerate() {
                gather[p * width + slot] = s as i64;
                scatter[s] = (p * width + slot) as i64;
            }
        }
        Self {
            width,
            gather: Tensor::from_data(TensorData::new(gather, [plans * width]), device),
            scatter: Tensor::from_data(TensorData::new(scatter, [plan_of.len()]), device),
        }
    }

    /// `[N, ...]` per sample → `[U·width, rest]` per grouped slot.
    fn group(&self, x: Tensor<4>) -> Tensor<2> {
        let [n, a, b, c] = x.dims();
        x.reshape([n, a * b * c]).select(0, self.gather.clone())
    }

    /// `[U·width, rest]` per grouped slot → `[N, rest]` per sample.
    fn ungroup(&self, x: Tensor<2>) -> Tensor<2> {
        x.select(0, self.scatter.clone())
    }
}

/// The token embedding shared by the TR² bodies: one Linear per token kind, optional
/// plan timestep embeddings, and a LayerNorm over every token.
#[derive(Module, Debug)]
pub struct TokenEmbed {
    plan_enc: Linear,
    student_enc: Linear,
    timestep: Option<Embedding>,
    ln_embed: LayerNorm,
    #[module(skip)]
    norm: Option<InputNorm>,
}

/// `(x - shift) / scale` over the last axis of `x`.
fn affine(x: Tensor<3>, shift: &[f32], scale: &[f32]) -> Tensor<3> {
    let device = x.device();
    let row =
        |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [shift.len()]), &device).reshape([1, 1, shift.len()]);
    (x - row(shift.to_vec())) * row(scale.iter().map(|s| 1.0 / s).collect())
}

impl TokenEmbed {
    /// Builds the encoders for `cfg`.
    pub fn new(cfg: &ModelConfig, device: &Device) -> Self {
        let e = cfg.embed;
        Self {
            plan_enc: LinearConfig::new(cfg.plan_dim, e).init(device),
            student_enc: LinearConfig::new(cfg.frame_dim(), e).init(device),
            timestep: cfg.timestep_embeddings.then(|| EmbeddingConfig::new(1024, e).init(device)),
            ln_embed: LayerNormConfig::new(e).with_epsilon(1e-5).init(device),
            norm: cfg.input_norm.clone(),
        }
    }

    /// Plan tokens `[U, L, P]`, zero past each plan's length `lens[u]`, and their timestep ids
    /// `[U, L]` → `[U, L, E]`. Past its length a plan still reads as zeros after an input map, as
    /// the reference's padding does (the LSTM runs over its padding).
    pub fn plan(&self, values: Tensor<3>, timesteps: Tensor<2, Int>, lens: &[usize]) -> Tensor<3> {
        let values = match &self.norm {
            Some(n) => {
                let [u, l, _] = values.dims();
                let valid: Vec<f32> = (0..u * l).map(|t| f32::from(u8::from(t % l < lens[t / l]))).collect();
                let valid =
                    Tensor::<1>::from_data(TensorData::new(valid, [u * l]), &values.device()).reshape([u, l, 1]);
                affine(values, &n.plan_shift, &n.plan_scale) * valid
            }
            None => values,
        };
        let mut x = linear(&self.plan_enc, values);
        if let Some(emb) = &self.timestep {
            x = x + emb.forward(timesteps);
        }
        self.ln_embed.forward(x)
    }

    /// Frames `[N, k, F]` → `[N, k, E]`.
    pub fn frames(&self, frames: Tensor<3>) -> Tensor<3> {
        let frames = match &self.norm {
            Some(n) => affine(frames, &n.frame_shift, &n.frame_scale),
            None => frames,
        };
        self.ln_embed.forward(linear(&self.student_enc, frames))
    }
}

/// The transformer body of TR²-GPT2 (actor and critic each own one).
#[derive(Module, Debug)]
pub struct Gpt2 {
    embed: TokenEmbed,
    blocks: Vec<Block>,
    ln_f: LayerNorm,
}

/// Per-layer attention of the last token over all tokens: `[N, H, L + k]` each.
pub type AttentionMaps = Vec<Tensor<3>>;

impl Gpt2 {
    /// Builds the body for `cfg` (weights are then set by the seeded initialiser).
    pub fn new(cfg: &ModelConfig, device: &Device) -> Self {
        let e = cfg.embed;
        Self {
            embed: TokenEmbed::new(cfg, device),
            blocks: (0..cfg.layers).map(|_| Block::new(e, cfg.heads, cfg.activation, device)).collect(),
            ln_f: LayerNormConfig::new(e).with_epsilon(1e-5).init(device),
        }
    }

    /// Runs the plans through every layer and keeps each layer's keys and values.
    /// Input `[U, L, P]`; the cache holds `[U, H, L, hd]` per layer.
    pub fn prefill(&self, plans: &PlanBatch) -> KvCache {
        let device = plans.values.device();
        let [u, l, _] = plans.values.dims();
        // Plan queries see earlier plan keys only, and never padding.
        let mut bias = vec![0.0f32; u * l * l];
        for (p, &len) in plans.lens.iter().enumerate() {
            for i in 0..l {
                for j in 0..l {
                    if j > i || j >= len {
                        bias[(p * l + i) * l + j] = MASKED;
                    }
                }
            }
        }
        let bias: Tensor<4> = Tensor::from_data(TensorData::new(bias, [u, 1, l, l]), &device);
        let mut x = self.embed.plan(plans.values.clone(), plans.timesteps.clone(), &plans.lens);
        let mut layers = Vec::with_capacity(self.blocks.len());
        for (i, block) in self.blocks.iter().enumerate() {
            let [q, k, v] = block.qkv(x.clone());
            layers.push((k.clone(), v.clone()));
            // The last layer's plan outputs feed nothing: only its keys and values are needed.
            if i + 1 < self.blocks.len() {
                let (attn, _) = block.attend(q, k, v, bias.clone());
                x = x + attn;
                x = x.clone() + block.mlp(x);
            }
        }
        KvCache { layers, lens: plans.lens.clone() }
    }

    /// Runs the k student tokens of each sample against its plan's cached prefix.
    /// Frames `[N, k, F]` → the last token's hidden state `[N, E]`, and, if asked,
    /// the last token's attention per layer `[N, H, L + k]`.
    pub fn step(&self, cache: &KvCache, frames: &FrameBatch, attention: bool) -> (Tensor<2>, Option<AttentionMaps>) {
        let device = frames.frames.device();
        let [n, k, _] = frames.frames.dims();
        let l = cache.layers.first().map_or(0, |(kc, _)| kc.dims()[2]);
        let identity = cache.plans() == n && frames.plan_of.iter().enumerate().all(|(i, &p)| i == p);
        let groups = (!identity).then(|| Groups::new(&frames.plan_of, cache.plans(), &device));
        // Student query i sees the valid plan keys, then student keys j <= i that are valid frames.
        let t = l + k;
        let mut bias = vec![0.0f32; n * k * t];
        for s in 0..n {
            let len = cache.lens[frames.plan_of[s]];
            for i in 0..k {
                let row = &mut bias[(s * k + i) * t..(s * k + i + 1) * t];
                for (j, b) in row.iter_mut().enumerate() {
                    let masked = if j < l { j >= len } else { j - l > i || !frames.mask[s * k + (j - l)] };
                    if masked {
                        *b = MASKED;
                    }
                }
            }
        }
        let bias: Tensor<4> = Tensor::from_data(TensorData::new(bias, [n, 1, k, t]), &device);
        let mut x = self.embed.frames(frames.frames.clone());
        let mut maps = attention.then(Vec::new);
        for (block, (kc, vc)) in self.blocks.iter().zip(&cache.layers) {
            let [q, ks, vs] = block.qkv(x.clone());
            let (attn, weights) = match &groups {
                Some(g) => block.attend_grouped(q, [kc.clone(), vc.clone(), ks, vs], bias.clone(), g),
                None => {
                    let keys = Tensor::cat(vec![kc.clone(), ks], 2);
                    let values = Tensor::cat(vec![vc.clone(), vs], 2);
                    block.attend(q, keys, values, bias.clone())
                }
            };
            if let Some(maps) = maps.as_mut() {
                let [_, h, _, _] = weights.dims();
                maps.push(weights.narrow(2, k - 1, 1).reshape([n, h, t]));
            }
            x = x + attn;
            x = x.clone() + block.mlp(x);
        }
        let last = x.narrow(1, k - 1, 1).reshape([n, self.ln_f.gamma.val().dims()[0]]);
        (self.ln_f.forward(last), maps)
    }

    /// The uncached reference: the whole sequence `[plan (L), frames (k)]` of each sample at once,
    /// as the authors' code computes it. Plans `[N, L, P]` (one per sample) → `[N, E]`.
    pub fn forward_full(
        &self,
        plans: &PlanBatch,
        frames: &FrameBatch,
        attention: bool,
    ) -> (Tensor<2>, Option<AttentionMaps>) {
        let device = frames.frames.device();
        let [n, k, _] = frames.frames.dims();
        let l = plans.max_len();
        let t = l + k;
        let mut bias = vec![0.0f32; n * t * t];
        for s in 0..n {
            let len = plans.lens[frames.plan_of[s]];
            for i in 0..t {
                for j in 0..t {
                    let valid = if j < l { j < len } else { frames.mask[s * k + (j - l)] };
                    if j > i || !valid {
                        bias[(s * t + i) * t + j] = MASKED;
                    }
                }
            }
        }
        let bias: Tensor<4> = Tensor::from_data(TensorData::new(bias, [n, 1, t, t]), &device);
        let idx: Vec<i64> = frames.plan_of.iter().map(|&p| p as i64).collect();
        let idx: Tensor<1, Int> = Tensor::from_data(TensorData::new(idx, [n]), &device);
        let plan_tokens = self.embed.plan(plans.values.clone(), plans.timesteps.clone(), &plans.lens).select(0, idx);
        let mut x = Tensor::cat(vec![plan_tokens, self.embed.frames(frames.frames.clone())], 1);
        let mut maps = attention.then(Vec::new);
        for block in &self.blocks {
            let [q, k_, v] = block.qkv(x.clone());
            let (attn, weights) = block.attend(q, k_, v, bias.clone());
            if let Some(maps) = maps.as_mut() {
                let [_, h, _, _] = weights.dims();
                maps.push(weights.narrow(2, t - 1, 1).reshape([n, h, t]));
            }
            x = x + attn;
            x = x.clone() + block.mlp(x);
        }
        let e = self.ln_f.gamma.val().dims()[0];
        let last = x.narrow(1, t - 1, 1).reshape([n, e]);
        (self.ln_f.forward(last), maps)
    }
}
