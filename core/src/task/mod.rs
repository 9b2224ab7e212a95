//! Tasks: a low-level env paired with its abstract side, its reward constants
//! and its oracle, built from a string id by the registry.

use serde::Serialize;

use crate::env::couch::{self, CouchConfig, CouchMoving};
use crate::env::{
    BoxPusher, BoxPusherConfig, BoxPusherScene, Env, EnvError, EnvSpec, Intervention, Physics, StepResult, TimeLimit,
};
use crate::plan::{self, PlanConfig, PlanError, PlanFamily, StateLayout, box_pusher::AxisOrder};
use crate::reward::RewardConfig;

pub mod drawer;
pub mod stack;
pub mod xmagical;

pub use drawer::{DrawerBuild, DrawerTask};
pub use stack::{Build, StackTask};
pub use xmagical::XMagicalTask;

/// Static facts about a task: what it is and the defaults its plans and reward use.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskInfo {
    /// The registry id, e.g. `box-pusher`.
    pub id: String,
    /// One line for people.
    pub description: String,
    /// Episode length (time limit) in env steps.
    pub max_steps: usize,
    /// The high-level state layout of plans.
    pub layout: StateLayout,
    /// Plan preprocessing defaults.
    pub plan: PlanConfig,
    /// Matching and reward defaults.
    pub reward: RewardConfig,
    /// SGC's sub-goal is the plan state this many steps past `farthest`.
    pub sub_goal_ahead: usize,
    /// Dimension of the task goal given to the GC baseline.
    pub goal_dim: usize,
    /// Steps on one plan before `tr2 eval --replan` forces a new one, unless told otherwise.
    pub replan_after: usize,
    /// How many variants the heuristic planner has for one layout (Box Pusher's axis orders: 4).
    pub plan_variants: usize,
}

/// A low-level env that also knows its abstract side. Object-safe.
pub trait TaskEnv: Env {
    /// The task's static facts.
    fn info(&self) -> &TaskInfo;
    /// The mapping f(current low-level state) → high-level state.
    fn high_level_state(&self) -> Vec<f32>;
    /// The high-level state the matcher compares with the plan whose last state is `plan_end`:
    /// the true one, except where a task's reference matches otherwise (X-Magical).
    fn matched_state(&self, _plan_end: &[f32]) -> Vec<f32> {
        self.high_level_state()
    }
    /// The task goal, as the GC baseline sees it.
    fn goal(&self) -> Vec<f32>;
    /// The heuristic plan from the current state (raw, before resampling); `variant` picks among the planner's variants.
    fn plan(&self, variant: usize) -> Result<Vec<Vec<f32>>, PlanError>;
    /// A plan of `family` from the current state (raw): `draw` picks the heuristic's variant, or
    /// seeds a generated shape. Tasks without generators have the heuristic alone.
    fn plan_drawn(&self, family: PlanFamily, draw: u64) -> Result<Vec<Vec<f32>>, PlanError> {
        match family {
            PlanFamily::Heuristic => self.plan(draw as usize),
            _ => Err(PlanError::heuristic_only(&self.info().id, family)),
        }
    }
    /// A plan dreamed from a person's sketch of agent positions.
    fn plan_from_sketch(&self, sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError>;
    /// The scene as plain data (bodies, goal, obstacles) for the CLI and the UI.
    fn scene(&self) -> serde_json::Value;
    /// The parts of the scene that move during an episode (per-frame data for the player);
    /// static parts such as maze walls are left out. The whole scene by default.
    fn scene_dynamic(&self) -> serde_json::Value {
        self.scene()
    }
    /// Steps taken in the current episode.
    fn steps(&self) -> usize;
    /// Changes the episode length limit.
    fn set_max_steps(&mut self, max_steps: usize);
    /// The current low-level observation (after an intervention, before the next step).
    fn observe(&self) -> Vec<f32>;
    /// Applies a person's drag or kick to one of the task's movable bodies.
    fn intervene(&mut self, iv: &Intervention) -> Result<(), EnvError>;
    /// Fills observation features that depend on the plan and the matcher (Couch's local path
    /// direction); most tasks have none.
    fn plan_features(&self, _obs: &mut [f32], _plan: &[Vec<f32>], _closest: usize) {}
    /// Called after each step with the plan's last state: a task built in parts (Block Stacking)
    /// moves on to its next part when this one is done, and returns true so that the wrapper
    /// installs the next part's plan. Single-part tasks never do.
    fn advance_part(&mut self, _plan_end: &[f32]) -> bool {
        false
    }
    /// Which part of a multi-part build is under way (Block Stacking: the block being worked
    /// on); a plan made for another part is stale. Always 0 for single-part tasks.
    fn part(&self) -> usize {
        0
    }
    /// Scripted interventions carried out so far in this episode; a plan made before the latest
    /// one is stale. Always 0 for tasks without them.
    fn knocks_done(&self) -> usize {
        0
    }
    /// Schedules `k` scripted interventions per episode from the next reset on, each moving its
    /// object as `to` says; returns whether the task has any (Block Stacking knocks placed blocks
    /// off).
    fn set_interventions(&mut self, _k: usize, _to: KnockTo) -> bool {
        false
    }
    /// Switches the physics from the next reset on; tasks with one kind refuse others.
    fn set_physics(&mut self, physics: Physics) -> Result<(), TaskError> {
        if physics.is_default() {
            Ok(())
        } else {
            Err(TaskError::Physics { id: self.info().id.clone(), physics: physics.to_string() })
        }
    }
    /// The concrete task, for controllers written for it (oracles).
    fn as_any(&self) -> &dyn std::any::Any;
}

/// The index `i` of a body named `<prefix><i>` with `i < n` (`block2`, `drawer0`), or the
/// refusal that lists the movable bodies.
pub(crate) fn indexed_body(iv: &Intervention, prefix: &str, n: usize) -> Result<usize, EnvError> {
    iv.body().strip_prefix(prefix).and_then(|s| s.parse::<usize>().ok()).filter(|&i| i < n).ok_or_else(|| {
        let known: Vec<String> = (0..n).map(|i| format!("{prefix}{i}")).collect();
        EnvError::UnknownBody { name: iv.body().into(), known: known.join(", ") }
    })
}

/// Where a scripted intervention puts the object it knocks off.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KnockTo {
    /// Back into the spawn area, as the reference's interventions do: the old plan still leads
    /// from about there, so re-planning buys little.
    #[default]
    Spawn,
    /// Anywhere on the table off the build (behind it included), clear of the other blocks: the
    /// old plan leads to the wrong place, so only a new plan recovers (the paper's Fig. 5, left).
    Random,
}

impl KnockTo {
    /// Both kinds, for help texts and the intervention table.
    pub const ALL: [KnockTo; 2] = [KnockTo::Spawn, KnockTo::Random];

    /// The name the CLI uses.
    pub fn name(self) -> &'static str {
        match self {
            KnockTo::Spawn => "spawn",
            KnockTo::Random => "random",
        }
    }
}

impl std::str::FromStr for KnockTo {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown knock target `{s}`; known: spawn, random"))
    }
}

impl std::fmt::Display for KnockTo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a task could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TaskError {
    /// The id names no registered task.
    #[error("unknown task `{id}`; known tasks: {known}")]
    Unknown {
        /// The id asked for.
        id: String,
        /// The registered ids, comma-separated.
        known: String,
    },
    /// A custom Block Stacking layout or Open Drawer cabinet was malformed.
    #[error("bad layout: {0}")]
    Layout(String),
    /// The task has no such physics (only Box Pusher's family offers the reference's PhysX step
    /// and a choice of walls, only Block Stacking's a choice of sub-steps).
    #[error(
        "task `{id}` has no {physics}; the dynamics and walls are Box Pusher's choices, the sub-steps Block Stacking's"
    )]
    Physics {
        /// The task's id.
        id: String,
        /// What was asked for, in words.
        physics: String,
    },
    /// The physics' settings were out of range.
    #[error("bad physics: {0}")]
    BadPhysics(String),
}

/// The ids of all registered tasks.
pub fn task_ids() -> Vec<&'static str> {
    vec![
        "box-pusher",
        "box-pusher-obstacles",
        "couch-short-3",
        "couch-long-3",
        "couch-long-4",
        "couch-long-5",
        "couch-long-6",
        "stack-train",
        "stack-train-home",
        "stack-train-wide",
        "stack-train-plinth",
        "stack-train-plinth-half",
        "stack-tower-4",
        "stack-tower-5",
        "stack-tower-6",
        "stack-pyramid-3",
        "stack-pyramid-4",
        "drawer-train",
        "drawer-unseen",
        "drawer-two",
        "silo-obstacle-push",
        "silo-pick-place",
        "xmagical-shortstick",
        "xmagical-mediumstick",
        "xmagical-longstick",
        "xmagical-gripper",
    ]
}

/// Builds the task named `id`.
pub fn make(id: &str) -> Result<Box<dyn TaskEnv>, TaskError> {
    if let Some((long, n)) = parse_couch(id) {
        return Ok(Box::new(CouchTask::new(n, long)));
    }
    if let Some(build) = parse_stack(id) {
        return Ok(Box::new(StackTask::new(build?)));
    }
    if let Some(build) = drawer::parse(id) {
        return Ok(Box::new(DrawerTask::new(build?)));
    }
    if let Some(embodiment) = xmagical::parse(id) {
        return Ok(Box::new(XMagicalTask::new(embodiment)));
    }
    match id {
        "box-pusher" => Ok(Box::new(BoxPusherTask::new(false))),
        "box-pusher-obstacles" => Ok(Box::new(BoxPusherTask::new(true))),
        "silo-obstacle-push" => Ok(Box::new(BoxPusherTask::silo_obstacle_push())),
        "silo-pick-place" => Ok(Box::new(StackTask::new(Build::SiloPickPlace))),
        _ => Err(TaskError::Unknown { id: id.to_string(), known: task_ids().join(", ") }),
    }
}

/// `couch-short-N` / `couch-long-N` with 1 ≤ N ≤ [`MAX_CORNERS`] → (long, N).
fn parse_couch(id: &str) -> Option<(bool, usize)> {
    let rest = id.strip_prefix("couch-")?;
    let (kind, n) = rest.split_once('-')?;
    let long = match kind {
        "short" => false,
        "long" => true,
        _ => return None,
    };
    let n: usize = n.parse().ok()?;
    (1..=MAX_CORNERS).contains(&n).then_some((long, n))
}

/// `stack-train`, `stack-train-home`, `stack-train-wide`, `stack-train-plinth`, `stack-train-plinth-half`, `stack-tower-N` (1 ≤ N ≤ 16), `stack-pyramid-N` (1 ≤ N ≤ 5), and
/// `stack-custom:[[x, y, z], …]` (goal centres, built in order).
fn parse_stack(id: &str) -> Option<Result<Build, TaskError>> {
    let rest = id.strip_prefix("stack-")?;
    if rest == "train" {
        return Some(Ok(Build::Train));
    }
    if rest == "train-home" {
        return Some(Ok(Build::TrainHome));
    }
    if rest == "train-wide" {
        return Some(Ok(Build::TrainWide));
    }
    if rest == "train-plinth" {
        return Some(Ok(Build::TrainPlinth { every: true }));
    }
    if rest == "train-plinth-half" {
        return Some(Ok(Build::TrainPlinth { every: false }));
    }
    if let Some(json) = rest.strip_prefix("custom:") {
        let goals = serde_json::from_str::<Vec<[f32; 3]>>(json)
            .map_err(|e| TaskError::Layout(format!("a custom layout is a JSON list of [x, y, z] goals: {e}")))
            .and_then(|g| stack::check_layout(&g).map(|()| g).map_err(|e| TaskError::Layout(e.to_string())));
        return Some(goals.map(Build::Custom));
    }
    let (kind, n) = rest.split_once('-')?;
    let n: usize = n.parse().ok()?;
    match kind {
        "tower" if (1..=stack::MAX_BLOCKS).contains(&n) => Some(Ok(Build::Tower(n))),
        "pyramid" if (1..=5).contains(&n) => Some(Ok(Build::Pyramid(n))),
        _ => None,
    }
}

/// Box Pusher's matching and reward constants (reference §8).
const BOX_PUSHER_REWARD: RewardConfig = RewardConfig {
    eps_agent: 0.4,
    eps_world: 0.1,
    max_skip: 15,
    w: 10.0,
    end_bonus: 5.0,
    end_window: 1,
    task_weight: 0.1,
    mode: crate::reward::RewardMode::Trajectory,
};

/// Box Pusher (train) and Box Pusher w/ Obstacles (test) as tasks.
pub struct BoxPusherTask {
    env: TimeLimit<BoxPusher>,
    info: TaskInfo,
    /// The task's own world half-width, which physics without one restores.
    world_half: f32,
}

impl BoxPusherTask {
    /// The training task, or the obstacle test task.
    pub fn new(obstacles: bool) -> Self {
        let cfg = BoxPusherConfig { obstacles, ..Default::default() };
        let world = cfg.world_half;
        let info = TaskInfo {
            id: if obstacles { "box-pusher-obstacles" } else { "box-pusher" }.into(),
            description: if obstacles {
                "Push the box to the goal past 5 fixed obstacles the policy cannot see (test task)"
            } else {
                "Push the box to the goal (training task)"
            }
            .into(),
            max_steps: 200,
            layout: plan::box_pusher::layout(world),
            plan: PlanConfig { epsilon: 0.1, stride: 3, max_len: 32 },
            reward: BOX_PUSHER_REWARD,
            sub_goal_ahead: 15,
            replan_after: 100,
            goal_dim: 2,
            // The obstacle task orders its axes by the obstacles, not by the variant.
            plan_variants: if obstacles { 1 } else { 4 },
        };
        Self { env: TimeLimit::new(BoxPusher::new(cfg), 200), info, world_half: world }
    }

    /// SILO's Obstacle Push (reference §2.6, constants from §8): the plan carries the box straight
    /// through the middle obstacle, so the policy must push it around one.
    pub fn silo_obstacle_push() -> Self {
        let cfg = BoxPusherConfig::silo_obstacle_push();
        let info = TaskInfo {
            id: "silo-obstacle-push".into(),
            description:
                "SILO's Obstacle Push: a stick pushes the box past a row of obstacles that the plan goes through".into(),
            max_steps: 50,
            layout: plan::box_pusher::layout(cfg.world_half),
            plan: PlanConfig { epsilon: 0.1, stride: 2, max_len: 12 },
            // Box Pusher's, with the world threshold 0.3 (reference §8).
            reward: RewardConfig { eps_world: 0.3, ..BOX_PUSHER_REWARD },
            sub_goal_ahead: 15,
            replan_after: 50,
            goal_dim: 2,
            // The reference's four dataset variants all use planner type 0 (one plan per layout).
            plan_variants: 1,
        };
        let world_half = cfg.world_half;
        Self { env: TimeLimit::new(BoxPusher::new(cfg), 50), info, world_half }
    }

    /// The underlying physics env (for interventions and rendering).
    pub fn env(&self) -> &BoxPusher {
        self.env.inner()
    }

    /// The underlying physics env, mutably.
    pub fn env_mut(&mut self) -> &mut BoxPusher {
        self.env.inner_mut()
    }
}

/// Implements [`Env`] for a task struct by forwarding to its `env: TimeLimit<_>` field.
macro_rules! forward_env {
    ($task:ty) => {
        impl Env for $task {
            fn spec(&self) -> &EnvSpec {
                self.env.spec()
            }
            fn reset(&mut self, seed: u64) -> Vec<f32> {
                self.env.reset(seed)
            }
            fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
                self.env.step(action)
            }
        }
    };
}

forward_env!(BoxPusherTask);

impl TaskEnv for BoxPusherTask {
    fn info(&self) -> &TaskInfo {
        &self.info
    }
    fn high_level_state(&self) -> Vec<f32> {
        plan::box_pusher::high_level(&self.env().layout())
    }
    fn goal(&self) -> Vec<f32> {
        self.env().layout().goal.to_vec()
    }
    fn set_physics(&mut self, physics: Physics) -> Result<(), TaskError> {
        physics.validate().map_err(TaskError::BadPhysics)?;
        if physics.substeps.is_some() {
            // One physics step a control step is part of the reference's dynamics here.
            return Err(TaskError::Physics { id: self.info.id.clone(), physics: physics.to_string() });
        }
        let world_half = physics.world_half.unwrap_or(self.world_half);
        self.env_mut().set_dynamics(physics.dynamics);
        self.env_mut().set_world_half(world_half);
        self.info.layout = plan::box_pusher::layout(world_half);
        Ok(())
    }
    fn plan(&self, variant: usize) -> Result<Vec<Vec<f32>>, PlanError> {
        let layout = self.env().layout();
        let cfg = self.env().config();
        let order = if cfg.scene == BoxPusherScene::SiloObstaclePush {
            // SILO's planner: straight up through the middle obstacle, then across (type 0).
            AxisOrder::variant(0)
        } else if cfg.obstacles {
            AxisOrder::avoiding(&layout)
        } else {
            AxisOrder::variant(variant)
        };
        plan::box_pusher::heuristic(&layout, order)
    }
    fn plan_drawn(&self, family: PlanFamily, draw: u64) -> Result<Vec<Vec<f32>>, PlanError> {
        let cfg = self.env().config();
        if family.is_heuristic() {
            return self.plan(draw as usize);
        }
        if cfg.obstacles || cfg.scene != BoxPusherScene::Reference {
            // Generated shapes ignore obstacles, which the obstacle test's plans must avoid.
            return Err(PlanError::heuristic_only(&self.info.id, family));
        }
        plan::box_pusher::generated(&self.env().layout(), family, draw, cfg.world_half - cfg.half_size)
    }
    fn plan_from_sketch(&self, sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
        plan::box_pusher::from_sketch(
            &self.env().layout(),
            sketch,
            self.env().config().world_half - self.env().config().half_size,
        )
    }
    fn scene(&self) -> serde_json::Value {
        let cfg = self.env().config();
        let layout = self.env().layout();
        serde_json::json!({
            "kind": "box-pusher",
            "world_half": cfg.world_half,
            // Walls moved out of reach still leave the table the episodes start on in view.
            "view_half": self.world_half.min(cfg.world_half),
            "half_size": cfg.half_size,
            "agent_half": cfg.agent_half,
            "box_angle": self.env().box_angle(),
            "success_radius": cfg.success_radius,
            "goal": layout.goal,
            "agent": layout.agent,
            "box": layout.box_,
            "obstacles": layout.obstacles,
        })
    }
    fn steps(&self) -> usize {
        self.env.steps()
    }
    fn set_max_steps(&mut self, max_steps: usize) {
        self.env.set_max_steps(max_steps);
    }
    fn observe(&self) -> Vec<f32> {
        plan::box_pusher::high_level(&self.env().layout())
    }
    fn intervene(&mut self, iv: &Intervention) -> Result<(), EnvError> {
        self.env_mut().intervene(iv)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Couch Moving with N corners: `couch-short-N` (walks of 12–19 cells, training at N = 3) or
/// `couch-long-N` (20–23 cells).
pub struct CouchTask {
    env: TimeLimit<CouchMoving>,
    info: TaskInfo,
}

/// Most corners a couch task may have.
pub const MAX_CORNERS: usize = 12;

impl CouchTask {
    /// The task with `corners` corners, short or long corridors.
    pub fn new(corners: usize, long: bool) -> Self {
        let cfg = CouchConfig::new(corners, long);
        // Training length 150 at short-3; evaluation 100·(N−1) for long mazes (decisions.md).
        let max_steps = if long { 100 * corners.saturating_sub(1).max(1) } else { 50 * corners.max(1) };
        let kind = if long { "long" } else { "short" };
        let info = TaskInfo {
            id: format!("couch-{kind}-{corners}"),
            description: format!(
                "Move the couch through a maze with {corners} corners ({} corridors); rotate it only in chambers",
                if long { "20–23-cell" } else { "12–19-cell" }
            ),
            max_steps,
            layout: plan::couch::layout(),
            plan: PlanConfig { epsilon: 0.025, stride: 4, max_len: 50 },
            reward: RewardConfig {
                eps_agent: 0.3,
                eps_world: 0.0,
                max_skip: 10,
                w: 30.0,
                end_bonus: 10.0,
                end_window: 4,
                task_weight: 0.5,
                mode: crate::reward::RewardMode::Trajectory,
            },
            sub_goal_ahead: 5,
            replan_after: 100,
            goal_dim: 2,
            plan_variants: 1,
        };
        Self { env: TimeLimit::new(CouchMoving::new(cfg), max_steps), info }
    }

    /// The underlying physics env.
    pub fn env(&self) -> &CouchMoving {
        self.env.inner()
    }
}

forward_env!(CouchTask);

impl TaskEnv for CouchTask {
    fn info(&self) -> &TaskInfo {
        &self.info
    }
    fn high_level_state(&self) -> Vec<f32> {
        self.env().position().to_vec()
    }
    fn goal(&self) -> Vec<f32> {
        couch::cell_to_world(self.env().maze().goal).to_vec()
    }
    fn plan(&self, _variant: usize) -> Result<Vec<Vec<f32>>, PlanError> {
        plan::couch::heuristic(self.env().maze(), self.env().position())
    }
    fn plan_drawn(&self, family: PlanFamily, draw: u64) -> Result<Vec<Vec<f32>>, PlanError> {
        plan::couch::drawn(self.env().maze(), self.env().position(), family, draw)
    }
    fn plan_from_sketch(&self, sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
        plan::couch::from_sketch(self.env().maze(), sketch)
    }
    fn scene(&self) -> serde_json::Value {
        let e = self.env();
        let m = e.maze();
        let w = |cells: &[[i32; 2]]| cells.iter().map(|&c| couch::cell_to_world(c)).collect::<Vec<_>>();
        let mut scene = self.scene_dynamic();
        scene["unit"] = couch::UNIT.into();
        scene["walls"] = m
            .wall_runs()
            .iter()
            .map(|[x0, x1, y]| {
                let a = couch::to_world([*x0 as f32 - 0.5, *y as f32 - 0.5]);
                let b = couch::to_world([*x1 as f32 + 0.5, *y as f32 + 0.5]);
                serde_json::json!([a[0], a[1], b[0], b[1]])
            })
            .collect();
        scene["chambers"] = serde_json::json!(w(&m.chambers));
        scene["corners"] = serde_json::json!(w(&m.path));
        scene["goal"] = serde_json::json!(couch::cell_to_world(m.goal));
        scene["success_radius"] = e.config().success_radius.into();
        scene
    }
    fn scene_dynamic(&self) -> serde_json::Value {
        let e = self.env();
        let (centre, heading) = e.pose();
        let cfg = e.config();
        serde_json::json!({
            "kind": "couch",
            "couch": {
                "centre": couch::to_world(centre),
                "heading": heading,
                "thickness": cfg.thickness * couch::UNIT,
                "bar": cfg.bar,
            },
            "agent": e.position(),
        })
    }
    fn steps(&self) -> usize {
        self.env.steps()
    }
    fn set_max_steps(&mut self, max_steps: usize) {
        self.env.set_max_steps(max_steps);
    }
    fn observe(&self) -> Vec<f32> {
        self.env().observe()
    }
    fn intervene(&mut self, iv: &Intervention) -> Result<(), EnvError> {
        self.env.inner_mut().intervene(iv)
    }
    fn plan_features(&self, obs: &mut [f32], plan: &[Vec<f32>], closest: usize) {
        // The local direction of the full-resolution plan at the matched index (reference §2.2).
        let n = plan.len();
        if n < 2 || obs.len() < 15 {
            return;
        }
        let (a, b) = (&plan[closest.min(n - 2)], &plan[(closest + 1).min(n - 1)]);
        obs[13] = b[0] - a[0];
        obs[14] = b[1] - a[1];
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::check::check_env;
    use sha2::{Digest, Sha256};

    #[test]
    fn every_registered_task_passes_check_env() {
        for id in task_ids() {
            let mut task = make(id).unwrap();
            let max = task.info().max_steps;
            check_env(task.as_mut(), 11, max + 1).unwrap_or_else(|e| panic!("{id}: {e}"));
        }
    }

    #[test]
    fn only_box_pushers_change_physics_and_bad_worlds_are_refused() {
        use crate::env::Dynamics;
        let open = Physics { dynamics: Dynamics::Rapier, world_half: Some(10.0), substeps: None };
        let mut bp = make("box-pusher").unwrap();
        bp.set_physics(open).unwrap();
        assert_eq!(bp.info().layout.high[0], 10.0, "plans may use the wider world");
        bp.set_physics(Physics::default()).unwrap();
        assert_eq!(bp.info().layout.high[0], 1.0, "the default restores the task's own walls");
        let small = Physics { world_half: Some(0.5), ..open };
        assert!(matches!(bp.set_physics(small), Err(TaskError::BadPhysics(_))));
        let err = make("couch-short-3").unwrap().set_physics(open).unwrap_err();
        assert!(err.to_string().contains("walls 10 m from the centre"), "{err}");
        make("couch-short-3").unwrap().set_physics(Physics::default()).unwrap();
    }

    #[test]
    fn unknown_tasks_are_refused() {
        let err = make("box-puller").err().unwrap();
        assert!(err.to_string().contains("box-pusher-obstacles"), "{err}");
    }

    /// Seed 7, a fixed action pattern, 200 steps: the SHA-256 of every observation bit.
    /// A change here means the physics or the env changed; update it knowingly.
    const GOLDEN_BOX_PUSHER: &str = "1c893bd9235fdc9f649c2d922eacea835d5a126bbc25c073863523bdc6271f01";

    #[test]
    fn golden_digest() {
        let mut task = make("box-pusher").unwrap();
        let mut h = Sha256::new();
        let obs = task.reset(7);
        for x in obs {
            h.update(x.to_bits().to_le_bytes());
        }
        for t in 0..200 {
            let a = [((t % 13) as f32 / 6.0 - 1.0), ((t % 7) as f32 / 3.0 - 1.0)];
            let r = task.step(&a).unwrap();
            for x in r.obs {
                h.update(x.to_bits().to_le_bytes());
            }
        }
        let got: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, GOLDEN_BOX_PUSHER);
    }

    /// The SILO oracle's episode on seed 7: a change means its physics, plan or oracle changed.
    const GOLDEN_SILO_ORACLE: &str = "d8a65bb5f3a0947e069b7e88fabf6188294639db37670f7396f9b172ce1cd22d";

    #[test]
    fn golden_digest_of_the_silo_oracle_episode() {
        let r = crate::rollout::oracle_episode("silo-obstacle-push", &Default::default(), 7).unwrap();
        assert!(r.success, "{r:?}");
        assert_eq!(r.digest, GOLDEN_SILO_ORACLE, "{r:?}");
    }

    #[test]
    fn silo_plans_cross_the_middle_obstacle_and_the_box_never_does() {
        let mut task = make("silo-obstacle-push").unwrap();
        for seed in 0..16 {
            task.reset(seed);
            let plan = task.plan(0).unwrap();
            // Straight up through the obstacle at (0, 0.4), as SILO's planner does.
            assert!(plan.iter().any(|s| s[2].abs() < 0.05 && (s[3] - 0.4).abs() < 0.05), "seed {seed}");
            let goal = task.goal();
            assert!(goal[1] >= 0.6 && goal[0].abs() <= 0.25, "{goal:?}");
        }
        // Pushed straight up, the real box stops at the obstacle.
        task.reset(0);
        let mut top: f32 = 0.0;
        for _ in 0..50 {
            top = top.max(task.step(&[0.0, 0.3]).unwrap().obs[3]);
        }
        assert!(top < 0.4 - 0.1 + 0.01, "the box reached y = {top}");
    }

    #[test]
    fn heuristic_plans_exist_for_sampled_layouts() {
        for id in task_ids() {
            let mut task = make(id).unwrap();
            for seed in 0..64 {
                task.reset(seed);
                let plan = task.plan(seed as usize).unwrap_or_else(|e| panic!("{id} seed {seed}: {e}"));
                let last = plan.last().unwrap();
                let goal = task.goal();
                if id.starts_with("xmagical") {
                    // SweepToTop: every debris carried up into the band, the agent back below.
                    assert!(last[3..].iter().step_by(2).all(|y| *y > 0.94), "{id} seed {seed}: {last:?}");
                    assert!((last[1] + 0.5).abs() < 0.02);
                } else if task.info().layout.has_world() {
                    // Box Pusher and Block Stacking: the last state's object sits exactly on the goal.
                    assert_eq!(&last[task.info().layout.agent_dims..], goal.as_slice());
                } else {
                    // Couch: the path ends one cell past the goal.
                    let d = ((last[0] - goal[0]).powi(2) + (last[1] - goal[1]).powi(2)).sqrt();
                    assert!(d <= 1.01 * couch::UNIT, "{id} seed {seed}: {d}");
                }
            }
        }
    }
}
