//! A learned policy as a controller: the deterministic mean action, with the
//! plan's prefix cache rebuilt only when the plan changes.

use burn::tensor::Device;

use super::{Attention, Controller};
use crate::model::{ActorCritic, ModelConfig, PlanBatch, PolicyCache};
use crate::ppo::{gather_inputs, step_input};
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Runs an [`ActorCritic`] on one env.
pub struct PolicyController {
    net: ActorCritic,
    cfg: ModelConfig,
    device: Device,
    cache: Option<(u64, PolicyCache)>,
    record_attention: bool,
    attention: Option<Attention>,
}

impl PolicyController {
    /// Wraps inference weights (use `net.valid()` for a training network).
    pub fn new(net: ActorCritic, cfg: ModelConfig, device: &Device) -> Self {
        Self { net, cfg, device: device.clone(), cache: None, record_attention: false, attention: None }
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
            let cache = self.net.prefill(&PlanBatch::new(&[tokens], 0, &self.device));
            self.cache = Some((obs.plan_version, cache));
        }
        let (_, cache) = self.cache.as_ref().expect("cache was just built");
        let inp = gather_inputs(self.cfg.model, std::slice::from_ref(env), std::slice::from_ref(obs));
        let out = self.net.forward(cache, &step_input(&self.cfg, inp, vec![0], &self.device), self.record_attention);
        if let Some(maps) = out.attention {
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
        out.mean.into_data().iter::<f32>().collect()
    }

    fn attention(&self) -> Option<&Attention> {
        self.attention.as_ref()
    }
}
