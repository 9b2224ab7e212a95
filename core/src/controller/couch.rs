//! The scripted Couch Moving controller: follow the maze's path with a velocity
//! controller, keep the couch's long axis along the path, and turn it round in
//! a chamber when the coming corner needs its legs on the other side.

use super::Controller;
use crate::env::couch::{Maze, cell_to_world, to_cell};
use crate::plan;
use crate::task::CouchTask;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Drives the couch along the maze's path to the goal (it ignores sketches: it proves the maze solvable).
#[derive(Clone, Debug)]
pub struct CouchOracle {
    /// Cruise speed, cells per second.
    pub speed: f32,
    /// How far ahead on the path the couch steers to, cells.
    pub lookahead: f32,
    /// Proportional gain of the heading controller (action per radian).
    pub turn_gain: f32,
    /// Turn the couch round in a chamber when the coming corner needs it (off: keep the legs' side).
    pub turn_round: bool,
    /// The maze's path in cells, densified to quarter cells; rebuilt when the plan (and so possibly the maze) changes.
    path: Vec<[f32; 2]>,
    /// Index into `path` of the last nearest point (progress only moves forward).
    progress: usize,
    plan_version: u64,
}

impl Default for CouchOracle {
    fn default() -> Self {
        Self {
            speed: 15.0,
            lookahead: 1.5,
            turn_gain: 2.0,
            turn_round: true,
            path: Vec::new(),
            progress: 0,
            plan_version: u64::MAX,
        }
    }
}

fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    (a + std::f32::consts::PI).rem_euclid(t) - std::f32::consts::PI
}

/// The maze's own path (corner to corner, not the resampled plan, which cuts corners), in cells,
/// densified to quarter cells so that the lookahead is smooth.
fn maze_path(maze: &Maze) -> Vec<[f32; 2]> {
    let Ok(full) = plan::couch::heuristic(maze, cell_to_world(maze.start())) else { return Vec::new() };
    let mut path: Vec<[f32; 2]> = Vec::with_capacity(full.len() * 4);
    for w in full.windows(2) {
        let (a, b) = (to_cell([w[0][0], w[0][1]]), to_cell([w[1][0], w[1][1]]));
        path.extend((0..4).map(|i| {
            let s = i as f32 / 4.0;
            [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s]
        }));
    }
    path.push(to_cell([full[full.len() - 1][0], full[full.len() - 1][1]]));
    path
}

impl Controller for CouchOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        let Some(task) = env.task().as_any().downcast_ref::<CouchTask>() else { return vec![0.0; 3] };
        let couch = task.env();
        let maze = couch.maze();
        if obs.plan_version != self.plan_version {
            self.plan_version = obs.plan_version;
            self.progress = 0;
            self.path = maze_path(maze);
        }
        let path = &self.path;
        if path.is_empty() {
            return vec![0.0; 3];
        }
        let pos = to_cell(couch.position());
        let d2 = |p: &[f32; 2]| (p[0] - pos[0]).powi(2) + (p[1] - pos[1]).powi(2);
        let window = (self.progress..(self.progress + 24).min(path.len()))
            .min_by(|&i, &j| d2(&path[i]).total_cmp(&d2(&path[j])));
        self.progress = window.unwrap_or(self.progress);
        let ahead = |cells: f32| path[(self.progress + (cells / 0.25) as usize).min(path.len() - 1)];
        let target = ahead(self.lookahead);
        let tangent = {
            let (a, b) = (ahead(0.5), ahead(2.0));
            let t = [b[0] - a[0], b[1] - a[1]];
            let n = (t[0] * t[0] + t[1] * t[1]).sqrt();
            if n < 1e-6 { None } else { Some([t[0] / n, t[1] / n]) }
        };

        // Legs side: keep the side the couch has; after this walk's chamber, take the coming corner's side.
        let (centre, th) = couch.pose();
        let legs = [th.cos(), th.sin()];
        let walk = (0..maze.dirs.len())
            .min_by(|&a, &b| {
                let dist = |k: usize| {
                    let (s, e) = (maze.path[k], maze.path[k + 1]);
                    let (lo, hi) = ([s[0].min(e[0]), s[1].min(e[1])], [s[0].max(e[0]), s[1].max(e[1])]);
                    let dx = (lo[0] as f32 - pos[0]).max(pos[0] - hi[0] as f32).max(0.0);
                    let dy = (lo[1] as f32 - pos[1]).max(pos[1] - hi[1] as f32).max(0.0);
                    dx.max(dy)
                };
                dist(a).total_cmp(&dist(b))
            })
            .unwrap_or(0);
        let mut heading = th;
        let mut hold = None;
        if let Some(t) = tangent {
            let side_now = if t[0] * legs[1] - t[1] * legs[0] >= 0.0 { 1.0 } else { -1.0 };
            let side = match couch.last_chamber() {
                Some(k) if self.turn_round && k == walk && k + 1 < maze.dirs.len() => {
                    let (d, e) = (maze.dirs[k], maze.dirs[k + 1]);
                    (d[0] * e[1] - d[1] * e[0]) as f32
                }
                _ => side_now,
            };
            heading = t[1].atan2(t[0]) + side * std::f32::consts::FRAC_PI_2;
            // Turning round needs the chamber: stay at its centre until the turn is done.
            if side != side_now && couch.in_chamber(walk) {
                let c = maze.chambers[walk];
                hold = Some([c[0] as f32, c[1] as f32]);
            }
        }
        let err = wrap(heading - th);
        let v = couch.velocity();
        let (goal, speed) = match hold {
            Some(c) => (c, 0.0),
            // Slow down while the couch is still turning into the path.
            None => (target, self.speed / (1.0 + err.abs())),
        };
        let from = if hold.is_some() { centre } else { pos };
        let gap = [goal[0] - from[0], goal[1] - from[1]];
        let n = (gap[0] * gap[0] + gap[1] * gap[1]).sqrt().max(1e-6);
        let v_want = if hold.is_some() {
            [gap[0] * 4.0, gap[1] * 4.0]
        } else {
            [gap[0] / n * speed.min(n * 6.0), gap[1] / n * speed.min(n * 6.0)]
        };
        // At steady state the couch moves at action × force / (mass × damping) cells per second.
        let cfg = couch.config();
        let v_max = cfg.force / (cfg.mass * cfg.damping);
        let a = |i: usize| (v_want[i] / v_max + 0.08 * (v_want[i] - v[i])).clamp(-1.0, 1.0);
        vec![a(0), a(1), (self.turn_gain * err).clamp(-1.0, 1.0)]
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

    /// The task's point: corners pass only with the legs inside the turn, so a driver that never
    /// turns the couch round in a chamber fails most mazes.
    #[test]
    fn without_turning_round_in_chambers_the_couch_gets_stuck() {
        let rate = oracle_rate("couch-short-3", 24, false);
        assert!(rate < 0.5, "success {rate} without turning round");
    }
}
