//! The SweepToTop oracle: line up below a debris facing up, push it into the band, back down,
//! and on to the next; the long stick sweeps all three in one push.
//!
//! The robots drive like unicycles (forward along their heading, turning in place), so every
//! move is "turn toward the target, then drive". Lateral moves happen far enough below the debris
//! row that a stick turned sideways clears it. It reads the observation, the embodiment and
//! which debris the env counts as swept (a turned debris needs a higher centre, and the
//! observation does not say how a debris is turned).

use super::Controller;
use crate::env::xmagical::{
    ARENA_HALF, DEBRIS, DEBRIS_HALF, Embodiment, ROBOT_RADIUS, STICK_DEPTH, Sweep, in_goal, wrap_angle,
};
use crate::task::XMagicalTask;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Spare room between the robot and the debris row while moving across.
const CLEARANCE: f32 = 0.03;
/// Heading error (rad) below which the robot drives while it turns, slower the larger it is.
const ALIGNED: f32 = 0.9;
/// Heading error below which a push goes on.
const PUSHING: f32 = 0.25;
/// Sideways offset from a debris' centre within which a push goes on.
const ON_LINE: f32 = 0.05;
/// Where pushes aim: well past the top wall, so that the robot drives on until the debris is swept.
const PUSH_TO_Y: f32 = 1.6;

/// A scripted sweeper for the four embodiments.
#[derive(Default)]
pub struct XMagicalOracle;

/// How far the robot's front reaches ahead of its centre, and how far its side reaches when it
/// is turned across (the stick's half-width, the gripper's disc).
fn reach(e: Embodiment) -> (f32, f32) {
    match e.stick_width() {
        Some(w) => (STICK_DEPTH / 2.0, w / 2.0),
        // The finger tips reach 0.35 ahead of the disc's centre, and a little more turning.
        None => (0.4, ROBOT_RADIUS),
    }
}

/// The distance from `p` to the segment `a`–`b`.
fn segment_distance(a: [f32; 2], b: [f32; 2], p: [f32; 2]) -> f32 {
    let (d, e) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 { ((e[0] * d[0] + e[1] * d[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    libm::hypotf(e[0] - t * d[0], e[1] - t * d[1])
}

/// The turn command that closes `err` radians in about one step (the env spins at turn/0.0125
/// rad/s for 0.125 s, capped at 2.5 rad/s).
fn turn(err: f32) -> f32 {
    (err / 10.0).clamp(-1.0, 1.0)
}

/// Speed and turn toward `target`: turn to face it (or, with `reverse`, to back into it when
/// it lies behind), driving once the heading is within [`ALIGNED`].
fn drive(pos: [f32; 2], heading: f32, target: [f32; 2], reverse: bool) -> [f32; 2] {
    let d = [target[0] - pos[0], target[1] - pos[1]];
    let dist = libm::hypotf(d[0], d[1]);
    if dist < 0.02 {
        return [0.0, 0.0];
    }
    // Facing θ moves along (−sin θ, cos θ).
    let mut err = wrap_angle(libm::atan2f(-d[0], d[1]) - heading);
    let mut dir = 1.0;
    if reverse && err.abs() > std::f32::consts::FRAC_PI_2 {
        err = wrap_angle(err + std::f32::consts::PI);
        dir = -1.0;
    }
    // Braking from full speed takes about 7 cm (5 N on 1 kg); cos(err) slows the drive while it turns.
    let speed = if err.abs() < ALIGNED { dir * (6.0 * dist).min(0.8) * libm::cosf(err) } else { 0.0 };
    [speed, turn(err)]
}

impl XMagicalOracle {
    /// The next push: the x of its line and the lowest centre of the debris it takes. A stick
    /// wide enough takes two neighbours at once from between them (the medium stick covers 17 cm
    /// of each); ties go to the push nearest the robot.
    fn target(e: Embodiment, pos: [f32; 2], debris: &[[f32; 2]; DEBRIS], left: &[usize]) -> (f32, f32) {
        let cover = e.stick_width().map_or(0.0, |w| w / 2.0 - 0.055);
        let mut lines: Vec<f32> = left.iter().map(|&i| debris[i][0]).collect();
        for (a, &i) in left.iter().enumerate() {
            for &j in &left[a + 1..] {
                lines.push((debris[i][0] + debris[j][0]) / 2.0);
            }
        }
        let taken = |c: f32| left.iter().copied().filter(move |&i| (debris[i][0] - c).abs() <= cover + 1e-3);
        let best = lines
            .iter()
            .copied()
            .max_by(|&a, &b| {
                taken(a).count().cmp(&taken(b).count()).then((b - pos[0]).abs().total_cmp(&(a - pos[0]).abs()))
            })
            .expect("some debris is left");
        let low = taken(best).map(|i| debris[i][1]).fold(f32::INFINITY, f32::min);
        (best, low)
    }

    fn sweep(
        e: Embodiment,
        pos: [f32; 2],
        heading: f32,
        debris: &[[f32; 2]; DEBRIS],
        swept: [bool; DEBRIS],
    ) -> [f32; 2] {
        let left: Vec<usize> = (0..DEBRIS).filter(|&i| !swept[i]).collect();
        if left.is_empty() {
            return [0.0, 0.0];
        }
        if e == Embodiment::Longstick {
            // 1.6 wide: one push up through the middle of what is left takes all of it.
            let cx = left.iter().map(|&i| debris[i][0]).sum::<f32>() / left.len() as f32;
            return drive(pos, heading, [cx.clamp(-0.3, 0.3), PUSH_TO_Y], false);
        }
        let (front, side) = reach(e);
        let standoff = (front + DEBRIS_HALF + CLEARANCE).max(side + DEBRIS_HALF + CLEARANCE);
        let (c, low) = Self::target(e, pos, debris, &left);
        // A debris against a side wall is pushed from as close as the robot gets to it.
        let c = c.clamp(-(ARENA_HALF - side - 0.01), ARENA_HALF - side - 0.01);
        // On the push line, below what it pushes and facing up: push on.
        let facing = heading.abs() < PUSHING;
        if (pos[0] - c).abs() < ON_LINE && pos[1] < low && low - pos[1] < standoff + 0.1 && facing {
            // Straight up: steering after a debris that slides sideways pushes it further off.
            return drive(pos, heading, [pos[0], PUSH_TO_Y], false);
        }
        let stand = [c, low - standoff];
        // A debris wedged between the robot's front and a wall stops it turning: back straight off.
        let fwd = [-libm::sinf(heading), libm::cosf(heading)];
        let wedged = debris.iter().any(|d| {
            let rel = [d[0] - pos[0], d[1] - pos[1]];
            let (ahead, across) = (rel[0] * fwd[0] + rel[1] * fwd[1], rel[0] * fwd[1] - rel[1] * fwd[0]);
            ahead > 0.0 && ahead < front + DEBRIS_HALF + 0.05 && across.abs() < side + DEBRIS_HALF
        });
        if wedged && pos[1] > low {
            return drive(pos, heading, [pos[0] - 0.2 * fwd[0], pos[1] - 0.2 * fwd[1]], true);
        }
        // A move along the robot's heading sweeps a band as wide as the robot is across.
        let clear = side + DEBRIS_HALF * std::f32::consts::SQRT_2 + 0.02;
        let blocked = left.iter().any(|&i| segment_distance(pos, stand, debris[i]) < clear);
        if pos[1] > stand[1] + 0.4 && blocked {
            // Above the row (after a push) with debris in the way: straight back down first, facing up.
            return drive(pos, heading, [pos[0], stand[1]], true);
        }
        if libm::hypotf(stand[0] - pos[0], stand[1] - pos[1]) > 0.04 {
            return drive(pos, heading, stand, true);
        }
        [0.0, turn(wrap_angle(-heading))]
    }
}

impl Controller for XMagicalOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        let sweep = env.task().as_any().downcast_ref::<XMagicalTask>().map(XMagicalTask::env);
        let e = sweep.map_or(Embodiment::Shortstick, Sweep::embodiment);
        let swept: [bool; DEBRIS] = std::array::from_fn(|i| sweep.is_some_and(|s| in_goal(s.debris(i))));
        let o = &obs.obs;
        let pos = [o[0], o[1]];
        let heading = libm::atan2f(o[9], o[8]);
        let debris = [[o[2], o[3]], [o[4], o[5]], [o[6], o[7]]];
        let [speed, turn] = Self::sweep(e, pos, heading, &debris, swept);
        if e == Embodiment::Gripper {
            // Fingers open: their two tips hold a square square-on.
            vec![speed, turn, -1.0]
        } else {
            vec![speed, turn]
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::rollout::{EpisodeOptions, evaluate};
    use crate::traj_env::TrajConfig;

    #[test]
    fn the_oracle_sweeps_with_every_embodiment() {
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let mut rates = Vec::new();
        for id in ["xmagical-shortstick", "xmagical-mediumstick", "xmagical-longstick", "xmagical-gripper"] {
            let (report, _) =
                evaluate(id, &traj, 32, 0, &EpisodeOptions::default(), &|env| crate::controller::oracle(env.task()))
                    .unwrap();
            rates.push((id, report.success_rate));
        }
        // Seeds 0–31 and 100–163 were used to tune it.
        let want = [0.8, 0.8, 0.8, 0.8];
        assert!(rates.iter().zip(want).all(|((_, r), w)| *r >= w), "{rates:?}");
    }
}
