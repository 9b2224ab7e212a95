//! Block Stacking's abstract side (reference §2.3): a magic point-mass hand that
//! grasps a block the moment it reaches it. A plan is one pick-and-place, the
//! part of a longer build that concerns the current block.
//!
//! High-level state: `[hand x, y, z, block x, y, z]`.

use rand::RngExt;

use super::{PlanFamily, StateLayout};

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

/// SILO's Pick & Place plan (reference §2.7), dreamed through a wall: grasp the block, carry it to
/// a point halfway to the goal inside the wall on `side` (±1: y = ±0.24, the carried block 6 cm
/// up), then on to the goal, where it is released. Straight lines between these, as the
/// reference's gotos give once resampled; the hand's grasp offset is ours ([`Heights`]).
pub fn through_wall(hand: [f32; 3], block: [f32; 3], goal: [f32; 3], side: f32, grasp: f32) -> Vec<Vec<f32>> {
    let s = |hand: [f32; 3], block: [f32; 3]| vec![hand[0], hand[1], hand[2], block[0], block[1], block[2]];
    let carried = |hand: [f32; 3]| [hand[0], hand[1], hand[2] - grasp];
    let lift = |b: [f32; 3]| [b[0], b[1], b[2] + grasp];
    let via = lift([(block[0] + goal[0]) / 2.0, side.signum() * SILO_WALL_Y, SILO_VIA_Z]);
    vec![s(hand, block), s(lift(block), block), s(via, carried(via)), s(lift(goal), goal)]
}

/// The y of SILO's walls, whose plane the plan's middle point lies in.
pub const SILO_WALL_Y: f32 = 0.24;
/// Height of the carried block's centre at the plan's middle point (the reference's 0.1 for its
/// point-mass agent, which holds the block 4 cm below itself).
const SILO_VIA_Z: f32 = 0.06;

/// A pick-and-place of a non-heuristic `family` (not in the reference; issue 32's plan shapes):
/// the same grasp and release as [`pick_place`], with other ways between them. `draw` seeds the
/// shape; the heuristic's draw is ignored, as the heuristic has one variant.
/// - `line`: no travel height: the hand goes straight to above the block, and the carry goes in one
///   straight line from the lift to above the goal.
/// - `bend`: approach and above-goal heights drawn per plan (0.12–0.45 m, 0.03–0.3 m above the
///   release), and a carry through one random waypoint up to 0.15 m off the straight path.
/// - `arc` (held out): the carry is an arc in the vertical plane whose apex rises 0.05–0.25 m above
///   the higher of its ends.
pub fn drawn(
    family: PlanFamily,
    draw: u64,
    hand: [f32; 3],
    block: [f32; 3],
    goal: [f32; 3],
    home: [f32; 3],
    h: &Heights,
) -> Vec<Vec<f32>> {
    let mut rng = crate::rng(draw ^ (family as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let s = |hand: [f32; 3], block: [f32; 3]| vec![hand[0], hand[1], hand[2], block[0], block[1], block[2]];
    let carried = |hand: [f32; 3]| [hand[0], hand[1], hand[2] - h.grasp];
    let grasp = [block[0], block[1], block[2] + h.grasp];
    let release = [goal[0], goal[1], goal[2] + h.release];
    // Clear of any tower the block passes: the grasp plus 5 cm, as the heuristic.
    let floor = block[2] + h.grasp + 0.05;
    let (above_block, above_goal_dz) = match family {
        PlanFamily::Heuristic => return pick_place(hand, block, goal, home, h),
        PlanFamily::Line => ([block[0], block[1], floor], h.above_goal),
        PlanFamily::Bend | PlanFamily::Arc => {
            ([block[0], block[1], rng.random_range(0.12f32..0.45).max(floor)], rng.random_range(0.03f32..0.3))
        }
    };
    let above_goal = [goal[0], goal[1], release[2] + above_goal_dz];
    let mut plan = vec![s(hand, block)];
    if family == PlanFamily::Bend {
        plan.push(s([hand[0], hand[1], above_block[2].max(hand[2])], block));
    }
    plan.push(s(above_block, block));
    plan.push(s(grasp, block));
    plan.push(s(above_block, carried(above_block)));
    match family {
        PlanFamily::Bend => {
            let t = rng.random_range(0.3f32..0.7);
            let mid: [f32; 3] = std::array::from_fn(|i| above_block[i] + t * (above_goal[i] - above_block[i]));
            let off =
                [rng.random_range(-0.15f32..0.15), rng.random_range(-0.15f32..0.15), rng.random_range(0.0f32..0.1)];
            let via = [mid[0] + off[0], mid[1] + off[1], mid[2] + off[2]];
            plan.push(s(via, carried(via)));
        }
        PlanFamily::Arc => {
            let apex = above_block[2].max(above_goal[2]) + rng.random_range(0.05f32..0.25);
            for k in 1..8 {
                let t = k as f32 / 8.0;
                let lift = (std::f32::consts::PI * t).sin();
                let base: [f32; 3] = std::array::from_fn(|i| above_block[i] + t * (above_goal[i] - above_block[i]));
                let p = [base[0], base[1], base[2] + lift * (apex - base[2]).max(0.0)];
                plan.push(s(p, carried(p)));
            }
        }
        _ => {}
    }
    plan.push(s(above_goal, carried(above_goal)));
    plan.push(s(release, goal));
    plan.push(s(above_goal, goal));
    plan.push(s([home[0], home[1], above_goal[2].max(home[2])], goal));
    plan.push(s(home, goal));
    plan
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

    #[test]
    fn every_family_grasps_and_releases_where_the_heuristic_does() {
        let (hand, block, goal, home) = ([-0.05, 0.02, 0.3], [0.0, -0.1, 0.02], [0.07, 0.05, 0.06], [-0.1, 0.0, 0.25]);
        let h = Heights::test(TOWER_RELEASE);
        let heuristic = pick_place(hand, block, goal, home, &h);
        let at = |p: &[Vec<f32>], z: f32, b: [f32; 3]| p.iter().any(|s| (s[2] - z).abs() < 1e-6 && s[3..] == b);
        for family in PlanFamily::ALL {
            for draw in 0..8 {
                let p = drawn(family, draw, hand, block, goal, home, &h);
                assert!(at(&p, block[2] + h.grasp, block), "{family} grasps at the block");
                assert!(at(&p, goal[2] + h.release, goal), "{family} releases on the goal");
                assert_eq!(p.last(), heuristic.last(), "{family} ends home");
                assert!(p.iter().all(|s| s.len() == 6 && s.iter().all(|v| v.is_finite())));
                // Never below the grasp height while carrying (the carried block would hit the table).
                assert!(p.iter().all(|s| s[5] >= block[2].min(goal[2]) - 1e-6), "{family}");
            }
        }
        assert_ne!(
            drawn(PlanFamily::Arc, 1, hand, block, goal, home, &h),
            drawn(PlanFamily::Arc, 2, hand, block, goal, home, &h)
        );
    }
}
