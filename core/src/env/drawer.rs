//! Open Drawer (reference §2.4) on rapier3d: a procedural cabinet of 1–3 drawers, each on a
//! prismatic joint with friction and damping, and a gripper on a Cartesian mobile base (base x,
//! base y, lift z) whose two pads close along z around the target drawer's handle.
//!
//! The world is z-up, metres. The cabinet's carcass fills x ∈ [0, depth]; drawers open toward −x,
//! their front panels in x ∈ [−panel, 0] when shut. What the policy reads of the cabinet is the
//! target handle's axis-aligned bounding box, as in the reference, so procedural cabinets carry the
//! same task as PartNet's.

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BoxSpace, Env, EnvError, EnvSpec, StepResult, checked_action};

/// Physical constants of the drawer scene (the cabinet itself is a [`Cabinet`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DrawerConfig {
    /// Most speed of each base joint (x, y, lift), m/s: the reference's base velocity limit.
    pub joint_speed: f32,
    /// Widest opening of each pad from the grasp site, metres.
    pub max_opening: f32,
    /// Half-extents of a pad (x along the approach, y, z = half its thickness along the closing axis).
    pub pad_half: [f32; 3],
    /// Mass of a pad, kg.
    pub pad_mass: f32,
    /// Friction of the pads (the larger of two frictions is used in a contact).
    pub pad_friction: f32,
    /// The pad motors' force limit, N.
    pub pad_force: f32,
    /// Stiffness (N/m) and damping (N·s/m) of the pad position motors: stiff enough that pads
    /// shut on a 1–3 cm handle squeeze it with most of their force limit, so that their friction
    /// outpulls the stiffest slide (20 N·s/m at full speed).
    pub pad_gains: [f32; 2],
    /// Mass of a drawer, kg.
    pub drawer_mass: f32,
    /// Thickness of a drawer's front panel, metres.
    pub panel: f32,
    /// Lower corner of the box the grasp site stays in.
    pub hand_low: [f32; 3],
    /// Upper corner of the box the grasp site stays in.
    pub hand_high: [f32; 3],
    /// Physics steps per control step: 100 Hz physics (the reference runs 500 Hz). 10 sub-steps
    /// measured the same oracle success (100% / 100% on drawer-train / drawer-unseen, 128
    /// episodes) at half the speed (5.8k against 11.9k steps/s).
    pub substeps: usize,
    /// Control period, seconds (20 Hz, as the reference).
    pub dt: f32,
    /// A drawer counts as open from this fraction of its range (the reference's open_extent).
    pub open_extent: f32,
    /// Most drawer speed (m/s) at which an open drawer counts as still.
    pub still_speed: f32,
}

impl Default for DrawerConfig {
    fn default() -> Self {
        Self {
            joint_speed: 0.5,
            max_opening: 0.035,
            pad_half: [0.012, 0.012, 0.004],
            pad_mass: 0.1,
            pad_friction: 2.0,
            pad_force: 10.0,
            pad_gains: [1000.0, 20.0],
            drawer_mass: 1.5,
            panel: 0.02,
            hand_low: [-0.9, -0.6, 0.05],
            hand_high: [0.05, 0.6, 0.9],
            substeps: 5,
            dt: 0.05,
            open_extent: 0.9,
            still_speed: 0.1,
        }
    }
}

/// The shape of a drawer's handle. All are gripped by closing the pads along z.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Handle {
    /// A horizontal bar along y on two posts, `standoff` in front of the panel.
    Bar {
        /// Length along y, metres.
        length: f32,
        /// Thickness of the bar (square section), metres.
        thickness: f32,
        /// Gap between the panel and the bar, metres.
        standoff: f32,
    },
    /// A block sticking out of the panel.
    Knob {
        /// Width along y, metres.
        width: f32,
        /// Height along z, metres.
        height: f32,
        /// How far it sticks out along −x, metres.
        depth: f32,
    },
    /// A thin plate along the panel's top edge, sticking out along −x (an edge pull).
    Lip {
        /// Length along y, metres.
        length: f32,
        /// Thickness along z, metres.
        thickness: f32,
        /// How far it sticks out, metres.
        depth: f32,
    },
}

impl Handle {
    /// The name of its kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Handle::Bar { .. } => "bar",
            Handle::Knob { .. } => "knob",
            Handle::Lip { .. } => "lip",
        }
    }

    /// How much of it sticks out in front of the panel, metres.
    fn reach(&self) -> f32 {
        match *self {
            Handle::Bar { thickness, standoff, .. } => standoff + thickness,
            Handle::Knob { depth, .. } | Handle::Lip { depth, .. } => depth,
        }
    }

    /// Its extent along z (what the pads close on), metres.
    fn grip(&self) -> f32 {
        match *self {
            Handle::Bar { thickness, .. } => thickness,
            Handle::Knob { height, .. } => height,
            Handle::Lip { thickness, .. } => thickness,
        }
    }

    /// Its extent along y, metres.
    fn width(&self) -> f32 {
        match *self {
            Handle::Bar { length, .. } | Handle::Lip { length, .. } => length,
            Handle::Knob { width, .. } => width,
        }
    }

    fn values(&self) -> [f32; 3] {
        match *self {
            Handle::Bar { length, thickness, standoff } => [length, thickness, standoff],
            Handle::Knob { width, height, depth } => [width, height, depth],
            Handle::Lip { length, thickness, depth } => [length, thickness, depth],
        }
    }
}

/// One drawer of a cabinet.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrawerSpec {
    /// Height of the drawer's bottom edge above the floor, metres.
    pub bottom: f32,
    /// Height of its front panel, metres.
    pub height: f32,
    /// How far it slides out, metres.
    pub range: f32,
    /// Its handle.
    pub handle: Handle,
    /// Height of the handle's centre above the drawer's bottom edge, metres.
    pub handle_z: f32,
    /// Coulomb friction of its slide, as a fraction of the drawer's weight (reference: U(0.05, 0.15)).
    pub friction: f32,
    /// Viscous damping of its slide, N·s/m (reference: U(5, 20)).
    pub damping: f32,
}

/// A procedural cabinet: its carcass and its drawers, bottom to top.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cabinet {
    /// Width along y, metres.
    pub width: f32,
    /// Depth along x, metres.
    pub depth: f32,
    /// Height of the carcass, metres.
    pub height: f32,
    /// The drawers, bottom to top.
    pub drawers: Vec<DrawerSpec>,
}

/// Why a cabinet was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CabinetError {
    /// A size or a parameter is NaN, infinite, zero or negative where it must be positive.
    #[error("{0} must be a finite positive number")]
    NotPositive(String),
    /// The cabinet has no drawer, or more than [`MAX_DRAWERS`].
    #[error("a cabinet has 1 to {MAX_DRAWERS} drawers, this one has {0}")]
    DrawerCount(usize),
    /// Two drawers overlap, or a drawer leaves the carcass.
    #[error("drawer {0} overlaps the one below it or leaves the carcass")]
    Overlap(usize),
    /// A handle does not fit its drawer's front or the gripper's opening.
    #[error("drawer {0}'s handle {1}")]
    Handle(usize, String),
    /// A drawer slides out further than the cabinet is deep.
    #[error("drawer {0} slides out {1} m, more than the cabinet's depth")]
    Range(usize, f32),
    /// The target drawer does not exist.
    #[error("target drawer {0} does not exist (the cabinet has {1})")]
    Target(usize, usize),
}

/// Most drawers in a cabinet.
pub const MAX_DRAWERS: usize = 3;

impl Cabinet {
    /// Checks sizes, overlaps and handles against `cfg`'s gripper.
    pub fn check(&self, cfg: &DrawerConfig) -> Result<(), CabinetError> {
        let positive =
            |name: String, v: f32| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(CabinetError::NotPositive(name)) };
        positive("width".into(), self.width)?;
        positive("depth".into(), self.depth)?;
        positive("height".into(), self.height)?;
        if self.drawers.is_empty() || self.drawers.len() > MAX_DRAWERS {
            return Err(CabinetError::DrawerCount(self.drawers.len()));
        }
        let mut top = 0.0f32;
        for (i, d) in self.drawers.iter().enumerate() {
            positive(format!("drawer {i}'s height"), d.height)?;
            positive(format!("drawer {i}'s range"), d.range)?;
            positive(format!("drawer {i}'s friction"), d.friction)?;
            positive(format!("drawer {i}'s damping"), d.damping)?;
            if !d.bottom.is_finite() || d.bottom < top - 1e-6 || d.bottom + d.height > self.height + 1e-6 {
                return Err(CabinetError::Overlap(i));
            }
            top = d.bottom + d.height;
            for (k, v) in d.handle.values().into_iter().enumerate() {
                positive(format!("drawer {i}'s handle value {k}"), v)?;
            }
            if d.range > 0.9 * self.depth {
                return Err(CabinetError::Range(i, d.range));
            }
            let h = &d.handle;
            if h.grip() + 0.004 > 2.0 * cfg.max_opening {
                return Err(CabinetError::Handle(
                    i,
                    format!("is {} m thick; the pads open to {} m", h.grip(), 2.0 * cfg.max_opening),
                ));
            }
            if h.width() > self.width - 0.02 {
                return Err(CabinetError::Handle(i, "is wider than the drawer".into()));
            }
            let (lo, hi) = (d.handle_z - h.grip() / 2.0, d.handle_z + h.grip() / 2.0);
            if !d.handle_z.is_finite() || lo < 0.0 || hi > d.height {
                return Err(CabinetError::Handle(i, "sits outside the drawer's front".into()));
            }
            // Pads closing on the handle need room above and below it on the front.
            if matches!(h, Handle::Bar { .. } | Handle::Knob { .. }) && (lo < 0.012 || hi > d.height - 0.012) {
                return Err(CabinetError::Handle(i, "leaves the pads no room on the front".into()));
            }
        }
        Ok(())
    }
}

/// One episode's scene: the cabinet, which drawer is to be opened, and where the hand starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DrawerLayout {
    /// The cabinet.
    pub cabinet: Cabinet,
    /// The drawers to open, in order (one for the single-drawer tasks).
    pub targets: Vec<usize>,
    /// The grasp site's start.
    pub hand: [f32; 3],
    /// Each drawer's opening at the start, metres.
    pub open: Vec<f32>,
}

/// The low-level observation, 23 values (see [`OBS_NAMES`]).
pub const OBS_DIM: usize = 23;

/// Names of the observation dimensions: the reference's layout (joint positions and velocities,
/// hand position and orientation, the target handle's AABB) with this agent's five joints.
pub const OBS_NAMES: [&str; OBS_DIM] = [
    "base_x",
    "base_y",
    "lift_z",
    "pad_top",
    "pad_bottom",
    "base_vx",
    "base_vy",
    "lift_vz",
    "pad_top_v",
    "pad_bottom_v",
    "hand_x",
    "hand_y",
    "hand_z",
    "hand_qw",
    "hand_qx",
    "hand_qy",
    "hand_qz",
    "handle_min_x",
    "handle_min_y",
    "handle_min_z",
    "handle_max_x",
    "handle_max_y",
    "handle_max_z",
];

/// An axis-aligned box: its centre (from a body's origin) and half-extents, metres.
pub type Cuboid3 = ([f32; 3], [f32; 3]);

/// Mass of each box of a handle, kg.
const HANDLE_BOX_MASS: f32 = 0.05;
/// Collision group of the pads: they touch drawers and the carcass, never each other.
const PADS: Group = Group::GROUP_2;
/// Collision group of the drawers: they slide inside the carcass without touching it.
const DRAWERS: Group = Group::GROUP_3;

/// A drawer in the world.
struct Slide {
    body: RigidBodyHandle,
    /// Where the body's origin is when shut, and its boxes (centre from the origin, half-extents):
    /// the front panel, then the handle's.
    origin: [f32; 3],
    boxes: Vec<Cuboid3>,
    /// Where its front panel's face is when shut (x), and the handle's AABB then.
    shut_aabb: [f32; 6],
    range: f32,
    damping: f32,
}

/// The drawer env. Observation: the base and pad joints with their velocities, the grasp site's
/// pose, and the target handle's AABB. Action: base x, base y and lift velocities (±1 = ±0.5
/// m/s) and the pad opening (−1 shut, 1 open).
pub struct OpenDrawer {
    cfg: DrawerConfig,
    spec: EnvSpec,
    world: PhysicsWorld,
    hand: RigidBodyHandle,
    pads: [(RigidBodyHandle, ColliderHandle, ImpulseJointHandle); 2],
    slides: Vec<Slide>,
    layout: DrawerLayout,
    /// Index into `layout.targets` of the drawer being opened.
    target: usize,
    hand_pos: [f32; 3],
    hand_vel: [f32; 3],
    solved: bool,
    next: Option<DrawerLayout>,
}

impl OpenDrawer {
    /// Builds the env with `layout`; `reset_to` installs another.
    pub fn new(cfg: DrawerConfig, layout: DrawerLayout) -> Self {
        let spec = EnvSpec {
            observation: observation_space(&cfg),
            observation_names: OBS_NAMES.to_vec(),
            action: BoxSpace::uniform(4, -1.0, 1.0),
            dt: cfg.dt,
        };
        let mut env = Self {
            cfg,
            spec,
            world: PhysicsWorld::new(),
            hand: RigidBodyHandle::invalid(),
            pads: [(RigidBodyHandle::invalid(), ColliderHandle::invalid(), ImpulseJointHandle::invalid()); 2],
            slides: Vec::new(),
            layout: layout.clone(),
            target: 0,
            hand_pos: layout.hand,
            hand_vel: [0.0; 3],
            solved: false,
            next: None,
        };
        env.reset_to(&layout);
        env
    }

    /// The configuration the env was built with.
    pub fn config(&self) -> &DrawerConfig {
        &self.cfg
    }

    /// The episode's layout.
    pub fn layout(&self) -> &DrawerLayout {
        &self.layout
    }

    /// Makes the next [`Env::reset`] build `layout`.
    pub fn set_next_layout(&mut self, layout: DrawerLayout) {
        self.next = Some(layout);
    }

    /// Builds the scene for `layout`, at rest (the layout must pass [`Cabinet::check`]).
    pub fn reset_to(&mut self, layout: &DrawerLayout) -> Vec<f32> {
        let cfg = &self.cfg;
        let cab = &layout.cabinet;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = cfg.dt / cfg.substeps as f32;
        world.integration_parameters.normalized_prediction_distance = 0.002;
        let (carcass, _) = world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(cab.depth / 2.0, 0.0, cab.height / 2.0)),
            ColliderBuilder::cuboid(cab.depth / 2.0, cab.width / 2.0, cab.height / 2.0).collision_groups(
                InteractionGroups::new(Group::GROUP_1, Group::ALL ^ DRAWERS, InteractionTestMode::And),
            ),
        );
        let slides = cab
            .drawers
            .iter()
            .enumerate()
            .map(|(i, d)| {
                let open = layout.open.get(i).copied().unwrap_or(0.0).clamp(0.0, d.range);
                let groups = InteractionGroups::new(DRAWERS, PADS, InteractionTestMode::And);
                // The body's origin is the centre of the front panel's face when shut.
                let origin = Vector::new(0.0, 0.0, d.bottom + d.height / 2.0);
                let body = RigidBodyBuilder::dynamic()
                    .translation(origin)
                    .gravity_scale(0.0)
                    .can_sleep(false)
                    .lock_rotations();
                let body = world.bodies.insert(body);
                let p = cfg.panel / 2.0;
                let panel = ColliderBuilder::cuboid(p, cab.width / 2.0 - 0.005, d.height / 2.0 - 0.002)
                    .translation(Vector::new(-p, 0.0, 0.0))
                    .mass(cfg.drawer_mass)
                    .friction(1.0)
                    .collision_groups(groups);
                world.colliders.insert_with_parent(panel, body, &mut world.bodies);
                let z = d.handle_z - d.height / 2.0;
                let mut boxes = vec![([-p, 0.0, 0.0], [p, cab.width / 2.0 - 0.005, d.height / 2.0 - 0.002])];
                boxes.extend(handle_boxes(&d.handle, cfg.panel, z));
                for &(centre, half) in &boxes[1..] {
                    let c = ColliderBuilder::cuboid(half[0], half[1], half[2])
                        .translation(Vector::new(centre[0], centre[1], centre[2]))
                        .mass(HANDLE_BOX_MASS)
                        .friction(1.0)
                        .collision_groups(groups);
                    world.colliders.insert_with_parent(c, body, &mut world.bodies);
                }
                // Coulomb friction as a velocity motor holding the slide still with at most the
                // friction force (rapier joints have no friction of their own); viscous damping is
                // added as a force each sub-step.
                let friction = d.friction * (cfg.drawer_mass + HANDLE_BOX_MASS * (boxes.len() - 1) as f32) * 9.81;
                let joint = PrismaticJointBuilder::new(Vector::new(-1.0, 0.0, 0.0))
                    .local_anchor1(Vector::new(-cab.depth / 2.0, 0.0, origin.z - cab.height / 2.0))
                    .local_anchor2(Vector::ZERO)
                    .limits([0.0, d.range])
                    .motor_model(MotorModel::ForceBased)
                    .motor_velocity(0.0, 1.0e4)
                    .motor_max_force(friction)
                    .contacts_enabled(false);
                world.insert_impulse_joint(carcass, body, joint);
                world.bodies[body].set_translation(origin - Vector::new(open, 0.0, 0.0), true);
                let [lo, hi] = handle_aabb(&d.handle, cfg.panel, origin.z + z);
                Slide {
                    body,
                    origin: [origin.x, origin.y, origin.z],
                    boxes,
                    shut_aabb: [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]],
                    range: d.range,
                    damping: d.damping,
                }
            })
            .collect();
        let hand_pos = clamp3(layout.hand, cfg.hand_low, cfg.hand_high);
        let hand = world.insert_body(RigidBodyBuilder::kinematic_position_based().translation(v3(hand_pos)));
        let f = cfg.pad_half;
        let pads = [1.0f32, -1.0].map(|side| {
            let centre = [hand_pos[0], hand_pos[1], hand_pos[2] + side * (cfg.max_opening + f[2])];
            let (body, collider) = world.insert(
                RigidBodyBuilder::dynamic().translation(v3(centre)).gravity_scale(0.0).can_sleep(false),
                ColliderBuilder::cuboid(f[0], f[1], f[2])
                    .mass(cfg.pad_mass)
                    .friction(cfg.pad_friction)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(InteractionGroups::new(PADS, Group::ALL ^ PADS, InteractionTestMode::And)),
            );
            let joint = PrismaticJointBuilder::new(Vector::new(0.0, 0.0, side))
                .local_anchor1(Vector::new(0.0, 0.0, side * f[2]))
                .local_anchor2(Vector::ZERO)
                .limits([0.0, cfg.max_opening])
                .motor_model(MotorModel::ForceBased)
                .motor_position(cfg.max_opening, cfg.pad_gains[0], cfg.pad_gains[1])
                .motor_max_force(cfg.pad_force)
                .contacts_enabled(false);
            let joint = world.insert_impulse_joint(hand, body, joint);
            (body, collider, joint)
        });
        self.world = world;
        self.hand = hand;
        self.pads = pads;
        self.slides = slides;
        self.layout = layout.clone();
        self.target = 0;
        self.hand_pos = hand_pos;
        self.hand_vel = [0.0; 3];
        self.solved = false;
        self.observe()
    }

    /// The grasp site: the point midway between the pads.
    pub fn hand(&self) -> [f32; 3] {
        self.hand_pos
    }

    /// Each pad's opening from the grasp site (0 shut, `max_opening` open): top, bottom.
    pub fn openings(&self) -> [f32; 2] {
        [0, 1].map(|i| {
            let side = if i == 0 { 1.0 } else { -1.0 };
            side * (self.world.bodies[self.pads[i].0].translation().z - self.hand_pos[2]) - self.cfg.pad_half[2]
        })
    }

    /// How far drawer `i` is open, metres.
    pub fn opening(&self, i: usize) -> f32 {
        -self.world.bodies[self.slides[i].body].translation().x
    }

    /// Drawer `i`'s opening as a fraction of its range.
    pub fn open_fraction(&self, i: usize) -> f32 {
        self.opening(i) / self.slides[i].range
    }

    /// Drawer `i`'s opening speed, m/s.
    pub fn drawer_speed(&self, i: usize) -> f32 {
        -self.world.bodies[self.slides[i].body].linvel().x
    }

    /// The drawer being opened.
    pub fn target(&self) -> usize {
        self.layout.targets[self.target.min(self.layout.targets.len() - 1)]
    }

    /// Number of drawers.
    pub fn drawers(&self) -> usize {
        self.slides.len()
    }

    /// Whether drawer `i` is open to `open_extent` of its range and still.
    pub fn is_open(&self, i: usize) -> bool {
        self.open_fraction(i) >= self.cfg.open_extent && self.drawer_speed(i).abs() <= self.cfg.still_speed
    }

    /// Drawer `i`'s handle AABB, min xyz then max xyz.
    pub fn handle_aabb(&self, i: usize) -> [f32; 6] {
        let mut b = self.slides[i].shut_aabb;
        let dx = self.opening(i);
        b[0] -= dx;
        b[3] -= dx;
        b
    }

    /// Drawer `i`'s boxes for drawing: where its origin is when shut, and each box's centre from
    /// there and half-extents (the front panel first, then the handle's).
    pub fn drawer_shape(&self, i: usize) -> ([f32; 3], &[Cuboid3]) {
        (self.slides[i].origin, &self.slides[i].boxes)
    }

    /// Whether both pads touch drawer `i` (its panel or handle).
    pub fn grasping(&self, i: usize) -> bool {
        let body = self.slides[i].body;
        self.pads.iter().all(|p| {
            self.world.narrow_phase.contact_pairs_with(p.1).any(|pair| {
                let other = if pair.collider1 == p.1 { pair.collider2 } else { pair.collider1 };
                pair.has_any_active_contact() && self.world.colliders[other].parent() == Some(body)
            })
        })
    }

    /// Moves the next drawer of the layout's list up as the target; returns whether there was one.
    pub fn next_target(&mut self) -> bool {
        if self.target + 1 >= self.layout.targets.len() {
            return false;
        }
        self.target += 1;
        true
    }

    /// Sets drawer `i`'s opening (clamped to its range) and stops it: a person pushing it shut.
    pub fn set_opening(&mut self, i: usize, open: f32) {
        let s = &self.slides[i];
        let open = open.clamp(0.0, s.range);
        let body = &mut self.world.bodies[s.body];
        let t = body.translation();
        body.set_translation(Vector::new(-open, t.y, t.z), true);
        body.set_linvel(Vector::ZERO, true);
    }

    /// The current low-level observation.
    pub fn observe(&self) -> Vec<f32> {
        let [top, bottom] = self.openings();
        let pad_v = [0, 1].map(|i| {
            let side = if i == 0 { 1.0 } else { -1.0 };
            side * (self.world.bodies[self.pads[i].0].linvel().z - self.hand_vel[2])
        });
        let mut obs = Vec::with_capacity(OBS_DIM);
        obs.extend(self.hand_pos);
        obs.extend([top, bottom]);
        obs.extend(self.hand_vel);
        obs.extend(pad_v);
        obs.extend(self.hand_pos);
        obs.extend([1.0, 0.0, 0.0, 0.0]);
        obs.extend(self.handle_aabb(self.target()));
        let space = &self.spec.observation;
        obs.iter_mut().zip(space.low.iter().zip(&space.high)).for_each(|(x, (lo, hi))| *x = x.clamp(*lo, *hi));
        obs
    }

    /// Whether every drawer asked for is open (the two-drawer task: all of its targets).
    pub fn success(&self) -> bool {
        self.layout.targets.iter().all(|&i| self.is_open(i))
    }
}

/// The boxes of a handle (centre relative to the drawer body's origin, half-extents), the
/// handle's centre `z` above or below the origin.
fn handle_boxes(h: &Handle, panel: f32, z: f32) -> Vec<Cuboid3> {
    match *h {
        Handle::Bar { length, thickness, standoff } => {
            let t = thickness / 2.0;
            let post = (standoff / 2.0).max(0.001);
            let x_bar = -panel - standoff - t;
            let mut boxes = vec![([x_bar, 0.0, z], [t, length / 2.0, t])];
            for side in [-1.0, 1.0] {
                boxes.push(([-panel - post, side * (length / 2.0 - t), z], [post, t, t]));
            }
            boxes
        }
        Handle::Knob { width, height, depth } => {
            vec![([-panel - depth / 2.0, 0.0, z], [depth / 2.0, width / 2.0, height / 2.0])]
        }
        Handle::Lip { length, thickness, depth } => {
            vec![([-panel - depth / 2.0, 0.0, z], [depth / 2.0, length / 2.0, thickness / 2.0])]
        }
    }
}

/// A handle's AABB in world coordinates when its drawer is shut, its centre at height `z`.
fn handle_aabb(h: &Handle, panel: f32, z: f32) -> [[f32; 3]; 2] {
    let (w, g) = (h.width() / 2.0, h.grip() / 2.0);
    [[-panel - h.reach(), -w, z - g], [-panel, w, z + g]]
}

impl Env for OpenDrawer {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Builds the layout given to [`OpenDrawer::set_next_layout`], else the current one again.
    fn reset(&mut self, _seed: u64) -> Vec<f32> {
        let layout = self.next.take().unwrap_or_else(|| self.layout.clone());
        self.reset_to(&layout)
    }

    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        let a: [f32; 4] = checked_action(action)?;
        let cfg = &self.cfg;
        let opening = 0.5 * (a[3] + 1.0) * cfg.max_opening;
        for p in &self.pads {
            if let Some(joint) = self.world.impulse_joints.get_mut(p.2, true) {
                joint.data.set_motor_position(JointAxis::LinX, opening, cfg.pad_gains[0], cfg.pad_gains[1]);
            }
        }
        let h = self.world.integration_parameters.dt;
        let vel: [f32; 3] = std::array::from_fn(|i| cfg.joint_speed * a[i]);
        let start = self.hand_pos;
        for _ in 0..cfg.substeps {
            self.hand_pos = clamp3(std::array::from_fn(|i| self.hand_pos[i] + vel[i] * h), cfg.hand_low, cfg.hand_high);
            self.world.bodies[self.hand].set_next_kinematic_translation(v3(self.hand_pos));
            for s in &self.slides {
                let body = &mut self.world.bodies[s.body];
                let v = body.linvel().x;
                body.reset_forces(false);
                body.add_force(Vector::new(-s.damping * v, 0.0, 0.0), true);
            }
            self.world.step();
        }
        self.hand_vel = std::array::from_fn(|i| (self.hand_pos[i] - start[i]) / cfg.dt);
        self.solved |= self.success();
        let reward = dense_reward(self);
        Ok(StepResult::task(self.observe(), reward, self.solved))
    }
}

/// The task reward: ManiSkill-1's staged dense reward for opening a drawer, without its
/// gripper-angle term (this hand cannot turn). Stage offsets make every later stage worth more
/// than any earlier one: reaching (minus the distance to the handle), touching (the opening
/// fraction), open (minus the drawer's speed, to make it come to rest).
fn dense_reward(env: &OpenDrawer) -> f32 {
    let i = env.target();
    let b = env.handle_aabb(i);
    let h = env.hand();
    let d = (0..3).map(|k| (b[k] - h[k]).max(h[k] - b[k + 3]).max(0.0).powi(2)).sum::<f32>().sqrt();
    let frac = env.open_fraction(i).clamp(0.0, 1.0);
    if env.success() {
        return 3.0 - env.drawer_speed(i).abs().min(1.0);
    }
    if frac >= env.cfg.open_extent {
        return 2.0 - env.drawer_speed(i).abs().min(1.0);
    }
    if d < 0.02 || env.grasping(i) {
        return 1.0 + frac - d;
    }
    -d.min(1.0)
}

fn observation_space(cfg: &DrawerConfig) -> BoxSpace {
    let v = 5.0;
    let mut low = Vec::with_capacity(OBS_DIM);
    let mut high = Vec::with_capacity(OBS_DIM);
    low.extend(cfg.hand_low);
    high.extend(cfg.hand_high);
    low.extend([-0.01, -0.01]);
    high.extend([cfg.max_opening + 0.01; 2]);
    low.extend([-v; 5]);
    high.extend([v; 5]);
    low.extend(cfg.hand_low);
    high.extend(cfg.hand_high);
    low.extend([-1.0; 4]);
    high.extend([1.0; 4]);
    low.extend([-2.0, -1.0, 0.0, -2.0, -1.0, 0.0]);
    high.extend([0.5, 1.0, 2.0, 0.5, 1.0, 2.0]);
    BoxSpace { low, high }
}

fn v3(a: [f32; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

fn clamp3(a: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> [f32; 3] {
    std::array::from_fn(|i| a[i].clamp(lo[i], hi[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One drawer with a bar handle, the hand in front of it.
    pub(crate) fn one_drawer() -> DrawerLayout {
        DrawerLayout {
            cabinet: Cabinet {
                width: 0.5,
                depth: 0.4,
                height: 0.3,
                drawers: vec![DrawerSpec {
                    bottom: 0.05,
                    height: 0.2,
                    range: 0.3,
                    handle: Handle::Bar { length: 0.2, thickness: 0.02, standoff: 0.03 },
                    handle_z: 0.1,
                    friction: 0.1,
                    damping: 10.0,
                }],
            },
            targets: vec![0],
            hand: [-0.4, 0.0, 0.3],
            open: vec![0.0],
        }
    }

    fn drive(env: &mut OpenDrawer, target: [f32; 3], grip: f32, steps: usize) {
        for _ in 0..steps {
            let h = env.hand();
            let a: Vec<f32> = (0..3).map(|i| ((target[i] - h[i]) * 20.0).clamp(-1.0, 1.0)).chain([grip]).collect();
            env.step(&a).unwrap();
        }
    }

    #[test]
    fn a_gripped_bar_pulls_the_drawer_open_and_it_stays_open() {
        let cfg = DrawerConfig::default();
        let layout = one_drawer();
        layout.cabinet.check(&cfg).unwrap();
        let mut env = OpenDrawer::new(cfg, layout);
        let b = env.handle_aabb(0);
        let c = [(b[0] + b[3]) / 2.0, (b[1] + b[4]) / 2.0, (b[2] + b[5]) / 2.0];
        drive(&mut env, [b[0] - 0.05, c[1], c[2]], 1.0, 30);
        drive(&mut env, [b[0] + 0.012, c[1], c[2]], 1.0, 20);
        assert!(env.opening(0).abs() < 0.01, "approaching must not push the drawer: {}", env.opening(0));
        drive(&mut env, [b[0] + 0.012, c[1], c[2]], -1.0, 10);
        assert!(env.grasping(0), "both pads touch the handle");
        drive(&mut env, [b[0] - 0.3, c[1], c[2]], -1.0, 40);
        assert!(env.open_fraction(0) > 0.9, "the drawer opened to {}", env.open_fraction(0));
        let h = env.hand();
        drive(&mut env, h, 1.0, 10);
        drive(&mut env, [-0.7, 0.0, 0.5], 1.0, 20);
        assert!(
            env.is_open(0) && env.success(),
            "open and still after release: {} at {} m/s",
            env.open_fraction(0),
            env.drawer_speed(0)
        );
    }

    #[test]
    fn a_released_drawer_is_slowed_by_its_damping_and_friction() {
        let mut env = OpenDrawer::new(DrawerConfig::default(), one_drawer());
        // Kick it open: 1 m/s with damping 10 N·s/m on 1.6 kg stops in well under a second.
        let body = env.slides[0].body;
        env.world.bodies[body].set_linvel(Vector::new(-1.0, 0.0, 0.0), true);
        let h = env.hand();
        drive(&mut env, h, 1.0, 20);
        assert!(env.drawer_speed(0).abs() < 0.01, "stopped: {}", env.drawer_speed(0));
        let open = env.opening(0);
        assert!(open > 0.02 && open < 0.3, "slid {open} m");
    }

    #[test]
    fn bad_cabinets_are_refused_with_their_reason() {
        let cfg = DrawerConfig::default();
        let mut c = one_drawer().cabinet;
        c.width = 0.0;
        assert_eq!(c.check(&cfg), Err(CabinetError::NotPositive("width".into())));
        let mut c = one_drawer().cabinet;
        c.drawers[0].height = f32::NAN;
        assert!(matches!(c.check(&cfg), Err(CabinetError::NotPositive(_))));
        let mut c = one_drawer().cabinet;
        c.drawers.push(DrawerSpec { bottom: 0.1, ..c.drawers[0].clone() });
        assert_eq!(c.check(&cfg), Err(CabinetError::Overlap(1)));
        let mut c = one_drawer().cabinet;
        c.drawers[0].handle = Handle::Knob { width: 0.03, height: 0.09, depth: 0.03 };
        assert!(matches!(c.check(&cfg), Err(CabinetError::Handle(0, _))));
        let mut c = one_drawer().cabinet;
        c.drawers.clear();
        assert_eq!(c.check(&cfg), Err(CabinetError::DrawerCount(0)));
    }
}
