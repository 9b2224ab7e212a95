//! The Gymnasium-shaped environment API shared by every task.
//!
//! Nothing here names a physics or tensor type: observations and actions are
//! plain `f32` slices, and each env scales actions from [-1, 1] itself.

mod box_pusher;
pub mod check;
mod time_limit;

pub use box_pusher::{BoxPusher, BoxPusherConfig, BoxPusherLayout};
pub use time_limit::TimeLimit;

use serde::Serialize;

/// The bounds of a box-shaped space, one entry per dimension.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoxSpace {
    /// Lower bound of each dimension.
    pub low: Vec<f32>,
    /// Upper bound of each dimension.
    pub high: Vec<f32>,
}

impl BoxSpace {
    /// A space of `dim` dimensions, each in `[low, high]`.
    pub fn uniform(dim: usize, low: f32, high: f32) -> Self {
        Self { low: vec![low; dim], high: vec![high; dim] }
    }

    /// The number of dimensions.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// Whether `x` has the right length and lies inside the bounds.
    pub fn contains(&self, x: &[f32]) -> bool {
        x.len() == self.dim() && x.iter().zip(&self.low).zip(&self.high).all(|((v, lo), hi)| *v >= *lo && *v <= *hi)
    }
}

/// What an env observes and accepts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EnvSpec {
    /// The observation space, with one name per dimension.
    pub observation: BoxSpace,
    /// Names of the observation dimensions, in order.
    pub observation_names: Vec<&'static str>,
    /// The action space; always [-1, 1] per dimension.
    pub action: BoxSpace,
    /// The control period in seconds.
    pub dt: f32,
}

/// Named reward terms and the success flag of one step.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StepInfo {
    /// Whether the task is solved in the state reached by this step.
    pub success: bool,
    /// Each reward term by name; their weighted sum is the reward.
    pub terms: Vec<(&'static str, f32)>,
}

impl StepInfo {
    /// The value of the named term, if present.
    pub fn term(&self, name: &str) -> Option<f32> {
        self.terms.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

/// The outcome of one [`Env::step`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepResult {
    /// The observation after the step.
    pub obs: Vec<f32>,
    /// The scalar reward of the step.
    pub reward: f32,
    /// The episode reached a terminal state of the task (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut by a time limit (bootstrap from `obs`).
    pub truncated: bool,
    /// Named reward terms and success.
    pub info: StepInfo,
}

/// Why a step was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum EnvError {
    /// The action has the wrong number of dimensions.
    #[error("action has {got} dimensions, the env expects {expected}")]
    ActionDim {
        /// The env's action dimension.
        expected: usize,
        /// The length of the action given.
        got: usize,
    },
    /// The action holds NaN or an infinity.
    #[error("action holds a non-finite value")]
    NonFiniteAction,
    /// `step` was called after the episode ended, or before any `reset`.
    #[error("the episode is over (or was never reset): call reset first")]
    EpisodeOver,
}

/// A Gymnasium-shaped environment: `reset(seed)` then `step(action)` until
/// `terminated` or `truncated`. Object-safe so tasks can be picked at run time.
pub trait Env: Send {
    /// The observation and action spaces.
    fn spec(&self) -> &EnvSpec;
    /// Starts a new episode whose initial state is drawn from `seed`.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Applies one action in [-1, 1]^n (values outside are clipped).
    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError>;
}

/// Checks an action's length and finiteness against a spec, and clips it to [-1, 1].
pub fn checked_action<const N: usize>(action: &[f32]) -> Result<[f32; N], EnvError> {
    if action.len() != N {
        return Err(EnvError::ActionDim { expected: N, got: action.len() });
    }
    if action.iter().any(|a| !a.is_finite()) {
        return Err(EnvError::NonFiniteAction);
    }
    Ok(std::array::from_fn(|i| action[i].clamp(-1.0, 1.0)))
}
