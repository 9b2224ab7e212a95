//! The scripted Couch Moving controller: follow the plan with a velocity
//! controller, keep the couch's long axis along it, and turn the couch round in
//! a chamber when the plan's coming corner needs its legs on the other side.
//!
//! It reads only what a policy reads — the observation (position, heading, the
//! 3×3 wall patch) and the plan — so that its actions can be cloned: a chamber
//! is where the patch is all free, and the coming corner is the plan's next
//! change of axis. Its only memory is its progress along the plan and a turn
//! begun. It follows sketches as well as the heuristic plan.

use super::Controller;
use crate::env::couch::to_cell;
use crate::task::CouchTask;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Drives the couch along the plan to its end.
#[derive(Clone, Debug)]
pub struct CouchOracle {
    /// Cruise speed, cells per second.
    pub speed: f32,
    /// Speed where the wall patch shows a chamber near, cells per second.
    pub chamber_speed: f32,
    /// How far ahead on the path the couch steers to, cells.
    pub lookahead: f32,
    /// Proportional gain of the heading controller (action per radian).
    pub turn_gain: f32,
    /// Turn the couch round in a chamber when the coming corner needs it (off: keep the legs' side).
    pub turn_round: bool,
    /// The plan in cells, densified to quarter cells, with the axis each point moves along.
    path: Vec<[f32; 2]>,
    axes: Vec<[i32; 2]>,
    /// Index into `path` of the last nearest point (progress only moves forward).
    progress: usize,
    plan_version: u64,
    /// The chamber cell the couch is being turned round in, until the turn is done. The one memory
    /// beyond the plan and the frames: without it, a couch that drove out of the chamber mid-turn
    /// is not sent back, and DAgger's mixture recovered far less (measured, DESIGN.md).
    turning: Option<[f32; 2]>,
    /// The last position (cells), for the velocity estimate.
    last_pos: Option<[f32; 2]>,
}

impl Default for CouchOracle {
    fn default() -> Self {
        Self {
            speed: 15.0,
            chamber_speed: 6.0,
            lookahead: 1.5,
            turn_gain: 2.0,
            turn_round: true,
            path: Vec::new(),
            axes: Vec::new(),
            progress: 0,
            plan_version: u64::MAX,
            turning: None,
            last_pos: None,
        }
    }
}

fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    (a + std::f32::consts::PI).rem_euclid(t) - std::f32::consts::PI
}

/// The dominant axis of a step, as a unit grid direction.
fn axis(d: [f32; 2]) -> [i32; 2] {
    if d[0].abs() >= d[1].abs() { [d[0].signum() as i32, 0] } else { [0, d[1].signum() as i32] }
}

/// The plan (world units) in cells, made Manhattan and densified to quarter cells, with each
/// point's axis of travel (the last point repeats the one before).
///
/// ε-resampling cuts every corner of the maze's path by up to ε (2.5 cells, more than a corridor's
/// width), so a step that changes both coordinates is split at the corner it cut: the point that
/// keeps the previous axis first.
fn densify(plan: &[Vec<f32>]) -> (Vec<[f32; 2]>, Vec<[i32; 2]>) {
    let cells: Vec<[f32; 2]> = plan.iter().map(|p| to_cell([p[0], p[1]])).collect();
    let mut corners: Vec<[f32; 2]> = cells.first().copied().into_iter().collect();
    let mut previous = None;
    for w in cells.windows(2) {
        let (a, b) = (w[0], w[1]);
        let gap = [b[0] - a[0], b[1] - a[1]];
        if gap[0].abs() > 0.3 && gap[1].abs() > 0.3 {
            let along_x = previous.map_or(gap[0].abs() >= gap[1].abs(), |d: [i32; 2]| d[0] != 0);
            corners.push(if along_x { [b[0], a[1]] } else { [a[0], b[1]] });
            previous = Some(if along_x { [0, gap[1].signum() as i32] } else { [gap[0].signum() as i32, 0] });
        } else {
            previous = Some(axis(gap));
        }
        corners.push(b);
    }
    let mut path: Vec<[f32; 2]> = Vec::with_capacity(plan.len() * 10);
    let mut axes = Vec::with_capacity(plan.len() * 10);
    for w in corners.windows(2) {
        let (a, b) = (w[0], w[1]);
        let gap = [b[0] - a[0], b[1] - a[1]];
        let n = ((gap[0].abs() + gap[1].abs()) * 4.0).ceil() as usize;
        for i in 0..n {
            let s = i as f32 / n as f32;
            path.push([a[0] + gap[0] * s, a[1] + gap[1] * s]);
            axes.push(axis(gap));
        }
    }
    if let Some(&last) = corners.last() {
        path.push(last);
        axes.push(axes.last().copied().unwrap_or([1, 0]));
    }
    (path, axes)
}

impl CouchOracle {
    /// The side (+1: left of the path) the legs must be on for the first corner after `from`, if any.
    fn coming_side(&self, from: usize) -> Option<f32> {
        let d = self.axes[from];
        let e = self.axes[from..].iter().find(|e| e[0] * d[0] + e[1] * d[1] == 0)?;
        Some((d[0] * e[1] - d[1] * e[0]) as f32)
    }
}

impl Controller for CouchOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        let Some(task) = env.task().as_any().downcast_ref::<CouchTask>() else { return vec![0.0; 3] };
        let cfg = task.env().config();
        if obs.plan_version != self.plan_version {
            self.plan_version = obs.plan_version;
            self.progress = 0;
            self.turning = None;
            (self.path, self.axes) = densify(&env.plan().full);
        }
        if self.path.is_empty() {
            return vec![0.0; 3];
        }
        let o = &obs.obs;
        let pos = to_cell([o[0], o[1]]);
        let th = libm::atan2f(o[2], o[3]);
        let legs = [o[3], o[2]];
        let centre = [pos[0] - cfg.thickness * legs[0], pos[1] - cfg.thickness * legs[1]];
        let v = self.last_pos.map_or([0.0; 2], |p| [(pos[0] - p[0]) / cfg.dt, (pos[1] - p[1]) / cfg.dt]);
        self.last_pos = Some(pos);

        let path = &self.path;
        let d2 = |p: &[f32; 2]| (p[0] - pos[0]).powi(2) + (p[1] - pos[1]).powi(2);
        let window = (self.progress..(self.progress + 24).min(path.len()))
            .min_by(|&i, &j| d2(&path[i]).total_cmp(&d2(&path[j])));
        self.progress = window.unwrap_or(self.progress);
        let at = |cells: f32| (self.progress + (cells / 0.25) as usize).min(path.len() - 1);
        let target = path[at(self.lookahead)];
        let tangent = {
            let (a, b) = (path[at(0.5)], path[at(2.0)]);
            let t = [b[0] - a[0], b[1] - a[1]];
            let n = (t[0] * t[0] + t[1] * t[1]).sqrt();
            if n < 1e-6 { None } else { Some([t[0] / n, t[1] / n]) }
        };

        // A chamber's centre cell is the only place whose 3×3 patch holds no wall.
        let free = o[4..13].iter().filter(|&&w| w < 0.5).count();
        let in_chamber = free == 9;
        let mut heading = th;
        let mut flipping = false;
        // Whether the coming corner needs the legs on the other side (a turn round at the next chamber).
        let mut flip_coming = false;
        if let Some(t) = tangent {
            let side_now = if t[0] * legs[1] - t[1] * legs[0] >= 0.0 { 1.0 } else { -1.0 };
            let coming = self.coming_side(self.progress);
            let side = match coming {
                Some(s) if self.turn_round && (in_chamber || self.turning.is_some()) => s,
                _ => side_now,
            };
            heading = libm::atan2f(t[1], t[0]) + side * std::f32::consts::FRAC_PI_2;
            flipping = side != side_now;
            flip_coming = coming.is_some_and(|s| s != side_now);
        }
        let err = wrap(heading - th);
        // Turning round needs the chamber: stay at its centre until the turn is done.
        self.turning = if flipping || (self.turning.is_some() && err.abs() > 0.2) {
            self.turning.or(Some([pos[0].round(), pos[1].round()]))
        } else {
            None
        };
        let hold = self.turning;
        // A half turn could go either way; always going anticlockwise keeps the action a function
        // of what the policy sees, so that it can be cloned.
        let spin = if flipping { 1.0 } else { (self.turn_gain * err).clamp(-1.0, 1.0) };
        // A corridor or corner shows 3 free cells; more means a chamber is near. Coming in slowly
        // where it must turn round makes the couch stop in the centre cell with the patch all free, so that the label
        // "stop and turn round" is a function of what the policy sees rather than of `turning`.
        let near_chamber = free > 3;
        let cruise = if self.turn_round && near_chamber && flip_coming { self.chamber_speed } else { self.speed };
        let (goal, from, speed) = match hold {
            Some(c) => (c, centre, 0.0),
            // Slow down while the couch is still turning into the path.
            None => (target, pos, cruise / (1.0 + err.abs())),
        };
        let gap = [goal[0] - from[0], goal[1] - from[1]];
        let n = (gap[0] * gap[0] + gap[1] * gap[1]).sqrt().max(1e-6);
        let v_want = if hold.is_some() {
            [gap[0] * 4.0, gap[1] * 4.0]
        } else {
            [gap[0] / n * speed.min(n * 8.0), gap[1] / n * speed.min(n * 8.0)]
        };
        // At steady state the couch moves at action × force / (mass × damping) cells per second.
        let v_max = cfg.force / (cfg.mass * cfg.damping);
        let a = |i: usize| (v_want[i] / v_max + 0.08 * (v_want[i] - v[i])).clamp(-1.0, 1.0);
        vec![a(0), a(1), spin]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::{EpisodeOptions, evaluate};
    use crate::traj_env::TrajConfig;

    fn oracle_rate(task: &str, episodes: usize, turn_round: bool) -> f64 {
        let traj = TrajConfig { early_success: true, ..TrajConfig::default() };
        let make =
            |_: &TrajectoryEnv| -> Box<dyn Controller> { Box::new(CouchOracle { turn_round, ..Default::default() }) };
        evaluate(task, &traj, episodes, 0, &EpisodeOptions::default(), &make).unwrap().0.success_rate
    }

    #[test]
    fn the_oracle_solves_short_and_long_mazes() {
        let short = oracle_rate("couch-short-3", 24, true);
        let long = oracle_rate("couch-long-5", 24, true);
        assert!(short >= 0.9 && long >= 0.9, "short-3 {short}, long-5 {long}");
    }

    /// It reads the plan, not the maze: a sketch that ends at the first chamber parks the couch there.
    #[test]
    fn the_oracle_follows_a_sketch_and_stops_where_it_ends() {
        use crate::env::couch::cell_to_world;
        let traj = TrajConfig { early_success: true, ..TrajConfig::default() };
        let mut env = TrajectoryEnv::new(crate::task::make("couch-short-3").unwrap(), traj);
        env.reset(3).unwrap();
        let maze = env.task().as_any().downcast_ref::<CouchTask>().unwrap().env().maze().clone();
        let (start, chamber) = (cell_to_world(maze.start()), cell_to_world(maze.chambers[0]));
        let mut obs = env.reset_with_sketch(3, &[start, chamber]).unwrap();
        let mut oracle = CouchOracle::default();
        for _ in 0..80 {
            obs = env.step(&oracle.act(&env, &obs)).unwrap().0;
        }
        let at = to_cell([obs.obs[0], obs.obs[1]]);
        let c = maze.chambers[0];
        let off = (at[0] - c[0] as f32).abs().max((at[1] - c[1] as f32).abs());
        assert!(off < 1.0, "the couch is {off} cells from the sketch's end");
    }

    /// The task's point: corners pass only with the legs inside the turn, so a driver that never
    /// turns the couch round in a chamber fails most mazes.
    #[test]
    fn without_turning_round_in_chambers_the_couch_gets_stuck() {
        let rate = oracle_rate("couch-short-3", 24, false);
        assert!(rate < 0.5, "success {rate} without turning round");
    }

    /// A clone of the oracle is a little off on every step; the oracle's labels along such a
    /// drift must still lead through the maze.
    #[test]
    fn a_follower_that_drifts_still_gets_through() {
        let solved = super::super::solved_with_bias("couch-short-3", 16, &[0.05, -0.05, 0.05], || {
            Box::new(CouchOracle::default())
        });
        assert!(solved >= 14, "{solved}/16 solved with a drift");
    }
}
