//! Block Stacking (reference §2.3) on rapier3d: a parallel-jaw gripper on a
//! kinematic hand picks 4 cm cubes up by contact and friction alone.
//!
//! The world is z-up, metres, with the table top at z = 0. Only one block is
//! active at a time: the others wait disabled ("parked") until their turn, and
//! the task's plan part for the current block decides when the next one appears.

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BoxSpace, Env, EnvError, EnvSpec, StepResult, checked_action};

/// Physical constants of the stacking scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StackConfig {
    /// Half the edge of a block, metres (4 cm cubes).
    pub half: f32,
    /// Mass of a block, kg.
    pub block_mass: f32,
    /// Friction of blocks and table.
    pub block_friction: f32,
    /// Friction of the finger pads (the larger of two frictions is used in a contact).
    pub finger_friction: f32,
    /// Widest opening of each finger from the centre line, metres.
    pub max_opening: f32,
    /// Height of the hand above the grasp site (the point between the finger pads).
    pub finger_drop: f32,
    /// Half-extents of a finger pad (x = thickness along the closing axis, y, z).
    pub finger_half: [f32; 3],
    /// Mass of a finger, kg.
    pub finger_mass: f32,
    /// The finger motors' force limit, N.
    pub finger_force: f32,
    /// Stiffness (N/m) and damping (N·s/m) of the finger position motors.
    pub finger_gains: [f32; 2],
    /// Most speed of the hand, m/s.
    pub hand_speed: f32,
    /// Hand target offset per unit action, metres (target = hand + reach · a[0:3]).
    pub hand_reach: f32,
    /// Lower corner of the box the hand stays in.
    pub hand_low: [f32; 3],
    /// Upper corner of the box the hand stays in.
    pub hand_high: [f32; 3],
    /// Half-width of the walled table; blocks cannot leave it.
    pub table_half: f32,
    /// Physics steps per control step (500 Hz physics, 20 Hz control).
    pub substeps: usize,
    /// Rapier's solver iterations per physics step (its default, 4).
    #[serde(default = "default_solver_iterations")]
    pub solver_iterations: usize,
    /// Control period, seconds.
    pub dt: f32,
    /// Distance within which rapier keeps a speculative contact, metres (its default is 0.02,
    /// half a block: 2 cm let a closing pad push a pyramid block 1.2 cm away).
    pub prediction_distance: f32,
    /// Whether rapier may reuse a pair's contacts while it moved less than 5 cm (off: stale
    /// contacts at the scale of these blocks).
    pub contact_recycling: bool,
}

impl Default for StackConfig {
    fn default() -> Self {
        Self {
            half: 0.02,
            block_mass: 0.1,
            block_friction: 1.0,
            finger_friction: 2.0,
            max_opening: 0.04,
            finger_drop: 0.093,
            finger_half: [0.006, 0.008, 0.018],
            finger_mass: 0.1,
            finger_force: 5.0,
            finger_gains: [250.0, 10.0],
            hand_speed: 0.5,
            hand_reach: 0.2,
            hand_low: [-0.45, -0.45, 0.112],
            hand_high: [0.45, 0.45, 0.65],
            table_half: 0.6,
            substeps: 25,
            solver_iterations: default_solver_iterations(),
            dt: 0.05,
            prediction_distance: 0.002,
            contact_recycling: false,
        }
    }
}

fn default_solver_iterations() -> usize {
    4
}

/// One episode's scene as plain data: where each block is to go and where it appears.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StackLayout {
    /// The hand's start.
    pub hand: [f32; 3],
    /// Goal centre of each block, in build order.
    pub goals: Vec<[f32; 3]>,
    /// Where each block appears when its turn comes.
    pub spawns: Vec<[f32; 3]>,
    /// Blocks that start on their goals (the training tower).
    pub prebuilt: usize,
    /// Height of a fixed block-wide column standing on the table under the first goal (0: none),
    /// which lifts the training tower (`stack-train-plinth`).
    pub plinth: f32,
    /// Fixed walls standing on the table (SILO's Pick & Place); the hand cannot enter them.
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Whether a block counts as placed while the gripper still holds it (SILO's Pick & Place,
    /// whose goal hangs in the air); otherwise the gripper must also be clear of it.
    #[serde(default)]
    pub held_goal: bool,
}

/// A fixed box on the table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Centre, metres.
    pub centre: [f32; 3],
    /// Half-extents, metres.
    pub half: [f32; 3],
}

impl Wall {
    /// Whether a box of half-extents `half` centred at `p` overlaps the wall.
    fn overlaps(&self, p: [f32; 3], half: [f32; 3]) -> bool {
        (0..3).all(|i| (p[i] - self.centre[i]).abs() < self.half[i] + half[i])
    }
}

impl StackLayout {
    /// Number of blocks.
    pub fn blocks(&self) -> usize {
        self.goals.len()
    }
}

/// The low-level observation, 17 values (see [`OBS_NAMES`]).
pub const OBS_DIM: usize = 17;

/// Names of the observation dimensions.
pub const OBS_NAMES: [&str; OBS_DIM] = [
    "hand_x",
    "hand_y",
    "hand_z",
    "hand_vx",
    "hand_vy",
    "hand_vz",
    "finger_l",
    "finger_r",
    "finger_vl",
    "finger_vr",
    "block_x",
    "block_y",
    "block_z",
    "block_qw",
    "block_qx",
    "block_qy",
    "block_qz",
];

/// Where parked blocks wait (far off the table, disabled).
const PARK: [f32; 3] = [10.0, 10.0, 0.02];
/// Collision group of the fingers: they never touch each other.
const FINGERS: Group = Group::GROUP_2;

/// The stacking env: a kinematic hand with two motorised fingers, blocks, a walled table.
/// Observation: hand position and velocity, finger openings and their speeds, and the
/// current block's position and orientation (wxyz).
pub struct Stack {
    cfg: StackConfig,
    spec: EnvSpec,
    world: PhysicsWorld,
    hand: RigidBodyHandle,
    fingers: [(RigidBodyHandle, ColliderHandle, ImpulseJointHandle); 2],
    blocks: Vec<(RigidBodyHandle, ColliderHandle)>,
    layout: StackLayout,
    /// Blocks unparked so far (the prebuilt ones plus those whose turn came).
    active: usize,
    hand_pos: [f32; 3],
    hand_vel: [f32; 3],
    /// Success tolerance on each block's distance to its goal.
    tolerance: f32,
    solved: bool,
    /// The layout (and tolerance) the next `reset` builds.
    next: Option<(StackLayout, f32)>,
}

impl Stack {
    /// Builds the env with a one-block placeholder layout; `reset_to` installs a real one.
    pub fn new(cfg: StackConfig) -> Self {
        let spec = EnvSpec {
            observation: observation_space(&cfg),
            observation_names: OBS_NAMES.to_vec(),
            action: BoxSpace::uniform(4, -1.0, 1.0),
            dt: cfg.dt,
        };
        let layout = StackLayout {
            hand: [0.0, 0.0, 0.3],
            goals: vec![[0.0; 3]],
            spawns: vec![[0.1, 0.0, 0.02]],
            prebuilt: 0,
            plinth: 0.0,
            walls: Vec::new(),
            held_goal: false,
        };
        let mut env = Self {
            cfg,
            spec,
            world: PhysicsWorld::new(),
            hand: RigidBodyHandle::invalid(),
            fingers: [(RigidBodyHandle::invalid(), ColliderHandle::invalid(), ImpulseJointHandle::invalid()); 2],
            blocks: Vec::new(),
            layout: layout.clone(),
            active: 0,
            hand_pos: layout.hand,
            hand_vel: [0.0; 3],
            tolerance: 0.025,
            solved: false,
            next: None,
        };
        env.reset_to(&layout, 0.025);
        env
    }

    /// The configuration the env was built with.
    pub fn config(&self) -> &StackConfig {
        &self.cfg
    }

    /// Sets the physics steps per control step (at least 1) from the next reset on.
    pub fn set_substeps(&mut self, substeps: usize) {
        self.cfg.substeps = substeps.max(1);
    }

    /// The episode's layout.
    pub fn layout(&self) -> &StackLayout {
        &self.layout
    }

    /// Builds the scene for `layout`, at rest; success needs every block within `tolerance` of its goal.
    pub fn reset_to(&mut self, layout: &StackLayout, tolerance: f32) -> Vec<f32> {
        assert!(layout.blocks() >= 1 && layout.spawns.len() == layout.blocks() && layout.prebuilt < layout.blocks());
        let cfg = &self.cfg;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = cfg.dt / cfg.substeps as f32;
        world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
        // length_unit is 1, so the normalised distance is in metres.
        world.integration_parameters.normalized_prediction_distance = cfg.prediction_distance;
        world.integration_parameters.contact_recycling = cfg.contact_recycling;
        let (t, wall) = (cfg.table_half, 0.05);
        world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05)),
            ColliderBuilder::cuboid(t + wall, t + wall, 0.05).friction(cfg.block_friction),
        );
        for (x, y, hx, hy) in
            [(t + wall, 0.0, wall, t), (-t - wall, 0.0, wall, t), (0.0, t + wall, t, wall), (0.0, -t - wall, t, wall)]
        {
            world.insert(
                RigidBodyBuilder::fixed().translation(Vector::new(x, y, 0.25)),
                ColliderBuilder::cuboid(hx, hy, 0.25).friction(0.0),
            );
        }
        for w in &layout.walls {
            world.insert(
                RigidBodyBuilder::fixed().translation(v3(w.centre)),
                ColliderBuilder::cuboid(w.half[0], w.half[1], w.half[2]).friction(0.0),
            );
        }
        if layout.plinth > 0.0 {
            let (g, p) = (layout.goals[0], layout.plinth / 2.0);
            world.insert(
                RigidBodyBuilder::fixed().translation(Vector::new(g[0], g[1], p)),
                ColliderBuilder::cuboid(cfg.half, cfg.half, p).friction(cfg.block_friction),
            );
        }
        let hand_pos = clamp3(layout.hand, cfg.hand_low, cfg.hand_high);
        let hand = world.insert_body(RigidBodyBuilder::kinematic_position_based().translation(v3(hand_pos)));
        let f = cfg.finger_half;
        let fingers = [1.0f32, -1.0].map(|side| {
            // The fingers close along x, so pyramid rows (along y) leave room for them.
            let centre = [hand_pos[0] + side * (cfg.max_opening + f[0]), hand_pos[1], hand_pos[2] - cfg.finger_drop];
            let (body, collider) = world.insert(
                RigidBodyBuilder::dynamic().translation(v3(centre)).gravity_scale(0.0).can_sleep(false),
                ColliderBuilder::cuboid(f[0], f[1], f[2])
                    .mass(cfg.finger_mass)
                    .friction(cfg.finger_friction)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .collision_groups(InteractionGroups::new(FINGERS, Group::ALL ^ FINGERS, InteractionTestMode::And)),
            );
            let joint = PrismaticJointBuilder::new(Vector::new(side, 0.0, 0.0))
                .local_anchor1(Vector::new(side * f[0], 0.0, -cfg.finger_drop))
                .local_anchor2(Vector::ZERO)
                .limits([0.0, cfg.max_opening])
                .motor_model(MotorModel::ForceBased)
                .motor_position(cfg.max_opening, cfg.finger_gains[0], cfg.finger_gains[1])
                .motor_max_force(cfg.finger_force)
                .contacts_enabled(false);
            let joint = world.insert_impulse_joint(hand, body, joint);
            (body, collider, joint)
        });
        let h = cfg.half;
        let blocks = (0..layout.blocks())
            .map(|i| {
                let (at, enabled) = if i < layout.prebuilt {
                    (layout.goals[i], true)
                } else if i == layout.prebuilt {
                    (layout.spawns[i], true)
                } else {
                    ([PARK[0] + 0.05 * i as f32, PARK[1], PARK[2]], false)
                };
                let (body, collider) = world.insert(
                    RigidBodyBuilder::dynamic().translation(v3(at)).enabled(enabled),
                    ColliderBuilder::cuboid(h, h, h).mass(cfg.block_mass).friction(cfg.block_friction).restitution(0.0),
                );
                (body, collider)
            })
            .collect();
        self.world = world;
        self.hand = hand;
        self.fingers = fingers;
        self.blocks = blocks;
        self.layout = layout.clone();
        self.active = layout.prebuilt + 1;
        self.hand_pos = hand_pos;
        self.hand_vel = [0.0; 3];
        self.tolerance = tolerance;
        self.solved = false;
        self.observe()
    }

    /// Makes the next [`Env::reset`] build `layout` with success `tolerance` (so that a wrapper's
    /// reset, such as the time limit's, builds the scene once).
    pub fn set_next_layout(&mut self, layout: StackLayout, tolerance: f32) {
        self.next = Some((layout, tolerance));
    }

    /// Position of block `i`.
    pub fn block(&self, i: usize) -> [f32; 3] {
        a3(self.world.bodies[self.blocks[i].0].translation())
    }

    /// Orientation of block `i`, quaternion w, x, y, z.
    pub fn block_rotation(&self, i: usize) -> [f32; 4] {
        let q = self.world.bodies[self.blocks[i].0].rotation();
        [q.w, q.x, q.y, q.z]
    }

    /// The hand's position.
    pub fn hand(&self) -> [f32; 3] {
        self.hand_pos
    }

    /// The grasp site: the point between the finger pads.
    pub fn grasp_site(&self) -> [f32; 3] {
        [self.hand_pos[0], self.hand_pos[1], self.hand_pos[2] - self.cfg.finger_drop]
    }

    /// Each finger's opening from the centre line (0 closed, `max_opening` open).
    pub fn openings(&self) -> [f32; 2] {
        [0, 1].map(|i| {
            let side = if i == 0 { 1.0 } else { -1.0 };
            let x = self.world.bodies[self.fingers[i].0].translation().x - self.hand_pos[0];
            side * x - self.cfg.finger_half[0]
        })
    }

    /// How many blocks are on the table (not parked).
    pub fn active(&self) -> usize {
        self.active
    }

    /// Number of blocks in the episode.
    pub fn blocks(&self) -> usize {
        self.blocks.len()
    }

    /// The block being worked on: the first active block off its goal, else the newest.
    pub fn current(&self) -> usize {
        (0..self.active).find(|&i| !self.at_goal(i)).unwrap_or(self.active - 1)
    }

    /// Whether block `i` lies within the success tolerance of its goal.
    pub fn at_goal(&self, i: usize) -> bool {
        dist3(self.block(i), self.layout.goals[i]) < self.tolerance
    }

    /// Whether both finger pads touch block `i` (the reference's grasp test, by contact).
    pub fn grasping(&self, i: usize) -> bool {
        let block = self.blocks[i].1;
        self.fingers.iter().all(|f| self.world.contact_pair(f.1, block).is_some_and(|p| p.has_any_active_contact()))
    }

    /// Whether every active block is on its goal and (unless the goal may be held) the gripper is
    /// clear of them all.
    fn active_done(&self) -> bool {
        let site = self.grasp_site();
        (0..self.active).all(|i| self.at_goal(i) && (self.layout.held_goal || dist3(site, self.block(i)) > 0.08))
    }

    /// Half-extents of the gripper's box around the hand, and its centre's offset below the hand:
    /// the fingers at their widest, from the hand down to the pads' bottom.
    fn gripper_box(&self) -> ([f32; 3], f32) {
        let c = &self.cfg;
        let depth = c.finger_drop + c.finger_half[2];
        ([c.max_opening + 2.0 * c.finger_half[0], c.finger_half[1], depth / 2.0], depth / 2.0)
    }

    /// The hand moved from `from` toward `to`, axis by axis, leaving out any axis' move that would
    /// put the gripper into a wall: it slides along a wall's face instead of entering it.
    fn clear_of_walls(&self, from: [f32; 3], to: [f32; 3]) -> [f32; 3] {
        if self.layout.walls.is_empty() {
            return to;
        }
        let (half, below) = self.gripper_box();
        let blocked = |p: [f32; 3]| self.layout.walls.iter().any(|w| w.overlaps([p[0], p[1], p[2] - below], half));
        let mut at = from;
        for i in 0..3 {
            let mut next = at;
            next[i] = to[i];
            if !blocked(next) {
                at = next;
            }
        }
        at
    }

    /// Brings the next block onto the table if every active block is placed and released.
    /// Returns whether one appeared.
    pub fn advance(&mut self) -> bool {
        if self.active >= self.blocks.len() || !self.active_done() {
            return false;
        }
        let i = self.active;
        let body = &mut self.world.bodies[self.blocks[i].0];
        body.set_enabled(true);
        body.set_translation(v3(self.layout.spawns[i]), true);
        self.active += 1;
        true
    }

    /// Teleports block `i` to `at` (clamped onto the table) and stops it: a knock off the tower.
    pub fn place_block(&mut self, i: usize, at: [f32; 3]) {
        let t = self.cfg.table_half - self.cfg.half;
        let at = [at[0].clamp(-t, t), at[1].clamp(-t, t), at[2].max(self.cfg.half)];
        let body = &mut self.world.bodies[self.blocks[i].0];
        body.set_translation(v3(at), true);
        body.set_rotation(Rotation::IDENTITY, true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(Vector::ZERO, true);
    }

    /// Adds an impulse (N·s) to block `i`.
    pub fn push_block(&mut self, i: usize, impulse: [f32; 3]) {
        self.world.bodies[self.blocks[i].0].apply_impulse(v3(impulse), true);
    }

    /// The current low-level observation.
    pub fn observe(&self) -> Vec<f32> {
        let c = self.current();
        let [ol, or] = self.openings();
        let finger_v = [0, 1].map(|i| {
            let side = if i == 0 { 1.0 } else { -1.0 };
            side * (self.world.bodies[self.fingers[i].0].linvel().x - self.hand_vel[0])
        });
        let mut obs = Vec::with_capacity(OBS_DIM);
        obs.extend(self.hand_pos);
        obs.extend(self.hand_vel);
        obs.extend([ol, or, finger_v[0], finger_v[1]]);
        obs.extend(self.block(c));
        obs.extend(self.block_rotation(c));
        // Blocks knocked hard can spin or fly briefly; keep the observation inside its space.
        let space = &self.spec.observation;
        obs.iter_mut().zip(space.low.iter().zip(&space.high)).for_each(|(x, (lo, hi))| *x = x.clamp(*lo, *hi));
        obs
    }

    fn success(&self) -> bool {
        self.active == self.blocks.len() && self.active_done()
    }
}

impl Env for Stack {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Builds the layout given to [`Stack::set_next_layout`], else a fixed single pick-and-place
    /// (tasks draw their layouts from the seed themselves).
    fn reset(&mut self, _seed: u64) -> Vec<f32> {
        let (layout, tolerance) = self.next.take().unwrap_or_else(|| {
            let layout = StackLayout {
                hand: [-0.1, 0.0, 0.25],
                goals: vec![[0.05, 0.05, 0.02]],
                spawns: vec![[0.0, -0.1, 0.02]],
                prebuilt: 0,
                plinth: 0.0,
                walls: Vec::new(),
                held_goal: false,
            };
            (layout, 0.02)
        });
        self.reset_to(&layout, tolerance)
    }

    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        let a: [f32; 4] = checked_action(action)?;
        let cfg = &self.cfg;
        let target =
            clamp3(std::array::from_fn(|i| self.hand_pos[i] + cfg.hand_reach * a[i]), cfg.hand_low, cfg.hand_high);
        let opening = 0.5 * (a[3] + 1.0) * cfg.max_opening;
        for f in &self.fingers {
            if let Some(joint) = self.world.impulse_joints.get_mut(f.2, true) {
                joint.data.set_motor_position(JointAxis::LinX, opening, cfg.finger_gains[0], cfg.finger_gains[1]);
            }
        }
        let h = self.world.integration_parameters.dt;
        let max_step = cfg.hand_speed * h;
        let start = self.hand_pos;
        for _ in 0..cfg.substeps {
            let d: [f32; 3] = std::array::from_fn(|i| target[i] - self.hand_pos[i]);
            let n = norm3(d);
            let s = if n > max_step { max_step / n } else { 1.0 };
            let next = std::array::from_fn(|i| self.hand_pos[i] + s * d[i]);
            self.hand_pos = self.clear_of_walls(self.hand_pos, next);
            self.world.bodies[self.hand].set_next_kinematic_translation(v3(self.hand_pos));
            self.world.step();
        }
        self.hand_vel = std::array::from_fn(|i| (self.hand_pos[i] - start[i]) / cfg.dt);
        self.solved |= self.success();
        let reward = if self.solved { 1.0 } else { 0.0 };
        Ok(StepResult::task(self.observe(), reward, self.solved))
    }
}

fn observation_space(cfg: &StackConfig) -> BoxSpace {
    let t = cfg.table_half;
    let v = 20.0;
    let mut low = Vec::with_capacity(OBS_DIM);
    let mut high = Vec::with_capacity(OBS_DIM);
    low.extend(cfg.hand_low);
    high.extend(cfg.hand_high);
    low.extend([-v; 3]);
    high.extend([v; 3]);
    low.extend([-0.01, -0.01, -v, -v]);
    high.extend([cfg.max_opening + 0.01, cfg.max_opening + 0.01, v, v]);
    low.extend([-t, -t, -0.01]);
    high.extend([t, t, 1.0]);
    low.extend([-1.0; 4]);
    high.extend([1.0; 4]);
    BoxSpace { low, high }
}

fn v3(a: [f32; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

fn a3(v: Vector) -> [f32; 3] {
    [v.x, v.y, v.z]
}

fn clamp3(a: [f32; 3], lo: [f32; 3], hi: [f32; 3]) -> [f32; 3] {
    std::array::from_fn(|i| a[i].clamp(lo[i], hi[i]))
}

fn norm3(a: [f32; 3]) -> f32 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Euclidean distance between two points.
pub fn dist3(a: [f32; 3], b: [f32; 3]) -> f32 {
    norm3([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_block() -> Stack {
        let mut env = Stack::new(StackConfig::default());
        env.reset_to(
            &StackLayout {
                hand: [0.0, 0.0, 0.2],
                goals: vec![[0.1, 0.1, 0.02]],
                spawns: vec![[0.0, 0.0, 0.02]],
                prebuilt: 0,
                plinth: 0.0,
                walls: Vec::new(),
                held_goal: false,
            },
            0.02,
        );
        env
    }

    /// Drives the hand toward `target` with the fingers at `grip` for `steps` steps.
    fn drive(env: &mut Stack, target: [f32; 3], grip: f32, steps: usize) {
        for _ in 0..steps {
            let h = env.hand();
            let a: Vec<f32> = (0..3).map(|i| ((target[i] - h[i]) / 0.2).clamp(-1.0, 1.0)).chain([grip]).collect();
            env.step(&a).unwrap();
        }
    }

    #[test]
    fn a_block_rests_on_the_table() {
        let mut env = one_block();
        drive(&mut env, [0.0, 0.0, 0.3], 1.0, 20);
        let b = env.block(0);
        assert!((b[2] - 0.02).abs() < 2e-3 && b[0].abs() < 1e-3 && b[1].abs() < 1e-3, "{b:?}");
    }

    #[test]
    fn the_block_leaves_the_table_only_when_the_fingers_close_on_it() {
        // Open fingers: lowering onto the block and lifting leaves it on the table.
        let mut env = one_block();
        drive(&mut env, [0.0, 0.0, 0.113], 1.0, 20);
        assert!(!env.grasping(0));
        drive(&mut env, [0.0, 0.0, 0.3], 1.0, 20);
        assert!(env.block(0)[2] < 0.03, "lifted without closing: {:?}", env.block(0));

        // Closing on it grips it by contact, and lifting carries it.
        let mut env = one_block();
        drive(&mut env, [0.0, 0.0, 0.113], 1.0, 20);
        drive(&mut env, [0.0, 0.0, 0.113], -1.0, 10);
        assert!(env.grasping(0), "openings {:?}", env.openings());
        let o = env.openings();
        assert!((o[0] - 0.02).abs() < 3e-3 && (o[1] - 0.02).abs() < 3e-3, "fingers stop at the block: {o:?}");
        drive(&mut env, [0.0, 0.0, 0.3], -1.0, 20);
        let b = env.block(0);
        assert!(b[2] > 0.15, "the gripped block should rise with the hand: {b:?}");

        // Opening drops it back onto the table.
        drive(&mut env, [0.0, 0.0, 0.3], 1.0, 20);
        assert!(env.block(0)[2] < 0.03, "{:?}", env.block(0));
    }

    /// Lowering open pads onto a block and closing them leaves a neighbour 3 mm beyond the outer
    /// pad (and 12 mm to its side) alone: with rapier's 2 cm prediction distance and contact
    /// recycling it was shoved 3.4 cm, as pyramid blocks were thrown off their goals.
    #[test]
    fn closing_pads_do_not_push_a_block_they_do_not_touch() {
        let neighbour = [0.075, 0.0395, 0.02];
        let mut env = Stack::new(StackConfig::default());
        let layout = StackLayout {
            hand: [0.0, 0.0, 0.2],
            goals: vec![neighbour, [0.2, 0.2, 0.02]],
            spawns: vec![[0.0; 3], [0.0, 0.0, 0.02]],
            prebuilt: 1,
            plinth: 0.0,
            walls: Vec::new(),
            held_goal: false,
        };
        env.reset_to(&layout, 0.02);
        drive(&mut env, [0.0, 0.0, 0.113], 1.0, 20);
        drive(&mut env, [0.0, 0.0, 0.113], -1.0, 10);
        drive(&mut env, [0.0, 0.0, 0.3], -1.0, 10);
        assert!(env.block(1)[2] > 0.15, "the gripped block rises: {:?}", env.block(1));
        assert!(dist3(env.block(0), neighbour) < 1e-3, "the neighbour moved to {:?}", env.block(0));
    }

    #[test]
    fn the_hand_is_speed_capped_and_stays_in_its_box() {
        let mut env = one_block();
        env.step(&[1.0, 0.0, 0.0, 1.0]).unwrap();
        let v = env.observe()[3];
        assert!((v - 0.5).abs() < 1e-3, "one full step moves at the cap: {v}");
        drive(&mut env, [0.0, 0.0, -1.0], 1.0, 20);
        assert!(env.hand()[2] >= env.config().hand_low[2] - 1e-6);
    }
}
