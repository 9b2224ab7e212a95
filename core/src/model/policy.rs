//! The actor-critic: a translator body and a head for each, a state-independent
//! log standard deviation, and the Gaussian maths PPO needs.

use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, tanh};
use burn::tensor::{Device, Tensor, TensorData};

use super::gpt2::AttentionMaps;
use super::init::SeededInit;
use super::lstm::{LstmBody, LstmCache};
use super::{Arch, FrameBatch, Gpt2, KvCache, ModelConfig, PlanBatch};

/// A translator body: exactly one of the fields is set, by architecture.
#[derive(Module, Debug)]
pub struct Body {
    gpt2: Option<Gpt2>,
    lstm: Option<LstmBody>,
    mlp: Option<Linear>,
}

/// A body's plan cache.
#[derive(Clone, Debug)]
pub enum BodyCache {
    /// GPT2 keys and values per layer.
    Gpt2(KvCache),
    /// LSTM states per layer.
    Lstm(LstmCache),
    /// MLP baselines read no plan tokens.
    None,
}

/// `Linear → ReLU → Linear → ReLU → Linear`.
#[derive(Module, Debug)]
pub struct Head {
    l1: Linear,
    l2: Linear,
    out: Linear,
}

impl Head {
    fn new(e: usize, hidden: usize, out: usize, device: &Device) -> Self {
        Self {
            l1: LinearConfig::new(e, hidden).init(device),
            l2: LinearConfig::new(hidden, hidden).init(device),
            out: LinearConfig::new(hidden, out).init(device),
        }
    }

    fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.out.forward(relu(self.l2.forward(relu(self.l1.forward(x)))))
    }
}

impl Body {
    fn new(cfg: &ModelConfig, device: &Device) -> Self {
        match cfg.model {
            Arch::Gpt2 => Self { gpt2: Some(Gpt2::new(cfg, device)), lstm: None, mlp: None },
            Arch::Lstm => Self { gpt2: None, lstm: Some(LstmBody::new(cfg, device)), mlp: None },
            Arch::Gc | Arch::Sgc => {
                Self { gpt2: None, lstm: None, mlp: Some(LinearConfig::new(cfg.flat_dim, cfg.embed).init(device)) }
            }
        }
    }

    fn prefill(&self, plans: &PlanBatch) -> BodyCache {
        if let Some(g) = &self.gpt2 {
            BodyCache::Gpt2(g.prefill(plans))
        } else if let Some(l) = &self.lstm {
            BodyCache::Lstm(l.prefill(plans))
        } else {
            BodyCache::None
        }
    }

    fn step(&self, cache: &BodyCache, input: &StepInput, attention: bool) -> (Tensor<2>, Option<AttentionMaps>) {
        match (cache, &self.gpt2, &self.lstm, &self.mlp) {
            (BodyCache::Gpt2(c), Some(g), _, _) => g.step(c, &input.frames, attention),
            (BodyCache::Lstm(c), _, Some(l), _) => (l.step(c, &input.frames), None),
            (_, _, _, Some(m)) => (relu(m.forward(input.flat.clone().expect("GC/SGC need the flat input"))), None),
            _ => panic!("the plan cache does not belong to this architecture"),
        }
    }
}

/// What one policy step reads: student frames (translators) or the flat input (GC/SGC).
#[derive(Clone, Debug)]
pub struct StepInput {
    /// Frames and the plan each sample follows.
    pub frames: FrameBatch,
    /// `[N, flat_dim]` observation + goal or sub-goal, for GC/SGC.
    pub flat: Option<Tensor<2>>,
}

/// The actor's and the critic's plan caches.
#[derive(Clone, Debug)]
pub struct PolicyCache {
    /// The actor body's cache.
    pub actor: BodyCache,
    /// The critic body's cache.
    pub critic: BodyCache,
}

/// The networks of a policy (a burn module: what the optimiser and checkpoints see).
#[derive(Module, Debug)]
pub struct ActorCritic {
    actor: Body,
    actor_head: Head,
    log_std: Param<Tensor<1>>,
    critic: Body,
    critic_head: Head,
}

/// One policy step for N samples.
#[derive(Clone, Debug)]
pub struct PolicyOutput {
    /// `[N, A]` action means in (-1, 1).
    pub mean: Tensor<2>,
    /// `[N]` state values.
    pub value: Tensor<1>,
    /// The actor's per-layer attention of the last token, if asked (GPT2 only).
    pub attention: Option<AttentionMaps>,
}

impl ActorCritic {
    /// Builds the networks of `cfg` with weights drawn from `seed`.
    pub fn new(cfg: &ModelConfig, seed: u64, device: &Device) -> Self {
        let e = cfg.embed;
        let net = Self {
            actor: Body::new(cfg, device),
            actor_head: Head::new(e, cfg.head_hidden, cfg.act_dim, device),
            log_std: Param::from_tensor(Tensor::zeros([cfg.act_dim], device)),
            critic: Body::new(cfg, device),
            critic_head: Head::new(e, cfg.head_hidden, 1, device),
        };
        net.map(&mut SeededInit::new(seed, device, cfg.log_std_init))
    }

    /// Computes the plan caches of the actor and the critic for `plans`.
    pub fn prefill(&self, plans: &PlanBatch) -> PolicyCache {
        PolicyCache { actor: self.actor.prefill(plans), critic: self.critic.prefill(plans) }
    }

    /// The actor's plan cache alone: acting needs no values, so a player or an evaluation
    /// skips the critic's half of the work.
    pub fn prefill_actor(&self, plans: &PlanBatch) -> BodyCache {
        self.actor.prefill(plans)
    }

    /// Action means `[N, A]` against the actor's cached plans, with its attention if asked.
    pub fn act(&self, cache: &BodyCache, input: &StepInput, attention: bool) -> (Tensor<2>, Option<AttentionMaps>) {
        let (h, attention) = self.actor.step(cache, input, attention);
        (tanh(self.actor_head.forward(h)), attention)
    }

    /// Action means and values of N samples against cached plans.
    pub fn forward(&self, cache: &PolicyCache, input: &StepInput, attention: bool) -> PolicyOutput {
        let (mean, attention) = self.act(&cache.actor, input, attention);
        let (hv, _) = self.critic.step(&cache.critic, input, false);
        let n = hv.dims()[0];
        let value = self.critic_head.forward(hv).reshape([n]);
        PolicyOutput { mean, value, attention }
    }

    /// The actor alone: prefill and step its body → action means `[N, A]` (training runs actor and critic apart).
    pub fn actor_mean(&self, plans: &PlanBatch, input: &StepInput) -> Tensor<2> {
        let (h, _) = self.actor.step(&self.actor.prefill(plans), input, false);
        tanh(self.actor_head.forward(h))
    }

    /// The critic alone: prefill and step its body → values `[N]`.
    pub fn critic_value(&self, plans: &PlanBatch, input: &StepInput) -> Tensor<1> {
        let (hv, _) = self.critic.step(&self.critic.prefill(plans), input, false);
        let n = hv.dims()[0];
        self.critic_head.forward(hv).reshape([n])
    }

    /// The uncached reference forward of GPT2 policies (each sample's whole sequence at once).
    pub fn forward_full(&self, plans: &PlanBatch, input: &StepInput, attention: bool) -> Option<PolicyOutput> {
        let (actor, critic) = (self.actor.gpt2.as_ref()?, self.critic.gpt2.as_ref()?);
        let (h, attention) = actor.forward_full(plans, &input.frames, attention);
        let (hv, _) = critic.forward_full(plans, &input.frames, false);
        let n = hv.dims()[0];
        Some(PolicyOutput {
            mean: tanh(self.actor_head.forward(h)),
            value: self.critic_head.forward(hv).reshape([n]),
            attention,
        })
    }

    /// The same networks with `log_std` replaced (the parameter keeps its id, so optimiser state still applies).
    pub fn with_log_std(mut self, log_std: Tensor<1>) -> Self {
        let grad = self.log_std.val().is_require_grad();
        let id = self.log_std.id;
        self.log_std = Param::initialized(id, if grad { log_std.require_grad() } else { log_std });
        self
    }

    /// The log standard deviation `[A]`.
    pub fn log_std(&self) -> Tensor<1> {
        self.log_std.val()
    }

    /// Gaussian log-density of `actions [N, A]` under `mean [N, A]`, summed over action dims → `[N]`.
    pub fn log_prob(&self, mean: Tensor<2>, actions: Tensor<2>) -> Tensor<1> {
        gaussian_log_prob(mean, self.log_std(), actions)
    }

    /// Entropy of the (state-independent) Gaussian, summed over action dims.
    pub fn entropy(&self) -> Tensor<1> {
        let a = self.log_std.val().dims()[0] as f32;
        self.log_std().sum().add_scalar(a * 0.5 * (1.0 + (2.0 * std::f32::consts::PI).ln()))
    }
}

/// `Σ_a [-½((x-μ)/σ)² - log σ - ½ log 2π]` per row: `[N, A]` → `[N]`.
pub fn gaussian_log_prob(mean: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> Tensor<1> {
    let n = mean.dims()[0];
    gaussian_log_prob_dims(mean, log_std, actions).sum_dim(1).reshape([n])
}

/// The per-dimension terms of [`gaussian_log_prob`]: `[N, A]`.
pub fn gaussian_log_prob_dims(mean: Tensor<2>, log_std: Tensor<1>, actions: Tensor<2>) -> Tensor<2> {
    let a = mean.dims()[1];
    let log_std = log_std.reshape([1, a]);
    let z = (actions - mean) / log_std.clone().exp();
    z.powi_scalar(2).mul_scalar(-0.5) - log_std - 0.5 * (2.0 * std::f32::consts::PI).ln()
}

/// Builds a `[rows, cols]` tensor from host values.
pub fn tensor2(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}
