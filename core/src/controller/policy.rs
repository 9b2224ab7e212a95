//! A learned policy as a controller: the deterministic mean action, with the
//! plan's prefix cache rebuilt only when the plan changes.

use burn::tensor::Device;

use super::{Attention, Controller};
use crate::model::policy::{StepInput, tensor2};
use crate::model::{ActorCritic, Arch, BodyCache, FrameBatch, ModelConfig, PlanBatch};
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Policy inputs of a set of envs, as plain vectors.
pub struct Inputs {
    /// `[N, k·F]` frames.
    pub frames: Vec<f32>,
    /// `[N, k]` frame masks.
    pub mask: Vec<bool>,
    /// `[N, flat_dim]` GC/SGC input.
    pub flat: Vec<f32>,
}

/// Gathers the policy inputs of `envs` with their current observations.
pub fn gather_inputs(arch: Arch, envs: &[TrajectoryEnv], obs: &[TrajObs]) -> Inputs {
    let mut inp = Inputs { frames: Vec::new(), mask: Vec::new(), flat: Vec::new() };
    for (env, o) in envs.iter().zip(obs) {
        inp.frames.extend_from_slice(&o.frames);
        inp.mask.extend_from_slice(&o.frame_mask);
        match arch {
            Arch::Gc => inp.flat.extend(env.gc_input()),
            Arch::Sgc => inp.flat.extend(env.sgc_input()),
            _ => {}
        }
    }
    inp
}

/// Builds the model's step input for `n` samples.
pub fn step_input(cfg: &ModelConfig, inp: Inputs, plan_of: Vec<usize>, device: &Device) -> StepInput {
    let n = plan_of.len();
    let flat = (!inp.flat.is_empty()).then(|| tensor2(inp.flat, n, cfg.flat_dim, device));
    StepInput { frames: FrameBatch::new(inp.frames, inp.mask, plan_of, cfg.k, device), flat }
}

/// Runs an [`ActorCritic`] on one env.
pub struct PolicyController {
    net: ActorCritic,
    cfg: ModelConfig,
    device: Device,
    cache: Option<(u64, BodyCache)>,
    /// The prefix cache of [`Self::act_on`], keyed by the tokens themselves.
    raw_cache: Option<(Vec<Vec<f32>>, BodyCache)>,
    record_attention: bool,
    attention: Option<Attention>,
}

impl PolicyController {
    /// Wraps inference weights (use `net.valid()` for a training network).
    pub fn new(net: ActorCritic, cfg: ModelConfig, device: &Device) -> Self {
        Self {
            net,
            cfg,
            device: device.clone(),
            cache: None,
            raw_cache: None,
            record_attention: false,
            attention: None,
        }
    }

    /// The deterministic action for inputs given as plain arrays rather than an env (the Python
    /// bindings): the valid plan `tokens`, `[k, frame_dim]` `frames` with their `frame_mask`, and
    /// the GC/SGC input `flat` (empty for models that read plans).
    pub fn act_on(&mut self, tokens: &[Vec<f32>], frames: Vec<f32>, frame_mask: Vec<bool>, flat: Vec<f32>) -> Vec<f32> {
        if self.raw_cache.as_ref().is_none_or(|(t, _)| t != tokens) {
            let cache = self.net.prefill_actor(&PlanBatch::new(&[tokens], 0, &self.device));
            self.raw_cache = Some((tokens.to_vec(), cache));
        }
        let (_, cache) = self.raw_cache.as_ref().expect("cache was just built");
        let inp = Inputs { frames, mask: frame_mask, flat };
        let (mean, _) = self.net.act(cache, &step_input(&self.cfg, inp, vec![0], &self.device), false);
        mean.into_data().iter::<f32>().collect()
    }

    /// Records the actor's attention at every step (GPT2 only), for [`Controller::attention`].
    pub fn with_attention(mut self) -> Self {
        self.record_attention = true;
        self
    }
}

impl Controller for PolicyController {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        if self.cache.as_ref().is_none_or(|(v, _)| *v != obs.plan_version) {
            let tokens = env.policy_tokens();
            let cache = self.net.prefill_actor(&PlanBatch::new(&[tokens], 0, &self.device));
            self.cache = Some((obs.plan_version, cache));
        }
        let (_, cache) = self.cache.as_ref().expect("cache was just built");
        let inp = gather_inputs(self.cfg.model, std::slice::from_ref(env), std::slice::from_ref(obs));
        let (mean, attention) =
            self.net.act(cache, &step_input(&self.cfg, inp, vec![0], &self.device), self.record_attention);
        if let Some(maps) = attention {
            let weights = maps
                .into_iter()
                .map(|layer| {
                    let [_, h, t] = layer.dims();
                    let flat: Vec<f32> = layer.into_data().iter::<f32>().collect();
                    flat.chunks(t).take(h).map(<[f32]>::to_vec).collect()
                })
                .collect();
            self.attention = Some(Attention { weights, plan_tokens: env.policy_tokens().len() });
        }
        mean.into_data().iter::<f32>().collect()
    }

    fn attention(&self) -> Option<&Attention> {
        self.attention.as_ref()
    }
}
