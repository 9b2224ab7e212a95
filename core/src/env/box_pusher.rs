//! Box Pusher (reference §2.1): a heavy agent pushes a light box to a goal,
//! top-down on rapier2d. The control is a force, as in the authors' code.
//!
//! The same env, with [`BoxPusherScene::SiloObstaclePush`], is SILO's Obstacle Push (reference §2.6): a
//! light stick pushes a box that may turn past three fixed obstacles.

use rand::RngExt;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BoxSpace, Env, EnvError, EnvSpec, Intervention, StepResult, checked_action};

/// How a body's velocity evolves between contacts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dynamics {
    /// Rapier's own: implicit damping `v / (1 + c·dt)` after the force, no floor (what every
    /// policy before the physics audit was trained on, and what an unlabelled checkpoint means).
    #[default]
    Rapier,
    /// The reference's PhysX step: the force's velocity change, then damping `v·max(0, 1 − c·dt)`,
    /// then Coulomb friction with the floor, then the contact solve (DESIGN.md, physics parity).
    Physx,
}

impl Dynamics {
    /// Every kind, for help texts and errors.
    pub const ALL: [Dynamics; 2] = [Dynamics::Rapier, Dynamics::Physx];

    /// The name configs and checkpoints use.
    pub fn name(self) -> &'static str {
        match self {
            Dynamics::Rapier => "rapier",
            Dynamics::Physx => "physx",
        }
    }

    /// Whether this is [`Dynamics::Rapier`], the kind a config or header without the field means.
    pub fn is_rapier(&self) -> bool {
        *self == Dynamics::Rapier
    }
}

impl std::str::FromStr for Dynamics {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| format!("unknown dynamics `{s}`; known: rapier, physx"))
    }
}

impl std::fmt::Display for Dynamics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The physics a task's env runs on: the integrator, where Box Pusher's walls stand, and how
/// finely Block Stacking sub-steps. A policy trains on one, its checkpoint records it, and
/// evaluation runs on it again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Physics {
    /// The integrator and damping order.
    pub dynamics: Dynamics,
    /// Inner half-width of Box Pusher's walled world, metres; `None` keeps the task's own (1 m).
    /// The reference has no walls; 10 m puts them beyond where its episodes go.
    pub world_half: Option<f32>,
    /// Physics steps per control step of the sub-stepped tasks (Block Stacking and SILO's Pick &
    /// Place: 25, i.e. 500 Hz); `None` keeps the task's own. 5 runs them about 5× faster and
    /// costs a 500 Hz policy a few points on the tallest tower (DESIGN.md, *What the physics rate costs*).
    pub substeps: Option<usize>,
}

impl Physics {
    /// The smallest and largest world half-width: the goal range (0.75 m) plus a box must fit.
    pub const WORLD_HALF_RANGE: std::ops::RangeInclusive<f32> = 1.0..=100.0;
    /// The fewest and most sub-steps: 1 keeps contacts at 20 Hz, 100 (2 kHz) is past any gain.
    pub const SUBSTEPS_RANGE: std::ops::RangeInclusive<usize> = 1..=100;

    /// Whether this is what a config or header without the fields means: the task's own.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the world size and the sub-steps; names the field.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(w) = self.world_half.filter(|w| !Self::WORLD_HALF_RANGE.contains(w)) {
            return Err(format!(
                "world_half is {w}; it must lie in {}..={} m",
                Self::WORLD_HALF_RANGE.start(),
                Self::WORLD_HALF_RANGE.end()
            ));
        }
        if let Some(n) = self.substeps.filter(|n| !Self::SUBSTEPS_RANGE.contains(n)) {
            return Err(format!(
                "substeps is {n}; it must lie in {}..={}",
                Self::SUBSTEPS_RANGE.start(),
                Self::SUBSTEPS_RANGE.end()
            ));
        }
        Ok(())
    }
}

impl std::fmt::Display for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} dynamics", self.dynamics)?;
        if let Some(w) = self.world_half {
            write!(f, " with walls {w} m from the centre")?;
        }
        match self.substeps {
            Some(n) => write!(f, ", {n} sub-steps a control step"),
            None => Ok(()),
        }
    }
}

/// Which scene a Box Pusher env lays out at reset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoxPusherScene {
    /// The reference's Box Pusher: agent, box and goal drawn anywhere (obstacles if asked for).
    #[default]
    Reference,
    /// SILO's Obstacle Push: the box at the origin, the agent right behind it, the goal past a
    /// row of three fixed obstacles (reference §2.6).
    SiloObstaclePush,
}

/// Centres of SILO's three fixed obstacles (x ∈ {−0.4, 0, 0.4}, y = 0.16 · 2.5).
pub const SILO_OBSTACLES: [[f32; 2]; 3] = [[-0.4, 0.4], [0.0, 0.4], [0.4, 0.4]];

/// Physical constants and sampling ranges of Box Pusher (defaults follow the reference).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxPusherConfig {
    /// Half-size of the box (and obstacle) cubes, metres.
    pub half_size: f32,
    /// Half-size of the agent's square footprint, metres.
    pub agent_half: f32,
    /// Agent mass, kg (density 1e5 × 0.1³ m³).
    pub agent_mass: f32,
    /// Box mass, kg (density 1e3 × 0.1³ m³).
    pub box_mass: f32,
    /// Linear damping of both bodies; it stands in for floor friction.
    pub damping: f32,
    /// Force per unit action, N (4 · 10⁴ · speed factor 0.5).
    pub force_scale: f32,
    /// Physics step, seconds; one physics step per env step.
    pub dt: f32,
    /// Half-width of the square the goal is drawn from.
    pub goal_range: f32,
    /// Half-width of the square the agent and box are drawn from.
    pub spawn_range: f32,
    /// Success when the box centre is this close to the goal.
    pub success_radius: f32,
    /// Inner half-width of the walled world; bodies never leave it.
    pub world_half: f32,
    /// Whether the five fixed obstacles of the test task are placed.
    pub obstacles: bool,
    /// The integrator and damping order; see [`Dynamics`].
    pub dynamics: Dynamics,
    /// Coulomb friction of the bodies on the floor under [`Dynamics::Physx`]: PhysX averages the
    /// ground's 1 and the bodies' 0.
    pub floor_friction: f32,
    /// Gravity pressing the bodies on the floor under [`Dynamics::Physx`], m/s².
    pub gravity: f32,
    /// Angular damping of the box; `None` locks its rotation, as the reference's Box Pusher does.
    pub box_angular_damping: Option<f32>,
    /// The scene laid out at reset.
    pub scene: BoxPusherScene,
}

impl Default for BoxPusherConfig {
    fn default() -> Self {
        Self {
            half_size: 0.05,
            agent_half: 0.05,
            agent_mass: 100.0,
            box_mass: 1.0,
            damping: 30.0,
            force_scale: 2.0e4,
            dt: 0.01,
            goal_range: 0.75,
            spawn_range: 0.55,
            success_radius: 0.1,
            world_half: 1.0,
            obstacles: false,
            dynamics: Dynamics::Rapier,
            floor_friction: 0.5,
            gravity: 9.81,
            box_angular_damping: None,
            scene: BoxPusherScene::Reference,
        }
    }
}

impl BoxPusherConfig {
    /// SILO's Obstacle Push (reference §2.6): a 5 cm stick of density 4000 (1 kg) driven by 8 ×
    /// 100 N per unit action, and a box that turns, damped 3000 as the reference's.
    pub fn silo_obstacle_push() -> Self {
        Self {
            agent_half: 0.025,
            agent_mass: 1.0,
            force_scale: 800.0,
            box_angular_damping: Some(3000.0),
            scene: BoxPusherScene::SiloObstaclePush,
            ..Self::default()
        }
    }

    /// How far from the world's centre a body's centre can get along an axis.
    pub fn bound(&self) -> f32 {
        self.world_half - self.half_size.min(self.agent_half)
    }

    /// Centre distance at which the agent touches a face of the box.
    pub fn contact(&self) -> f32 {
        self.half_size + self.agent_half
    }
}

/// The plain-data state of a Box Pusher scene: what the planner and the UI see.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxPusherLayout {
    /// Goal centre.
    pub goal: [f32; 2],
    /// Agent centre.
    pub agent: [f32; 2],
    /// Box centre.
    pub box_: [f32; 2],
    /// Centres of the fixed obstacles (same size as the box).
    pub obstacles: Vec<[f32; 2]>,
}

/// The Box Pusher low-level env. Observation `[agent_x, agent_y, box_x, box_y]`.
pub struct BoxPusher {
    cfg: BoxPusherConfig,
    spec: EnvSpec,
    world: PhysicsWorld,
    agent: RigidBodyHandle,
    box_: RigidBodyHandle,
    goal: [f32; 2],
    obstacles: Vec<[f32; 2]>,
    solved: bool,
}

const WALL_THICKNESS: f32 = 0.5;

/// The bodies a person may move in the workbench.
pub const MOVABLE: &[&str] = &["agent", "box"];

impl BoxPusher {
    /// Builds the env; call [`Env::reset`] before stepping.
    pub fn new(cfg: BoxPusherConfig) -> Self {
        let bound = cfg.bound();
        let spec = EnvSpec {
            observation: BoxSpace::uniform(4, -bound, bound),
            observation_names: vec!["agent_x", "agent_y", "box_x", "box_y"],
            action: BoxSpace::uniform(2, -1.0, 1.0),
            dt: cfg.dt,
        };
        let layout = BoxPusherLayout { goal: [0.5, 0.5], agent: [-0.3, 0.0], box_: [0.0, 0.0], obstacles: Vec::new() };
        let (world, agent, box_) = build_world(&cfg, &layout);
        Self { cfg, spec, world, agent, box_, goal: layout.goal, obstacles: Vec::new(), solved: false }
    }

    /// The configuration the env was built with.
    pub fn config(&self) -> &BoxPusherConfig {
        &self.cfg
    }

    /// Draws a layout from `seed` as the reference does (obstacles for the test task).
    pub fn sample_layout(&self, seed: u64) -> BoxPusherLayout {
        sample_layout(&self.cfg, seed)
    }

    /// The current state as plain data.
    pub fn layout(&self) -> BoxPusherLayout {
        BoxPusherLayout {
            goal: self.goal,
            agent: self.position(self.agent),
            box_: self.position(self.box_),
            obstacles: self.obstacles.clone(),
        }
    }

    /// Resets to an explicit layout, at rest.
    pub fn reset_to(&mut self, layout: &BoxPusherLayout) -> Vec<f32> {
        let (world, agent, box_) = build_world(&self.cfg, layout);
        self.world = world;
        self.agent = agent;
        self.box_ = box_;
        self.goal = layout.goal;
        self.obstacles = layout.obstacles.clone();
        self.solved = false;
        self.observe()
    }

    /// Switches the dynamics; takes effect at the next reset.
    pub fn set_dynamics(&mut self, dynamics: Dynamics) {
        self.cfg.dynamics = dynamics;
    }

    /// Moves the walls to `world_half` from the centre; takes effect at the next reset.
    pub fn set_world_half(&mut self, world_half: f32) {
        self.cfg.world_half = world_half;
        self.spec.observation = BoxSpace::uniform(4, -self.cfg.bound(), self.cfg.bound());
    }

    /// Teleports the box (an intervention): it comes to rest at `xy`, clamped into the world.
    pub fn place_box(&mut self, xy: [f32; 2]) {
        self.place(self.box_, xy);
    }

    /// Applies a person's intervention to the agent or the box.
    pub fn intervene(&mut self, iv: &Intervention) -> Result<(), EnvError> {
        iv.check()?;
        let handle = match iv.body() {
            "agent" => self.agent,
            "box" => self.box_,
            other => return Err(EnvError::UnknownBody { name: other.into(), known: MOVABLE.join(", ") }),
        };
        match iv {
            Intervention::Place { xy, .. } => self.place(handle, *xy),
            Intervention::Impulse { impulse, .. } => {
                self.world.bodies[handle].apply_impulse(Vector::new(impulse[0], impulse[1]), true)
            }
        }
        Ok(())
    }

    fn place(&mut self, handle: RigidBodyHandle, xy: [f32; 2]) {
        let half = if handle == self.agent { self.cfg.agent_half } else { self.cfg.half_size };
        let bound = self.cfg.world_half - half;
        let body = &mut self.world.bodies[handle];
        body.set_translation(Vector::new(xy[0].clamp(-bound, bound), xy[1].clamp(-bound, bound)), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(0.0, true);
    }

    /// The box's heading, radians (always 0 when its rotation is locked).
    pub fn box_angle(&self) -> f32 {
        self.world.bodies[self.box_].rotation().angle()
    }

    fn position(&self, h: RigidBodyHandle) -> [f32; 2] {
        let t = self.world.bodies[h].translation();
        [t.x, t.y]
    }

    fn observe(&self) -> Vec<f32> {
        let [ax, ay] = self.position(self.agent);
        let [bx, by] = self.position(self.box_);
        vec![ax, ay, bx, by]
    }

    fn task_reward(&self) -> (f32, bool) {
        let a = self.position(self.agent);
        let b = self.position(self.box_);
        let d_box_goal = dist(b, self.goal);
        (-(0.1 * dist(a, b) + 0.9 * d_box_goal), d_box_goal < self.cfg.success_radius)
    }
}

impl Env for BoxPusher {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let layout = self.sample_layout(seed);
        self.reset_to(&layout)
    }

    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        let a: [f32; 2] = checked_action(action)?;
        let force = Vector::new(a[0], a[1]) * self.cfg.force_scale;
        match self.cfg.dynamics {
            Dynamics::Rapier => {
                let agent = &mut self.world.bodies[self.agent];
                agent.reset_forces(true);
                agent.add_force(force, true);
            }
            Dynamics::Physx => {
                // The velocity PhysX hands its contact solver; rapier then solves the agent–box
                // contact and integrates x += v·dt, as PhysX does after its solve.
                let (c, dt) = (self.cfg.damping, self.cfg.dt);
                let slow = self.cfg.floor_friction * self.cfg.gravity * dt;
                for (h, f) in [(self.agent, force), (self.box_, Vector::ZERO)] {
                    let body = &mut self.world.bodies[h];
                    let v = (body.linvel() + f * (dt / body.mass())) * (1.0 - c * dt).max(0.0);
                    let speed = v.length();
                    body.set_linvel(if speed <= slow { Vector::ZERO } else { v * (1.0 - slow / speed) }, true);
                }
            }
        }
        self.world.step();
        let (task, success_now) = self.task_reward();
        // Once solved, the episode counts as solved (reference: "once done it stays done").
        self.solved |= success_now;
        Ok(StepResult::task(self.observe(), task, self.solved))
    }
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn build_world(cfg: &BoxPusherConfig, layout: &BoxPusherLayout) -> (PhysicsWorld, RigidBodyHandle, RigidBodyHandle) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = cfg.dt;
    let h = cfg.half_size;
    // SILO's light stick crosses an obstacle's width in one step at full action: sweep it.
    let fast = cfg.force_scale / cfg.agent_mass * cfg.dt * cfg.dt > cfg.agent_half;
    let body = |xy: [f32; 2]| {
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(xy[0], xy[1]))
            // Under PhysX dynamics the step applies the damping itself, before the solve.
            .linear_damping(if cfg.dynamics == Dynamics::Rapier { cfg.damping } else { 0.0 })
            .ccd_enabled(fast)
            .can_sleep(false)
    };
    // Zero friction between bodies, as the reference's object material (0, 0).
    let cube = |half: f32, mass: f32| ColliderBuilder::cuboid(half, half).mass(mass).friction(0.0).restitution(0.0);
    let (agent, _) = world.insert(body(layout.agent).lock_rotations(), cube(cfg.agent_half, cfg.agent_mass));
    let box_body = match cfg.box_angular_damping {
        Some(c) => body(layout.box_).angular_damping(c),
        None => body(layout.box_).lock_rotations(),
    };
    let (box_, _) = world.insert(box_body, cube(h, cfg.box_mass));
    for o in &layout.obstacles {
        world.insert(RigidBodyBuilder::fixed().translation(Vector::new(o[0], o[1])), cube(h, 1.0));
    }
    // Thick walls around the world so that no body can leave it (or tunnel out).
    let (w, t) = (cfg.world_half, WALL_THICKNESS);
    for (x, y, hx, hy) in
        [(0.0, w + t, w + 2.0 * t, t), (0.0, -w - t, w + 2.0 * t, t), (w + t, 0.0, t, w), (-w - t, 0.0, t, w)]
    {
        world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(x, y)),
            ColliderBuilder::cuboid(hx, hy).friction(0.0),
        );
    }
    (world, agent, box_)
}

fn sample_layout(cfg: &BoxPusherConfig, seed: u64) -> BoxPusherLayout {
    if cfg.scene == BoxPusherScene::SiloObstaclePush {
        return sample_silo_layout(seed);
    }
    let mut rng = crate::rng(seed);
    let mut uniform = |r: f32| -> [f32; 2] { [rng.random_range(-r..=r), rng.random_range(-r..=r)] };
    let goal = uniform(cfg.goal_range);
    let far_from_goal = |p: [f32; 2]| {
        if cfg.obstacles {
            (p[0] - goal[0]).abs() >= 0.4 && (p[1] - goal[1]).abs() >= 0.4
        } else {
            dist(p, goal) >= 0.16
        }
    };
    let (agent, box_) = loop {
        let agent = uniform(cfg.spawn_range);
        let box_ = uniform(cfg.spawn_range);
        if dist(agent, box_) >= 0.11 && far_from_goal(agent) && far_from_goal(box_) {
            break (agent, box_);
        }
    };
    let mut rng = crate::rng(seed ^ 0x6f62_7374_6163_6c65);
    let obstacles = if cfg.obstacles { sample_obstacles(&mut rng, goal, agent, box_) } else { Vec::new() };
    BoxPusherLayout { goal, agent, box_, obstacles }
}

/// SILO's Obstacle Push: only the goal varies, `(0, 0.625) + U(−0.25, 0.25)²` raised to y ≥ 0.6
/// past the obstacles. The box starts at the origin and the agent 0.2 behind it: the reference
/// means to draw the box near the origin but writes it into an integer array (reference §2.6).
fn sample_silo_layout(seed: u64) -> BoxPusherLayout {
    let mut rng = crate::rng(seed);
    let (u, v): (f32, f32) = (rng.random(), rng.random());
    let goal = [u * 0.5 - 0.25, (0.375 + v * 0.5).max(0.6)];
    BoxPusherLayout { goal, agent: [0.0, -0.2], box_: [0.0, 0.0], obstacles: SILO_OBSTACLES.to_vec() }
}

/// Five obstacles between the box and the goal (reference §2.1, one coin flip per layout).
/// An obstacle that would overlap the agent, the box or the goal is redrawn.
fn sample_obstacles(rng: &mut crate::Rng, goal: [f32; 2], agent: [f32; 2], box_: [f32; 2]) -> Vec<[f32; 2]> {
    let vertical = rng.random_bool(0.5);
    let mut out = Vec::with_capacity(5);
    let mut tries = 0;
    while out.len() < 5 && tries < 1000 {
        tries += 1;
        let (u, v): (f32, f32) = (rng.random(), rng.random());
        let o = if vertical {
            [goal[0] + v * 0.5 - 0.1, u * 0.75 * (goal[1] - box_[1]) + box_[1]]
        } else {
            [u * 0.75 * (goal[0] - box_[0]) + box_[0], goal[1] + v * 0.2 - 0.1]
        };
        if [agent, box_, goal].iter().all(|p| dist(*p, o) >= 0.15) {
            out.push(o);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of the reference's velocity update (DESIGN.md, physics parity): the force's
    /// velocity change, PhysX's damping `v·max(0, 1 − c·dt)`, then floor friction `μ·g·dt`.
    fn physx_update(cfg: &BoxPusherConfig, v: f32, accel: f32) -> f32 {
        let v = (v + accel * cfg.dt) * (1.0 - cfg.damping * cfg.dt).max(0.0);
        (v - cfg.floor_friction * cfg.gravity * cfg.dt).max(0.0)
    }

    /// The reference agent's steady displacement per step under constant action `a`.
    fn reference_displacement(cfg: &BoxPusherConfig, a: f32) -> f32 {
        let accel = a * cfg.force_scale / cfg.agent_mass;
        let v = (0..1000).fold(0.0, |v, _| physx_update(cfg, v, accel));
        v * cfg.dt
    }

    /// How far the reference's box slides once released at speed `v0`.
    fn reference_slide(cfg: &BoxPusherConfig, v0: f32) -> f32 {
        let mut v = v0;
        let mut x = 0.0;
        for _ in 0..1000 {
            v = physx_update(cfg, v, 0.0);
            x += v * cfg.dt;
        }
        x
    }

    fn env(dynamics: Dynamics) -> BoxPusher {
        let mut env = BoxPusher::new(BoxPusherConfig { dynamics, ..Default::default() });
        env.reset_to(&BoxPusherLayout {
            goal: [0.8, -0.8],
            agent: [-0.9, 0.0],
            box_: [-0.8, 0.6],
            obstacles: Vec::new(),
        });
        env
    }

    fn measured_displacement(dynamics: Dynamics, a: f32) -> f32 {
        let mut env = env(dynamics);
        let mut x = -0.9;
        let mut dx = 0.0;
        // 25 steps bring the velocity within 0.7²⁵ (PhysX) or 1.3⁻²⁵ (rapier) of its limit.
        for _ in 0..25 {
            let obs = env.step(&[a, 0.0]).unwrap().obs;
            dx = obs[0] - x;
            x = obs[0];
        }
        dx
    }

    fn measured_slide(dynamics: Dynamics, v0: f32) -> f32 {
        let mut env = env(dynamics);
        let mass = env.config().box_mass;
        env.intervene(&Intervention::Impulse { body: "box".into(), impulse: [v0 * mass, 0.0] }).unwrap();
        let mut x = -0.8;
        for _ in 0..200 {
            x = env.step(&[0.0, 0.0]).unwrap().obs[2];
        }
        x + 0.8
    }

    fn close(got: f32, want: f32, tol: f32) -> bool {
        (got - want).abs() <= tol * want.abs()
    }

    #[test]
    fn physx_dynamics_match_the_reference_integrator_within_15_percent() {
        let cfg = BoxPusherConfig::default();
        for a in [1.0, 0.5, 0.2] {
            let (got, want) = (measured_displacement(Dynamics::Physx, a), reference_displacement(&cfg, a));
            assert!(close(got, want, 0.15), "a = {a}: {got} m per step, the reference {want}");
        }
        for v0 in [1.0, 3.0, 4.5] {
            let (got, want) = (measured_slide(Dynamics::Physx, v0), reference_slide(&cfg, v0));
            assert!(close(got, want, 0.15), "v0 = {v0}: slid {got} m, the reference {want}");
        }
        // The derivation's figures (DESIGN.md): 4.50, 2.17 and 0.77 cm per step.
        assert!(close(reference_displacement(&cfg, 1.0), 0.0450, 0.01));
        assert!(close(reference_displacement(&cfg, 0.2), 0.0077, 0.01));
    }

    #[test]
    fn walls_farther_out_let_the_box_past_one_metre() {
        let push_right = |world_half: f32| {
            let mut env = env(Dynamics::Rapier);
            env.set_world_half(world_half);
            env.reset_to(&BoxPusherLayout { goal: [0.0, 0.8], agent: [0.3, 0.0], box_: [0.4, 0.0], obstacles: vec![] });
            (0..60).map(|_| env.step(&[1.0, 0.0]).unwrap().obs[2]).fold(f32::MIN, f32::max)
        };
        let stopped = push_right(1.0);
        assert!(stopped < 1.0, "the default walls stop the box near 0.95, got {stopped}");
        assert!(push_right(10.0) > 2.0, "walls at 10 m leave it free");
        let mut env = env(Dynamics::Rapier);
        env.set_world_half(10.0);
        assert_eq!(env.spec().observation.high[0], 9.95);
    }

    #[test]
    fn physx_dynamics_match_real_physx_within_15_percent() {
        // The reference's scene stepped in SAPIEN 2.2.2 / PhysX 4.1
        // (docs/experiments/physx-parity-sapien/sapien_default.json): cm per step at a = 1, 0.5,
        // 0.2, and cm slid from 1, 3 and 4.5 m/s. Our emulation is 1–10% off (its floor
        // friction is 1/0.7 of the engine's, RESULTS.md there).
        for (a, sapien_cm) in [(1.0, 4.552), (0.5, 2.219), (0.2, 0.819)] {
            let got = measured_displacement(Dynamics::Physx, a) * 100.0;
            assert!(close(got, sapien_cm, 0.15), "a = {a}: {got} cm per step, PhysX {sapien_cm}");
        }
        for (v0, sapien_cm) in [(1.0, 1.608), (3.0, 5.944), (4.5, 9.319)] {
            let got = measured_slide(Dynamics::Physx, v0) * 100.0;
            assert!(close(got, sapien_cm, 0.15), "v0 = {v0}: slid {got} cm, PhysX {sapien_cm}");
        }
    }

    #[test]
    fn rapier_dynamics_run_faster_and_slide_farther_than_the_reference() {
        let cfg = BoxPusherConfig::default();
        // Measured (DESIGN.md, physics parity): 7.9 cm per step at a = 1 against the reference's
        // 4.5, and a released box slides 0.043·v0 m against the reference's 0.014 m at 1 m/s.
        let fast = measured_displacement(Dynamics::Rapier, 1.0);
        assert!(close(fast, 0.079, 0.05), "{fast}");
        assert!(fast > 1.6 * reference_displacement(&cfg, 1.0));
        assert!(measured_slide(Dynamics::Rapier, 3.0) > 2.0 * reference_slide(&cfg, 3.0));
    }
}
