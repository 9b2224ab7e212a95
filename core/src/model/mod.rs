//! Translator policies in burn: TR²-GPT2 (with its exact prefix cache), the
//! TR²-LSTM, GC and SGC baselines, the Gaussian policy head, and checkpoints.
//!
//! Every model takes a `&Device`; only the server and the web crate choose it.

pub mod checkpoint;
pub mod gpt2;
mod init;
pub mod lstm;
pub mod policy;
#[cfg(test)]
mod tests;

pub use gpt2::{FrameBatch, Gpt2, KvCache, PlanBatch};
pub use policy::{ActorCritic, BodyCache, PolicyCache, PolicyOutput};

use serde::{Deserialize, Serialize};

/// Which translator architecture a policy uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Arch {
    /// TR²-GPT2: a causal transformer over plan tokens then student frames.
    Gpt2,
    /// TR²-LSTM: a 4-layer LSTM over the same token sequence.
    Lstm,
    /// GC: an MLP on observation + task goal.
    Gc,
    /// SGC: an MLP on observation + the plan's sub-goal.
    Sgc,
}

impl Arch {
    /// The name configs use (`gpt2`, `lstm`, `gc`, `sgc`).
    pub fn name(self) -> &'static str {
        match self {
            Arch::Gpt2 => "gpt2",
            Arch::Lstm => "lstm",
            Arch::Gc => "gc",
            Arch::Sgc => "sgc",
        }
    }
}

/// Every size of a translator policy (decisions.md, Models).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// The architecture.
    pub model: Arch,
    /// Embedding width E (also the transformer and LSTM width).
    pub embed: usize,
    /// Transformer blocks, or LSTM layers.
    pub layers: usize,
    /// Attention heads (E must divide by it).
    pub heads: usize,
    /// Student frames k.
    pub k: usize,
    /// Most plan tokens.
    pub max_len: usize,
    /// Add plan timestep embeddings (a table of 1024).
    pub timestep_embeddings: bool,
    /// Each student frame also carries the previous action.
    pub prev_action: bool,
    /// Dimension of a high-level (plan) state.
    pub plan_dim: usize,
    /// Dimension of a low-level observation.
    pub obs_dim: usize,
    /// Dimension of an action.
    pub act_dim: usize,
    /// Dimension of the flat input of GC/SGC (observation + goal or sub-goal).
    pub flat_dim: usize,
    /// Width of the two hidden layers of the actor and critic heads.
    pub head_hidden: usize,
    /// Initial value of the state-independent log standard deviation.
    pub log_std_init: f32,
    /// A fixed affine map of the inputs before the token encoders (unset: raw inputs, as in the
    /// reference). Not in the paper; see [`InputNorm`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_norm: Option<InputNorm>,
    /// Read every table-plane position relative to the plan's goal (not in the paper; see
    /// [`crate::traj_env::TrajConfig::goal_frame`]). Off in the reference and in old checkpoints.
    #[serde(default)]
    pub goal_frame: bool,
    /// With `goal_frame`, read heights (`*_z`) relative to the goal's height too (not in the paper;
    /// see [`crate::traj_env::TrajConfig::goal_frame_z`]). Off in old checkpoints.
    #[serde(default)]
    pub goal_frame_z: bool,
    /// The GPT-2 blocks' activation: the exact erf GELU (what every checkpoint without the field
    /// was trained with) or `gelu_new`, the tanh form the reference's HF GPT-2 uses.
    #[serde(default, skip_serializing_if = "Activation::is_erf")]
    pub activation: Activation,
}

/// The activation inside the GPT-2 blocks' MLP.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// `x·Φ(x)` with the exact erf.
    #[default]
    GeluErf,
    /// HF's `gelu_new`, `x/2·(1 + tanh(√(2/π)(x + 0.044715x³)))`, computed as the equal
    /// `x·σ(x·(1.5957691 + 0.0713548·x²))`: five elementwise kernels and one sigmoid, no erf.
    GeluNew,
}

impl Activation {
    /// Whether this is the default [`Activation::GeluErf`].
    pub fn is_erf(&self) -> bool {
        *self == Activation::GeluErf
    }
}

/// `x' = (x - shift) / scale` per dimension of the plan tokens and of the student frames.
///
/// The encoders are a Linear and then a LayerNorm, so only the direction of each input vector
/// counts. In raw metres a block 1 cm off turns that direction by about 1% next to a unit
/// quaternion, and a finger opening (0–4 cm) hardly at all; a shift to the workspace's centre and
/// a scale of a few cm lets a small policy resolve the centimetres a grasp and a release need.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputNorm {
    /// Subtracted from each plan-token dimension.
    pub plan_shift: Vec<f32>,
    /// Then each plan-token dimension is divided by this.
    pub plan_scale: Vec<f32>,
    /// Subtracted from each student-frame dimension.
    pub frame_shift: Vec<f32>,
    /// Then each student-frame dimension is divided by this.
    pub frame_scale: Vec<f32>,
}

/// Most parameters a model may hold (actor and critic): 64 MiB of f32, a checkpoint's size limit.
pub const MAX_PARAMS: u128 = 16 << 20;

impl InputNorm {
    /// Checks the lengths against the model's and that every scale is finite and positive.
    pub fn validate(&self, plan_dim: usize, frame_dim: usize) -> Result<(), String> {
        let parts = [
            ("plan_shift", &self.plan_shift, plan_dim),
            ("plan_scale", &self.plan_scale, plan_dim),
            ("frame_shift", &self.frame_shift, frame_dim),
            ("frame_scale", &self.frame_scale, frame_dim),
        ];
        for (name, v, want) in parts {
            if v.len() != want {
                return Err(format!("model.input_norm.{name} has {} values, the model needs {want}", v.len()));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(format!("model.input_norm.{name} must be finite"));
            }
        }
        if self.plan_scale.iter().chain(&self.frame_scale).any(|&x| x <= 0.0) {
            return Err("model.input_norm scales must be > 0".into());
        }
        Ok(())
    }
}

impl ModelConfig {
    /// The Box Pusher TR²-GPT2 sizes (E 32, k 2, max_len 32, timestep embeddings on).
    pub fn box_pusher(model: Arch) -> Self {
        Self {
            model,
            embed: 32,
            layers: 4,
            heads: 2,
            k: if matches!(model, Arch::Gc | Arch::Sgc) { 1 } else { 2 },
            max_len: 32,
            timestep_embeddings: matches!(model, Arch::Gpt2 | Arch::Lstm),
            prev_action: false,
            plan_dim: 4,
            obs_dim: 4,
            act_dim: 2,
            flat_dim: if model == Arch::Sgc { 8 } else { 6 },
            head_hidden: 128,
            log_std_init: -0.5,
            input_norm: None,
            goal_frame: false,
            goal_frame_z: false,
            activation: Activation::GeluErf,
        }
    }

    /// The Couch TR²-GPT2 sizes (E 64, k 5, max_len 50, no timestep embeddings, previous action in frames).
    pub fn couch(model: Arch) -> Self {
        Self {
            model,
            embed: 64,
            layers: 4,
            heads: 2,
            k: if matches!(model, Arch::Gc | Arch::Sgc) { 1 } else { 5 },
            max_len: 50,
            timestep_embeddings: false,
            prev_action: model == Arch::Gpt2,
            plan_dim: 2,
            obs_dim: 15,
            act_dim: 3,
            flat_dim: 17,
            head_hidden: 128,
            log_std_init: -0.5,
            input_norm: None,
            goal_frame: false,
            goal_frame_z: false,
            activation: Activation::GeluErf,
        }
    }

    /// Dimension of one student frame.
    pub fn frame_dim(&self) -> usize {
        self.obs_dim + if self.prev_action { self.act_dim } else { 0 }
    }

    /// An upper bound on the parameters of actor and critic together, computed without
    /// allocating: what [`Self::validate`] bounds before anything builds the networks.
    pub fn params_bound(&self) -> u128 {
        let (e, h) = (self.embed as u128, self.head_hidden as u128);
        let dims = (self.plan_dim + self.frame_dim() + self.flat_dim + self.act_dim) as u128;
        // Encoders and timestep embeddings, blocks (qkv, proj, mlp, norms), heads with two hidden layers.
        let body = (dims + 1024 + 16) * e + self.layers as u128 * (12 * e * e + 16 * e);
        let head = (e + dims) * h + h * h + 4 * h + dims;
        2 * (body + head) + self.max_len as u128 * e
    }

    /// Checks the sizes; the message names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("embed", self.embed),
            ("layers", self.layers),
            ("heads", self.heads),
            ("k", self.k),
            ("max_len", self.max_len),
            ("plan_dim", self.plan_dim),
            ("obs_dim", self.obs_dim),
            ("act_dim", self.act_dim),
            ("head_hidden", self.head_hidden),
        ];
        if let Some((name, _)) = positive.iter().find(|(_, v)| *v == 0) {
            return Err(format!("model.{name} must be at least 1"));
        }
        let params = self.params_bound();
        if params > MAX_PARAMS {
            return Err(format!(
                "the model would hold about {params} parameters, the most is {MAX_PARAMS} (lower model.embed, \
                 model.layers, model.head_hidden or model.max_len)"
            ));
        }
        if !self.embed.is_multiple_of(self.heads) {
            return Err(format!("model.embed ({}) must be divisible by model.heads ({})", self.embed, self.heads));
        }
        if self.max_len > 1024 && self.timestep_embeddings {
            return Err(format!("model.max_len ({}) exceeds the 1024 timestep embeddings", self.max_len));
        }
        if !self.log_std_init.is_finite() {
            return Err("model.log_std_init must be finite".into());
        }
        if let Some(norm) = &self.input_norm {
            norm.validate(self.plan_dim, self.frame_dim())?;
        }
        if self.goal_frame && matches!(self.model, Arch::Gc | Arch::Sgc) {
            // Their flat input is not a plan and frames, and it already holds the goal.
            return Err("model.goal_frame needs a model that reads plan tokens and frames (gpt2, lstm)".into());
        }
        if self.goal_frame_z && !self.goal_frame {
            return Err("model.goal_frame_z moves heights on top of model.goal_frame, which is off".into());
        }
        Ok(())
    }
}
