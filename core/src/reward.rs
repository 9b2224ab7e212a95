//! Plan matching and the trajectory-following reward, exactly as decisions.md
//! specifies (it follows the authors' code). Pure functions of plain vectors.

use serde::{Deserialize, Serialize};

/// Matching thresholds and the reward's constants for one task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardConfig {
    /// Agent-part threshold ε_agent.
    pub eps_agent: f32,
    /// World-part threshold ε_world (unused when the state has no world part).
    pub eps_world: f32,
    /// A match `c` counts only if `c - farthest < max_skip`.
    pub max_skip: usize,
    /// The tanh scale w in `1 - tanh(w·d)`.
    pub w: f32,
    /// The end bonus E.
    pub end_bonus: f32,
    /// The end bonus is paid once `farthest >= N - end_window` (1: only the last state; Couch: 4).
    pub end_window: usize,
    /// The weight λ_task of the env's task reward.
    pub task_weight: f32,
    /// Which terms the reward sums.
    #[serde(default)]
    pub mode: RewardMode,
}

/// Which terms a step's reward sums.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardMode {
    /// Trajectory following plus `λ_task·R_task`: what the reference's released configs train
    /// every model on, GC included (spec/reference.md §4.3).
    #[default]
    Trajectory,
    /// `λ_task·R_task` alone: what the paper's text says its GC baseline receives ("the original
    /// task reward"). The matcher still runs, so match fractions stay comparable.
    Task,
}

impl RewardMode {
    /// Whether this is the default, [`RewardMode::Trajectory`] (configs then leave it out).
    pub fn is_trajectory(&self) -> bool {
        *self == Self::Trajectory
    }
}

/// The matcher's memory over an episode: `farthest` never decreases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct MatchState {
    /// The farthest plan index matched so far.
    pub farthest: usize,
    /// The index matched on the last step (0 when nothing matched).
    pub closest: usize,
}

/// What one matching step found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MatchOutcome {
    /// `farthest` moved forward on this step.
    pub improved: bool,
    /// Some plan state within `max_skip` of `farthest` matched (tracking is not lost).
    pub matched: bool,
    /// Weighted distance to the plan state at `farthest` (after the update).
    pub d_farthest: f32,
    /// Weighted distance to the plan's last state.
    pub d_last: f32,
}

/// The reward of one step, by named term.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RewardTerms {
    /// `(10 + 50·farthest/(N-1))·(1 - tanh(w·d_farthest))` on progress, else 0.
    pub progress: f32,
    /// `E·(1 - tanh(w·d_last))` once the end window is reached without progress, else 0.
    pub end_bonus: f32,
    /// `λ_task · R_task`.
    pub task: f32,
}

impl RewardTerms {
    /// The scalar reward: the sum of the terms.
    pub fn total(&self) -> f32 {
        self.progress + self.end_bonus + self.task
    }
}

/// tanh from the portable libm: the platform's tanhf may differ by an ulp between native
/// and wasm, and rewards enter the rollout digest.
fn tanh(x: f32) -> f32 {
    libm::tanhf(x)
}

fn norm(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>().sqrt()
}

/// The agent and world distances of `state` to `target`, split at `agent_dims`.
pub fn component_distances(state: &[f32], target: &[f32], agent_dims: usize) -> (f32, f32) {
    let da = norm(&state[..agent_dims], &target[..agent_dims]);
    let dw = norm(&state[agent_dims..], &target[agent_dims..]);
    (da, dw)
}

/// The weighted dissimilarity `0.1·d_agent + 0.9·d_world`, or `d_agent` with no world part.
pub fn weighted_distance(state: &[f32], target: &[f32], agent_dims: usize) -> f32 {
    let (da, dw) = component_distances(state, target, agent_dims);
    if agent_dims < state.len() { 0.1 * da + 0.9 * dw } else { da }
}

/// One matching step: find the best plan state within both thresholds and update `state`.
pub fn match_step(
    plan: &[Vec<f32>],
    agent_dims: usize,
    hl: &[f32],
    cfg: &RewardConfig,
    state: &mut MatchState,
) -> MatchOutcome {
    let has_world = agent_dims < hl.len();
    let mut best: Option<(usize, f32)> = None;
    for (i, p) in plan.iter().enumerate() {
        let (da, dw) = component_distances(hl, p, agent_dims);
        if da < cfg.eps_agent && (!has_world || dw < cfg.eps_world) {
            let d = if has_world { 0.1 * da + 0.9 * dw } else { da };
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
    }
    let mut improved = false;
    let matched = matches!(best, Some((c, _)) if c < state.farthest + cfg.max_skip);
    match best {
        Some((c, _)) if matched => {
            state.closest = c;
            if c > state.farthest {
                state.farthest = c;
                improved = true;
            }
        }
        _ => state.closest = 0,
    }
    MatchOutcome {
        improved,
        matched,
        d_farthest: weighted_distance(hl, &plan[state.farthest], agent_dims),
        d_last: weighted_distance(hl, &plan[plan.len() - 1], agent_dims),
    }
}

/// The trajectory-following reward of a step, given the matcher's outcome and state after it.
pub fn trajectory_reward(
    outcome: &MatchOutcome,
    state: &MatchState,
    plan_len: usize,
    task_reward: f32,
    cfg: &RewardConfig,
) -> RewardTerms {
    let last = plan_len.saturating_sub(1);
    let frac = if last == 0 { 1.0 } else { state.farthest as f32 / last as f32 };
    let mut terms = RewardTerms { task: cfg.task_weight * task_reward, ..Default::default() };
    if cfg.mode == RewardMode::Task {
        return terms;
    }
    if outcome.improved {
        terms.progress = (10.0 + 50.0 * frac) * (1.0 - tanh(cfg.w * outcome.d_farthest));
    } else if state.farthest + cfg.end_window > last {
        terms.end_bonus = cfg.end_bonus * (1.0 - tanh(cfg.w * outcome.d_last));
    }
    terms
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> RewardConfig {
        RewardConfig {
            eps_agent: 0.4,
            eps_world: 0.1,
            max_skip: 3,
            w: 10.0,
            end_bonus: 5.0,
            end_window: 1,
            task_weight: 0.1,
            mode: RewardMode::Trajectory,
        }
    }

    /// A straight plan: the agent stays at x = 0 and the box walks along x in steps of 0.1.
    fn plan(n: usize) -> Vec<Vec<f32>> {
        (0..n).map(|i| vec![0.0, 0.0, 0.1 * i as f32, 0.0]).collect()
    }

    #[test]
    fn no_progress_pays_only_the_task_term() {
        let p = plan(5);
        let mut st = MatchState::default();
        let out = match_step(&p, 2, &[0.0, 0.0, 0.0, 0.0], &cfg(), &mut st);
        assert!(!out.improved);
        assert_eq!(st, MatchState { farthest: 0, closest: 0 });
        let r = trajectory_reward(&out, &st, p.len(), -2.0, &cfg());
        assert_eq!(r, RewardTerms { progress: 0.0, end_bonus: 0.0, task: -0.2 });
    }

    #[test]
    fn progress_by_hand() {
        let p = plan(5);
        let mut st = MatchState::default();
        // Box at x = 0.19: closest to index 2 (d_world 0.01, d_agent 0) → d = 0.9·0.01.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.19, 0.0], &cfg(), &mut st);
        assert!(out.improved);
        assert_eq!(st, MatchState { farthest: 2, closest: 2 });
        let r = trajectory_reward(&out, &st, p.len(), 0.0, &cfg());
        let want = (10.0 + 50.0 * 2.0 / 4.0) * (1.0 - (10.0f32 * 0.009).tanh());
        assert!((r.progress - want).abs() < 1e-4, "{} vs {want}", r.progress);
        assert_eq!(r.end_bonus, 0.0);
    }

    #[test]
    fn a_jump_past_max_skip_is_not_credited() {
        let p = plan(10);
        let mut st = MatchState { farthest: 1, closest: 1 };
        // Index 4: 4 - 1 = 3 = max_skip, so it is refused and closest resets.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.4, 0.0], &cfg(), &mut st);
        assert!(!out.improved);
        assert_eq!(st, MatchState { farthest: 1, closest: 0 });
        // Index 3 is within reach.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.3, 0.0], &cfg(), &mut st);
        assert!(out.improved);
        assert_eq!(st.farthest, 3);
    }

    #[test]
    fn end_bonus_after_the_last_state() {
        let p = plan(3);
        let c = cfg();
        let mut st = MatchState { farthest: 1, closest: 1 };
        // Reaching the last index pays progress, not the end bonus.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.2, 0.0], &c, &mut st);
        let r = trajectory_reward(&out, &st, 3, 0.0, &c);
        assert!(r.progress > 0.0 && r.end_bonus == 0.0);
        assert!((r.progress - 60.0).abs() < 1e-4);
        // Staying there pays E·(1 - tanh(w·d_last)) on every later step, matched or not.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.25, 0.0], &c, &mut st);
        let r = trajectory_reward(&out, &st, 3, 0.0, &c);
        let want = 5.0 * (1.0 - (10.0f32 * 0.9 * 0.05).tanh());
        assert!((r.end_bonus - want).abs() < 1e-5 && r.progress == 0.0);
        // Far away (no match at all), the bonus still uses the current distance.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.9, 0.0], &c, &mut st);
        assert_eq!(st.closest, 0);
        let r = trajectory_reward(&out, &st, 3, 0.0, &c);
        assert!((r.end_bonus - 5.0 * (1.0 - (10.0f32 * 0.9 * 0.7).tanh())).abs() < 1e-5);
    }

    #[test]
    fn end_window_pays_before_the_last_state() {
        let c = RewardConfig { end_window: 4, ..cfg() };
        let st = MatchState { farthest: 6, closest: 6 };
        let out = MatchOutcome { improved: false, matched: false, d_farthest: 0.0, d_last: 0.0 };
        assert_eq!(trajectory_reward(&out, &st, 10, 0.0, &c).end_bonus, 5.0);
        let st = MatchState { farthest: 5, closest: 5 };
        assert_eq!(trajectory_reward(&out, &st, 10, 0.0, &c).end_bonus, 0.0);
    }

    #[test]
    fn a_match_after_losing_track() {
        let p = plan(6);
        let c = cfg();
        let mut st = MatchState::default();
        match_step(&p, 2, &[0.0, 0.0, 0.2, 0.0], &c, &mut st);
        assert_eq!(st.farthest, 2);
        // The box is knocked off the plan: no candidate, closest resets, farthest stays.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.2, 0.5], &c, &mut st);
        assert_eq!((st.farthest, st.closest, out.improved), (2, 0, false));
        // Back on the plan behind farthest: closest tracks it but nothing is paid.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.1, 0.0], &c, &mut st);
        assert_eq!((st.farthest, st.closest, out.improved), (2, 1, false));
        assert_eq!(trajectory_reward(&out, &st, 6, 0.0, &c).total(), 0.0);
        // And forward again: progress resumes from farthest.
        let out = match_step(&p, 2, &[0.0, 0.0, 0.3, 0.0], &c, &mut st);
        assert!(out.improved && st.farthest == 3);
    }

    #[test]
    fn the_world_threshold_gates_candidates() {
        let p = plan(4);
        let mut st = MatchState::default();
        // Box exactly on index 1 but the agent 0.5 away: fails ε_agent = 0.4.
        let out = match_step(&p, 2, &[0.5, 0.0, 0.1, 0.0], &cfg(), &mut st);
        assert!(!out.improved);
        // Agent-only layouts use d = d_agent.
        assert_eq!(weighted_distance(&[0.3, 0.4], &[0.0, 0.0], 2), 0.5);
    }
}
