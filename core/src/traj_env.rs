//! The trajectory env: a task, a plan, the matcher and the reward composed
//! into what a translator policy (or a controller) sees each step.

use serde::{Deserialize, Serialize};

use crate::env::{EnvError, Intervention, StepInfo, StepResult};
use crate::model::ModelConfig;
use crate::plan::{PlanConfig, PlanError, PlanFamily, PlanTokens, ProcessedPlan};
use crate::reward::{self, MatchState, RewardConfig};
use crate::task::TaskEnv;

/// The action value that marks "no action yet" in a frame (reference §1.2).
pub const NULL_ACTION: f32 = -10.0;

/// How the wrapper builds the policy input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajConfig {
    /// Number of low-level frames k in the student window.
    pub k: usize,
    /// Whether each frame also carries the action taken from it (Couch GPT2).
    pub prev_action: bool,
    /// End the episode (terminated) at the first success; evaluation does, training does not.
    pub early_success: bool,
    /// Hand the policy every table-plane position (`*_x`, `*_y` of the plan and the frames)
    /// relative to the plan's goal, its last state's object position (not in the paper).
    ///
    /// A free hand's physics does not change with where on the table it works, so this makes a
    /// policy read a tower 15 cm beyond the training ring as one at a training spot. Matching, the
    /// reward and [`TrajectoryEnv::plan`] stay in world coordinates.
    #[serde(default)]
    pub goal_frame: bool,
    /// With `goal_frame`, also hand the policy every height (`*_z`) relative to the goal's height
    /// (not in the paper): a block coming down onto a tower taller than any in training then
    /// closes in on height 0, as in training, and the table is what moves.
    #[serde(default)]
    pub goal_frame_z: bool,
}

impl Default for TrajConfig {
    fn default() -> Self {
        Self { k: 2, prev_action: false, early_success: false, goal_frame: false, goal_frame_z: false }
    }
}

impl TrajConfig {
    /// The frames a policy of `model` reads, with episodes stopping at the first success (evaluation).
    pub fn for_policy(model: &ModelConfig) -> Self {
        Self {
            k: model.k,
            prev_action: model.prev_action,
            early_success: true,
            goal_frame: model.goal_frame,
            goal_frame_z: model.goal_frame && model.goal_frame_z,
        }
    }
}

/// The table-plane position dimensions of a task's layouts: `(dim, axis)`, axis 0 = x, 1 = y.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlaneAxes {
    /// The `*_x` and `*_y` dimensions of a high-level state.
    pub plan: Vec<(usize, usize)>,
    /// The `*_x` and `*_y` dimensions of a low-level observation.
    pub obs: Vec<(usize, usize)>,
    /// The plan dimensions of the goal's x and y: the world part's first, else the agent's.
    pub goal: Option<[usize; 2]>,
    /// The `*_z` dimensions of a high-level state.
    pub plan_z: Vec<usize>,
    /// The `*_z` dimensions of a low-level observation.
    pub obs_z: Vec<usize>,
    /// The plan dimension of the goal's height, chosen as for `goal`.
    pub goal_z: Option<usize>,
}

impl PlaneAxes {
    /// Found by name in the task's plan layout and observation names.
    pub fn of(task: &dyn TaskEnv) -> Self {
        let axes = |names: &[&str]| -> Vec<(usize, usize)> {
            let axis = |n: &str| match () {
                _ if n.ends_with("_x") => Some(0),
                _ if n.ends_with("_y") => Some(1),
                _ => None,
            };
            names.iter().enumerate().filter_map(|(i, n)| axis(n).map(|a| (i, a))).collect()
        };
        let layout = &task.info().layout;
        let plan = axes(&layout.names);
        let first = |axis: usize, world: bool| {
            plan.iter().find(|&&(i, a)| a == axis && (i >= layout.agent_dims) == world).map(|&(i, _)| i)
        };
        let pick = |world| Some([first(0, world)?, first(1, world)?]);
        let goal = pick(true).or_else(|| pick(false));
        let heights = |names: &[&str]| -> Vec<usize> {
            names.iter().enumerate().filter(|(_, n)| n.ends_with("_z")).map(|(i, _)| i).collect()
        };
        let plan_z = heights(&layout.names);
        let goal_z = [true, false]
            .into_iter()
            .find_map(|world| plan_z.iter().copied().find(|&i| (i >= layout.agent_dims) == world));
        Self {
            plan,
            obs: axes(&task.spec().observation_names),
            goal,
            plan_z,
            obs_z: heights(&task.spec().observation_names),
            goal_z,
        }
    }

    /// The goal's height in `plan`'s last state (0 if there is none).
    pub fn goal_height_of(&self, plan: &[Vec<f32>]) -> f32 {
        match (self.goal_z, plan.last()) {
            (Some(z), Some(last)) => last[z],
            _ => 0.0,
        }
    }

    /// The goal's table-plane position in `plan`'s last state (the origin if there is none).
    pub fn goal_of(&self, plan: &[Vec<f32>]) -> [f32; 2] {
        match (self.goal, plan.last()) {
            (Some([x, y]), Some(last)) => [last[x], last[y]],
            _ => [0.0, 0.0],
        }
    }

    /// Moves a high-level state by `d` on the plane and by `dz` in height.
    pub fn move_state(&self, state: &mut [f32], d: [f32; 2], dz: f32) {
        self.plan.iter().for_each(|&(i, a)| state[i] += d[a]);
        self.plan_z.iter().for_each(|&i| state[i] += dz);
    }

    /// Moves a low-level observation (or a frame, which starts with one) by `d` and `dz`.
    pub fn move_obs(&self, obs: &mut [f32], d: [f32; 2], dz: f32) {
        self.obs.iter().for_each(|&(i, a)| obs[i] += d[a]);
        self.obs_z.iter().for_each(|&i| obs[i] += dz);
    }
}

/// What the policy reads at one step, besides the plan tokens.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrajObs {
    /// The current low-level observation.
    pub obs: Vec<f32>,
    /// `[k, frame_dim]` row-major frames, oldest first; the last is the current one.
    pub frames: Vec<f32>,
    /// `[k]`, true on valid frames (the last is always valid).
    pub frame_mask: Vec<bool>,
    /// Bumped whenever the plan changes, so caches keyed on it stay exact.
    pub plan_version: u64,
}

/// A task wrapped with a plan, the matcher and the trajectory-following reward.
pub struct TrajectoryEnv {
    task: Box<dyn TaskEnv>,
    cfg: TrajConfig,
    reward: RewardConfig,
    plan_cfg: PlanConfig,
    plan: ProcessedPlan,
    plan_version: u64,
    plans_made: usize,
    /// The family and draw of the plan being followed: a multi-part build plans its next part
    /// from the same family.
    drawn: (PlanFamily, u64),
    /// The task's part and knock count when the plan was made (see [`TaskEnv::part`]).
    planned_for: (usize, usize),
    matcher: MatchState,
    /// Consecutive steps on which no plan state matched.
    unmatched: usize,
    /// `[k, frame_dim]` ring of frames, oldest first.
    frames: Vec<f32>,
    /// How many of the newest frames belong to the current plan segment.
    valid: usize,
    obs: Vec<f32>,
    over: bool,
    axes: PlaneAxes,
    /// The plan tokens as the policy reads them (moved into the goal frame if it is on).
    policy_tokens: Vec<Vec<f32>>,
}

impl TrajectoryEnv {
    /// Wraps `task`; the reward constants are the task's defaults.
    pub fn new(task: Box<dyn TaskEnv>, cfg: TrajConfig) -> Self {
        let reward = task.info().reward.clone();
        let plan_cfg = task.info().plan.clone();
        let placeholder =
            ProcessedPlan { full: vec![task.high_level_state()], tokens: vec![task.high_level_state()], epsilon: 1.0 };
        let frame_dim = task.spec().observation.dim() + if cfg.prev_action { task.spec().action.dim() } else { 0 };
        let k = cfg.k.max(1);
        let axes = PlaneAxes::of(task.as_ref());
        Self {
            task,
            cfg: TrajConfig { k, ..cfg },
            reward,
            plan_cfg,
            plan: placeholder,
            plan_version: 0,
            plans_made: 0,
            drawn: (PlanFamily::Heuristic, 0),
            planned_for: (0, 0),
            matcher: MatchState::default(),
            unmatched: 0,
            frames: vec![0.0; k * frame_dim],
            valid: 0,
            obs: Vec::new(),
            over: true,
            axes,
            policy_tokens: Vec::new(),
        }
    }

    /// Overrides the matching and reward constants.
    pub fn set_reward_config(&mut self, reward: RewardConfig) {
        self.reward = reward;
    }

    /// Overrides the plan preprocessing (ε, stride, max_len) for plans installed from now on.
    pub fn set_plan_config(&mut self, cfg: PlanConfig) {
        self.plan_cfg = cfg;
    }

    /// The plan preprocessing in use.
    pub fn plan_config(&self) -> &PlanConfig {
        &self.plan_cfg
    }

    /// The wrapped task.
    pub fn task(&self) -> &dyn TaskEnv {
        self.task.as_ref()
    }

    /// The wrapped task, mutably (for interventions).
    pub fn task_mut(&mut self) -> &mut dyn TaskEnv {
        self.task.as_mut()
    }

    /// The wrapper's settings.
    pub fn config(&self) -> &TrajConfig {
        &self.cfg
    }

    /// The current plan, in world coordinates.
    pub fn plan(&self) -> &ProcessedPlan {
        &self.plan
    }

    /// The plan tokens a policy reads: [`Self::plan`]'s, moved into the goal frame if it is on.
    pub fn policy_tokens(&self) -> &[Vec<f32>] {
        &self.policy_tokens
    }

    /// The matcher's state.
    pub fn match_state(&self) -> MatchState {
        self.matcher
    }

    /// Whether the episode has ended (or was never started).
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// Consecutive steps on which no plan state matched (0 after a plan is installed).
    pub fn unmatched_steps(&self) -> usize {
        self.unmatched
    }

    /// Plans made in this episode (1 after reset).
    pub fn plans_made(&self) -> usize {
        self.plans_made
    }

    /// Dimension of one frame: the observation, plus the action if `prev_action`.
    pub fn frame_dim(&self) -> usize {
        self.task.spec().observation.dim() + if self.cfg.prev_action { self.task.spec().action.dim() } else { 0 }
    }

    /// Starts an episode from `seed` and plans it with the heuristic (variant `seed % 4`).
    pub fn reset(&mut self, seed: u64) -> Result<TrajObs, PlanError> {
        self.reset_variant(seed, (seed % 4) as usize)
    }

    /// Starts an episode from `seed` and plans it with the heuristic's `variant` (a pool entry).
    pub fn reset_variant(&mut self, seed: u64, variant: usize) -> Result<TrajObs, PlanError> {
        self.reset_drawn(seed, PlanFamily::Heuristic, variant as u64)
    }

    /// Starts an episode from `seed` and plans it with a plan of `family` (`draw` as in
    /// [`TaskEnv::plan_drawn`]).
    pub fn reset_drawn(&mut self, seed: u64, family: PlanFamily, draw: u64) -> Result<TrajObs, PlanError> {
        self.obs = self.task.reset(seed);
        let raw = self.task.plan_drawn(family, draw)?;
        self.drawn = (family, draw);
        self.plans_made = 0;
        self.install_plan(&raw, true)?;
        self.over = false;
        Ok(self.observe())
    }

    /// Starts an episode from `seed` and follows a plan dreamed from a sketch.
    pub fn reset_with_sketch(&mut self, seed: u64, sketch: &[[f32; 2]]) -> Result<TrajObs, PlanError> {
        self.obs = self.task.reset(seed);
        let raw = self.task.plan_from_sketch(sketch)?;
        self.drawn = (PlanFamily::Heuristic, 0);
        self.plans_made = 0;
        self.install_plan(&raw, true)?;
        self.over = false;
        Ok(self.observe())
    }

    /// Re-plans from f(current low-level state) with the heuristic; the matcher and frame window restart.
    pub fn replan(&mut self, variant: usize) -> Result<TrajObs, PlanError> {
        self.replan_drawn(PlanFamily::Heuristic, variant as u64)
    }

    /// Re-plans from f(current low-level state) with a plan of `family`.
    pub fn replan_drawn(&mut self, family: PlanFamily, draw: u64) -> Result<TrajObs, PlanError> {
        let raw = self.task.plan_drawn(family, draw)?;
        self.drawn = (family, draw);
        self.install_plan(&raw, true)?;
        Ok(self.observe())
    }

    /// Applies a person's drag or kick; the newest frame shows the moved world at once.
    pub fn intervene(&mut self, iv: &Intervention) -> Result<TrajObs, EnvError> {
        if self.over {
            return Err(EnvError::EpisodeOver);
        }
        self.task.intervene(iv)?;
        self.obs = self.task.observe();
        self.task.plan_features(&mut self.obs, &self.plan.full, self.matcher.closest);
        let last = self.frames.len() - self.frame_dim();
        self.frames[last..last + self.obs.len()].copy_from_slice(&self.obs);
        Ok(self.observe())
    }

    /// Replaces the plan with `raw` high-level states (validated; the old plan stays on error).
    pub fn set_plan(&mut self, raw: &[Vec<f32>]) -> Result<TrajObs, PlanError> {
        self.install_plan(raw, true)?;
        Ok(self.observe())
    }

    fn install_plan(&mut self, raw: &[Vec<f32>], counts: bool) -> Result<(), PlanError> {
        let info = self.task.info();
        self.plan = ProcessedPlan::new(raw, &info.layout, &self.plan_cfg)?;
        self.policy_tokens = self.plan.tokens.clone();
        if self.cfg.goal_frame {
            let (g, gz) = self.goal_origin();
            for token in &mut self.policy_tokens {
                self.axes.move_state(token, [-g[0], -g[1]], -gz);
            }
        }
        self.plan_version += 1;
        self.plans_made += usize::from(counts);
        self.planned_for = (self.task.part(), self.task.knocks_done());
        self.matcher = MatchState::default();
        self.unmatched = 0;
        // Matching runs on reset too, so the first step's progress is measured from here.
        let hl = self.task.matched_state(self.plan.last());
        reward::match_step(&self.plan.full, info.layout.agent_dims, &hl, &self.reward, &mut self.matcher);
        self.task.plan_features(&mut self.obs, &self.plan.full, self.matcher.closest);
        // Older frames are masked out but kept, as the reference's clear_past_obs does.
        self.valid = 0;
        self.push_frame();
        Ok(())
    }

    /// Where the goal frame puts the origin: the goal's table-plane position, and its height when
    /// heights move too (else 0).
    fn goal_origin(&self) -> ([f32; 2], f32) {
        let gz = if self.cfg.goal_frame_z { self.axes.goal_height_of(&self.plan.full) } else { 0.0 };
        (self.axes.goal_of(&self.plan.full), gz)
    }

    fn push_frame(&mut self) {
        let fd = self.frame_dim();
        self.frames.copy_within(fd.., 0);
        let last = self.frames.len() - fd;
        let od = self.obs.len();
        self.frames[last..last + od].copy_from_slice(&self.obs);
        self.frames[last + od..].fill(NULL_ACTION);
        self.valid = (self.valid + 1).min(self.cfg.k);
    }

    fn observe(&self) -> TrajObs {
        let k = self.cfg.k;
        let mut frames = self.frames.clone();
        if self.cfg.goal_frame {
            let (g, gz) = self.goal_origin();
            let fd = self.frame_dim();
            // Masked frames are padding the model never reads; they stay as they are.
            for f in frames.chunks_mut(fd).skip(k - self.valid) {
                self.axes.move_obs(f, [-g[0], -g[1]], -gz);
            }
        }
        TrajObs {
            obs: self.obs.clone(),
            frames,
            frame_mask: (0..k).map(|i| i >= k - self.valid).collect(),
            plan_version: self.plan_version,
        }
    }

    /// Steps the task and scores the step against the plan.
    ///
    /// The reward is `progress + end_bonus + λ_task·task`, reported term by term in `info`.
    pub fn step(&mut self, action: &[f32]) -> Result<(TrajObs, StepResult), EnvError> {
        if self.over {
            return Err(EnvError::EpisodeOver);
        }
        let inner = self.task.step(action)?;
        if self.cfg.prev_action {
            // The action taken from the previous newest frame is written into its slot (unclipped, as sampled).
            let fd = self.frame_dim();
            let start = self.frames.len() - fd + self.obs.len();
            self.frames[start..start + action.len()].copy_from_slice(action);
        }
        let info = self.task.info();
        let hl = self.task.matched_state(self.plan.last());
        let task_reward = inner.info.term("task").unwrap_or(inner.reward);
        let outcome = reward::match_step(&self.plan.full, info.layout.agent_dims, &hl, &self.reward, &mut self.matcher);
        self.unmatched = if outcome.matched { 0 } else { self.unmatched + 1 };
        let mut obs = inner.obs;
        self.task.plan_features(&mut obs, &self.plan.full, self.matcher.closest);
        self.obs = obs.clone();
        self.push_frame();
        let terms = reward::trajectory_reward(&outcome, &self.matcher, self.plan.full.len(), task_reward, &self.reward);
        let success = inner.info.success;
        if !success && self.task.advance_part(self.plan.last()) {
            // The next part of a multi-part build: a fresh plan for the next block, from here.
            // It is part of the same plan, so it does not count as a re-plan.
            // Each part draws its own shape of the episode's family (the heuristic's is the same).
            let (family, draw) = self.drawn;
            let draw = draw.wrapping_add(self.task.part() as u64);
            let raw = self.task.plan_drawn(family, draw).map_err(|e| EnvError::NextPart(e.to_string()))?;
            self.obs = self.task.observe();
            self.install_plan(&raw, false).map_err(|e| EnvError::NextPart(e.to_string()))?;
            obs = self.obs.clone();
        }
        let terminated = inner.terminated || (self.cfg.early_success && success);
        let result = StepResult {
            obs,
            reward: terms.total(),
            terminated,
            truncated: inner.truncated && !terminated,
            info: StepInfo {
                success,
                terms: vec![("progress", terms.progress), ("end_bonus", terms.end_bonus), ("task", terms.task)],
            },
        };
        self.over = result.terminated || result.truncated;
        Ok((self.observe(), result))
    }

    /// The policy's plan tokens padded to `max_len`, with mask and timestep ids.
    pub fn plan_tokens(&self) -> PlanTokens {
        PlanTokens::new(&self.policy_tokens, self.task.info().plan.max_len)
    }

    /// Whether the task moved to another part than the plan was made for, or a scripted knock
    /// undid what the plan built (the reference re-plans there): a re-plan trigger.
    pub fn plan_stale(&self) -> bool {
        (self.task.part(), self.task.knocks_done()) != self.planned_for
    }

    /// Whether the last plan state was matched on the last step (a re-plan trigger).
    pub fn plan_done(&self) -> bool {
        self.matcher.closest + 1 == self.plan.full.len()
    }

    /// The GC baseline's input: the observation followed by the task goal.
    pub fn gc_input(&self) -> Vec<f32> {
        let mut v = self.obs.clone();
        v.extend(self.task.goal());
        v
    }

    /// The SGC baseline's input: the observation followed by the plan state `m` past `farthest`.
    pub fn sgc_input(&self) -> Vec<f32> {
        let n = self.plan.full.len();
        let i = (self.matcher.farthest + self.task.info().sub_goal_ahead).min(n - 1);
        let mut v = self.obs.clone();
        v.extend_from_slice(&self.plan.full[i]);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task;

    fn env(cfg: TrajConfig) -> TrajectoryEnv {
        TrajectoryEnv::new(task::make("box-pusher").unwrap(), cfg)
    }

    #[test]
    fn frames_shift_and_mask() {
        let mut e =
            env(TrajConfig { k: 3, prev_action: true, early_success: false, goal_frame: false, goal_frame_z: false });
        let o = e.reset(1).unwrap();
        assert_eq!(e.frame_dim(), 6);
        assert_eq!(o.frame_mask, vec![false, false, true]);
        assert_eq!(&o.frames[12..16], o.obs.as_slice());
        assert_eq!(&o.frames[16..], &[NULL_ACTION; 2]);
        let (o2, _) = e.step(&[0.5, -0.25]).unwrap();
        assert_eq!(o2.frame_mask, vec![false, true, true]);
        // The previous frame now carries the action taken from it; the current one is null.
        assert_eq!(&o2.frames[6..10], o.obs.as_slice());
        assert_eq!(&o2.frames[10..12], &[0.5, -0.25]);
        assert_eq!(&o2.frames[16..], &[NULL_ACTION; 2]);
        e.step(&[0.0, 0.0]).unwrap();
        let (o4, _) = e.step(&[0.0, 0.0]).unwrap();
        assert_eq!(o4.frame_mask, vec![true, true, true]);
        // A re-plan masks the old frames and bumps the plan version.
        let o5 = e.replan(0).unwrap();
        assert_eq!(o5.frame_mask, vec![false, false, true]);
        assert_eq!(o5.plan_version, o4.plan_version + 1);
    }

    #[test]
    fn reward_terms_sum_to_the_reward() {
        let mut e = env(TrajConfig::default());
        e.reset(5).unwrap();
        for _ in 0..50 {
            let (_, r) = e.step(&[0.3, 0.3]).unwrap();
            let sum: f32 = r.info.terms.iter().map(|(_, v)| v).sum();
            assert!((sum - r.reward).abs() < 1e-5);
        }
    }

    #[test]
    fn baseline_inputs() {
        let mut e = env(TrajConfig::default());
        e.reset(2).unwrap();
        let gc = e.gc_input();
        assert_eq!(gc.len(), 6);
        assert_eq!(&gc[4..], e.task().goal().as_slice());
        let sgc = e.sgc_input();
        assert_eq!(sgc.len(), 8);
        let tokens = e.plan_tokens();
        assert_eq!(tokens.mask.len(), 32);
        assert!(tokens.len >= 2 && tokens.len <= 32);
    }

    #[test]
    fn the_goal_frame_moves_plane_positions_of_plan_and_frames_only() {
        let cfg = TrajConfig { k: 3, ..TrajConfig::default() };
        let mut world = TrajectoryEnv::new(task::make("stack-train").unwrap(), cfg.clone());
        let mut framed = TrajectoryEnv::new(task::make("stack-train").unwrap(), TrajConfig { goal_frame: true, ..cfg });
        let model = crate::model::ModelConfig {
            goal_frame: true,
            ..crate::model::ModelConfig::box_pusher(crate::model::Arch::Gpt2)
        };
        assert!(TrajConfig::for_policy(&model).goal_frame, "a goal-frame checkpoint gets its view everywhere");
        let axes = PlaneAxes::of(framed.task());
        assert_eq!(axes.goal, Some([3, 4]), "the block's x and y in [agent xyz, block xyz]");
        assert_eq!(axes.obs.len(), 4, "hand and block x, y; velocities are not positions");
        let (mut a, mut b) = (world.reset(9).unwrap(), framed.reset(9).unwrap());
        assert_eq!(world.plan(), framed.plan(), "matching and display stay in world coordinates");
        let g = axes.goal_of(&world.plan().full);
        assert_eq!(world.task().goal()[..2], g, "the plan's last block position is the goal");
        let last = framed.policy_tokens().last().unwrap();
        assert!(last[3].abs() < 1e-6 && last[4].abs() < 1e-6, "the goal sits at the origin");
        for (w, f) in world.policy_tokens().iter().zip(framed.policy_tokens()) {
            assert!((w[0] - g[0] - f[0]).abs() < 1e-6 && (w[1] - g[1] - f[1]).abs() < 1e-6);
            assert_eq!(w[2], f[2], "heights do not move");
        }
        let padded = framed.plan_tokens();
        assert_eq!(&padded.values[..6], framed.policy_tokens()[0].as_slice());
        for _ in 0..3 {
            (a, _) = world.step(&[0.3, -0.2, 0.1, 1.0]).unwrap();
            (b, _) = framed.step(&[0.3, -0.2, 0.1, 1.0]).unwrap();
        }
        assert_eq!(a.obs, b.obs, "the raw observation is untouched");
        let fd = world.frame_dim();
        for (i, (wf, ff)) in a.frames.chunks(fd).zip(b.frames.chunks(fd)).enumerate() {
            for d in 0..fd {
                let moved = axes.obs.iter().find(|&&(j, _)| j == d).map_or(0.0, |&(_, ax)| g[ax]);
                assert!((wf[d] - moved - ff[d]).abs() < 1e-6, "frame {i} dim {d}");
            }
        }
    }

    #[test]
    fn the_height_frame_moves_heights_by_the_goal_height() {
        let cfg = TrajConfig { k: 2, goal_frame: true, ..TrajConfig::default() };
        let make =
            |z| TrajectoryEnv::new(task::make("stack-tower-3").unwrap(), TrajConfig { goal_frame_z: z, ..cfg.clone() });
        let (mut plane, mut both) = (make(false), make(true));
        let axes = PlaneAxes::of(both.task());
        assert_eq!((axes.plan_z.clone(), axes.obs_z.len(), axes.goal_z), (vec![2, 5], 2, Some(5)));
        let (a, b) = (plane.reset(4).unwrap(), both.reset(4).unwrap());
        let gz = axes.goal_height_of(&plane.plan().full);
        assert!((gz - 0.02).abs() < 1e-6, "the first block goes on the table: {gz}");
        for (p, q) in plane.policy_tokens().iter().zip(both.policy_tokens()) {
            assert!((p[2] - gz - q[2]).abs() < 1e-6 && (p[5] - gz - q[5]).abs() < 1e-6);
            assert_eq!((p[0], p[3]), (q[0], q[3]), "the plane positions move as before");
        }
        let fd = plane.frame_dim();
        let (fa, fb) = (&a.frames[fd..], &b.frames[fd..]);
        for d in 0..fd {
            let moved = if axes.obs_z.contains(&d) { gz } else { 0.0 };
            assert!((fa[d] - moved - fb[d]).abs() < 1e-6, "dim {d}");
        }
        let model = crate::model::ModelConfig {
            goal_frame_z: true,
            ..crate::model::ModelConfig::box_pusher(crate::model::Arch::Gpt2)
        };
        assert!(model.validate().is_err_and(|e| e.contains("goal_frame_z")), "heights alone are refused");
        assert!(!TrajConfig::for_policy(&model).goal_frame_z);
        assert!(TrajConfig::for_policy(&crate::model::ModelConfig { goal_frame: true, ..model }).goal_frame_z);
    }

    #[test]
    fn bad_sketch_keeps_the_old_plan() {
        let mut e = env(TrajConfig::default());
        e.reset(3).unwrap();
        let before = e.plan().clone();
        assert!(e.set_plan(&[vec![f32::NAN, 0.0, 0.0, 0.0]]).is_err());
        assert!(e.set_plan(&[]).is_err());
        assert_eq!(e.plan(), &before);
    }
}
