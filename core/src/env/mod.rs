//! The Gymnasium-shaped environment API shared by every task.
//!
//! Nothing here names a physics or tensor type: observations and actions are
//! plain `f32` slices, and each env scales actions from [-1, 1] itself.

mod box_pusher;
pub mod check;
pub mod couch;
pub mod drawer;
pub mod stack;
mod time_limit;
pub mod xmagical;

pub use box_pusher::{BoxPusher, BoxPusherConfig, BoxPusherLayout, BoxPusherScene, Dynamics, Physics, SILO_OBSTACLES};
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

impl StepResult {
    /// A physics env's step: its task reward as the only term; only wrappers (the time limit,
    /// early success) end episodes.
    pub fn task(obs: Vec<f32>, reward: f32, success: bool) -> Self {
        Self {
            obs,
            reward,
            terminated: false,
            truncated: false,
            info: StepInfo { success, terms: vec![("task", reward)] },
        }
    }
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
    /// An intervention named a body the env does not let people move.
    #[error("unknown body `{name}`; movable bodies: {known}")]
    UnknownBody {
        /// The name asked for.
        name: String,
        /// The movable bodies, comma-separated.
        known: String,
    },
    /// The plan for the next part of a multi-part build could not be made.
    #[error("the next part's plan failed: {0}")]
    NextPart(String),
    /// An intervention held NaN or an infinity.
    #[error("intervention holds a non-finite value")]
    NonFiniteIntervention,
    /// A body would be placed into another one.
    #[error("`{body}` cannot be placed there: `{other}` stands in the way")]
    Occupied {
        /// The body being placed.
        body: String,
        /// The body in the way.
        other: String,
    },
}

/// A person's push on the world during an episode (a drag or a kick in the workbench).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Intervention {
    /// Moves a body to `xy` and stops it (clamped into the world).
    Place {
        /// The body's name, one of the task's movable bodies.
        body: String,
        /// The new centre.
        xy: [f32; 2],
    },
    /// Adds an impulse (N·s) to a body.
    Impulse {
        /// The body's name.
        body: String,
        /// The impulse vector.
        impulse: [f32; 2],
    },
}

impl Intervention {
    /// The body it acts on.
    pub fn body(&self) -> &str {
        match self {
            Self::Place { body, .. } | Self::Impulse { body, .. } => body,
        }
    }

    /// Refuses NaN and infinities.
    pub fn check(&self) -> Result<(), EnvError> {
        let v = match self {
            Self::Place { xy, .. } => xy,
            Self::Impulse { impulse, .. } => impulse,
        };
        if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(EnvError::NonFiniteIntervention) }
    }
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
