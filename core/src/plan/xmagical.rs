//! X-Magical's abstract side (reference §2.5): a point mass that takes each debris in turn,
//! carries it straight up into the goal band, and comes back down. One plan serves all four
//! embodiments: it says nothing about the body that carries it out.
//!
//! High-level state: `[agent x, y, debris0 x, y, debris1 x, y, debris2 x, y]`.

use super::{PlanError, StateLayout, validate_points};
use crate::env::xmagical::{ARENA_HALF, D_MAX, DEBRIS, DEBRIS_HALF};

/// Agent displacement per dream step.
pub const DREAM_STEP: f32 = 0.04;
/// The agent takes a debris once this close to it.
const GRASP: f32 = 0.03;
/// A debris counts as carried up once its distance to y = 1, over [`D_MAX`], is below this.
const DONE: f32 = 0.02;
/// After each debris the agent goes back down to this height.
const RETURN_Y: f32 = -0.5;
/// ... stopping within this of it.
const RETURN_TOL: f32 = 0.02;
/// Step budget of one dream.
const MAX_DREAM_STEPS: usize = 2000;
/// A sketched path takes a debris it passes this close to (a mouse cannot aim within 3 cm).
const SKETCH_GRASP: f32 = 0.12;

/// The high-level state layout: agent xy (agent part), then the three debris (world part).
pub fn layout() -> StateLayout {
    StateLayout {
        names: vec!["agent_x", "agent_y", "debris0_x", "debris0_y", "debris1_x", "debris1_y", "debris2_x", "debris2_y"],
        agent_dims: 2,
        low: vec![-ARENA_HALF; 2 + 2 * DEBRIS],
        high: vec![ARENA_HALF; 2 + 2 * DEBRIS],
    }
}

/// The high-level state of an agent and three debris.
pub fn state(agent: [f32; 2], debris: &[[f32; 2]; DEBRIS]) -> Vec<f32> {
    let mut s = vec![agent[0], agent[1]];
    debris.iter().for_each(|d| s.extend(d));
    s
}

/// Whether the dream counts debris at `p` as carried up.
fn carried_up(p: [f32; 2]) -> bool {
    (1.0 - p[1]).abs() / D_MAX < DONE
}

struct Dream {
    agent: [f32; 2],
    debris: [[f32; 2]; DEBRIS],
    states: Vec<Vec<f32>>,
}

impl Dream {
    /// Records the state; a dream, or a sketch's walk, longer than [`MAX_DREAM_STEPS`] fails.
    fn record(&mut self) -> Result<(), PlanError> {
        self.states.push(state(self.agent, &self.debris));
        if self.states.len() > MAX_DREAM_STEPS {
            return Err(PlanError::PlannerFailed { steps: MAX_DREAM_STEPS });
        }
        Ok(())
    }
}

/// The reference's dream from the current state: for each debris in `order` not yet carried up,
/// walk to it at [`DREAM_STEP`] (taking it once within 3 cm), carry it straight up until it is
/// carried up, then walk back down to y = −0.5. States are recorded before each move and at the end.
pub fn heuristic(
    agent: [f32; 2],
    debris: [[f32; 2]; DEBRIS],
    order: [usize; DEBRIS],
) -> Result<Vec<Vec<f32>>, PlanError> {
    let mut d = Dream { agent, debris, states: Vec::new() };
    for i in order {
        let mut held = false;
        while !carried_up(d.debris[i]) {
            d.record()?;
            if held {
                d.agent[1] += DREAM_STEP;
                d.debris[i][1] += DREAM_STEP;
                continue;
            }
            let to = [d.debris[i][0] - d.agent[0], d.debris[i][1] - d.agent[1]];
            let len = libm::hypotf(to[0], to[1]);
            held = len < GRASP;
            let step =
                if len > 1e-6 { [to[0] / len * DREAM_STEP, to[1] / len * DREAM_STEP] } else { [0.0, DREAM_STEP] };
            d.agent = [d.agent[0] + step[0], d.agent[1] + step[1]];
            if held {
                d.debris[i] = [d.debris[i][0] + step[0], d.debris[i][1] + step[1]];
            }
        }
        while (d.agent[1] - RETURN_Y).abs() >= RETURN_TOL {
            d.record()?;
            d.agent[1] -= DREAM_STEP * (d.agent[1] - RETURN_Y).signum();
        }
    }
    d.record()?;
    Ok(d.states)
}

/// A dream from a person's sketch of the agent's path: the agent walks the polyline; a debris it
/// passes within 12 cm of rides with it until carried up, one at a time.
pub fn from_sketch(
    agent: [f32; 2],
    debris: [[f32; 2]; DEBRIS],
    sketch: &[[f32; 2]],
) -> Result<Vec<Vec<f32>>, PlanError> {
    validate_points(sketch, 2, &[-ARENA_HALF; 2], &[ARENA_HALF; 2])?;
    let mut d = Dream { agent, debris, states: Vec::new() };
    d.record()?;
    let mut path = Vec::with_capacity(sketch.len() + 1);
    path.push(agent);
    path.extend_from_slice(sketch);
    let mut held: Option<usize> = None;
    for p in super::arc_length_points(&path, DREAM_STEP) {
        let step = [p[0] - d.agent[0], p[1] - d.agent[1]];
        d.agent = p;
        match held {
            Some(i) => {
                let b = ARENA_HALF - DEBRIS_HALF;
                d.debris[i] = [(d.debris[i][0] + step[0]).clamp(-b, b), (d.debris[i][1] + step[1]).clamp(-b, b)];
                if carried_up(d.debris[i]) {
                    held = None;
                }
            }
            None => {
                held = (0..DEBRIS).find(|&i| {
                    !carried_up(d.debris[i])
                        && libm::hypotf(d.debris[i][0] - p[0], d.debris[i][1] - p[1]) < SKETCH_GRASP
                })
            }
        }
        d.record()?;
    }
    Ok(d.states)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{PlanConfig, ProcessedPlan};

    #[test]
    fn the_dream_carries_every_debris_up_and_ends_below() {
        let debris = [[-0.8, 0.2], [0.16, 0.2], [0.64, 0.2]];
        let plan = heuristic([0.0, -0.6], debris, [2, 0, 1]).unwrap();
        let last = plan.last().unwrap();
        assert!((last[1] - RETURN_Y).abs() < RETURN_TOL);
        for i in 0..DEBRIS {
            assert!(carried_up([last[2 + 2 * i], last[3 + 2 * i]]), "{last:?}");
            // Carried straight up: its x never changes by more than the grasping step.
            assert!(plan.iter().all(|s| (s[2 + 2 * i] - debris[i][0]).abs() <= DREAM_STEP));
        }
        // Debris 2 goes first: it is up before debris 0 moves.
        let first_move = |i: usize| plan.iter().position(|s| s[3 + 2 * i] != debris[i][1]).unwrap();
        assert!(first_move(2) < first_move(0) && first_move(0) < first_move(1));
        let p = ProcessedPlan::new(&plan, &layout(), &PlanConfig { epsilon: 0.1, stride: 3, max_len: 48 }).unwrap();
        assert!(p.tokens.len() <= 48, "{}", p.tokens.len());
    }

    #[test]
    fn a_sketch_takes_the_debris_it_passes() {
        let debris = [[-0.8, 0.0], [0.16, 0.0], [0.64, 0.0]];
        let plan = from_sketch([0.0, -0.6], debris, &[[0.16, -0.2], [0.16, 1.0]]).unwrap();
        let last = plan.last().unwrap();
        assert!(carried_up([last[4], last[5]]));
        assert_eq!(&last[2..4], &debris[0]);
        assert!(matches!(from_sketch([0.0, 0.0], debris, &[[f32::NAN, 0.0]]), Err(PlanError::NonFinite { .. })));
    }
}
