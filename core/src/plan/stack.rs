//! Block Stacking's abstract side (reference §2.3): a magic point-mass hand that
//! grasps a block the moment it reaches it. A plan is one pick-and-place, the
//! part of a longer build that concerns the current block.
//!
//! High-level state: `[hand x, y, z, block x, y, z]`.

use super::StateLayout;

/// The high-level state layout: hand xyz (agent part), then block xyz (world part).
pub fn layout(table_half: f32) -> StateLayout {
    let t = table_half;
    StateLayout {
        names: vec!["hand_x", "hand_y", "hand_z", "block_x", "block_y", "block_z"],
        agent_dims: 3,
        low: vec![-t, -t, 0.0, -t, -t, 0.0],
        high: vec![t, t, 1.0, t, t, 1.0],
    }
}

/// The heights a pick-and-place passes through, metres (hand heights).
#[derive(Clone, Debug, PartialEq)]
pub struct Heights {
    /// Travel height at the start and the end of a part (the hand's home height).
    pub travel: f32,
    /// Above the block before descending to grasp.
    pub above_block: f32,
    /// Hand height above a block's centre when grasping it (the finger drop).
    pub grasp: f32,
    /// Extra height above the release point on the way to the goal.
    pub above_goal: f32,
    /// Hand height above the goal centre at release.
    pub release: f32,
}

impl Heights {
    /// The training plans' heights with the reference's random variations `dh ∈ [0, 0.32]`, `dg ∈ [0, 0.16]`.
    pub fn train(dh: f32, dg: f32) -> Self {
        Self { travel: 0.35, above_block: 0.25 + dh, grasp: 0.093, above_goal: 0.05 + dg, release: 0.096 }
    }

    /// The test plans' heights: the reference's fixed `Δh = Δg = 0.2`, with the release moved by
    /// `release_offset` (the reference's `release_dist`: [`TOWER_RELEASE`], [`PYRAMID_RELEASE`]).
    pub fn test(release_offset: f32) -> Self {
        Self { travel: 0.35, above_block: 0.45, grasp: 0.093, above_goal: 0.25, release: 0.096 + release_offset }
    }
}

/// A tower's test plans release 2 cm lower than training's, pressing the block onto the one
/// below (the reference's `release_dist` for towers). Measured with `stack-gpt2-clone-wide`:
/// tower-4 72.7% → 83.6%, tower-5 5.5% → 10.2% (128 episodes, seeds 0..128).
pub const TOWER_RELEASE: f32 = -0.02;

/// Pyramids and custom layouts release where training does. The reference's +0.05 for pyramids
/// measured worse here (pyramid-4 38.3% → 26.6% with `stack-gpt2-clone-wide`), as did the
/// tower's −0.02 (30.5%): pressing down shoves a neighbour, a drop lands askew.
pub const PYRAMID_RELEASE: f32 = 0.0;

/// One pick-and-place from the current state: hand up to travel height, over the block,
/// down to grasp, up, over the goal, down to release, up, and back home.
/// Raw waypoints; resampling interpolates between them. The last state's block is the goal.
pub fn pick_place(hand: [f32; 3], block: [f32; 3], goal: [f32; 3], home: [f32; 3], h: &Heights) -> Vec<Vec<f32>> {
    let s = |hand: [f32; 3], block: [f32; 3]| vec![hand[0], hand[1], hand[2], block[0], block[1], block[2]];
    let above_block = [block[0], block[1], h.above_block.max(block[2] + h.grasp + 0.05)];
    let grasp = [block[0], block[1], block[2] + h.grasp];
    let release = [goal[0], goal[1], goal[2] + h.release];
    let above_goal = [goal[0], goal[1], release[2] + h.above_goal];
    // The carried block hangs below the hand by the grasp offset until it is released at the goal.
    let carried = |hand: [f32; 3]| [hand[0], hand[1], hand[2] - h.grasp];
    let travel = h.travel.max(hand[2]);
    vec![
        s(hand, block),
        s([hand[0], hand[1], travel], block),
        s(above_block, block),
        s(grasp, block),
        s(above_block, carried(above_block)),
        s(above_goal, carried(above_goal)),
        s(release, goal),
        s(above_goal, goal),
        s([home[0], home[1], h.travel.max(above_goal[2])], goal),
        s(home, goal),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{PlanConfig, ProcessedPlan};

    #[test]
    fn a_pick_place_ends_home_with_the_block_on_its_goal() {
        let goal = [0.07, 0.05, 0.06];
        let home = [-0.1, 0.0, 0.25];
        let p = pick_place([-0.05, 0.02, 0.3], [0.0, -0.1, 0.02], goal, home, &Heights::test(TOWER_RELEASE));
        let last = p.last().unwrap();
        assert_eq!(&last[..3], &home);
        assert_eq!(&last[3..], &goal);
        // The block rides 0.093 below the hand while carried.
        assert!((p[5][2] - p[5][5] - 0.093).abs() < 1e-6);
        let plan = ProcessedPlan::new(&p, &layout(0.6), &PlanConfig { epsilon: 0.04, stride: 2, max_len: 55 }).unwrap();
        assert!(plan.tokens.len() <= 55);
        assert!(plan.full.len() > 20);
    }
}
