//! An interactive episode for the workbench: a trajectory env, a controller
//! and the frames a viewer draws. The browser (wasm) and the server share it.

use serde::Serialize;

use crate::controller::Controller;
use crate::env::StepInfo;
use crate::rollout::RolloutError;
use crate::task;
use crate::traj_env::{TrajConfig, TrajObs, TrajectoryEnv};

/// What a viewer draws after a step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frame {
    /// Steps taken in the episode.
    pub step: usize,
    /// Bodies, goal and obstacles as plain data.
    pub scene: serde_json::Value,
    /// The full-resolution plan being followed.
    pub plan: Vec<Vec<f32>>,
    /// The matcher's farthest plan index.
    pub farthest: usize,
    /// The plan index matched on this step (0 when none).
    pub closest: usize,
    /// The last step's reward terms by name.
    pub terms: Vec<(&'static str, f32)>,
    /// The last step's reward.
    pub reward: f32,
    /// Whether the task is solved.
    pub success: bool,
    /// Whether the episode has ended.
    pub done: bool,
}

/// One episode of one task, driven step by step by a controller.
pub struct Player {
    env: TrajectoryEnv,
    controller: Box<dyn Controller>,
    obs: TrajObs,
    seed: u64,
    /// The last step's reward and info.
    last: Option<(f32, StepInfo)>,
}

impl Player {
    /// Starts `task_id` from `seed` with its heuristic plan; the task's oracle drives it.
    pub fn new(task_id: &str, seed: u64, traj: TrajConfig) -> Result<Self, RolloutError> {
        let mut env = TrajectoryEnv::new(task::make(task_id)?, TrajConfig { early_success: true, ..traj });
        let obs = env.reset(seed)?;
        let controller = env.task().oracle();
        Ok(Self { env, controller, obs, seed, last: None })
    }

    /// Hands control to `controller` (the oracle, a policy, …).
    pub fn set_controller(&mut self, controller: Box<dyn Controller>) {
        self.controller = controller;
    }

    /// Restarts the episode and follows a plan dreamed from a sketch; the old plan stays on error.
    pub fn set_sketch(&mut self, sketch: &[[f32; 2]]) -> Result<Frame, RolloutError> {
        let raw = self.env.task().plan_from_sketch(sketch)?;
        self.obs = self.env.reset(self.seed)?;
        self.obs = self.env.set_plan(&raw)?;
        self.last = None;
        Ok(self.frame())
    }

    /// Re-plans from the current state with the heuristic.
    pub fn replan(&mut self) -> Result<Frame, RolloutError> {
        self.obs = self.env.replan(self.seed as usize % 4)?;
        Ok(self.frame())
    }

    /// Runs up to `n` steps (fewer if the episode ends) and returns the frame after each.
    pub fn step(&mut self, n: usize) -> Result<Vec<Frame>, RolloutError> {
        let mut frames = Vec::with_capacity(n);
        for _ in 0..n {
            if self.env.is_over() {
                break;
            }
            let action = self.controller.act(&self.env, &self.obs);
            let (obs, r) = self.env.step(&action)?;
            self.obs = obs;
            self.last = Some((r.reward, r.info));
            frames.push(self.frame());
        }
        Ok(frames)
    }

    /// The current frame.
    pub fn frame(&self) -> Frame {
        let ms = self.env.match_state();
        let (reward, info) = self.last.clone().unwrap_or_default();
        Frame {
            step: self.env.task().steps(),
            scene: self.env.task().scene(),
            plan: self.env.plan().full.clone(),
            farthest: ms.farthest,
            closest: ms.closest,
            terms: info.terms,
            reward,
            success: info.success,
            done: self.env.is_over(),
        }
    }

    /// The trajectory env (for attention maps, inputs, …).
    pub fn env(&self) -> &TrajectoryEnv {
        &self.env
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oracle_plays_an_episode_to_success() {
        let mut p = Player::new("box-pusher", 7, TrajConfig::default()).unwrap();
        let frames = p.step(300).unwrap();
        let last = frames.last().unwrap();
        assert!(last.success && last.done, "{last:?}");
        assert!(frames.len() < 200);
        // Once over, stepping returns no frames rather than an error.
        assert!(p.step(5).unwrap().is_empty());
        assert!(frames.windows(2).all(|w| w[1].farthest >= w[0].farthest));
    }

    #[test]
    fn sketches_restart_the_episode_and_bad_ones_keep_the_plan() {
        let mut p = Player::new("box-pusher", 3, TrajConfig::default()).unwrap();
        p.step(10).unwrap();
        let before = p.frame().plan;
        assert!(p.set_sketch(&[[0.0, 0.0], [f32::NAN, 0.0]]).is_err());
        assert_eq!(p.frame().plan, before);
        let f = p.set_sketch(&[[0.1, 0.1], [0.4, 0.4]]).unwrap();
        assert_eq!(f.step, 0);
        assert_ne!(f.plan, before);
    }
}
