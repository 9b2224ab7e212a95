//! What a training run is: its PPO settings, where its episodes and plans come from, its
//! validation, and the checks that run before anything is built.

use rand::distr::weighted::WeightedIndex;
use serde::{Deserialize, Serialize};

use crate::env::{Dynamics, Physics};
use crate::model::{Arch, ModelConfig};
use crate::plan::PlanFamily;
use crate::reward::{RewardConfig, RewardMode};
use crate::rollout::TRAIN_SEED_BASE;
use crate::task::{self, TaskEnv};
use crate::traj_env::{TrajConfig, TrajectoryEnv};

use super::clone;
/// PPO settings (decisions.md, PPO).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Parallel envs.
    pub n_envs: usize,
    /// Transitions collected per epoch (over all envs).
    pub steps_per_epoch: usize,
    /// Samples per gradient step.
    pub minibatch: usize,
    /// Passes over the epoch's data.
    pub passes: usize,
    /// The surrogate's clip ε.
    pub clip: f32,
    /// Adam learning rate of the actor and its log_std (and of the critic unless `critic_lr` is set).
    pub lr: f64,
    /// The critic's Adam learning rate; unset, it is `lr`. The paper's table gives 3e-4 for both;
    /// the submission code's defaults, which its Box Pusher runs kept, are 1e-4 actor / 4e-4 critic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub critic_lr: Option<f64>,
    /// Adam's ε: burn's 1e-5 by default, what every measured run used; the reference's Adams are
    /// torch's, 1e-8, which steps weights with tiny gradients harder (on the 20k-step Box Pusher
    /// check at lr 1e-3 it reached a return of 44.9 against 62.7).
    #[serde(default = "burn_adam_eps")]
    pub adam_eps: f32,
    /// Discount γ.
    pub gamma: f32,
    /// GAE λ.
    pub lambda: f32,
    /// Target KL; the update stops once a minibatch's approx-KL exceeds `kl_stop · target_kl`.
    pub target_kl: f32,
    /// Multiplier of `target_kl` for early stopping.
    pub kl_stop: f32,
    /// Epochs of a full run.
    pub epochs: usize,
    /// Epochs at the start of a run in which only the critic learns (a warm-started actor waits
    /// for values that fit it); 0 in the paper's settings.
    #[serde(default)]
    pub critic_warmup: usize,
    /// Weight of an auxiliary loss, the MSE between the actor's mean and the task oracle's action
    /// on the rollout's own states (oracle-guided PPO, not in the paper); 0 turns it off.
    #[serde(default)]
    pub bc_coef: f32,
    /// The action dimensions the `bc_coef` term covers; empty means all. Guiding only the gripper
    /// of Block Stacking (`[3]`) leaves the hand's motion to PPO alone.
    #[serde(default)]
    pub bc_dims: Vec<usize>,
    /// The `bc_dims` are taught by the oracle alone: rollouts take their mean action (no noise)
    /// and the surrogate's log-probabilities leave them out (DAgger on those dims, PPO on the rest).
    #[serde(default)]
    pub bc_only: bool,
    /// The reference's fine-tuning update: each pass sums the losses of all its minibatches and
    /// takes one Adam step (`passes` steps an epoch), skipped, and the update stopped, when the
    /// pass's mean approx-KL exceeds `kl_stop · target_kl`.
    #[serde(default)]
    pub accumulate_grads: bool,
    /// Sets the actor's log_std on every action dimension before the first epoch, after any warm
    /// start or `--init-from` (not in the paper). A clone's log_std is its residual, and sampling
    /// that much noise undoes a precise grasp; unset keeps it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_log_std: Option<f32>,
    /// What the critic regresses on: the GAE return `A + V` (default, decisions.md) or the
    /// reference's discounted reward-to-go with the bootstrap at each episode's cut.
    #[serde(default)]
    pub value_target: ValueTarget,
    /// Splits the epoch's plans into this many random blocks, and each pass into the blocks'
    /// shuffled samples one block after another (ours; 0 or 1 is the reference's one permutation
    /// of all samples). Every sample still lands in a minibatch equally often, but a minibatch
    /// holds only its block's plans, so fewer prefixes are computed. Whole plans per minibatch
    /// (as many blocks as plans) stopped X-Magical long-stick PPO from learning (DESIGN.md).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub plan_blocks: usize,
}

/// The critic's regression target.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValueTarget {
    /// `A + V` with the advantages' λ.
    #[default]
    Gae,
    /// `r_t + γ·r_{t+1} + …` to the episode's end, plus `γ^T·V(final obs)` where it was cut: the
    /// reference's `discount_cumsum(r ++ [last_val], γ)` (spec/reference.md §5).
    RewardToGo,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// burn's `AdamConfig` ε.
fn burn_adam_eps() -> f32 {
    1e-5
}

impl PpoConfig {
    /// The critic's learning rate: `critic_lr`, or `lr` where unset.
    pub fn critic_rate(&self) -> f64 {
        self.critic_lr.unwrap_or(self.lr)
    }
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            n_envs: 20,
            steps_per_epoch: 20_000,
            minibatch: 1024,
            passes: 3,
            clip: 0.2,
            lr: 3e-4,
            critic_lr: None,
            adam_eps: burn_adam_eps(),
            gamma: 0.99,
            lambda: 0.97,
            target_kl: 0.15,
            kl_stop: 1.5,
            epochs: 2000,
            critic_warmup: 0,
            bc_coef: 0.0,
            bc_dims: Vec::new(),
            bc_only: false,
            accumulate_grads: false,
            start_log_std: None,
            value_target: ValueTarget::Gae,
            plan_blocks: 0,
        }
    }
}

/// One training run's resolved configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// The task trained on.
    pub task: String,
    /// Seed of weights, env draws and minibatch order.
    pub seed: u64,
    /// The policy.
    pub model: ModelConfig,
    /// PPO settings.
    pub ppo: PpoConfig,
    /// Clone the oracle into the actor before the first epoch (not in the paper; see [`clone`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub warm_start: Option<clone::WarmStartConfig>,
    /// Deterministic evaluation on held-out seeds during training (not in the reference).
    #[serde(default)]
    pub validation: ValidationConfig,
    /// Which episodes training draws (a fresh layout each, or a fixed pool).
    #[serde(default, skip_serializing_if = "EnvConfig::is_default")]
    pub env: EnvConfig,
    /// Which plans training episodes follow (the heuristic's alone, or a mix of families).
    #[serde(default, skip_serializing_if = "PlanMixConfig::is_default")]
    pub plan: PlanMixConfig,
}

/// The plan families training episodes follow, one drawn per episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanMixConfig {
    /// Families drawn from; empty means the heuristic alone, the paper's plans.
    #[serde(default)]
    pub generators: Vec<PlanFamily>,
    /// Relative weight of each generator, in the same order; empty means equal weights.
    #[serde(default)]
    pub weights: Vec<f32>,
}

impl PlanMixConfig {
    /// Whether every field has its default (then configs and headers leave the section out).
    pub fn is_default(&self) -> bool {
        self == &Self::default()
    }

    /// The weighted draw over the generators; `None` for the heuristic alone.
    pub(super) fn index(&self) -> Result<Option<WeightedIndex<f32>>, String> {
        if self.generators.is_empty() {
            return Ok(None);
        }
        let weights = if self.weights.is_empty() { vec![1.0; self.generators.len()] } else { self.weights.clone() };
        if weights.len() != self.generators.len() {
            return Err(format!(
                "plan.weights has {} entries for {} plan.generators",
                weights.len(),
                self.generators.len()
            ));
        }
        WeightedIndex::new(&weights).map(Some).map_err(|e| format!("plan.weights: {e}"))
    }
}

/// Where training episodes come from.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    /// Train on a fixed pool of this many layouts × the task's plan variants, one entry drawn
    /// uniformly per episode (the reference's training set: Box Pusher 1000 × 4); 0 draws a fresh
    /// layout every episode.
    #[serde(default)]
    pub train_pool: usize,
    /// Plan variants per pool layout; 0 (the default) keeps all of the planner's, as the
    /// reference does. Fewer repeat each layout less (one variant each: layout `l` gets `l % 4`).
    #[serde(default)]
    pub pool_variants: usize,
    /// The physics' dynamics (Box Pusher: `rapier` or the reference's `physx`); a config without
    /// the field means `rapier`, what every run before the physics audit used.
    #[serde(default, skip_serializing_if = "Dynamics::is_rapier")]
    pub dynamics: Dynamics,
    /// Box Pusher's world half-width, metres (the reference has no walls; 10 puts them out of
    /// reach); absent keeps the task's 1 m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world_half: Option<f32>,
    /// Block Stacking's physics steps per control step (absent keeps the task's 25, 500 Hz; 5
    /// steps the env about 5× faster: DESIGN.md, *What the physics rate costs*).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substeps: Option<usize>,
    /// Which reward training episodes pay: `trajectory` (the default, the reference's configs) or
    /// `task`, the task reward alone (the paper's text for GC).
    #[serde(default, skip_serializing_if = "RewardMode::is_trajectory")]
    pub reward: RewardMode,
    /// Training and validation episode length; absent keeps the task's. The reference runs
    /// X-Magical at 200 (`fixed_max_ep_len`, which overrides x-magical's own 100 and 50).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<usize>,
}

impl EnvConfig {
    /// Whether every field has its default (then configs and headers leave the section out).
    pub fn is_default(&self) -> bool {
        self == &Self::default()
    }

    /// The physics training episodes run on.
    pub fn physics(&self) -> Physics {
        Physics { dynamics: self.dynamics, world_half: self.world_half, substeps: self.substeps }
    }
}

/// The largest `env.train_pool`: far more layouts than an epoch visits, far fewer than the seed range.
pub const MAX_TRAIN_POOL: usize = 1 << 24;

/// Seeds of validation episodes start here: above the eval seeds people use (0, 1, …) and below
/// [`TRAIN_SEED_BASE`], so validation never sees a test maze or a training one.
pub const VALIDATION_SEED_BASE: u64 = 1 << 31;

/// Periodic evaluation of the deterministic policy on fixed held-out seeds of the training task,
/// so that a checkpoint can be chosen on episodes that are neither trained on nor reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationConfig {
    /// Validate after every `every`-th epoch; 0 turns validation off.
    pub every: usize,
    /// Episodes per validation.
    pub episodes: usize,
    /// Episode i uses env seed `seed + i`.
    pub seed: u64,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        Self { every: 0, episodes: 64, seed: VALIDATION_SEED_BASE }
    }
}

impl TrainConfig {
    /// The task this run trains on, with the run's physics.
    pub fn make_task(&self) -> Result<Box<dyn TaskEnv>, String> {
        let mut t = task::make(&self.task).map_err(|e| e.to_string())?;
        t.set_physics(self.env.physics()).map_err(|e| e.to_string())?;
        if let Some(n) = self.env.max_steps {
            t.set_max_steps(n);
        }
        Ok(t)
    }

    /// A training episode's env: the task on this run's physics, wrapped with `traj` and paying
    /// this run's reward.
    pub fn make_env(&self, traj: TrajConfig) -> Result<TrajectoryEnv, String> {
        let mut env = TrajectoryEnv::new(self.make_task()?, traj);
        if !self.env.reward.is_trajectory() {
            let reward = RewardConfig { mode: self.env.reward, ..env.task().info().reward.clone() };
            env.set_reward_config(reward);
        }
        Ok(env)
    }

    /// Checks values and divisibility against each other and against the task; names the field.
    pub fn validate(&self) -> Result<(), String> {
        self.model.validate()?;
        if let Some(ws) = &self.warm_start {
            ws.validate()?;
            if ws.shift_xy > 0.0 && matches!(self.model.model, Arch::Gc | Arch::Sgc) {
                // Their flat input is not a plan and frames; there is nothing named to move.
                return Err("warm_start.shift_xy needs a model that reads plan tokens and frames (gpt2, lstm)".into());
            }
            if ws.shift_xy > 0.0 && self.model.goal_frame {
                // The goal frame already puts every goal at the origin; a shift would move it off.
                return Err("warm_start.shift_xy and model.goal_frame exclude each other".into());
            }
            if ws.shift_z > 0.0 && matches!(self.model.model, Arch::Gc | Arch::Sgc) {
                return Err("warm_start.shift_z needs a model that reads plan tokens and frames (gpt2, lstm)".into());
            }
            if ws.shift_z > 0.0 && self.model.goal_frame_z {
                // The height frame already puts every goal at height 0; a shift would move it off.
                return Err("warm_start.shift_z and model.goal_frame_z exclude each other".into());
            }
        }
        self.plan.index()?;
        if self.env.train_pool > MAX_TRAIN_POOL {
            return Err(format!("env.train_pool is {}, the most is {MAX_TRAIN_POOL}", self.env.train_pool));
        }
        self.env.physics().validate().map_err(|e| format!("env.{e}"))?;
        if self.env.max_steps == Some(0) {
            return Err("env.max_steps must be at least 1".into());
        }
        let v = &self.validation;
        if v.every > 0 && (v.episodes == 0 || v.seed.saturating_add(v.episodes as u64) > TRAIN_SEED_BASE) {
            return Err(format!(
                "validation: need episodes >= 1 and seed + episodes <= {TRAIN_SEED_BASE} (training seeds start there)"
            ));
        }
        let p = &self.ppo;
        let t = self.make_task()?;
        for &family in &self.plan.generators {
            let mut probe = self.make_task()?;
            probe.reset(TRAIN_SEED_BASE);
            if let Err(e @ crate::plan::PlanError::Family { .. }) = probe.plan_drawn(family, 0) {
                return Err(format!("plan.generators: {e}"));
            }
        }
        if p.n_envs == 0 || p.steps_per_epoch == 0 || p.minibatch == 0 || p.passes == 0 {
            return Err("ppo.n_envs, ppo.steps_per_epoch, ppo.minibatch and ppo.passes must be at least 1".into());
        }
        // Upper bounds, so that a config (from a file or a web form) cannot exhaust the machine.
        let bounded = [
            ("ppo.n_envs", p.n_envs, MAX_ENVS),
            ("ppo.steps_per_epoch", p.steps_per_epoch, MAX_STEPS_PER_EPOCH),
            ("ppo.passes", p.passes, MAX_PASSES),
            ("validation.episodes", v.episodes, MAX_VALIDATION_EPISODES),
        ];
        if let Some((name, got, most)) = bounded.iter().find(|(_, got, most)| got > most) {
            return Err(format!("{name} is {got}, the most is {most}"));
        }
        if !p.steps_per_epoch.is_multiple_of(p.n_envs) {
            return Err(format!(
                "ppo.steps_per_epoch ({}) must be divisible by ppo.n_envs ({})",
                p.steps_per_epoch, p.n_envs
            ));
        }
        if p.minibatch > p.steps_per_epoch {
            return Err(format!("ppo.minibatch ({}) exceeds ppo.steps_per_epoch ({})", p.minibatch, p.steps_per_epoch));
        }
        if !p.bc_coef.is_finite() || p.bc_coef < 0.0 {
            return Err(format!("ppo.bc_coef must be a finite number >= 0, got {}", p.bc_coef));
        }
        if p.start_log_std.is_some_and(|l| !l.is_finite()) {
            return Err("ppo.start_log_std must be finite".into());
        }
        if p.bc_only && (p.bc_coef <= 0.0 || p.bc_dims.is_empty() || p.bc_dims.len() >= self.model.act_dim) {
            return Err("ppo.bc_only needs ppo.bc_coef > 0 and ppo.bc_dims naming some, not all, action dims".into());
        }
        if let Some(d) = p.bc_dims.iter().find(|&&d| d >= self.model.act_dim) {
            return Err(format!("ppo.bc_dims: action dimension {d} does not exist (act_dim {})", self.model.act_dim));
        }
        let critic_lr = p.critic_rate();
        let finite = [p.clip, p.gamma, p.lambda, p.target_kl, p.kl_stop].iter().all(|v| v.is_finite())
            && p.lr.is_finite()
            && critic_lr.is_finite();
        if !finite
            || p.lr <= 0.0
            || critic_lr <= 0.0
            || !(0.0..=1.0).contains(&p.gamma)
            || !(0.0..=1.0).contains(&p.lambda)
            || p.clip <= 0.0
        {
            return Err("ppo: need lr > 0, critic_lr > 0, 0 <= gamma, lambda <= 1, clip > 0 and finite values".into());
        }
        if !p.adam_eps.is_finite() || p.adam_eps <= 0.0 {
            return Err(format!("ppo.adam_eps must be a finite number > 0, got {}", p.adam_eps));
        }
        let info = t.info();
        let m = &self.model;
        let want = [
            ("model.plan_dim", m.plan_dim, info.layout.dim()),
            ("model.obs_dim", m.obs_dim, t.spec().observation.dim()),
            ("model.act_dim", m.act_dim, t.spec().action.dim()),
            ("model.max_len", m.max_len, info.plan.max_len),
        ];
        for (name, got, expected) in want {
            if got != expected {
                return Err(format!("{name} is {got}, but task {} needs {expected}", self.task));
            }
        }
        let flat = match m.model {
            Arch::Gc => t.spec().observation.dim() + info.goal_dim,
            Arch::Sgc => t.spec().observation.dim() + info.layout.dim(),
            _ => m.flat_dim,
        };
        if m.flat_dim != flat {
            return Err(format!("model.flat_dim is {}, but {:?} on {} needs {flat}", m.flat_dim, m.model, self.task));
        }
        Ok(())
    }
}

/// Most parallel envs a training config may ask for.
pub const MAX_ENVS: usize = 256;
/// Most env steps an epoch may collect (the rollout buffer holds them all).
pub const MAX_STEPS_PER_EPOCH: usize = 1 << 20;
/// Most passes over an epoch's buffer.
pub const MAX_PASSES: usize = 100;
/// Most episodes one validation may run.
pub const MAX_VALIDATION_EPISODES: usize = 10_000;
