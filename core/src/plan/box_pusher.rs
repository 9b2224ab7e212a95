//! The paired abstract env of Box Pusher: a point-mass agent with a magic
//! grasp (reference §2.1). Plans are "dreamed" kinematically, with no physics.
//!
//! High-level state: `[agent_x, agent_y, box_x, box_y]`.

use rand::RngExt;

use super::{MAX_PLAN_POINTS, PlanError, PlanFamily, StateLayout, validate_points};
use crate::env::BoxPusherLayout;

/// Agent displacement per dream step (action 1 · 4 · 0.01 s).
pub const DREAM_STEP: f32 = 0.04;
/// The box attaches once the agent's centre is this close to it (3 · ball radius).
pub const ATTACH_DIST: f32 = 0.15;
/// Axis gaps below this count as closed.
const AXIS_TOL: f32 = 0.03;
/// The planner stops once the box is this close to the goal.
const GOAL_TOL: f32 = 0.1;
/// Step budget of the heuristic planner.
pub const MAX_DREAM_STEPS: usize = 1000;

/// The high-level state layout inside a world of half-width `world_half`.
pub fn layout(world_half: f32) -> StateLayout {
    StateLayout {
        names: vec!["agent_x", "agent_y", "box_x", "box_y"],
        agent_dims: 2,
        low: vec![-world_half; 4],
        high: vec![world_half; 4],
    }
}

/// The mapping f(low-level state) → high-level state; for Box Pusher the 4-D observation itself.
pub fn high_level(layout: &BoxPusherLayout) -> Vec<f32> {
    vec![layout.agent[0], layout.agent[1], layout.box_[0], layout.box_[1]]
}

/// The magic point-mass world: an agent that may carry the box.
struct Dream {
    agent: [f32; 2],
    box_: [f32; 2],
    carried: bool,
    states: Vec<Vec<f32>>,
}

impl Dream {
    fn new(layout: &BoxPusherLayout) -> Self {
        let mut d = Self { agent: layout.agent, box_: layout.box_, carried: false, states: Vec::new() };
        d.record();
        d
    }

    fn record(&mut self) {
        self.states.push(vec![self.agent[0], self.agent[1], self.box_[0], self.box_[1]]);
    }

    /// Moves the agent by `delta`; the box moves with it once attached.
    fn shift(&mut self, delta: [f32; 2]) {
        self.agent = [self.agent[0] + delta[0], self.agent[1] + delta[1]];
        if self.carried {
            self.box_ = [self.box_[0] + delta[0], self.box_[1] + delta[1]];
        } else if dist(self.agent, self.box_) < ATTACH_DIST {
            self.carried = true;
        }
        self.record();
    }

    /// One heuristic step along `axis` toward `target`'s coordinate.
    fn step_axis(&mut self, axis: usize, gap: f32) {
        let mut delta = [0.0; 2];
        delta[axis] = DREAM_STEP * gap.signum();
        self.shift(delta);
    }

    fn budget_left(&self) -> Result<(), PlanError> {
        if self.states.len() > MAX_DREAM_STEPS {
            Err(PlanError::PlannerFailed { steps: MAX_DREAM_STEPS })
        } else {
            Ok(())
        }
    }
}

/// Axis orders of one heuristic plan: which axis the approach and the carry close first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AxisOrder {
    /// Approach the box along x first (else y first).
    pub approach_x_first: bool,
    /// Carry the box along x first (else y first).
    pub carry_x_first: bool,
}

impl AxisOrder {
    /// The reference's 4 variants: v < 2 approaches x first; v ∈ {1, 2} carries x first.
    pub fn variant(v: usize) -> Self {
        let v = v % 4;
        Self { approach_x_first: v < 2, carry_x_first: v == 1 || v == 2 }
    }

    /// Obstacle-aware order: close first the axis whose line is clear of obstacles.
    ///
    /// The approach goes y first when some obstacle shares the box's column more
    /// closely than any shares its row, and the carry likewise relative to the goal.
    pub fn avoiding(layout: &BoxPusherLayout) -> Self {
        let y_first = |p: [f32; 2]| {
            let min_dx = layout.obstacles.iter().map(|o| (p[0] - o[0]).abs()).fold(f32::INFINITY, f32::min);
            let min_dy = layout.obstacles.iter().map(|o| (p[1] - o[1]).abs()).fold(f32::INFINITY, f32::min);
            min_dx < min_dy
        };
        if layout.obstacles.is_empty() {
            return Self::variant(1);
        }
        Self { approach_x_first: !y_first(layout.box_), carry_x_first: !y_first(layout.goal) }
    }
}

/// Dreams the heuristic plan: approach the box axis by axis, attach, carry it to the goal.
/// The last state's box position is set to the true goal, as the reference does.
pub fn heuristic(layout: &BoxPusherLayout, order: AxisOrder) -> Result<Vec<Vec<f32>>, PlanError> {
    let mut d = Dream::new(layout);
    let axes = |x_first: bool| if x_first { [0, 1] } else { [1, 0] };
    // Approach: align on the first axis, then walk the second until the box attaches.
    let [first, second] = axes(order.approach_x_first);
    while !d.carried && (d.box_[first] - d.agent[first]).abs() > AXIS_TOL {
        d.budget_left()?;
        d.step_axis(first, d.box_[first] - d.agent[first]);
    }
    while !d.carried {
        d.budget_left()?;
        d.step_axis(second, d.box_[second] - d.agent[second]);
    }
    // Carry: close each axis gap in turn, stopping once the box is at the goal.
    for axis in axes(order.carry_x_first) {
        while (layout.goal[axis] - d.box_[axis]).abs() > AXIS_TOL && dist(d.box_, layout.goal) >= GOAL_TOL {
            d.budget_left()?;
            d.step_axis(axis, layout.goal[axis] - d.box_[axis]);
        }
    }
    if !d.carried || dist(d.box_, layout.goal) >= GOAL_TOL {
        return Err(PlanError::PlannerFailed { steps: d.states.len() });
    }
    let last = d.states.last_mut().expect("a dream records its start");
    last[2] = layout.goal[0];
    last[3] = layout.goal[1];
    Ok(d.states)
}

/// Dreams a plan from a person's sketch: the agent walks the polyline from its current
/// position, and the box attaches when reached. The polyline is first resampled by arc length at
/// [`DREAM_STEP`], so that a fast stroke (few mouse events) and a slow one (many) along the same
/// path dream the same plan.
pub fn from_sketch(layout: &BoxPusherLayout, sketch: &[[f32; 2]], world_half: f32) -> Result<Vec<Vec<f32>>, PlanError> {
    validate_points(sketch, 2, &[-world_half; 2], &[world_half; 2])?;
    let mut d = Dream::new(layout);
    let mut path = Vec::with_capacity(sketch.len() + 1);
    path.push(layout.agent);
    path.extend_from_slice(sketch);
    for p in super::arc_length_points(&path, DREAM_STEP) {
        d.shift([p[0] - d.agent[0], p[1] - d.agent[1]]);
        if d.states.len() > MAX_PLAN_POINTS {
            return Err(PlanError::TooLong { len: d.states.len() });
        }
    }
    Ok(d.states)
}

/// Box centres of a generated carry stay this far inside the plan's world, so that the agent
/// holding the box stays inside it too (the box hangs at most [`ATTACH_DIST`] off the agent).
const CARRY_MARGIN: f32 = 0.2;
/// Agent waypoints of a generated approach stay this far inside the plan's world.
const APPROACH_MARGIN: f32 = 0.05;
/// Points per generated arc.
const ARC_POINTS: usize = 10;

/// Dreams a plan of a non-heuristic `family` for `layout`: the agent walks a path of that shape
/// to the box, attaches it, and carries it along a path of that shape to the goal. `draw` seeds
/// the shape, so the same draw gives the same plan. The heuristic's draw picks its variant.
pub fn generated(
    layout: &BoxPusherLayout,
    family: PlanFamily,
    draw: u64,
    world_half: f32,
) -> Result<Vec<Vec<f32>>, PlanError> {
    // Each family draws from its own stream, so that `bend` and `arc` of one draw are unrelated.
    let mut rng = crate::rng(draw ^ (family as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let (approach, carry) = match family {
        PlanFamily::Heuristic => return heuristic(layout, AxisOrder::variant(draw as usize)),
        PlanFamily::Line => (vec![layout.box_], vec![layout.goal]),
        PlanFamily::Bend => {
            let approach_bends = rng.random_range(0..=1);
            let carry_bends = rng.random_range(1..=2);
            (
                bent(layout.agent, layout.box_, approach_bends, &mut rng),
                bent(layout.box_, layout.goal, carry_bends, &mut rng),
            )
        }
        PlanFamily::Arc => (arc(layout.agent, layout.box_, &mut rng), arc(layout.box_, layout.goal, &mut rng)),
    };
    let clamp = |p: [f32; 2], margin: f32| p.map(|v| v.clamp(-(world_half - margin), world_half - margin));
    let approach: Vec<[f32; 2]> = approach.into_iter().map(|p| clamp(p, APPROACH_MARGIN)).collect();
    let mut carry: Vec<[f32; 2]> = carry.into_iter().map(|p| clamp(p, CARRY_MARGIN)).collect();
    // The carry ends on the true goal, wherever the margin would put it.
    *carry.last_mut().expect("a carry ends at the goal") = layout.goal;
    dream_paths(layout, &approach, &carry)
}

/// Walks the agent through `approach` until the box attaches (the last approach point is the
/// box), then moves the box through the `carry` points, the agent holding it.
fn dream_paths(
    layout: &BoxPusherLayout,
    approach: &[[f32; 2]],
    carry: &[[f32; 2]],
) -> Result<Vec<Vec<f32>>, PlanError> {
    let mut d = Dream::new(layout);
    let toward = |from: [f32; 2], to: [f32; 2]| {
        let gap = [to[0] - from[0], to[1] - from[1]];
        let len = (gap[0] * gap[0] + gap[1] * gap[1]).sqrt();
        if len < 1e-6 { None } else { Some(gap.map(|g| g * DREAM_STEP.min(len) / len)) }
    };
    'approach: for target in approach {
        while let Some(delta) = toward(d.agent, *target) {
            if d.carried {
                break 'approach;
            }
            d.budget_left()?;
            d.shift(delta);
        }
    }
    if !d.carried {
        return Err(PlanError::PlannerFailed { steps: d.states.len() });
    }
    for target in carry {
        while let Some(delta) = toward(d.box_, *target) {
            d.budget_left()?;
            d.shift(delta);
        }
    }
    Ok(d.states)
}

/// A polyline from `a` to `b` (`b` included, `a` not) through `bends` random corners, each
/// pushed sideways by up to half the distance.
fn bent(a: [f32; 2], b: [f32; 2], bends: usize, rng: &mut crate::Rng) -> Vec<[f32; 2]> {
    let len = dist(a, b);
    let normal = if len < 1e-6 { [0.0, 0.0] } else { [-(b[1] - a[1]) / len, (b[0] - a[0]) / len] };
    let mut ts: Vec<f32> = (0..bends).map(|_| rng.random_range(0.2..0.8)).collect();
    ts.sort_by(f32::total_cmp);
    let mut out: Vec<[f32; 2]> = ts
        .into_iter()
        .map(|t| {
            let off = rng.random_range(-0.5..0.5) * len;
            [a[0] + (b[0] - a[0]) * t + normal[0] * off, a[1] + (b[1] - a[1]) * t + normal[1] * off]
        })
        .collect();
    out.push(b);
    out
}

/// A quadratic Bézier arc from `a` to `b` (`b` included, `a` not) that bows to a random side by
/// 20–60% of the distance.
fn arc(a: [f32; 2], b: [f32; 2], rng: &mut crate::Rng) -> Vec<[f32; 2]> {
    let len = dist(a, b);
    let normal = if len < 1e-6 { [0.0, 0.0] } else { [-(b[1] - a[1]) / len, (b[0] - a[0]) / len] };
    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let bow = side * rng.random_range(0.2..0.6) * len;
    let c = [(a[0] + b[0]) / 2.0 + normal[0] * bow, (a[1] + b[1]) / 2.0 + normal[1] * bow];
    (1..=ARC_POINTS)
        .map(|i| {
            let t = i as f32 / ARC_POINTS as f32;
            let (u, v, w) = ((1.0 - t) * (1.0 - t), 2.0 * (1.0 - t) * t, t * t);
            [u * a[0] + v * c[0] + w * b[0], u * a[1] + v * c[1] + w * b[1]]
        })
        .collect()
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> BoxPusherLayout {
        BoxPusherLayout { goal: [0.5, 0.5], agent: [-0.4, -0.3], box_: [0.1, -0.2], obstacles: vec![] }
    }

    #[test]
    fn every_variant_reaches_the_goal_with_the_box_attached() {
        for v in 0..4 {
            let states = heuristic(&scene(), AxisOrder::variant(v)).unwrap();
            let last = states.last().unwrap();
            assert_eq!(&last[2..], &[0.5, 0.5], "variant {v}: goal replaces the final box");
            // Consecutive states are one dream step apart (the agent teleports by 0.04).
            for w in states.windows(2) {
                let step = dist([w[0][0], w[0][1]], [w[1][0], w[1][1]]);
                assert!((step - DREAM_STEP).abs() < 1e-5, "variant {v}: step {step}");
            }
            // The box only moves once the agent is within reach.
            let first_move = states.iter().position(|s| s[2..] != states[0][2..]).unwrap();
            let s = &states[first_move - 1];
            assert!(dist([s[0], s[1]], [s[2], s[3]]) < ATTACH_DIST);
        }
    }

    #[test]
    fn variants_differ_in_axis_order() {
        let a = heuristic(&scene(), AxisOrder::variant(0)).unwrap();
        let b = heuristic(&scene(), AxisOrder::variant(3)).unwrap();
        // Variant 0 moves x first, variant 3 moves y first.
        assert!(a[1][0] != a[0][0] && a[1][1] == a[0][1]);
        assert!(b[1][1] != b[0][1] && b[1][0] == b[0][0]);
    }

    #[test]
    fn obstacle_ordering_picks_the_clear_axis() {
        let mut l = scene();
        // An obstacle in the goal's column, between box and goal: carry y first.
        l.obstacles = vec![[0.5, 0.15]];
        assert!(!AxisOrder::avoiding(&l).carry_x_first);
        // An obstacle in the goal's row instead: carry x first.
        l.obstacles = vec![[0.3, 0.5]];
        assert!(AxisOrder::avoiding(&l).carry_x_first);
    }

    #[test]
    fn sketch_attaches_the_box_and_carries_it() {
        let l = scene();
        let states = from_sketch(&l, &[[0.0, -0.2], [0.0, 0.4]], 1.0).unwrap();
        let last = states.last().unwrap();
        assert!((last[0] - 0.0).abs() < 1e-5 && (last[1] - 0.4).abs() < 1e-5);
        assert!(last[3] > 0.3, "box carried north: {last:?}");
    }

    #[test]
    fn a_fast_stroke_and_a_slow_one_dream_the_same_plan() {
        let l = scene();
        let fast = from_sketch(&l, &[[0.0, -0.2], [0.0, 0.4], [0.5, 0.5]], 1.0).unwrap();
        // The same path drawn slowly: a mouse event every 7 mm.
        let mut slow = Vec::new();
        for w in [[-0.4, -0.3], [0.0, -0.2], [0.0, 0.4], [0.5, 0.5]].windows(2) {
            let n = (dist(w[0], w[1]) / 0.007).ceil() as usize;
            slow.extend((1..=n).map(|i| {
                let t = i as f32 / n as f32;
                [w[0][0] + (w[1][0] - w[0][0]) * t, w[0][1] + (w[1][1] - w[0][1]) * t]
            }));
        }
        let slow = from_sketch(&l, &slow, 1.0).unwrap();
        assert_eq!(fast.len(), slow.len());
        for (a, b) in fast.iter().zip(&slow) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-4), "{a:?} vs {b:?}");
        }
        // Steps are one dream step apart, corners and the end aside.
        let full = fast.windows(2).filter(|w| (dist([w[0][0], w[0][1]], [w[1][0], w[1][1]]) - DREAM_STEP).abs() < 1e-4);
        assert!(full.count() + 4 >= fast.len() - 1);
    }

    #[test]
    fn every_family_carries_the_box_to_the_goal_inside_the_world() {
        let mut rng = crate::rng(7);
        for family in PlanFamily::ALL {
            for draw in 0..50u64 {
                let l = BoxPusherLayout {
                    goal: [rng.random_range(-0.75..0.75), rng.random_range(-0.75..0.75)],
                    agent: [rng.random_range(-0.55..0.55), rng.random_range(-0.55..0.55)],
                    box_: [rng.random_range(-0.55..0.55), rng.random_range(-0.55..0.55)],
                    obstacles: vec![],
                };
                if dist(l.agent, l.box_) < 0.2 || dist(l.box_, l.goal) < 0.2 {
                    continue;
                }
                let states = generated(&l, family, draw, 0.95).unwrap_or_else(|e| panic!("{family} {draw}: {e}"));
                let last = states.last().unwrap();
                assert!(dist([last[2], last[3]], l.goal) < GOAL_TOL, "{family} {draw}: ends at {last:?}");
                assert!(
                    validate_points(&states, 4, &[-0.95; 4], &[0.95; 4]).is_ok(),
                    "{family} {draw} leaves the world"
                );
                for w in states.windows(2) {
                    assert!(dist([w[0][0], w[0][1]], [w[1][0], w[1][1]]) <= DREAM_STEP + 1e-5);
                }
                assert_eq!(states, generated(&l, family, draw, 0.95).unwrap(), "a draw is reproducible");
            }
        }
    }

    #[test]
    fn families_differ_in_shape() {
        let l = scene();
        let line = generated(&l, PlanFamily::Line, 3, 0.95).unwrap();
        let arc = generated(&l, PlanFamily::Arc, 3, 0.95).unwrap();
        let heur = generated(&l, PlanFamily::Heuristic, 1, 0.95).unwrap();
        assert_eq!(heur, heuristic(&l, AxisOrder::variant(1)).unwrap());
        // A straight approach moves both coordinates from the first step; the heuristic moves one.
        assert!(line[1][0] != line[0][0] && line[1][1] != line[0][1]);
        // The arc bows away from the straight carry: its farthest box lies well off the line.
        let off = |p: &Vec<f32>| {
            let (a, b) = (l.box_, l.goal);
            let n = [-(b[1] - a[1]), b[0] - a[0]];
            ((p[2] - a[0]) * n[0] + (p[3] - a[1]) * n[1]).abs() / (n[0] * n[0] + n[1] * n[1]).sqrt()
        };
        let bow = arc.iter().map(off).fold(0.0, f32::max);
        let straight = line.iter().map(off).fold(0.0, f32::max);
        assert!(bow > 0.1 && straight < 0.05, "arc bows {bow}, line {straight}");
    }

    #[test]
    fn bad_sketches_get_typed_errors() {
        let l = scene();
        assert_eq!(from_sketch(&l, &[], 1.0), Err(PlanError::Empty));
        assert_eq!(from_sketch(&l, &[[f32::NAN, 0.0]], 1.0), Err(PlanError::NonFinite { index: 0 }));
        assert_eq!(from_sketch(&l, &[[0.0, 0.0], [2.0, 0.0]], 1.0), Err(PlanError::OutsideWorld { index: 1 }));
        assert_eq!(from_sketch(&l, &vec![[0.0, 0.0]; 5000], 1.0), Err(PlanError::TooLong { len: 5000 }));
        // A zig-zag sketch whose dream would exceed the point limit is refused, not cut.
        let zigzag: Vec<[f32; 2]> = (0..400).map(|i| [if i % 2 == 0 { -0.9 } else { 0.9 }, 0.0]).collect();
        assert!(matches!(from_sketch(&l, &zigzag, 1.0), Err(PlanError::TooLong { .. })));
    }
}
