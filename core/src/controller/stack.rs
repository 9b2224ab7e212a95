//! The Block Stacking oracle: a scripted grasp, lift, carry, place and release.
//!
//! It reads the observation (hand, fingers, current block) and the plan's last
//! state (home and the block's goal). Horizontal moves happen at a safe height
//! so that the fingers clear every tower; a block that slips is picked up again.
//! What to do next is read off the state (gripping? placed? above the block?),
//! not remembered.

use super::Controller;
use crate::env::stack::dist3;
use crate::traj_env::{TrajObs, TrajectoryEnv};

/// Hand height above a grasped block's centre (the env's finger drop).
const DROP: f32 = 0.093;
/// Hand target offset per unit action (the env's reach).
const REACH: f32 = 0.2;
/// A finger opening (m) below this, with the block between the pads, is a grip (the pads stop at
/// about 0.018 on a 4 cm block).
const GRIPPING: f32 = 0.022;
/// How close the hand must be to the grasp pose before closing, and the block to its goal before
/// opening. A follower with a small steady bias settles this far off (0.03 action units are 6 mm).
const AIM: f32 = 0.012;
/// Within this horizontal distance of the grasp pose (or of the goal, carrying), a misaligned hand
/// corrects across near the block rather than via the safe height.
const NEAR: f32 = 0.06;
/// Below the safe height by less than this, the hand may already move across (5 cm keeps the
/// carried block's bottom above the goal tower's top).
const BAND: f32 = 0.05;
/// Hand height above the grasp pose at which the open pads clear the block's top.
const CLEAR: f32 = 0.045;
/// Height above its resting place at which a carried block clears the neighbours of its goal.
const LIFT: f32 = 0.025;
/// Fingers must open past this before the hand leaves a placed block.
const OPEN: f32 = 0.035;

/// Finger speed (m/s) below which the pads have stopped.
const STILL: f32 = 0.02;
/// Pads closed further than this hold nothing.
const EMPTY: f32 = 0.01;

/// Whether the block sits between the pads: near the closing axis (x), anywhere along the pads'
/// faces (y), and hanging up to 3.5 cm below the grasp site or 2 cm above it. A policy's grasp is
/// often off-centre (2 cm along y, 3 cm low); a test on the distance to the grasp site would call
/// that block loose and label "open" while it is carried. A block pushed higher up the pads (onto a
/// pyramid's neighbour) is let go and grasped again.
fn in_grip(site: [f32; 3], block: [f32; 3]) -> bool {
    (site[0] - block[0]).abs() < 0.015
        && (site[1] - block[1]).abs() < 0.026
        && (-0.02..0.035).contains(&(site[2] - block[2]))
}

/// A scripted pick-and-place controller for the stacking tasks. It keeps no phase: each step's
/// action is decided from the observation and the plan alone, so that it can be cloned (a phase
/// the policy cannot see would make equal-looking states carry different labels).
#[derive(Default)]
pub struct StackOracle;

fn dxy(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// The next hand target toward `target`: up to `safe` first, across, then down. Across starts
/// within [`BAND`] below `safe`, so that a follower sagging a little is told to go on, not to stop.
fn via_safe_height(hand: [f32; 3], target: [f32; 3], safe: f32) -> [f32; 3] {
    if dxy(hand, target) > AIM {
        if hand[2] < safe - BAND { [hand[0], hand[1], safe] } else { [target[0], target[1], safe] }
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
        let o = &obs.obs;
        let hand = [o[0], o[1], o[2]];
        let fingers = (o[6] + o[7]) / 2.0;
        let block = [o[10], o[11], o[12]];
        // Travel as high as the plan does, so that the matcher keeps up; never lower than the tower needs.
        let plan_top = plan.iter().map(|p| p[2]).fold(0.0f32, f32::max);
        let safe = (goal[2] + DROP + 0.12).max(plan_top.min(0.5));
        let site = [hand[0], hand[1], hand[2] - DROP];
        let between = dist3(site, block) < 0.015;
        // Pads that have stopped on a block grip it, however wide it sits between them: a block
        // tilted against a neighbour stops them past GRIPPING, and waiting for more never ends.
        let still = o[8].abs().max(o[9].abs()) < STILL;
        let held = in_grip(site, block) && (EMPTY..if still { OPEN } else { GRIPPING }).contains(&fingers);
        // The pads are moving around the block (closing on it, or opening off it): hold still.
        let settling = between && fingers < OPEN;

        let (target, open) = if held {
            if dist3(block, goal) < AIM {
                // Release in place.
                (hand, true)
            } else {
                // Aim the block, not the hand, at the goal (it may sit off-centre in the fingers).
                let at: [f32; 3] =
                    std::array::from_fn(|i| goal[i] + hand[i] - block[i] + if i == 2 { 0.003 } else { 0.0 });
                let off = dxy(block, goal);
                if off > AIM && off < NEAR {
                    // Slightly off above the goal: correct across once the block clears its
                    // neighbours' tops, rising only that far. A label that climbs to the safe
                    // height from a block lowered a little askew teaches a clone to hover and loop.
                    let clear = at[2] + LIFT;
                    if hand[2] > clear - 0.005 {
                        ([at[0], at[1], hand[2].max(clear)], false)
                    } else {
                        ([hand[0], hand[1], clear], false)
                    }
                } else {
                    (via_safe_height(hand, at, safe), false)
                }
            }
        } else if dist3(block, goal) < 0.02 {
            // Placed: let the fingers open fully before the hand leaves, then go home. Near home,
            // and clear of the placed block, straight there: a label that climbs back to the safe
            // height whenever the hand drifts past AIM teaches a clone to hover above home, and the
            // next block waits for the hand to arrive.
            let clear_of_block = dxy(hand, goal) > NEAR || hand[2] > goal[2] + DROP + CLEAR;
            if settling {
                (hand, true)
            } else if dxy(hand, home) < NEAR && clear_of_block {
                (home, true)
            } else {
                (via_safe_height(hand, home, safe), true)
            }
        } else {
            let above = [block[0], block[1], block[2] + DROP];
            let off = dxy(hand, above);
            if settling {
                // Closing on the block, until the pads grip.
                (hand, false)
            } else if off > AIM && off < NEAR {
                // Slightly off above the block: correct across once the pads clear its top, rising
                // only that far (a policy drifts a little on the way down; a label that climbs to
                // the safe height from there teaches it to loop, not to correct).
                let clear = above[2] + CLEAR;
                if hand[2] > clear - 0.005 {
                    ([above[0], above[1], hand[2].max(clear)], true)
                } else {
                    ([hand[0], hand[1], clear], true)
                }
            } else if off > AIM {
                (via_safe_height(hand, above, safe), true)
            } else if dist3(hand, above) > AIM {
                (above, true)
            } else {
                // At the grasp pose: close, holding still.
                (hand, false)
            }
        };
        let mut a: Vec<f32> = (0..3).map(|i| ((target[i] - hand[i]) / REACH).clamp(-1.0, 1.0)).collect();
        a.push(if open { 1.0 } else { -1.0 });
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grasp off-centre along the pads still counts as held; a block beside the pads does not.
    #[test]
    fn an_off_centre_grasp_is_still_a_grip() {
        let site = [0.0, 0.0, 0.1];
        assert!(in_grip(site, [0.002, -0.019, 0.075]), "low and to one side along the pads");
        assert!(in_grip(site, [0.0, 0.01, 0.115]), "high in the pads");
        assert!(!in_grip(site, [0.0, 0.0, 0.13]), "pushed up the pads");
        assert!(!in_grip(site, [0.03, 0.0, 0.1]), "beside a pad, on the closing axis");
        assert!(!in_grip(site, [0.0, 0.0, 0.05]), "below the pads");
    }

    /// Pads that stopped wide on a tilted block hold it: the oracle carries it off instead of
    /// waiting for ever for them to close further. Pads still closing are waited for.
    #[test]
    fn pads_stopped_wide_on_a_block_are_a_grip() {
        let mut env = TrajectoryEnv::new(crate::task::make("stack-train").unwrap(), Default::default());
        let mut obs = env.reset(3).unwrap();
        let o = &mut obs.obs;
        let block = [o[10], o[11], o[12]];
        o[..3].copy_from_slice(&[block[0], block[1], block[2] + DROP]);
        o[3..6].fill(0.0);
        o[6..8].fill(0.024);
        let lifts = |a: &[f32]| a[3] < 0.0 && a[..3].iter().any(|v| v.abs() > 0.1);
        o[8..10].fill(0.0);
        let a = StackOracle.act(&env, &obs);
        assert!(lifts(&a), "stopped pads: {a:?}");
        obs.obs[8..10].fill(-0.1);
        let a = StackOracle.act(&env, &obs);
        assert!(a[..3].iter().all(|v| v.abs() < 1e-6) && a[3] < 0.0, "closing pads: {a:?}");
    }

    /// A block lowered 2 cm askew, 1 cm above its goal, is lifted just clear and moved across,
    /// not taken back up to the safe height (which teaches a clone to loop).
    #[test]
    fn a_block_lowered_askew_is_re_aimed_from_just_above() {
        let mut env = TrajectoryEnv::new(crate::task::make("stack-train").unwrap(), Default::default());
        let mut obs = env.reset(3).unwrap();
        let end = env.plan().full.last().unwrap().clone();
        let block = [end[3], end[4] + 0.02, end[5] + 0.01];
        let o = &mut obs.obs;
        o[..3].copy_from_slice(&[block[0], block[1], block[2] + DROP]);
        o[3..6].fill(0.0);
        o[6..10].copy_from_slice(&[0.018, 0.018, 0.0, 0.0]);
        o[10..13].copy_from_slice(&block);
        let a = StackOracle.act(&env, &obs);
        assert!(a[3] < 0.0, "still held: {a:?}");
        assert!(a[2] > 0.0 && a[2] * REACH < LIFT, "rises only clear of the neighbours: {a:?}");
    }

    /// Home again after a placement, a hand 2 cm off and 8 cm above home is sent straight there,
    /// not back up to the safe height (which teaches a clone to hover above home).
    #[test]
    fn a_hand_near_home_goes_straight_home() {
        let mut env = TrajectoryEnv::new(crate::task::make("stack-tower-4").unwrap(), Default::default());
        let mut obs = env.reset(1).unwrap();
        let end = env.plan().full.last().unwrap().clone();
        let (home, goal) = ([end[0], end[1], end[2]], [end[3], end[4], end[5]]);
        let o = &mut obs.obs;
        o[..3].copy_from_slice(&[home[0] + 0.02, home[1], home[2] + 0.08]);
        o[3..6].fill(0.0);
        o[6..10].copy_from_slice(&[0.04, 0.04, 0.0, 0.0]);
        o[10..13].copy_from_slice(&goal);
        let a = StackOracle.act(&env, &obs);
        assert!(a[3] > 0.0, "open: {a:?}");
        assert!(a[0] < 0.0 && a[2] < 0.0, "across and down toward home: {a:?}");
    }

    /// A clone of the oracle drifts a little sideways on every step; the oracle's labels along such
    /// a drift must lead back to the grasp, not up and down for ever.
    #[test]
    fn a_follower_that_drifts_sideways_still_stacks() {
        let solved = super::super::solved_with_bias("stack-train", 8, &[0.03, -0.02, -0.02], || Box::new(StackOracle));
        assert!(solved >= 7, "{solved}/8 solved with a drift");
    }
}
