//! The Block Stacking oracle: a scripted grasp, lift, carry, place and release.
//!
//! It reads the observation (hand, fingers, current block) and the plan's last
//! state (home and the block's goal). Horizontal moves happen at a safe height
//! so that the fingers clear every tower; a block that slips is picked up again.

use super::Controller;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Hand height above a grasped block's centre (the env's finger drop).
const DROP: f32 = 0.093;
/// Hand target offset per unit action (the env's reach).
const REACH: f32 = 0.2;
/// Steps to hold still while the fingers close or open.
const GRIP_STEPS: u8 = 4;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Approach,
    Descend,
    Close(u8),
    Carry,
    Release(u8),
    Retreat,
}

/// A scripted pick-and-place controller for the stacking tasks.
pub struct StackOracle {
    phase: Phase,
    plan_version: u64,
    goal: Option<[f32; 3]>,
}

impl Default for StackOracle {
    fn default() -> Self {
        Self { phase: Phase::Approach, plan_version: u64::MAX, goal: None }
    }
}

fn d3(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn dxy(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The next hand target toward `target`: up to `safe` first, across, then down.
fn via_safe_height(hand: [f32; 3], target: [f32; 3], safe: f32) -> [f32; 3] {
    if dxy(hand, target) > 0.004 {
        if hand[2] < safe - 0.01 { [hand[0], hand[1], safe] } else { [target[0], target[1], safe] }
    } else {
        target
    }
}

impl Controller for StackOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        let plan = &env.plan().full;
        let end = &plan[plan.len() - 1];
        let home = [end[0], end[1], end[2]];
        let goal = [end[3], end[4], end[5]];
        if obs.plan_version != self.plan_version {
            self.plan_version = obs.plan_version;
            // A re-plan for the same goal keeps the grasp; a new goal (next block) starts over.
            if self.goal != Some(goal) {
                self.phase = Phase::Approach;
            }
            self.goal = Some(goal);
        }
        let o = &obs.obs;
        let hand = [o[0], o[1], o[2]];
        let block = [o[10], o[11], o[12]];
        // Travel as high as the plan does, so that the matcher keeps up; never lower than the tower needs.
        let plan_top = plan.iter().map(|p| p[2]).fold(0.0f32, f32::max);
        let safe = (goal[2] + DROP + 0.12).max(plan_top.min(0.5));
        let site = [hand[0], hand[1], hand[2] - DROP];
        let held = d3(site, block) < 0.015;

        let (target, open) = match self.phase {
            Phase::Approach => {
                let above = [block[0], block[1], block[2] + DROP];
                if dxy(hand, above) < 0.004 {
                    self.phase = Phase::Descend;
                }
                (via_safe_height(hand, above, safe), true)
            }
            Phase::Descend => {
                let at = [block[0], block[1], block[2] + DROP];
                if d3(hand, at) < 0.004 {
                    self.phase = Phase::Close(0);
                }
                (at, true)
            }
            Phase::Close(n) => {
                self.phase = if n + 1 >= GRIP_STEPS { Phase::Carry } else { Phase::Close(n + 1) };
                (hand, false)
            }
            Phase::Carry => {
                if !held {
                    self.phase = Phase::Approach;
                    (hand, true)
                } else {
                    // Aim the block, not the hand, at the goal (it may sit off-centre in the fingers).
                    let at = std::array::from_fn(|i| goal[i] + hand[i] - block[i] + if i == 2 { 0.003 } else { 0.0 });
                    if d3(block, goal) < 0.006 {
                        self.phase = Phase::Release(0);
                    }
                    (via_safe_height(hand, at, safe), false)
                }
            }
            Phase::Release(n) => {
                self.phase = if n + 1 >= GRIP_STEPS { Phase::Retreat } else { Phase::Release(n + 1) };
                (hand, true)
            }
            Phase::Retreat => {
                if d3(block, goal) > 0.02 {
                    // It fell off the goal: pick it up again.
                    self.phase = Phase::Approach;
                }
                (via_safe_height(hand, home, safe), true)
            }
        };
        let mut a: Vec<f32> = (0..3).map(|i| ((target[i] - hand[i]) / REACH).clamp(-1.0, 1.0)).collect();
        a.push(if open { 1.0 } else { -1.0 });
        a
    }
}
