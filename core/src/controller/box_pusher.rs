//! The Box Pusher oracle: get behind the box, push it along the plan.
//!
//! Contacts are frictionless and rotations locked, so a face push moves the box
//! only along the face normal. The oracle therefore pushes along one axis at a
//! time: the axis with the larger gap to the plan's next box target. The agent
//! is moved by a PD law on position; its velocity is estimated from observations.

use super::Controller;
use crate::env::Dynamics;
use crate::task::BoxPusherTask;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// How far ahead along the plan the box is steered, metres.
const LOOKAHEAD: f32 = 0.12;
/// Plan states searched ahead of the cursor for the box's position.
const WINDOW: usize = 15;
/// Agent-centre offset behind the box while lining up (box and agent touch at 0.1).
const BEHIND: f32 = 0.13;
/// Lateral clearance when walking around the box.
const SIDE: f32 = 0.15;
/// How far short of `SIDE` a step out may stop and still count as clear of the box: more than
/// the 1.4 cm at which floor friction (the reference's dynamics) stops the PD law's small pushes.
const STEP_OUT_MARGIN: f32 = 0.03;
/// PD gains from position error (m) and velocity (m/s) to action, near critical damping
/// for the agent's 200 m/s² per unit action and damping 30.
const KP: f32 = 4.0;
const KD: f32 = 0.12;
/// The final push stops once the box is this close to the plan's last box position.
const DONE: f32 = 0.03;

/// Position errors below this get no friction feed-forward, so the agent settles instead of dithering.
const FF_DEADBAND: f32 = 0.002;

/// The PD law's adaptation to the env's dynamics: `KP` and `KD` were tuned on rapier's, whose
/// steady speed per unit action is `F/(m·c)`; PhysX's damping order gives `(1 − c·dt)` of that, so
/// its gains are scaled back up, and its floor friction eats `μ·g·dt` of speed each step.
struct Gains {
    scale: f32,
    friction: f32,
}

impl Gains {
    fn of(env: &TrajectoryEnv) -> Self {
        let cfg = env.task().as_any().downcast_ref::<BoxPusherTask>().map(|t| t.env().config());
        match cfg {
            Some(c) if c.dynamics == Dynamics::Physx => {
                let keep = (1.0 - c.damping * c.dt).max(0.05);
                // Action that the friction of one step cancels: keep·F/m·dt·a = μ·g·dt.
                let friction = c.floor_friction * c.gravity * c.agent_mass / (keep * c.force_scale);
                Self { scale: 1.0 / keep, friction }
            }
            _ => Self { scale: 1.0, friction: 0.0 },
        }
    }
}

/// A scripted plan follower for Box Pusher; it reads the observation, the plan and the env's
/// dynamics constants.
#[derive(Default)]
pub struct BoxPusherOracle {
    cursor: usize,
    plan_version: u64,
    last_agent: Option<[f32; 2]>,
}

fn sub(a: [f32; 2], b: [f32; 2]) -> [f32; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn norm(a: [f32; 2]) -> f32 {
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}

impl BoxPusherOracle {
    /// The plan index whose box is nearest the real box (the latest of equals, since the box
    /// rests during the approach), searched forward from the cursor.
    fn advance(&mut self, plan: &[Vec<f32>], bx: [f32; 2]) {
        let mut best = (self.cursor, f32::INFINITY);
        for i in (self.cursor..plan.len()).take(WINDOW) {
            let d = norm(sub([plan[i][2], plan[i][3]], bx));
            if d <= best.1 + 1e-6 {
                best = (i, d.min(best.1));
            }
        }
        self.cursor = best.0;
    }
}

impl Controller for BoxPusherOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        if obs.plan_version != self.plan_version {
            self.plan_version = obs.plan_version;
            self.cursor = 0;
        }
        let agent = [obs.obs[0], obs.obs[1]];
        let bx = [obs.obs[2], obs.obs[3]];
        let dt = env.task().spec().dt;
        let vel = self.last_agent.map_or([0.0; 2], |p| [(agent[0] - p[0]) / dt, (agent[1] - p[1]) / dt]);
        self.last_agent = Some(agent);
        let gains = Gains::of(env);
        let seek = |target: [f32; 2]| -> Vec<f32> {
            let e = sub(target, agent);
            (0..2)
                .map(|i| {
                    let a = gains.scale * (KP * e[i] - KD * vel[i]);
                    // Static floor friction swallows pushes below `friction`; add it on top.
                    let a = if e[i].abs() > FF_DEADBAND { a + gains.friction * e[i].signum() } else { a };
                    a.clamp(-1.0, 1.0)
                })
                .collect()
        };

        let plan = &env.plan().full;
        let box_at = |i: usize| [plan[i][2], plan[i][3]];
        self.advance(plan, bx);
        let last = plan.len() - 1;
        let ahead = (self.cursor..=last).find(|&i| norm(sub(box_at(i), bx)) >= LOOKAHEAD).unwrap_or(last);
        let gap = sub(box_at(ahead), bx);
        if ahead == last && norm(gap) < DONE {
            return seek(agent);
        }
        // Push along the axis with the larger gap; (d, n) is the push frame.
        let axis = if gap[0].abs() >= gap[1].abs() { 0 } else { 1 };
        let other = 1 - axis;
        let mut d = [0.0; 2];
        d[axis] = gap[axis].signum();
        let n = [-d[1], d[0]];
        let rel = sub(agent, bx);
        let u = rel[0] * d[0] + rel[1] * d[1];
        let v = rel[0] * n[0] + rel[1] * n[1];
        let at = |u: f32, v: f32| [bx[0] + d[0] * u + n[0] * v, bx[1] + d[1] * u + n[1] * v];
        if u < -0.09 && v.abs() < 0.03 {
            // Lined up: drive to where the agent stands when the box reaches the end of this
            // straight stretch of the plan, keeping the agent on the push line.
            let end = (ahead..=last)
                .take_while(|&i| (box_at(i)[other] - box_at(ahead)[other]).abs() < 0.02)
                .last()
                .unwrap_or(ahead);
            let mut goal = box_at(end);
            goal[axis] -= d[axis] * 0.1;
            goal[other] = bx[other];
            return seek(goal);
        }
        if u < -0.11 {
            // Behind the box but off-line: slide over to the push line.
            return seek(at(-BEHIND, 0.0));
        }
        if v.abs() < SIDE - STEP_OUT_MARGIN {
            // Beside or ahead of the box: step out sideways first, so the box is not pushed.
            return seek(at(u, if v >= 0.0 { SIDE } else { -SIDE }));
        }
        // Clear of the box to the side: go back past it.
        seek(at(-BEHIND, v))
    }
}
