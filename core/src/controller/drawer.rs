//! The Open Drawer oracle: line up in front of the handle with the pads open, move in, close,
//! pull along −x until the handle has moved as far as the plan pulls it, open, back off, and go
//! where the plan ends.
//!
//! It reads the observation (hand, pads, the target handle's AABB) and the plan's last state
//! (the handle's AABB at the end of the pull, and where the hand goes last). Like the other
//! oracles it keeps no phase: each action follows from the observation and the plan alone.

use super::Controller;
use crate::plan::drawer::grasp_point;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// The env's joint speed times its control period: how far one step at full action moves, metres.
const STEP: f32 = 0.5 * 0.05;
/// How close the hand must be to the grasp point (each axis, metres) before closing.
const AIM: f32 = 0.004;
/// Distance in front of the handle at which the hand lines up before moving in.
const STANDOFF: f32 = 0.04;
/// The pads' inner faces are within this outside the handle's faces: they touch it.
const TOUCH: f32 = 0.004;
/// ... or up to this far inside them: rapier's contacts are soft, and pads squeezing with 10 N
/// sink 3–5 mm into a handle.
const SINK: f32 = 0.008;
/// How far the hand backs off per step while its pads open.
const BACK_OFF: f32 = 0.02;
/// Pads open past this are clear of any handle.
const OPEN: f32 = 0.03;
/// The pull is done when the handle is within this of where the plan pulls it.
const PULLED: f32 = 0.003;
/// The oracle pulls this much past the plan's end: the plan stops a centimetre short of its
/// target (the point mass arrives within 1 cm), and the drawer's stop is past both.
const OVERPULL: f32 = 0.01;

/// The scripted drawer opener.
#[derive(Default)]
pub struct DrawerOracle;

/// The action that moves the hand toward `target` (a full step at most) with the pads at `grip`.
fn toward(hand: [f32; 3], target: [f32; 3], grip: f32) -> Vec<f32> {
    (0..3).map(|i| ((target[i] - hand[i]) / STEP).clamp(-1.0, 1.0)).chain([grip]).collect()
}

impl Controller for DrawerOracle {
    fn act(&mut self, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
        let o = &obs.obs;
        let hand = [o[0], o[1], o[2]];
        let pads = [o[3], o[4]];
        let aabb: [f32; 6] = std::array::from_fn(|i| o[17 + i]);
        let plan = &env.plan().full;
        let end = &plan[plan.len() - 1];
        let pulled_to = end[3];
        let grasp = grasp_point(&aabb);
        let half_grip = (aabb[5] - aabb[2]) / 2.0;
        let off: [f32; 3] = std::array::from_fn(|i| (hand[i] - grasp[i]).abs());
        let pulled = aabb[0] <= pulled_to + PULLED;
        let at_grasp = off[0] < 2.0 * AIM && off[1] < 0.01 && off[2] < AIM;
        // Both pads stopped on the handle's faces, the hand still over the handle: a grip. The
        // hand may lead the handle in x while pulling; that is still a grip.
        let gripped = pads.iter().all(|p| (half_grip - SINK..half_grip + TOUCH).contains(p));
        let holding = gripped && off[1] < 0.015 && off[2] < 2.0 * AIM && hand[0] > aabb[0] - 0.01 && hand[0] < aabb[3];
        if !pulled && holding {
            // Pull along −x past where the plan's handle ends (the drawer's stop ends it). The
            // target is where the grasp point ends, not an offset from the handle now: a grip
            // that slips a little must not stop the pull short.
            return toward(hand, [pulled_to + (grasp[0] - aabb[0]) - OVERPULL, grasp[1], grasp[2]], -1.0);
        }
        if !pulled && at_grasp {
            return toward(hand, grasp, -1.0);
        }
        // Anything else starts with the pads open and backing off: a handle just let go of (this
        // drawer's, or the last one's in the two-drawer test) must be cleared before moving across.
        if pads.iter().any(|p| *p < OPEN) {
            return toward(hand, [hand[0] - BACK_OFF, hand[1], hand[2]], 1.0);
        }
        let clear_x = aabb[0] - STANDOFF;
        if pulled {
            if hand[0] > clear_x {
                return toward(hand, [clear_x - 0.01, hand[1], hand[2]], 1.0);
            }
            return toward(hand, [end[0], end[1], end[2]], 1.0);
        }
        // In front of the handle first (along x alone), then lined up with it (y and z), then in.
        if off[1] > 0.01 || off[2] > AIM {
            if hand[0] > clear_x + 0.005 {
                return toward(hand, [clear_x, hand[1], hand[2]], 1.0);
            }
            return toward(hand, [hand[0], grasp[1], grasp[2]], 1.0);
        }
        toward(hand, grasp, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use crate::controller::oracle;
    use crate::rollout::{EpisodeOptions, evaluate};
    use crate::traj_env::TrajConfig;

    fn oracle_rate(id: &str, episodes: usize) -> f64 {
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let (report, _) =
            evaluate(id, &traj, episodes, 0, &EpisodeOptions::default(), &|env| oracle(env.task())).unwrap();
        report.success_rate
    }

    #[test]
    fn the_oracle_opens_training_and_unseen_drawers() {
        for id in ["drawer-train", "drawer-unseen"] {
            let rate = oracle_rate(id, 32);
            assert!(rate >= 0.9, "{id}: {rate}");
        }
    }
}
