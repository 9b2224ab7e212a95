//! TR²-LSTM: the GPT2 variant's encoders and token sequence, with a stacked
//! LSTM in place of the transformer. Its prefix cache is the per-layer LSTM
//! state after the plan tokens (plans are padded to `max_len`, as in the
//! reference, so the cached state does not depend on the batch).

use burn::module::Module;
use burn::nn::{Lstm, LstmConfig, LstmState};
use burn::tensor::{Device, Int, Tensor, TensorData};

use super::gpt2::TokenEmbed;
use super::{FrameBatch, ModelConfig, PlanBatch};

/// The LSTM body of TR²-LSTM.
#[derive(Module, Debug)]
pub struct LstmBody {
    embed: TokenEmbed,
    lstm: Vec<Lstm>,
    max_len: usize,
}

/// The per-layer LSTM state `[U, E]` after each cached plan.
#[derive(Clone, Debug)]
pub struct LstmCache {
    states: Vec<LstmState<2>>,
}

impl LstmBody {
    /// Builds the body for `cfg`.
    pub fn new(cfg: &ModelConfig, device: &Device) -> Self {
        let e = cfg.embed;
        Self {
            embed: TokenEmbed::new(cfg, device),
            lstm: (0..cfg.layers).map(|_| LstmConfig::new(e, e, true).init(device)).collect(),
            max_len: cfg.max_len,
        }
    }

    /// Runs the plans `[U, L, P]` (zero-padded to `max_len`) through every layer; keeps the final states.
    pub fn prefill(&self, plans: &PlanBatch) -> LstmCache {
        let device = plans.values.device();
        let [u, l, p] = plans.values.dims();
        let (mut values, mut ts) = (plans.values.clone(), plans.timesteps.clone());
        if l < self.max_len {
            let pad = self.max_len - l;
            values = Tensor::cat(vec![values, Tensor::zeros([u, pad, p], &device)], 1);
            let zeros: Tensor<2, Int> = Tensor::from_data(TensorData::new(vec![0i64; u * pad], [u, pad]), &device);
            ts = Tensor::cat(vec![ts, zeros], 1);
        }
        let mut x = self.embed.plan(values, ts, &plans.lens);
        let mut states = Vec::with_capacity(self.lstm.len());
        for layer in &self.lstm {
            let (out, state) = layer.forward(x, None);
            states.push(state);
            x = out;
        }
        LstmCache { states }
    }

    /// Runs each sample's frames `[N, k, F]` from its plan's cached state → last output `[N, E]`.
    pub fn step(&self, cache: &LstmCache, frames: &FrameBatch) -> Tensor<2> {
        let device = frames.frames.device();
        let [n, k, _] = frames.frames.dims();
        let idx: Vec<i64> = frames.plan_of.iter().map(|&p| p as i64).collect();
        let idx: Tensor<1, Int> = Tensor::from_data(TensorData::new(idx, [n]), &device);
        let mut x = self.embed.frames(frames.frames.clone());
        for (layer, state) in self.lstm.iter().zip(&cache.states) {
            let state =
                LstmState::new(state.cell.clone().select(0, idx.clone()), state.hidden.clone().select(0, idx.clone()));
            x = layer.forward(x, Some(state)).0;
        }
        let e = x.dims()[2];
        x.narrow(1, k - 1, 1).reshape([n, e])
    }
}
