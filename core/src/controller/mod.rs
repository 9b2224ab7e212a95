//! Controllers act on what the trajectory env shows: scripted oracles, simple
//! baselines, and (later) learned policies behind the same trait.

mod box_pusher;
mod couch;
mod drawer;
mod policy;
mod stack;
mod xmagical;

pub use box_pusher::BoxPusherOracle;
pub use couch::CouchOracle;
pub use drawer::DrawerOracle;
pub use policy::{Inputs, PolicyController, gather_inputs, step_input};
pub use stack::StackOracle;
pub use xmagical::XMagicalOracle;

use rand::RngExt;

use crate::task::{BoxPusherTask, CouchTask, DrawerTask, StackTask, TaskEnv, XMagicalTask};
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Anything that picks an action from the trajectory env's view.
pub trait Controller: Send {
    /// The action for the current step, in [-1, 1]^n.
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32>;

    /// What the last `act` attended to, if the controller is a transformer that was asked to record it.
    fn attention(&self) -> Option<&Attention> {
        None
    }
}

/// The last token's attention at one step: `weights[layer][head][token]` over the
/// `plan_tokens` plan tokens followed by the student frames.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Attention {
    /// `[layers][heads][plan_tokens + k]` softmax weights (each row sums to 1).
    pub weights: Vec<Vec<Vec<f32>>>,
    /// How many of the leading tokens are plan tokens.
    pub plan_tokens: usize,
}

/// The scripted oracle of `task`'s family. The pairing lives here, above both layers, so that
/// tasks never import controllers (ARCHITECTURE.md). Every built-in task has one; a task type
/// added without one here is a programming error, which the registry test catches.
pub fn oracle(task: &dyn TaskEnv) -> Box<dyn Controller> {
    let any = task.as_any();
    if any.is::<BoxPusherTask>() {
        Box::new(BoxPusherOracle::default())
    } else if any.is::<CouchTask>() {
        Box::new(CouchOracle::default())
    } else if any.is::<StackTask>() {
        Box::new(StackOracle)
    } else if any.is::<DrawerTask>() {
        Box::new(DrawerOracle)
    } else if any.is::<XMagicalTask>() {
        Box::new(XMagicalOracle)
    } else {
        panic!("no oracle is paired with task `{}` (controller::oracle)", task.info().id)
    }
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

/// Episodes (seeds `0..episodes`) that a controller solves with `bias` added to every action, as a
/// clone's steady error would be: a test that an oracle's labels still lead to success from there.
#[cfg(test)]
fn solved_with_bias(task: &str, episodes: u64, bias: &[f32], make: impl Fn() -> Box<dyn Controller>) -> usize {
    let traj = crate::traj_env::TrajConfig { early_success: true, ..Default::default() };
    let mut solved = 0;
    for seed in 0..episodes {
        let mut env = TrajectoryEnv::new(crate::task::make(task).unwrap(), traj.clone());
        let mut obs = env.reset(seed).unwrap();
        let mut controller = make();
        loop {
            let mut a = controller.act(&env, &obs);
            a.iter_mut().zip(bias).for_each(|(a, b)| *a += b);
            let (next, r) = env.step(&a).unwrap();
            obs = next;
            if r.terminated || r.truncated {
                solved += r.info.success as usize;
                break;
            }
        }
    }
    solved
}
