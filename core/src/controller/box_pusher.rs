//! The Box Pusher oracle: get behind the box, push it along the plan.
//!
//! Contacts are frictionless and rotations locked, so a face push moves the box
//! only along the face normal. The oracle therefore pushes along one axis at a
//! time: the axis with the larger remaining gap to the plan's next box target.

use super::Controller;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Plan states looked ahead of the box's nearest plan state.
const LOOKAHEAD: usize = 2;
/// Agent-centre offset behind the box while lining up (box and agent touch at 0.1).
const BEHIND: f32 = 0.13;
/// Lateral clearance when walking around the box.
const SIDE: f32 = 0.15;
/// Proportional gain from position error (m) to action.
const GAIN: f32 = 6.0;
/// The final push stops once the box is this close to the plan's last box position.
const DONE: f32 = 0.03;

/// A scripted plan follower for Box Pusher; it reads only the observation and the plan.
#[derive(Default)]
pub struct BoxPusherOracle {
    cursor: usize,
    plan_version: u64,
}

fn sub(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn norm(a: [f32; 2]) -> f32 {
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}

/// An action that drives the agent toward `target`.
fn seek(agent: [f32; 2], target: [f32; 2], gain: f32) -> Vec<f32> {
    let e = sub(target, agent);
    vec![(gain * e[0]).clamp(-1.0, 1.0), (gain * e[1]).clamp(-1.0, 1.0)]
}

impl Controller for BoxPusherOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        if obs.plan_version != self.plan_version {
            self.plan_version = obs.plan_version;
            self.cursor = 0;
        }
        let agent = [obs.obs[0], obs.obs[1]];
        let bx = [obs.obs[2], obs.obs[3]];
        let plan = &env.plan().full;
        let box_at = |i: usize| [plan[i][2], plan[i][3]];
        // Advance the cursor to the plan state whose box is nearest the real box, never backwards.
        let window = (self.cursor..plan.len()).take(15);
        self.cursor = window.min_by(|&i, &j| norm(sub(box_at(i), bx)).total_cmp(&norm(sub(box_at(j), bx)))).unwrap_or(self.cursor);
        let last = plan.len() - 1;
        let target = box_at((self.cursor + LOOKAHEAD).min(last));
        let gap = sub(target, bx);
        if self.cursor + LOOKAHEAD >= last && norm(sub(box_at(last), bx)) < DONE {
            return vec![0.0, 0.0];
        }
        // Push along the axis with the larger gap; (d, n) is the push frame.
        let axis = if gap[0].abs() >= gap[1].abs() { 0 } else { 1 };
        let mut d = [0.0; 2];
        d[axis] = gap[axis].signum();
        let n = [-d[1], d[0]];
        let rel = sub(agent, bx);
        let u = rel[0] * d[0] + rel[1] * d[1];
        let v = rel[0] * n[0] + rel[1] * n[1];
        let at = |u: f32, v: f32| [bx[0] + d[0] * u + n[0] * v, bx[1] + d[1] * u + n[1] * v];
        if u < -0.09 && v.abs() < 0.03 {
            // Lined up: push, slowing down as the gap closes, and correct the lateral offset.
            let speed = (gap[axis].abs() * GAIN).clamp(0.15, 1.0);
            let lateral = (-v * GAIN).clamp(-1.0, 1.0);
            return vec![(d[0] * speed + n[0] * lateral).clamp(-1.0, 1.0), (d[1] * speed + n[1] * lateral).clamp(-1.0, 1.0)];
        }
        if u < -0.11 {
            // Behind the box but off-line: slide over to the push line.
            return seek(agent, at(-BEHIND, 0.0), GAIN);
        }
        if v.abs() < SIDE - 0.01 {
            // Beside or ahead of the box: step out sideways first, so the box is not pushed.
            let side = if v >= 0.0 { SIDE } else { -SIDE };
            return seek(agent, at(u, side), GAIN);
        }
        // Clear of the box to the side: go back past it.
        seek(agent, at(-BEHIND, v), GAIN)
    }
}
