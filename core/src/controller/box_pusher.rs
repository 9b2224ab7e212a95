//! The Box Pusher oracle: get behind the box, push it along the plan.
//!
//! Contacts are frictionless and rotations locked, so a face push moves the box
//! only along the face normal. The oracle therefore pushes along one axis at a
//! time: the axis with the larger gap to the plan's next box target. The agent
//! is moved by a PD law on position; its velocity is estimated from observations.
//!
//! SILO's Obstacle Push plans through an obstacle on purpose; there the oracle pushes the box
//! along a detour of its own, through the gap on the goal's side, to the plan's goal.

use super::Controller;
use crate::env::{BoxPusherConfig, BoxPusherScene, Dynamics};
use crate::task::BoxPusherTask;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// How far ahead along the plan the box is steered, metres.
const LOOKAHEAD: f32 = 0.12;
/// Plan states searched ahead of the cursor for the box's position.
const WINDOW: usize = 15;
/// The agent–box contact distance the offsets below were tuned for (Box Pusher's cubes).
const TUNED_CONTACT: f32 = 0.1;
/// Agent-centre offset behind the box while lining up.
const BEHIND: f32 = 0.13;
/// Lateral clearance when walking around the box.
const SIDE: f32 = 0.15;
/// The agent counts as lined up behind the box inside this offset, and as off-line behind it
/// past `OFF_LINE`.
const LINED_UP: f32 = 0.09;
const OFF_LINE: f32 = 0.11;
/// SILO's stick (4× Box Pusher's acceleration, 50 steps an episode) is steered by inverse
/// dynamics instead: each step asks for this fraction of the remaining error, at most `SILO_MAX_STEP`
/// metres (both picked on seeds 0–63).
const SILO_FRACTION: f32 = 0.5;
const SILO_MAX_STEP: f32 = 0.1;
/// SILO's detour: the box passes the obstacle row with its centre in this |x| range, between two
/// obstacles with 3 cm to spare on either side.
const GAP_X: [f32; 2] = [0.13, 0.27];
/// SILO's detour moves the box across this far below the obstacle row.
const BELOW_ROW: f32 = 0.2;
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

/// The fraction of its velocity a body keeps through one step's damping.
fn keep(c: &BoxPusherConfig) -> f32 {
    match c.dynamics {
        Dynamics::Rapier => 1.0 / (1.0 + c.damping * c.dt),
        Dynamics::Physx => (1.0 - c.damping * c.dt).max(0.05),
    }
}

/// The action that moves the agent by `fraction` of the error `e` next step (at most
/// `max_step`), given its velocity `vel`: the damped velocity update solved for the force.
fn inverse_seek(c: &BoxPusherConfig, e: [f32; 2], vel: [f32; 2], fraction: f32, max_step: f32) -> Vec<f32> {
    let len = norm(e);
    let speed = (fraction * len).min(max_step) / c.dt;
    let per_action = c.force_scale / c.agent_mass * c.dt;
    (0..2)
        .map(|i| {
            let want = if len > 1e-6 { e[i] / len * speed } else { 0.0 };
            ((want / keep(c) - vel[i]) / per_action).clamp(-1.0, 1.0)
        })
        .collect()
}

impl Gains {
    fn of(c: &BoxPusherConfig) -> Self {
        match c.dynamics {
            Dynamics::Physx => {
                let keep = keep(c);
                // Action that the friction of one step cancels: keep·F/m·dt·a = μ·g·dt.
                let friction = c.floor_friction * c.gravity * c.agent_mass / (keep * c.force_scale);
                Self { scale: 1.0 / keep, friction }
            }
            Dynamics::Rapier => Self { scale: 1.0, friction: 0.0 },
        }
    }
}

/// Box positions of SILO's detour, [`crate::plan::box_pusher::DREAM_STEP`] apart, in the plan's
/// 4-D layout (only the box is read): up to below the obstacle row (the agent starts behind the
/// box), across to the gap on the goal's side, up to the goal's height, then across to the goal.
fn silo_detour(from: [f32; 2], goal: [f32; 2]) -> Vec<Vec<f32>> {
    let x = goal[0].abs().clamp(GAP_X[0], GAP_X[1]).copysign(goal[0]);
    let below = crate::env::SILO_OBSTACLES[0][1] - BELOW_ROW;
    let corners = [from, [from[0], below], [x, below], [x, goal[1]], goal];
    let mut path = vec![vec![0.0, 0.0, from[0], from[1]]];
    for w in corners.windows(2) {
        let len = norm(sub(w[1], w[0]));
        if len < 1e-4 {
            continue;
        }
        let n = (len / crate::plan::box_pusher::DREAM_STEP).ceil() as usize;
        for i in 1..=n {
            let t = i as f32 / n as f32;
            path.push(vec![0.0, 0.0, w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])]);
        }
    }
    path
}

/// A scripted plan follower for Box Pusher; it reads the observation, the plan and the env's
/// dynamics constants.
#[derive(Default)]
pub struct BoxPusherOracle {
    cursor: usize,
    plan_version: u64,
    last_agent: Option<[f32; 2]>,
    /// The box path followed instead of the plan's (SILO's detour around the obstacles).
    detour: Option<Vec<Vec<f32>>>,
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
    fn advance(cursor: usize, plan: &[Vec<f32>], bx: [f32; 2]) -> usize {
        let mut best = (cursor, f32::INFINITY);
        for i in (cursor..plan.len()).take(WINDOW) {
            let d = norm(sub([plan[i][2], plan[i][3]], bx));
            if d <= best.1 + 1e-6 {
                best = (i, d.min(best.1));
            }
        }
        best.0
    }
}

impl Controller for BoxPusherOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        let agent = [obs.obs[0], obs.obs[1]];
        let bx = [obs.obs[2], obs.obs[3]];
        let default_cfg = BoxPusherConfig::default();
        let task = env.task().as_any().downcast_ref::<BoxPusherTask>();
        let cfg = task.map_or(&default_cfg, |t| t.env().config());
        if obs.plan_version != self.plan_version {
            self.plan_version = obs.plan_version;
            self.cursor = 0;
            self.detour = (cfg.scene == BoxPusherScene::SiloObstaclePush).then(|| {
                let end = env.plan().full.last().expect("plans are never empty");
                silo_detour(bx, [end[2], end[3]])
            });
        }
        let dt = env.task().spec().dt;
        let vel = self.last_agent.map_or([0.0; 2], |p| [(agent[0] - p[0]) / dt, (agent[1] - p[1]) / dt]);
        self.last_agent = Some(agent);
        let gains = Gains::of(cfg);
        // Offsets grow with the contact distance (0 for Box Pusher's cubes, so exactly as tuned).
        let grow = cfg.contact() - TUNED_CONTACT;
        let (behind, side) = (BEHIND + grow, SIDE + grow);
        let silo = cfg.scene == BoxPusherScene::SiloObstaclePush;
        let seek = |target: [f32; 2]| -> Vec<f32> {
            let e = sub(target, agent);
            if silo {
                return inverse_seek(cfg, e, vel, SILO_FRACTION, SILO_MAX_STEP);
            }
            (0..2)
                .map(|i| {
                    let a = gains.scale * (KP * e[i] - KD * vel[i]);
                    // Static floor friction swallows pushes below `friction`; add it on top.
                    let a = if e[i].abs() > FF_DEADBAND { a + gains.friction * e[i].signum() } else { a };
                    a.clamp(-1.0, 1.0)
                })
                .collect()
        };

        let plan = self.detour.as_deref().unwrap_or(&env.plan().full);
        let box_at = |i: usize| [plan[i][2], plan[i][3]];
        let cursor = Self::advance(self.cursor, plan, bx);
        self.cursor = cursor;
        let last = plan.len() - 1;
        let ahead = (cursor..=last).find(|&i| norm(sub(box_at(i), bx)) >= LOOKAHEAD).unwrap_or(last);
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
        if u < -(LINED_UP + grow) && v.abs() < 0.03 {
            // Lined up: drive to where the agent stands when the box reaches the end of this
            // straight stretch of the plan, keeping the agent on the push line.
            let end = (ahead..=last)
                .take_while(|&i| (box_at(i)[other] - box_at(ahead)[other]).abs() < 0.02)
                .last()
                .unwrap_or(ahead);
            let mut goal = box_at(end);
            goal[axis] -= d[axis] * cfg.contact();
            goal[other] = bx[other];
            return seek(goal);
        }
        if u < -(OFF_LINE + grow) {
            // Behind the box but off-line: slide over to the push line.
            return seek(at(-behind, 0.0));
        }
        if v.abs() < side - STEP_OUT_MARGIN {
            // Beside or ahead of the box: step out sideways first, so the box is not pushed.
            return seek(at(u, if v >= 0.0 { side } else { -side }));
        }
        // Clear of the box to the side: go back past it.
        seek(at(-behind, v))
    }
}

#[cfg(test)]
mod tests {
    use crate::rollout::{EpisodeOptions, evaluate};
    use crate::traj_env::TrajConfig;

    #[test]
    fn the_oracle_pushes_silo_boxes_around_the_obstacle_the_plan_crosses() {
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let opts = EpisodeOptions::default();
        let (report, _) =
            evaluate("silo-obstacle-push", &traj, 64, 0, &opts, &|env| crate::controller::oracle(env.task())).unwrap();
        // 58 of seeds 0–63, where its two constants were picked.
        assert!(report.success_rate >= 0.85, "{report:?}");
    }
}
