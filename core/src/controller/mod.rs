//! Controllers act on what the trajectory env shows: scripted oracles, simple
//! baselines, and (later) learned policies behind the same trait.

mod box_pusher;
mod policy;

pub use box_pusher::BoxPusherOracle;
pub use policy::PolicyController;

use rand::RngExt;

use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Anything that picks an action from the trajectory env's view.
pub trait Controller: Send {
    /// The action for the current step, in [-1, 1]^n.
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32>;
}

/// Uniformly random actions: the bar any learner must clear.
pub struct RandomController {
    rng: crate::Rng,
}

impl RandomController {
    /// A random controller drawing from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { rng: crate::rng(seed) }
    }
}

impl Controller for RandomController {
    fn act(&mut self, env: &TrajectoryEnv, _obs: &TrajObs) -> Vec<f32> {
        (0..env.task().spec().action.dim()).map(|_| self.rng.random_range(-1.0..=1.0)).collect()
    }
}
