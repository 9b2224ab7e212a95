//! Open Drawer's abstract side (reference §2.4): a magic point-mass hand that goes to the handle,
//! grasps it the moment it arrives, pulls along the opening axis (the stored handle AABB
//! translating with it), releases, and moves away.
//!
//! High-level state: `[hand x, y, z, handle AABB min xyz, max xyz]` (9).

use super::{PlanError, StateLayout};

/// The high-level state layout: hand xyz (agent part), then the handle's AABB (world part).
pub fn layout() -> StateLayout {
    StateLayout {
        names: vec!["hand_x", "hand_y", "hand_z", "min_x", "min_y", "min_z", "max_x", "max_y", "max_z"],
        agent_dims: 3,
        low: vec![-2.0, -1.0, 0.0, -2.0, -1.0, 0.0, -2.0, -1.0, 0.0],
        high: vec![0.5, 1.0, 2.0, 0.5, 1.0, 2.0, 0.5, 1.0, 2.0],
    }
}

/// What the planner needs of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawerScene {
    /// The grasp site now.
    pub hand: [f32; 3],
    /// The target handle's AABB now (min xyz, max xyz).
    pub aabb: [f32; 6],
    /// How far the target drawer is open now, and its range, metres.
    pub open: f32,
    /// The target drawer's range, metres.
    pub range: f32,
    /// Where the hand goes after releasing, relative to where it released (the reference's
    /// random move-away; zero for the two-drawer plans, which go back to the start instead).
    pub away: [f32; 3],
    /// Whether the plan ends where the hand started (the two-drawer re-plans).
    pub end_at_start: bool,
}

/// The point-mass hand's step: a fraction of the way to the target per step, until within this.
const GAIN: f32 = 0.05;
const ARRIVED: f32 = 0.01;
/// Steps per goto at most; a goto that has not arrived by then fails the plan.
const MAX_STEPS: usize = 2000;
/// The grasp site goes this far behind the handle's front edge (inside it): where the pads close.
pub const GRASP_DEPTH: f32 = 0.012;
/// ... but no deeper than leaves this much of the handle behind it: the low-level pads reach
/// 1.2 cm behind the grasp site, and must clear the drawer's front by 2 mm.
pub const GRASP_CLEARANCE: f32 = 0.014;
/// The plan pulls the drawer to this fraction of its range (the reference: 1.2 × the 0.9 target,
/// capped short of the stop so that the plan's AABB never moves further than the drawer can).
pub const PULL_TO: f32 = 0.98;

/// The grasp point of a handle AABB: centred in y and z, [`GRASP_DEPTH`] into its front (less
/// for a shallow handle, see [`GRASP_CLEARANCE`]).
pub fn grasp_point(aabb: &[f32; 6]) -> [f32; 3] {
    let depth = GRASP_DEPTH.min(aabb[3] - aabb[0] - GRASP_CLEARANCE).max(0.0);
    [aabb[0] + depth, (aabb[1] + aabb[4]) / 2.0, (aabb[2] + aabb[5]) / 2.0]
}

/// The reference's heuristic: (start x, start y, handle z), the grasp point, a pull along −x
/// to [`PULL_TO`] of the range, then the move-away. Raw states, one per point-mass step.
pub fn open(scene: &DrawerScene) -> Result<Vec<Vec<f32>>, PlanError> {
    let mut hand = scene.hand;
    let mut aabb = scene.aabb;
    let mut out = vec![state(hand, &aabb)];
    let grasp = grasp_point(&aabb);
    goto(&mut out, &mut hand, &mut aabb, [scene.hand[0], scene.hand[1], grasp[2]], false)?;
    goto(&mut out, &mut hand, &mut aabb, grasp, false)?;
    let pull = (PULL_TO * scene.range - scene.open).max(0.0);
    let pulled = [grasp[0] - pull, grasp[1], grasp[2]];
    goto(&mut out, &mut hand, &mut aabb, pulled, true)?;
    let end = if scene.end_at_start {
        scene.hand
    } else {
        [pulled[0] + scene.away[0], pulled[1] + scene.away[1], pulled[2] + scene.away[2]]
    };
    goto(&mut out, &mut hand, &mut aabb, end, false)?;
    Ok(out)
}

fn state(hand: [f32; 3], aabb: &[f32; 6]) -> Vec<f32> {
    hand.iter().chain(aabb).copied().collect()
}

/// Moves the point mass toward `target` by [`GAIN`] of the way per step until it arrives, the
/// AABB translating with it along x while `grasped` (the reference translates it by the whole
/// step; a drawer cannot follow the rest).
fn goto(
    out: &mut Vec<Vec<f32>>,
    hand: &mut [f32; 3],
    aabb: &mut [f32; 6],
    target: [f32; 3],
    grasped: bool,
) -> Result<(), PlanError> {
    for _ in 0..MAX_STEPS {
        let d: [f32; 3] = std::array::from_fn(|i| target[i] - hand[i]);
        if libm::sqrtf(d.iter().map(|x| x * x).sum()) < ARRIVED {
            return Ok(());
        }
        let step: [f32; 3] = std::array::from_fn(|i| GAIN * d[i]);
        for i in 0..3 {
            hand[i] += step[i];
        }
        // A drawer slides along x alone: the held handle follows the hand's x.
        if grasped {
            aabb[0] += step[0];
            aabb[3] += step[0];
        }
        out.push(state(*hand, aabb));
    }
    Err(PlanError::PlannerFailed { steps: MAX_STEPS })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> DrawerScene {
        DrawerScene {
            hand: [-0.5, 0.1, 0.4],
            aabb: [-0.07, -0.1, 0.14, -0.02, 0.1, 0.16],
            open: 0.0,
            range: 0.3,
            away: [-0.1, 0.05, 0.1],
            end_at_start: false,
        }
    }

    #[test]
    fn the_plan_reaches_the_handle_pulls_it_with_the_aabb_and_moves_away() {
        let plan = open(&scene()).unwrap();
        let first = &plan[0];
        assert_eq!(&first[..3], &[-0.5, 0.1, 0.4]);
        let last = plan.last().unwrap();
        // The AABB moved along −x by the pull (0.98 · 0.3), and nowhere else.
        assert!((last[3] - (-0.07 - 0.294)).abs() < 0.02, "{last:?}");
        assert!((last[4] - -0.1).abs() < 1e-5 && (last[5] - 0.14).abs() < 1e-5);
        // The hand ended near the pull's end plus the move-away.
        let grasp = grasp_point(&scene().aabb);
        let end = [grasp[0] - 0.294 - 0.1, grasp[1] + 0.05, grasp[2] + 0.1];
        assert!((0..3).all(|i| (last[i] - end[i]).abs() < 0.02), "{last:?} vs {end:?}");
        // Every state is finite and 9-D.
        assert!(plan.iter().all(|s| s.len() == 9 && s.iter().all(|v| v.is_finite())));
    }

    #[test]
    fn a_drawer_already_open_is_not_pulled_further_than_its_range() {
        let mut s = scene();
        s.open = 0.3;
        let plan = open(&s).unwrap();
        let moved = plan.last().unwrap()[3] - s.aabb[0];
        assert!(moved.abs() < 1e-5, "the AABB stayed: {moved}");
    }
}
