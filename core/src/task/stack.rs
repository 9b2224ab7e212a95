//! Block Stacking tasks (reference §2.3): the training pick-and-place onto a
//! tower of 0–2 blocks, and the test builds (towers, pyramids, custom layouts)
//! done one block at a time, one plan part per block.

use rand::RngExt;

use super::{KnockTo, TaskEnv, TaskError, TaskInfo};
use crate::env::stack::{Stack, StackConfig, StackLayout, Wall, dist3};
use crate::env::{Env, EnvError, EnvSpec, Intervention, Physics, StepResult, TimeLimit};
use crate::plan::stack::{self as stack_plan, Heights, PYRAMID_RELEASE, TOWER_RELEASE};
use crate::plan::{PlanConfig, PlanError, PlanFamily};
use crate::reward::RewardConfig;

/// Where the hand starts and each plan part ends (the arm's rest pose, clear of every goal).
pub const HOME: [f32; 3] = [-0.25, 0.0, 0.3];
/// Most blocks a build may have.
pub const MAX_BLOCKS: usize = 16;
/// Control steps allowed per block in the test builds.
pub const STEPS_PER_BLOCK: usize = 150;

/// Steps on one part's plan before `tr2 eval --replan` forces a new one. A pick-and-place at the
/// test heights takes 85–130 steps, so the generic 100 cut into parts still under way: with
/// `stack-gpt2-clone-wide` on tower-4 with 4 knocks and re-planning, 46.9% at 100 and 64.1% at 200
/// (128 episodes, seeds 0..128).
pub const REPLAN_AFTER: usize = 200;

/// The highest plinth of `stack-train-plinth`: four blocks, so that its goals (up to 0.26 m) hold
/// tower-6's top (0.22 m) inside rather than at the edge.
pub const PLINTH_MAX: f32 = 0.16;
/// Where SILO's Pick & Place block starts, and its goal before the drawn 0–1 cm of height.
const SILO_BLOCK: [f32; 3] = [-0.09, 0.0, 0.02];
const SILO_GOAL: [f32; 3] = [0.08, 0.0, 0.08];

/// What is to be built.
#[derive(Clone, Debug, PartialEq)]
pub enum Build {
    /// One block onto a tower of 0–2 at a random spot (training).
    Train,
    /// `Train` with the arm's rest pose drawn per episode, where the hand starts and each plan
    /// ends (a training variation, not in the reference).
    TrainHome,
    /// `TrainHome` with the above-goal variation Δg drawn from [0, 0.24] instead of the reference's
    /// [0, 0.16], so that the test plans' Δg = 0.2 lies inside it (a training variation).
    TrainWide,
    /// `TrainWide` with its tower standing on a fixed column 0–[`PLINTH_MAX`] m high, so that the
    /// goal stands as high above the spawn as a test tower's top (a training variation): in every
    /// episode (`every`), or in half of them, the others keeping `TrainWide`'s goals on the table.
    TrainPlinth {
        /// Whether every episode has the column.
        every: bool,
    },
    /// A tower of N blocks.
    Tower(usize),
    /// A pyramid with N blocks in its bottom row (3 → 3-2-1).
    Pyramid(usize),
    /// Goal centres given by a person, built in the given order.
    Custom(Vec<[f32; 3]>),
    /// SILO's Pick & Place (reference §2.7): one block from a fixed spot to a goal in the air
    /// between two walls, with a plan that passes through one of them.
    SiloPickPlace,
}

impl Build {
    /// One pick-and-place onto a short tower, for training.
    fn is_training(&self) -> bool {
        matches!(self, Self::Train | Self::TrainHome | Self::TrainWide | Self::TrainPlinth { .. })
    }

    fn blocks(&self) -> usize {
        match self {
            Self::Train | Self::TrainHome | Self::TrainWide | Self::TrainPlinth { .. } | Self::SiloPickPlace => 1,
            Self::Tower(n) => *n,
            Self::Pyramid(n) => n * (n + 1) / 2,
            Self::Custom(goals) => goals.len(),
        }
    }
}

/// Why a custom layout was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LayoutError {
    /// No goals.
    #[error("a layout needs at least one goal")]
    Empty,
    /// Too many goals.
    #[error("a layout may have at most {MAX_BLOCKS} goals (got {0})")]
    TooMany(usize),
    /// A goal outside the build area or below the table.
    #[error("goal {0} must be finite, within 0.3 m of the table centre and at least one half-block high")]
    Outside(usize),
    /// The first goal leaves no room for the blocks' spawn area beside it.
    #[error(
        "the first goal must stand at least {SPAWN_CLEARANCE} m from some point of the spawn area \
         x ∈ [-0.02, 0], y ∈ [-0.14, -0.09]; move it away from there"
    )]
    NoSpawnRoom,
}

/// Custom layouts spawn their blocks in `x ∈ [-0.02, 0]`, `y ∈ [CUSTOM_SPAWN_Y[0], + CUSTOM_SPAWN_Y[1]]`.
const CUSTOM_SPAWN_Y: [f32; 2] = [-0.14, 0.05];

/// How far a spawned block must stand from the first goal's column (3 block widths).
const SPAWN_CLEARANCE: f32 = 0.1202;

/// Spawn draws before the sampler settles on the farthest corner of the spawn area.
const SPAWN_TRIES: usize = 1000;

/// The corner of the spawn area `x ∈ [-0.02, 0]`, `y ∈ [y0, y0 + dy]` farthest from `origin`.
fn farthest_spawn_corner(origin: [f32; 2], spawn_y: [f32; 2]) -> [f32; 2] {
    let x = if (origin[0] - -0.02).abs() > origin[0].abs() { -0.02 } else { 0.0 };
    let (y0, y1) = (spawn_y[0], spawn_y[0] + spawn_y[1]);
    let y = if (origin[1] - y0).abs() > (origin[1] - y1).abs() { y0 } else { y1 };
    [x, y]
}

/// Half-width of the square around the build's base that a random knock lands in: the spawn
/// side, both flanks and behind the build, all within the hand's reach.
const KNOCK_RANGE: f32 = 0.2;

/// Centre distance a randomly knocked block keeps from every other block and every goal: a
/// block's width (4 cm) of free table on each side, so that the open fingers fit around it.
const KNOCK_CLEARANCE: f32 = 0.08;

fn dist2(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Checks a person's goal layout.
pub fn check_layout(goals: &[[f32; 3]]) -> Result<(), LayoutError> {
    if goals.is_empty() {
        return Err(LayoutError::Empty);
    }
    if goals.len() > MAX_BLOCKS {
        return Err(LayoutError::TooMany(goals.len()));
    }
    for (i, g) in goals.iter().enumerate() {
        let ok =
            g.iter().all(|v| v.is_finite()) && g[0].abs() <= 0.3 && g[1].abs() <= 0.3 && (0.02..=0.6).contains(&g[2]);
        if !ok {
            return Err(LayoutError::Outside(i));
        }
    }
    // The spawn sampler draws until a point clears the first goal; where only a sliver of the
    // spawn area does, it would draw (nearly) for ever. Ask for a margin beyond the clearance.
    let origin = [goals[0][0], goals[0][1]];
    if dist2(farthest_spawn_corner(origin, CUSTOM_SPAWN_Y), origin) < SPAWN_CLEARANCE + 0.01 {
        return Err(LayoutError::NoSpawnRoom);
    }
    Ok(())
}

/// A stacking task: the physics env, its build and the plan heights of the episode.
pub struct StackTask {
    env: TimeLimit<Stack>,
    info: TaskInfo,
    build: Build,
    heights: Heights,
    /// Where the hand rests: it starts near here and every plan part ends here.
    home: [f32; 3],
    /// Block indices to knock back to the spawn area right after they are placed.
    knocks: Vec<usize>,
    knocks_wanted: usize,
    knocks_done: usize,
    knock_to: KnockTo,
    rng: crate::Rng,
    /// The side (±1 in y) whose wall SILO's plan passes through this episode.
    silo_side: f32,
    /// The sub-steps it was built with, which physics without a rate goes back to.
    own_substeps: usize,
}

impl StackTask {
    /// The task for `build`.
    pub fn new(build: Build) -> Self {
        Self::with_config(build, StackConfig::default())
    }

    /// The task for `build` on other physics constants (the physics benchmark's variants).
    pub fn with_config(build: Build, cfg: StackConfig) -> Self {
        let (id, description, max_steps) = match &build {
            Build::Train => (
                "stack-train".to_string(),
                "Pick one block and place it on a tower of 0–2 (training task)".to_string(),
                200,
            ),
            Build::TrainHome => (
                "stack-train-home".to_string(),
                "stack-train with the arm's rest pose drawn per episode (training variation)".to_string(),
                200,
            ),
            Build::TrainWide => (
                "stack-train-wide".to_string(),
                "stack-train-home with above-goal heights that cover the test plans' (training variation)".to_string(),
                200,
            ),
            Build::TrainPlinth { every } => (
                format!("stack-train-plinth{}", if *every { "" } else { "-half" }),
                format!(
                    "stack-train-wide with the tower on a fixed column up to 16 cm high{} (training variation)",
                    if *every { "" } else { " in half the episodes" }
                ),
                200,
            ),
            Build::Tower(n) => (
                format!("stack-tower-{n}"),
                format!("Build a tower of {n} blocks, one block at a time"),
                STEPS_PER_BLOCK * n,
            ),
            Build::Pyramid(n) => {
                let rows: Vec<String> = (1..=*n).rev().map(|r| r.to_string()).collect();
                (
                    format!("stack-pyramid-{n}"),
                    format!("Build a {} pyramid", rows.join("-")),
                    STEPS_PER_BLOCK * build.blocks(),
                )
            }
            Build::Custom(goals) => (
                format!("stack-custom:{}", serde_json::to_string(goals).unwrap_or_default()),
                format!("Build a custom layout of {} blocks", goals.len()),
                STEPS_PER_BLOCK * goals.len(),
            ),
            Build::SiloPickPlace => (
                "silo-pick-place".to_string(),
                "SILO's Pick & Place: carry the block to a spot in the air between two walls; the plan goes through one"
                    .to_string(),
                200,
            ),
        };
        // SILO's plans: resampled at 0.04, every state a token, at most 30 (reference §2.7).
        let plan = if build == Build::SiloPickPlace {
            PlanConfig { epsilon: 0.04, stride: 1, max_len: 30 }
        } else {
            PlanConfig { epsilon: 0.04, stride: 2, max_len: 55 }
        };
        let info = TaskInfo {
            id,
            description,
            max_steps,
            layout: stack_plan::layout(cfg.table_half),
            plan,
            reward: RewardConfig {
                eps_agent: 0.03,
                eps_world: 0.03,
                max_skip: 15,
                w: 30.0,
                end_bonus: 10.0,
                end_window: 1,
                task_weight: 0.2,
                mode: crate::reward::RewardMode::Trajectory,
            },
            sub_goal_ahead: 10,
            replan_after: REPLAN_AFTER,
            goal_dim: 3,
            plan_variants: 1,
        };
        Self {
            own_substeps: cfg.substeps,
            env: TimeLimit::new(Stack::new(cfg), max_steps),
            info,
            build,
            heights: Heights::test(PYRAMID_RELEASE),
            home: HOME,
            knocks: Vec::new(),
            knocks_wanted: 0,
            knocks_done: 0,
            knock_to: KnockTo::Spawn,
            rng: crate::rng(0),
            silo_side: 1.0,
        }
    }

    /// The underlying physics env.
    pub fn env(&self) -> &Stack {
        self.env.inner()
    }

    /// Knocks still to come in this episode.
    pub fn knocks_left(&self) -> usize {
        self.knocks.len()
    }

    fn sample(&mut self, seed: u64) -> StackLayout {
        let mut rng = crate::rng(seed);
        let mut u = |lo: f32, hi: f32| rng.random_range(lo..=hi);
        let z = |i: usize| (2 * i + 1) as f32 * 0.02;
        match &self.build {
            Build::SiloPickPlace => {
                // Everything fixed but the goal's height and the side the plan detours to.
                let goal = [SILO_GOAL[0], SILO_GOAL[1], SILO_GOAL[2] + u(0.0, 0.01)];
                self.silo_side = if u(0.0, 1.0) < 0.5 { 1.0 } else { -1.0 };
                self.home = HOME;
                let walls = [1.0f32, -1.0]
                    .map(|s| Wall { centre: [-0.05, s * stack_plan::SILO_WALL_Y, 0.1], half: [0.25, 0.01, 0.2] })
                    .to_vec();
                StackLayout {
                    hand: HOME,
                    goals: vec![goal],
                    spawns: vec![SILO_BLOCK],
                    prebuilt: 0,
                    plinth: 0.0,
                    walls,
                    held_goal: true,
                }
            }
            build if build.is_training() => {
                let prebuilt = u(0.0, 2.999) as usize;
                let base = [-0.56f32, 0.0];
                let from_base = |p: [f32; 2]| ((p[0] - base[0]).powi(2) + (p[1] - base[1]).powi(2)).sqrt();
                let goal = loop {
                    let p = [u(-0.2, 0.22), u(-0.25, 0.25)];
                    if (0.45..=0.5).contains(&from_base(p)) {
                        break p;
                    }
                };
                let spawn = loop {
                    let p = [u(-0.2, 0.22), u(-0.25, 0.25)];
                    let d = ((p[0] - goal[0]).powi(2) + (p[1] - goal[1]).powi(2)).sqrt();
                    if (0.35..=0.72).contains(&from_base(p)) && d >= 0.12 {
                        break p;
                    }
                };
                // Drawn only for the variations, so that stack-train's episodes stay as they were.
                let varied = matches!(self.build, Build::TrainHome | Build::TrainWide | Build::TrainPlinth { .. });
                self.home = if varied { [u(-0.42, -0.12), u(-0.15, 0.15), HOME[2]] } else { HOME };
                let home = self.home;
                let hand: [f32; 3] = std::array::from_fn(|i| home[i] + u(-0.07, 0.07));
                let wide = matches!(self.build, Build::TrainWide | Build::TrainPlinth { .. });
                self.heights = Heights::train(u(0.0, 0.32), u(0.0, if wide { 0.24 } else { 0.16 }));
                // Drawn after everything else, so that a seed's layout is stack-train-wide's, lifted;
                // the height before the coin, so that the half variation's columns are the full one's.
                let plinth = match self.build {
                    Build::TrainPlinth { every } => {
                        let height = u(0.0, PLINTH_MAX);
                        if every || u(0.0, 1.0) < 0.5 { height } else { 0.0 }
                    }
                    _ => 0.0,
                };
                let goals = (0..=prebuilt).map(|i| [goal[0], goal[1], plinth + z(i)]).collect();
                let mut spawns = vec![[0.0; 3]; prebuilt];
                spawns.push([spawn[0], spawn[1], 0.02]);
                StackLayout { hand, goals, spawns, prebuilt, plinth, walls: Vec::new(), held_goal: false }
            }
            build => {
                let (origin, goals, spawn_y): ([f32; 2], Vec<[f32; 3]>, [f32; 2]) = match build {
                    Build::Tower(n) => {
                        let o = [u(0.06, 0.09), u(0.04, 0.06)];
                        (o, (0..*n).map(|i| [o[0], o[1], z(i)]).collect(), [-0.14, 0.05])
                    }
                    Build::Pyramid(h) => {
                        let (ylo, yhi) = match h {
                            0..=3 => (-0.02, 0.06),
                            4 => (-0.02, 0.04),
                            _ => (-0.01, 0.03),
                        };
                        let o = [u(0.06, 0.08), u(ylo, yhi)];
                        let (t, gap) = (0.02f32, 0.009f32);
                        let mut goals = Vec::new();
                        for i in 0..*h {
                            let n = h - i;
                            for j in 0..n {
                                let y = (n as f32 - 1.0 - 2.0 * j as f32) * t - gap * (j as f32 + i as f32 / 2.0);
                                goals.push([o[0], o[1] + y, z(i)]);
                            }
                        }
                        (o, goals, [-0.12, 0.02])
                    }
                    Build::Custom(goals) => ([goals[0][0], goals[0][1]], goals.clone(), CUSTOM_SPAWN_Y),
                    _ => unreachable!("training builds are drawn above"),
                };
                let spawns = goals
                    .iter()
                    .map(|_| {
                        let p = (0..SPAWN_TRIES)
                            .map(|_| [-0.02 + 0.02 * u(0.0, 1.0), spawn_y[0] + spawn_y[1] * u(0.0, 1.0)])
                            .find(|&p| dist2(p, origin) >= SPAWN_CLEARANCE)
                            // Bounded, so that no layout can stall a reset; `check_layout` keeps
                            // custom layouts far from this fallback.
                            .unwrap_or_else(|| farthest_spawn_corner(origin, spawn_y));
                        [p[0], p[1], 0.02]
                    })
                    .collect();
                let release = if matches!(build, Build::Tower(_)) { TOWER_RELEASE } else { PYRAMID_RELEASE };
                self.heights = Heights::test(release);
                self.home = HOME;
                StackLayout { hand: HOME, goals, spawns, prebuilt: 0, plinth: 0.0, walls: Vec::new(), held_goal: false }
            }
        }
    }

    /// A spot on the table for knocked block `c`: within [`KNOCK_RANGE`] of the build's base and
    /// [`KNOCK_CLEARANCE`] clear of every other block and every goal; `None` if no draw of
    /// [`SPAWN_TRIES`] finds one (then the knock goes to the spawn area).
    fn random_knock_spot(&mut self, c: usize) -> Option<[f32; 2]> {
        let e = self.env.inner();
        let layout = e.layout();
        let base = [layout.goals[0][0], layout.goals[0][1]];
        let mut taken: Vec<[f32; 2]> = layout.goals.iter().map(|g| [g[0], g[1]]).collect();
        taken.extend((0..e.blocks()).filter(|&i| i != c).map(|i| {
            let b = e.block(i);
            [b[0], b[1]]
        }));
        let (low, high) = (e.config().hand_low, e.config().hand_high);
        let rng = &mut self.rng;
        (0..SPAWN_TRIES)
            .map(|_| {
                let p = [
                    base[0] + rng.random_range(-KNOCK_RANGE..KNOCK_RANGE),
                    base[1] + rng.random_range(-KNOCK_RANGE..KNOCK_RANGE),
                ];
                [p[0].clamp(low[0], high[0]), p[1].clamp(low[1], high[1])]
            })
            .find(|&p| taken.iter().all(|&t| dist2(p, t) >= KNOCK_CLEARANCE))
    }

    fn tolerance(&self) -> f32 {
        if self.build.is_training() { 0.02 } else { 0.025 }
    }
}

impl Env for StackTask {
    fn spec(&self) -> &EnvSpec {
        self.env.spec()
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let layout = self.sample(seed);
        let n = layout.blocks();
        // Knocks come from their own stream, so the layout of a seed is the same with and without them.
        self.rng = crate::rng(seed ^ 0x6b6e_6f63_6b73);
        // Only a block with another one after it can be knocked off: placing the last one ends the episode.
        let knockable = n - layout.prebuilt - 1;
        let mut knocks: Vec<usize> = (0..if knockable > 0 { self.knocks_wanted } else { 0 })
            .map(|_| layout.prebuilt + self.rng.random_range(0..knockable))
            .collect();
        knocks.sort_unstable();
        self.knocks = knocks;
        self.knocks_done = 0;
        let tolerance = self.tolerance();
        self.env.inner_mut().set_next_layout(layout, tolerance);
        self.env.reset(seed)
    }
    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        self.env.step(action)
    }
}

impl TaskEnv for StackTask {
    fn info(&self) -> &TaskInfo {
        &self.info
    }
    fn high_level_state(&self) -> Vec<f32> {
        let e = self.env();
        let (h, b) = (e.hand(), e.block(e.current()));
        vec![h[0], h[1], h[2], b[0], b[1], b[2]]
    }
    fn goal(&self) -> Vec<f32> {
        let e = self.env();
        e.layout().goals[e.current()].to_vec()
    }
    fn set_physics(&mut self, physics: Physics) -> Result<(), TaskError> {
        physics.validate().map_err(TaskError::BadPhysics)?;
        // Only the rate is a choice here: the dynamics and walls are Box Pusher's.
        if physics != (Physics { substeps: physics.substeps, ..Physics::default() }) {
            return Err(TaskError::Physics { id: self.info.id.clone(), physics: physics.to_string() });
        }
        self.env.inner_mut().set_substeps(physics.substeps.unwrap_or(self.own_substeps));
        Ok(())
    }
    fn plan(&self, _variant: usize) -> Result<Vec<Vec<f32>>, PlanError> {
        let e = self.env();
        let c = e.current();
        if self.build == Build::SiloPickPlace {
            let grasp = self.heights.grasp;
            return Ok(stack_plan::through_wall(e.hand(), e.block(c), e.layout().goals[c], self.silo_side, grasp));
        }
        Ok(stack_plan::pick_place(e.hand(), e.block(c), e.layout().goals[c], self.home, &self.heights))
    }
    fn plan_drawn(&self, family: PlanFamily, draw: u64) -> Result<Vec<Vec<f32>>, PlanError> {
        if self.build == Build::SiloPickPlace {
            // SILO's plan is the task: one that avoids the wall would not test going around it.
            return if family.is_heuristic() {
                self.plan(0)
            } else {
                Err(PlanError::heuristic_only(&self.info.id, family))
            };
        }
        let e = self.env();
        let c = e.current();
        Ok(stack_plan::drawn(family, draw, e.hand(), e.block(c), e.layout().goals[c], self.home, &self.heights))
    }
    fn plan_from_sketch(&self, _sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
        // A top-down 2-D sketch cannot say when the hand goes down to grasp; the workbench builds
        // stacking tasks from goal layouts instead.
        Err(PlanError::Settings("Block Stacking plans cannot be sketched in 2-D; use the heuristic plan".into()))
    }
    fn scene(&self) -> serde_json::Value {
        let e = self.env();
        let cfg = e.config();
        let mut scene = self.scene_dynamic();
        scene["half"] = cfg.half.into();
        scene["table_half"] = cfg.table_half.into();
        let layout = e.layout();
        scene["goals"] = serde_json::json!(layout.goals);
        if !layout.walls.is_empty() {
            scene["walls"] = serde_json::json!(layout.walls);
        }
        if layout.plinth > 0.0 {
            scene["plinth"] =
                serde_json::json!({ "at": [layout.goals[0][0], layout.goals[0][1]], "height": layout.plinth });
        }
        scene["finger_drop"] = cfg.finger_drop.into();
        scene["finger_half"] = serde_json::json!(cfg.finger_half);
        scene
    }
    fn scene_dynamic(&self) -> serde_json::Value {
        let e = self.env();
        let blocks: Vec<serde_json::Value> =
            (0..e.active()).map(|i| serde_json::json!({ "at": e.block(i), "rotation": e.block_rotation(i) })).collect();
        serde_json::json!({
            "kind": "stack",
            "hand": e.hand(),
            "openings": e.openings(),
            "blocks": blocks,
            "current": e.current(),
            "agent": e.hand(),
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
        iv.check()?;
        let e = self.env.inner_mut();
        let i = super::indexed_body(iv, "block", e.active())?;
        match iv {
            Intervention::Place { xy, .. } => {
                // A block dropped into another would be pushed out by the solver at any speed.
                let h = e.config().half;
                let clash = (0..e.blocks()).filter(|&j| j != i).find(|&j| {
                    let b = e.block(j);
                    (b[2] - h).abs() < 2.0 * h && dist2([b[0], b[1]], *xy) < 2.0 * h * std::f32::consts::SQRT_2
                });
                if let Some(j) = clash {
                    return Err(EnvError::Occupied { body: iv.body().into(), other: format!("block{j}") });
                }
                e.place_block(i, [xy[0], xy[1], h]);
            }
            Intervention::Impulse { impulse, .. } => e.push_block(i, [impulse[0], impulse[1], 0.0]),
        }
        Ok(())
    }
    fn advance_part(&mut self, plan_end: &[f32]) -> bool {
        let e = self.env.inner_mut();
        let c = e.current();
        let (h, b) = (e.hand(), e.block(c));
        let near = dist3(h, [plan_end[0], plan_end[1], plan_end[2]]) < 0.05
            && dist3(b, [plan_end[3], plan_end[4], plan_end[5]]) < 0.05;
        if !near || e.grasping(c) {
            return false;
        }
        if self.knocks.first() == Some(&c) && e.at_goal(c) {
            self.knocks.remove(0);
            self.knocks_done += 1;
            let at = match self.knock_to {
                KnockTo::Random => self.random_knock_spot(c),
                KnockTo::Spawn => None,
            };
            // The reference's intervention: the block just placed goes back to the spawn area.
            let at = at.unwrap_or_else(|| {
                [-0.02 + 0.04 * self.rng.random_range(0.0..1.0f32), -0.11 + 0.04 * self.rng.random_range(0.0..1.0f32)]
            });
            self.env.inner_mut().place_block(c, [at[0], at[1], 0.02]);
            return false;
        }
        e.advance()
    }
    fn part(&self) -> usize {
        self.env().current()
    }
    fn knocks_done(&self) -> usize {
        self.knocks_done
    }
    /// Knocks `k` placed blocks off per episode, to the spawn area or anywhere clear ([`KnockTo`]), each right after it is placed
    /// (the reference's interventions; which blocks is drawn from the episode seed, among all but
    /// the last block), and lengthens the episode by [`STEPS_PER_BLOCK`] per knock. Call it after
    /// `set_max_steps`.
    fn set_interventions(&mut self, k: usize, to: KnockTo) -> bool {
        self.knock_to = to;
        // Each knock adds a pick-and-place to the build, and the episode a block's worth of steps,
        // so that the experiment measures recovery rather than the time budget.
        self.knocks_wanted = k;
        self.env.set_max_steps(self.env.max_steps() + k * STEPS_PER_BLOCK);
        true
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Controller, StackOracle};
    use crate::env::check::check_env;
    use crate::rollout::{EpisodeOptions, evaluate};
    use crate::task;
    use crate::traj_env::{TrajConfig, TrajectoryEnv};

    #[test]
    fn the_stacking_tasks_pass_check_env() {
        for id in ["stack-train", "stack-tower-2", "stack-pyramid-2"] {
            let mut t = task::make(id).unwrap();
            let max = t.info().max_steps;
            check_env(t.as_mut(), 3, max + 1).unwrap_or_else(|e| panic!("{id}: {e}"));
        }
    }

    #[test]
    fn layouts_follow_the_reference() {
        let mut t = StackTask::new(Build::Pyramid(3));
        t.reset(5);
        let l = t.env().layout().clone();
        assert_eq!(l.blocks(), 6);
        assert_eq!(l.goals.iter().filter(|g| (g[2] - 0.02).abs() < 1e-6).count(), 3);
        assert_eq!(t.env().active(), 1, "only one block is on the table at first");
        let mut t = StackTask::new(Build::Train);
        for seed in 0..20 {
            t.reset(seed);
            let l = t.env().layout();
            let g = l.goals[l.prebuilt];
            assert!((g[2] - (2 * l.prebuilt + 1) as f32 * 0.02).abs() < 1e-6);
            assert!(dist3(l.spawns[l.prebuilt], [g[0], g[1], 0.02]) >= 0.12);
        }
        assert!(check_layout(&[[0.0, 0.0, 0.02], [0.0, 0.0, f32::NAN]]) == Err(LayoutError::Outside(1)));
        assert!(check_layout(&[]) == Err(LayoutError::Empty));
        // The layout that once hung the spawn sampler: its first goal sits by the spawn area.
        assert!(check_layout(&[[-0.01, -0.115, 0.02]]) == Err(LayoutError::NoSpawnRoom));
        assert!(check_layout(&[[0.07, 0.0, 0.02], [0.07, 0.0, 0.06]]).is_ok());
    }

    /// A tower's plan releases its block 2 cm lower than a pyramid's (the reference's
    /// `release_dist`); a pyramid's releases where training does.
    #[test]
    fn tower_plans_press_the_block_down_at_release() {
        let release = |build: Build| {
            let mut t = StackTask::new(build);
            t.reset(2);
            let goal = t.env().layout().goals[0];
            let plan = t.plan(0).unwrap();
            // The release waypoint is the lowest the hand goes over the goal with the block on it.
            plan.iter()
                .filter(|s| dist3([s[3], s[4], s[5]], goal) < 1e-6 && (s[0] - goal[0]).abs() < 1e-6)
                .map(|s| s[2] - goal[2])
                .fold(f32::INFINITY, f32::min)
        };
        assert!((release(Build::Tower(4)) - 0.076).abs() < 1e-6);
        assert!((release(Build::Pyramid(3)) - 0.096).abs() < 1e-6);
        assert!((release(Build::Custom(vec![[0.07, 0.05, 0.02]])) - 0.096).abs() < 1e-6);
    }

    /// stack-train-home draws the rest pose per episode: every plan ends there and the hand starts
    /// near it. stack-train keeps the fixed one.
    #[test]
    fn the_home_variation_moves_the_rest_pose_and_the_plan_end() {
        let ends = |build: Build| -> Vec<[f32; 3]> {
            let mut t = StackTask::new(build);
            (0..8)
                .map(|seed| {
                    t.reset(seed);
                    let end = t.plan(0).unwrap().last().unwrap().clone();
                    assert!(dist3(t.env().hand(), [end[0], end[1], end[2]]) < 0.07 * 3f32.sqrt() + 1e-4);
                    [end[0], end[1], end[2]]
                })
                .collect()
        };
        assert!(ends(Build::Train).iter().all(|&e| e == HOME));
        let moved = ends(Build::TrainHome);
        assert!(moved.iter().all(|e| (-0.42..=-0.12).contains(&e[0]) && e[1].abs() <= 0.15 && e[2] == HOME[2]));
        assert!(moved.windows(2).all(|w| w[0] != w[1]), "{moved:?}");
        assert!(oracle_rate("stack-train-home", 8) >= 0.9);
    }

    /// stack-train-wide is stack-train-home with Δg drawn from [0, 0.24]: same homes and layouts per
    /// seed, above-goal heights that reach past the reference's 0.05 + 0.16 and cover the test's 0.25.
    #[test]
    fn the_wide_variation_stretches_only_the_above_goal_height() {
        let (mut home, mut wide) = (StackTask::new(Build::TrainHome), StackTask::new(Build::TrainWide));
        let mut highest: f32 = 0.0;
        for seed in 0..64 {
            home.reset(seed);
            wide.reset(seed);
            assert_eq!(home.home, wide.home);
            assert_eq!(home.env().layout().goals, wide.env().layout().goals);
            assert_eq!(home.heights.above_block, wide.heights.above_block);
            assert!((0.05..=0.29).contains(&wide.heights.above_goal));
            highest = highest.max(wide.heights.above_goal);
        }
        assert!(highest > Heights::test(TOWER_RELEASE).above_goal, "{highest}");
        assert!(oracle_rate("stack-train-wide", 8) >= 0.9);
    }

    /// stack-train-plinth is stack-train-wide's layout lifted onto a fixed column: the same spots
    /// and heights per seed, goals raised by the column's height, and the prebuilt blocks stay on it.
    #[test]
    fn the_plinth_variation_lifts_the_tower_onto_a_fixed_column() {
        let (mut wide, mut lifted) =
            (StackTask::new(Build::TrainWide), StackTask::new(Build::TrainPlinth { every: true }));
        let mut half = StackTask::new(Build::TrainPlinth { every: false });
        let mut without = 0;
        let mut highest: f32 = 0.0;
        for seed in 0..32 {
            wide.reset(seed);
            lifted.reset(seed);
            let (w, l) = (wide.env().layout(), lifted.env().layout());
            assert_eq!((w.hand, &w.spawns, w.prebuilt, w.plinth), (l.hand, &l.spawns, l.prebuilt, 0.0));
            assert_eq!(wide.heights, lifted.heights);
            assert!((0.0..=PLINTH_MAX).contains(&l.plinth), "{}", l.plinth);
            for (gw, gl) in w.goals.iter().zip(&l.goals) {
                assert_eq!([gw[0], gw[1]], [gl[0], gl[1]]);
                assert!((gl[2] - gw[2] - l.plinth).abs() < 1e-6);
            }
            highest = highest.max(l.goals[l.prebuilt][2]);
            half.reset(seed);
            let h = half.env().layout();
            assert!(h.plinth == l.plinth || h.plinth == 0.0);
            assert!(h.goals.iter().zip(&w.goals).all(|(gh, gw)| (gh[2] - h.plinth - gw[2]).abs() < 1e-6));
            without += usize::from(h.plinth == 0.0);
            if l.prebuilt > 0 {
                let prebuilt = l.goals[..l.prebuilt].to_vec();
                for _ in 0..10 {
                    lifted.step(&[0.0, 0.0, 0.0, 1.0]).unwrap();
                }
                for (i, g) in prebuilt.iter().enumerate() {
                    assert!(dist3(lifted.env().block(i), *g) < 0.005, "seed {seed}: block {i} off the column");
                }
            }
        }
        assert!(highest > 0.22, "the column lifts goals past tower-6's top: {highest}");
        assert!(lifted.scene()["plinth"]["height"].as_f64().is_some_and(|h| h > 0.0));
        assert!((8..=24).contains(&without), "about half the episodes keep the table: {without}/32");
        assert!(oracle_rate("stack-train-plinth", 8) >= 0.9);
    }

    fn oracle_rate(id: &str, episodes: usize) -> f64 {
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let (report, _) =
            evaluate(id, &traj, episodes, 0, &EpisodeOptions::default(), &|env| crate::controller::oracle(env.task()))
                .unwrap();
        report.success_rate
    }

    #[test]
    fn the_oracle_stacks() {
        let rate = oracle_rate("stack-train", 16);
        assert!(rate >= 0.9, "stack-train oracle {rate}");
        let rate = oracle_rate("stack-tower-3", 4);
        assert!(rate >= 0.75, "stack-tower-3 oracle {rate}");
    }

    #[test]
    fn parts_switch_when_a_block_is_placed() {
        let mut env = TrajectoryEnv::new(task::make("stack-tower-2").unwrap(), TrajConfig::default());
        let mut oracle = StackOracle;
        let mut obs = env.reset(1).unwrap();
        let first = obs.plan_version;
        let mut switched_at = None;
        for t in 0..300 {
            let a = oracle.act(&env, &obs);
            let (next, r) = env.step(&a).unwrap();
            if next.plan_version != first && switched_at.is_none() {
                switched_at = Some(t);
                let task = env.task().as_any().downcast_ref::<StackTask>().unwrap();
                assert_eq!(task.env().active(), 2);
                assert_eq!(task.env().current(), 1);
                assert!(task.env().at_goal(0));
                assert_eq!(next.frame_mask.iter().filter(|m| **m).count(), 1, "old frames are masked");
                assert_eq!(env.plans_made(), 1, "a part is not a re-plan");
            }
            obs = next;
            if r.terminated || r.truncated {
                break;
            }
        }
        assert!(switched_at.is_some(), "the second part never started");
    }

    #[test]
    fn knocks_happen_and_replanning_follows_them() {
        use crate::rollout::run_episode;
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let run = |k: usize, replan: bool| {
            let mut env = TrajectoryEnv::new(task::make("stack-tower-3").unwrap(), traj.clone());
            let mut oracle = StackOracle;
            let opts =
                EpisodeOptions { interventions: k, replan, max_plans: 8, max_steps: Some(900), ..Default::default() };
            let report = run_episode(&mut env, &mut oracle, 4, &opts).unwrap();
            let left = env.task().as_any().downcast_ref::<StackTask>().unwrap().knocks_left();
            (report, left)
        };
        let (plain, _) = run(0, false);
        let (knocked, left) = run(2, false);
        assert_eq!(left, 0, "both knocks happened");
        assert_eq!(knocked.plans, 1);
        assert!(knocked.steps > plain.steps + 40, "rebuilding knocked blocks takes time: {plain:?} {knocked:?}");
        let (replanned, _) = run(2, true);
        assert!(replanned.success, "{replanned:?}");
        assert!(replanned.plans >= 3, "a new plan after each knock: {replanned:?}");
        let opts = EpisodeOptions { interventions: 1, ..Default::default() };
        assert!(evaluate("box-pusher", &traj, 1, 0, &opts, &|env| crate::controller::oracle(env.task())).is_err());
    }

    #[test]
    fn random_knocks_land_clear_of_the_build_and_replanning_recovers() {
        let mut t = StackTask::new(Build::Tower(3));
        t.reset(5);
        let goals = t.env().layout().goals.clone();
        let spots: Vec<[f32; 2]> = (0..200).map(|_| t.random_knock_spot(1).expect("room on the table")).collect();
        for p in &spots {
            for i in [0, 2] {
                let b = t.env().block(i);
                assert!(dist2(*p, [b[0], b[1]]) >= KNOCK_CLEARANCE, "{p:?} lands on block {i}");
            }
            assert!(goals.iter().all(|g| dist2(*p, [g[0], g[1]]) >= KNOCK_CLEARANCE), "{p:?} lands on the build");
            assert!(dist2(*p, [goals[0][0], goals[0][1]]) <= KNOCK_RANGE * 2f32.sqrt() + 1e-6);
        }
        // Behind the build too, not only in the spawn area in front of it.
        assert!(spots.iter().any(|p| p[1] > goals[0][1] + KNOCK_CLEARANCE), "no spot behind the build");
        assert!(
            spots.iter().filter(|p| !(-0.02..=0.02).contains(&p[0]) || !(-0.11..=-0.07).contains(&p[1])).count() > 150
        );

        use crate::rollout::run_episode;
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let mut env = TrajectoryEnv::new(task::make("stack-tower-3").unwrap(), traj);
        let opts = EpisodeOptions {
            interventions: 2,
            knock_to: KnockTo::Random,
            replan: true,
            max_plans: 8,
            max_steps: Some(900),
            ..Default::default()
        };
        let report = run_episode(&mut env, &mut StackOracle, 4, &opts).unwrap();
        assert!(report.success && report.plans >= 3, "{report:?}");
    }

    #[test]
    fn custom_layouts_are_tasks() {
        let id = "stack-custom:[[0.07,0.0,0.02],[0.07,0.06,0.02],[0.07,0.03,0.06]]";
        let mut t = task::make(id).unwrap();
        t.reset(0);
        assert_eq!(t.info().max_steps, 3 * STEPS_PER_BLOCK);
        // The id names the task again (the UI and the server pass it around).
        assert!(task::make(&t.info().id).is_ok());
        for bad in ["stack-custom:[]", "stack-custom:[[0,0]]", "stack-custom:[[5,0,0.02]]", "stack-custom:nope"] {
            let err = task::make(bad).err().unwrap();
            assert!(matches!(err, task::TaskError::Layout(_)), "{bad}: {err}");
        }
        let traj = TrajConfig { early_success: true, ..Default::default() };
        let (r, _) =
            evaluate(id, &traj, 2, 0, &EpisodeOptions::default(), &|env| crate::controller::oracle(env.task()))
                .unwrap();
        assert_eq!(r.successes, 2, "the oracle builds a small arch (the top block rests 1 cm on each)");
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(64))]
        /// Every layout `check_layout` accepts resets (the spawn sampler always settles), and every
        /// other one is refused with a typed error, never a panic.
        #[test]
        fn any_layout_resets_or_is_refused(
            goals in proptest::collection::vec((-0.35f32..0.35, -0.35f32..0.35, 0.0f32..0.7), 1..5),
            seed in 0u64..1000,
        ) {
            let goals: Vec<[f32; 3]> = goals.into_iter().map(|(x, y, z)| [x, y, z]).collect();
            let id = format!("stack-custom:{}", serde_json::to_string(&goals).unwrap());
            match (check_layout(&goals), task::make(&id)) {
                (Ok(()), Ok(mut t)) => proptest::prop_assert_eq!(t.reset(seed).len(), t.spec().observation_names.len()),
                (Err(_), Err(task::TaskError::Layout(_))) => {}
                (a, b) => proptest::prop_assert!(false, "check_layout {:?} but make {:?}", a, b.err()),
            }
        }
    }

    /// Seed 7 of `stack-tower-2`, a fixed action pattern, 100 steps: the SHA-256 of every
    /// observation bit. A change here means the physics or the env changed; update it knowingly.
    const GOLDEN_STACK: &str = "658696f7108f23459da11b1a52fe1edd925183ea24dbaa0e7081f4c5442b7a5b";

    #[test]
    fn golden_digest() {
        use sha2::{Digest, Sha256};
        let mut task = task::make("stack-tower-2").unwrap();
        let mut h = Sha256::new();
        for x in task.reset(7) {
            h.update(x.to_bits().to_le_bytes());
        }
        for t in 0..100 {
            let a = [
                (t % 13) as f32 / 6.0 - 1.0,
                (t % 7) as f32 / 3.0 - 1.0,
                (t % 5) as f32 / 2.0 - 1.0,
                (t % 3) as f32 - 1.0,
            ];
            for x in task.step(&a).unwrap().obs {
                h.update(x.to_bits().to_le_bytes());
            }
        }
        let got: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, GOLDEN_STACK);
    }

    /// The SILO Pick & Place oracle's episode on seed 7: a change means its physics, plan or oracle changed.
    const GOLDEN_SILO_ORACLE: &str = "7d1d505b50b586dc7335d6b211f5c4a5eb85127bfe0da0c4c773c29ebbb804ef";

    #[test]
    fn golden_digest_of_the_silo_pick_place_oracle() {
        let r = crate::rollout::oracle_episode("silo-pick-place", &Default::default(), 7).unwrap();
        assert!(r.success, "{r:?}");
        assert_eq!(r.digest, GOLDEN_SILO_ORACLE, "{r:?}");
    }

    #[test]
    fn silo_plans_pass_through_a_wall_that_stops_the_hand() {
        let mut t = StackTask::new(Build::SiloPickPlace);
        let mut sides = [false; 2];
        for seed in 0..16 {
            t.reset(seed);
            let plan = t.plan(0).unwrap();
            // The middle point lies in a wall's plane, carrying the block; the plan ends on the goal.
            assert_eq!(plan[2][1].abs(), stack_plan::SILO_WALL_Y);
            assert!((plan[2][2] - plan[2][5] - t.heights.grasp).abs() < 1e-6);
            assert_eq!(&plan.last().unwrap()[3..], t.goal().as_slice());
            sides[(plan[2][1] > 0.0) as usize] = true;
        }
        assert_eq!(sides, [true, true], "both walls");
        // Driven at the wall, the hand stops with its fingers at the wall's face (y = 0.23).
        t.reset(0);
        for _ in 0..40 {
            t.step(&[0.0, 1.0, -0.3, 1.0]).unwrap();
        }
        let y = t.env().hand()[1];
        let face = stack_plan::SILO_WALL_Y - 0.01 - t.env().config().finger_half[1];
        assert!(y <= face && y > face - 0.01, "the hand reached y = {y}");
        // Held at the goal, the block counts as placed (the goal hangs in the air).
        let mut env = crate::traj_env::TrajectoryEnv::new(
            Box::new(StackTask::new(Build::SiloPickPlace)),
            crate::traj_env::TrajConfig { early_success: true, ..Default::default() },
        );
        let mut c = crate::controller::oracle(env.task());
        let r = crate::rollout::run_episode(&mut env, c.as_mut(), 3, &Default::default()).unwrap();
        assert!(r.success, "{r:?}");
    }

    /// `substeps` changes the physics rate from the next reset and back again; the oracle still
    /// builds a tower at 100 Hz, and what the task cannot choose is refused by name.
    #[test]
    fn the_physics_rate_is_a_choice_of_block_stacking_alone() {
        use crate::env::{Dynamics, Physics};
        let episode = |substeps: Option<usize>| {
            let mut env =
                crate::traj_env::TrajectoryEnv::new(Box::new(StackTask::new(Build::Tower(2))), Default::default());
            let opts = crate::rollout::EpisodeOptions {
                physics: Some(Physics { substeps, ..Physics::default() }),
                ..Default::default()
            };
            let mut c = crate::controller::oracle(env.task());
            crate::rollout::run_episode(&mut env, c.as_mut(), 5, &opts).unwrap()
        };
        let (own, fast) = (episode(None), episode(Some(5)));
        assert!(own.success && fast.success, "{own:?} {fast:?}");
        assert_ne!(own.digest, fast.digest, "5 sub-steps are other physics");
        assert_eq!(episode(Some(25)).digest, own.digest, "25 is the task's own");
        let mut t = StackTask::new(Build::Train);
        t.set_physics(Physics { substeps: Some(5), ..Physics::default() }).unwrap();
        t.set_physics(Physics::default()).unwrap();
        assert_eq!(t.env().config().substeps, 25);
        let err = t.set_physics(Physics { substeps: Some(0), ..Physics::default() }).unwrap_err();
        assert!(err.to_string().contains("substeps is 0"), "{err}");
        let err = t.set_physics(Physics { dynamics: Dynamics::Physx, ..Physics::default() }).unwrap_err();
        assert!(matches!(err, TaskError::Physics { .. }), "{err}");
        let mut bp = crate::task::make("box-pusher").unwrap();
        let err = bp.set_physics(Physics { substeps: Some(5), ..Physics::default() }).unwrap_err();
        assert!(err.to_string().contains("5 sub-steps"), "{err}");
    }
}
