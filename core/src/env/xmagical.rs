//! X-Magical's SweepToTop (reference §2.5) on rapier2d: one of four robots sweeps three
//! debris squares into the band at the top of a walled arena, seen from above.
//!
//! x-magical runs on pymunk, whose top-down "ground friction" and robot drive are constraints
//! with capped forces: a pivot and a gear joint that match velocities and give up past their force
//! limit. Rapier has no such joint between a body and the world, so each sub-step applies the
//! force that would match the velocity in one sub-step, capped at the same limit. The constants
//! follow x-magical's (DESIGN.md, *X-Magical*).

use std::f32::consts::FRAC_PI_8;

use rand::RngExt;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BoxSpace, Env, EnvError, EnvSpec, Intervention, StepResult, checked_action};

/// The robot's radius; every size below is a multiple of it.
pub const ROBOT_RADIUS: f32 = 0.2;
/// Inner half-width of the arena.
pub const ARENA_HALF: f32 = 1.1;
/// The goal band's lower edge: a debris counts once its bounding box lies wholly above it.
pub const GOAL_BOTTOM: f32 = 0.76;
/// Half the side of a debris square with its bevel (side √π · 0.12, bevel 1% of it).
pub const DEBRIS_HALF: f32 = 0.108_47;
/// Number of debris.
pub const DEBRIS: usize = 3;
/// The normaliser of the observation's distances (the arena's diagonal, 2√2).
pub const D_MAX: f32 = std::f32::consts::SQRT_2 * 2.0;
/// The x positions TestLayout draws three debris from, without replacement.
const DEBRIS_XS: [f32; 4] = [-0.8, -0.32, 0.16, 0.64];
/// Fastest forward speed and the largest turn command (x-magical's 4r and 1.5).
const MAX_SPEED: f32 = 0.8;
const MAX_TURN: f32 = 1.5;
/// The drive's force cap (N), and its torque cap and angular speed limit (rad/s).
const DRIVE_FORCE: f32 = 5.0;
const DRIVE_TORQUE: f32 = 1.0;
const DRIVE_SPIN: f32 = 2.5;
/// Debris ground friction: the force and torque that stop a debris.
const DEBRIS_FORCE: f32 = 1.5;
const DEBRIS_TORQUE: f32 = 0.1;
const DEBRIS_MASS: f32 = 0.01;
/// Friction coefficients; pymunk multiplies a pair's, and so do these colliders.
const ROBOT_FRICTION: f32 = 0.5;
const FINGER_FRICTION: f32 = 5.0;
const WALL_FRICTION: f32 = 0.8;
/// The gripper's fingers open by this much from closed (radians).
const FINGER_TRAVEL: f32 = FRAC_PI_8;
/// The finger motors' torque cap, gain and speed limit.
const FINGER_TORQUE: f32 = 4.0;
const FINGER_GAIN: f32 = 10.0;
const FINGER_RATE: f32 = 1.0;
/// The finger motors' damping: stiff enough that each holds its rate, like pymunk's `SimpleMotor`,
/// until its torque cap; at 1 a blocked finger pushed with 1 N·m and gave way to any push.
const FINGER_DAMPING: f32 = 1000.0;
/// The robot's own colliders never touch each other.
const ROBOT_GROUP: Group = Group::GROUP_1;

/// The four bodies one plan drives (x-magical's embodiments).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Embodiment {
    /// A disc with two motorised fingers in front: 3 actions (speed, turn, close).
    Gripper,
    /// A stick 1.5 r wide.
    Shortstick,
    /// A stick 3 r wide.
    Mediumstick,
    /// A stick 8 r wide.
    Longstick,
}

impl Embodiment {
    /// All four, in the paper's order.
    pub const ALL: [Embodiment; 4] =
        [Embodiment::Shortstick, Embodiment::Mediumstick, Embodiment::Longstick, Embodiment::Gripper];

    /// The name task ids use (`xmagical-<name>`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gripper => "gripper",
            Self::Shortstick => "shortstick",
            Self::Mediumstick => "mediumstick",
            Self::Longstick => "longstick",
        }
    }

    /// The embodiment named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// The stick's width across the robot's forward direction (`None` for the gripper).
    pub fn stick_width(self) -> Option<f32> {
        match self {
            Self::Gripper => None,
            Self::Shortstick => Some(1.5 * ROBOT_RADIUS),
            Self::Mediumstick => Some(3.0 * ROBOT_RADIUS),
            Self::Longstick => Some(8.0 * ROBOT_RADIUS),
        }
    }

    /// Action dimensions: speed and turn, and the gripper's close command.
    pub fn action_dim(self) -> usize {
        if self == Self::Gripper { 3 } else { 2 }
    }

    /// Observation dimensions: 16, and the gripper's finger opening.
    pub fn obs_dim(self) -> usize {
        if self == Self::Gripper { 17 } else { 16 }
    }

    /// Episode length in env steps (x-magical's: 100, the long stick 50).
    pub fn max_steps(self) -> usize {
        if self == Self::Longstick { 50 } else { 100 }
    }
}

/// The stick's thickness along the forward direction (0.5 r).
pub const STICK_DEPTH: f32 = 0.5 * ROBOT_RADIUS;

/// One episode's start: where the debris lie (the robot always starts at (0, −0.6), facing +y).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepLayout {
    /// The three debris centres.
    pub debris: [[f32; 2]; DEBRIS],
}

impl SweepLayout {
    /// x-magical's TestLayout: one y ~ U(−0.1, 0.5) for all three, x drawn without replacement.
    pub fn sample(seed: u64) -> Self {
        let mut rng = crate::rng(seed);
        let y = rng.random_range(-0.1f32..0.5);
        let mut xs = DEBRIS_XS.to_vec();
        let debris = std::array::from_fn(|_| [xs.remove(rng.random_range(0..xs.len())), y]);
        Self { debris }
    }
}

/// Where the robot starts.
pub const ROBOT_START: [f32; 2] = [0.0, -0.6];

/// The SweepToTop env for one embodiment. Observation (16; 17 with the gripper): robot xy,
/// debris xy × 3, cos θ, sin θ, each debris' distance to the robot and to (x, 1) over
/// [`D_MAX`], and the gripper's finger opening in [0, 1].
pub struct Sweep {
    embodiment: Embodiment,
    spec: EnvSpec,
    /// Physics sub-steps per env step and their length.
    substeps: usize,
    world: PhysicsWorld,
    robot: RigidBodyHandle,
    /// The gripper's fingers (left, right) and their joints.
    fingers: Vec<(RigidBodyHandle, ImpulseJointHandle)>,
    debris: [RigidBodyHandle; DEBRIS],
    solved: bool,
}

impl Sweep {
    /// The env for `embodiment`; call [`Env::reset`] before stepping.
    pub fn new(embodiment: Embodiment) -> Self {
        let n = embodiment.obs_dim();
        let mut low = vec![-ARENA_HALF; 8];
        low.extend([-1.0, -1.0]);
        low.extend([0.0; 6]);
        let mut high = vec![ARENA_HALF; 8];
        high.extend([1.0, 1.0]);
        high.extend([1.0; 6]);
        if n == 17 {
            low.push(0.0);
            high.push(1.0);
        }
        let mut names = vec![
            "robot_x",
            "robot_y",
            "debris0_x",
            "debris0_y",
            "debris1_x",
            "debris1_y",
            "debris2_x",
            "debris2_y",
            "cos",
            "sin",
            "robot_debris0",
            "robot_debris1",
            "robot_debris2",
            "debris0_top",
            "debris1_top",
            "debris2_top",
        ];
        if n == 17 {
            names.push("finger_width");
        }
        let spec = EnvSpec {
            observation: BoxSpace { low, high },
            observation_names: names,
            action: BoxSpace::uniform(embodiment.action_dim(), -1.0, 1.0),
            dt: 0.125,
        };
        let layout = SweepLayout { debris: [[-0.5, 0.0], [0.0, 0.0], [0.5, 0.0]] };
        let mut env = Self {
            embodiment,
            spec,
            substeps: 10,
            world: PhysicsWorld::new(),
            robot: RigidBodyHandle::invalid(),
            fingers: Vec::new(),
            debris: [RigidBodyHandle::invalid(); DEBRIS],
            solved: false,
        };
        env.reset_to(&layout);
        env
    }

    /// The embodiment.
    pub fn embodiment(&self) -> Embodiment {
        self.embodiment
    }

    /// Builds the scene for `layout`, the robot at its start, at rest.
    pub fn reset_to(&mut self, layout: &SweepLayout) -> Vec<f32> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = self.spec.dt / self.substeps as f32;
        world.integration_parameters.num_solver_iterations = 10;
        let (a, t) = (ARENA_HALF, 0.5);
        for (x, y, hx, hy) in
            [(0.0, a + t, a + 2.0 * t, t), (0.0, -a - t, a + 2.0 * t, t), (a + t, 0.0, t, a), (-a - t, 0.0, t, a)]
        {
            world.insert(
                RigidBodyBuilder::fixed().translation(Vector::new(x, y)),
                collider(ColliderBuilder::cuboid(hx, hy), WALL_FRICTION),
            );
        }
        let robot_groups = InteractionGroups::new(ROBOT_GROUP, Group::ALL ^ ROBOT_GROUP, InteractionTestMode::And);
        let body =
            RigidBodyBuilder::dynamic().translation(Vector::new(ROBOT_START[0], ROBOT_START[1])).can_sleep(false);
        let shape = match self.embodiment.stick_width() {
            Some(w) => ColliderBuilder::cuboid(w / 2.0, STICK_DEPTH / 2.0),
            None => ColliderBuilder::ball(ROBOT_RADIUS),
        };
        let (robot, _) = world.insert(body, collider(shape, ROBOT_FRICTION).mass(1.0).collision_groups(robot_groups));
        let mut fingers = Vec::new();
        if self.embodiment == Embodiment::Gripper {
            for side in [-1.0f32, 1.0] {
                // Open: the left finger turned +π/8 from closed, the right −π/8.
                let open = -side * FINGER_TRAVEL;
                let root = Vector::new(side * 0.09, 0.02);
                let (finger, _) = world.insert(
                    RigidBodyBuilder::dynamic()
                        .translation(Vector::new(ROBOT_START[0], ROBOT_START[1]) + root)
                        .rotation(open)
                        .can_sleep(false),
                    collider(finger_part(side, false), FINGER_FRICTION).mass(1.0 / 16.0).collision_groups(robot_groups),
                );
                world.colliders.insert_with_parent(
                    collider(finger_part(side, true), FINGER_FRICTION).mass(1.0 / 16.0).collision_groups(robot_groups),
                    finger,
                    &mut world.bodies,
                );
                let limits = if side < 0.0 { [0.0, FINGER_TRAVEL] } else { [-FINGER_TRAVEL, 0.0] };
                let joint = RevoluteJointBuilder::new()
                    .local_anchor1(root)
                    .local_anchor2(Vector::ZERO)
                    .limits(limits)
                    .motor_model(MotorModel::ForceBased)
                    .motor_velocity(0.0, FINGER_DAMPING)
                    .motor_max_force(FINGER_TORQUE)
                    .contacts_enabled(false);
                let joint = world.insert_impulse_joint(robot, finger, joint);
                fingers.push((finger, joint));
            }
        }
        let h = DEBRIS_HALF;
        let debris = layout.debris.map(|p| {
            let (d, _) = world.insert(
                RigidBodyBuilder::dynamic().translation(Vector::new(p[0], p[1])).can_sleep(false),
                collider(ColliderBuilder::cuboid(h, h), ROBOT_FRICTION).mass(DEBRIS_MASS),
            );
            d
        });
        self.world = world;
        self.robot = robot;
        self.fingers = fingers;
        self.debris = debris;
        self.solved = false;
        self.observe()
    }

    /// The robot's position and heading (0: facing +y; counter-clockwise positive).
    pub fn robot(&self) -> ([f32; 2], f32) {
        let b = &self.world.bodies[self.robot];
        ([b.translation().x, b.translation().y], b.rotation().angle())
    }

    /// Debris `i`'s centre and heading.
    pub fn debris(&self, i: usize) -> ([f32; 2], f32) {
        let b = &self.world.bodies[self.debris[i]];
        ([b.translation().x, b.translation().y], b.rotation().angle())
    }

    /// The gripper's fingers as world-space polygons (none for the sticks), for drawing.
    pub fn finger_polygons(&self) -> Vec<Vec<[f32; 2]>> {
        let mut out = Vec::new();
        for &(finger, _) in &self.fingers {
            for &c in self.world.bodies[finger].colliders() {
                if let Some(poly) = self.world.colliders[c].shape().as_convex_polygon() {
                    let pose = self.world.colliders[c].position();
                    out.push(
                        poly.points()
                            .iter()
                            .map(|p| {
                                let w = pose * *p;
                                [w.x, w.y]
                            })
                            .collect(),
                    );
                }
            }
        }
        out
    }

    /// The gripper's opening in [0, 1] (1 open); 0 for the sticks.
    pub fn finger_width(&self) -> f32 {
        if self.fingers.len() < 2 {
            return 0.0;
        }
        let rel = |i: usize| self.finger_angle(i);
        ((rel(0) - rel(1)) / (2.0 * FINGER_TRAVEL)).clamp(0.0, 1.0)
    }

    /// Finger `i`'s angle relative to the robot body.
    fn finger_angle(&self, i: usize) -> f32 {
        let body = self.world.bodies[self.robot].rotation().angle();
        wrap_angle(self.world.bodies[self.fingers[i].0].rotation().angle() - body)
    }

    /// How many debris lie wholly inside the goal band.
    pub fn in_goal(&self) -> usize {
        (0..DEBRIS).filter(|&i| in_goal(self.debris(i))).count()
    }

    /// Teleports debris `i` (an intervention): it comes to rest at `xy`, clamped into the arena.
    pub fn place_debris(&mut self, i: usize, xy: [f32; 2]) {
        let b = ARENA_HALF - DEBRIS_HALF;
        let body = &mut self.world.bodies[self.debris[i]];
        body.set_translation(Vector::new(xy[0].clamp(-b, b), xy[1].clamp(-b, b)), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(0.0, true);
    }

    /// Applies a person's intervention to a debris.
    pub fn intervene(&mut self, i: usize, iv: &Intervention) -> Result<(), EnvError> {
        iv.check()?;
        match iv {
            Intervention::Place { xy, .. } => self.place_debris(i, *xy),
            Intervention::Impulse { impulse, .. } => {
                self.world.bodies[self.debris[i]].apply_impulse(Vector::new(impulse[0], impulse[1]), true)
            }
        }
        Ok(())
    }

    /// The current observation.
    pub fn observe(&self) -> Vec<f32> {
        let ([rx, ry], th) = self.robot();
        let d: [[f32; 2]; DEBRIS] = std::array::from_fn(|i| self.debris(i).0);
        let mut obs = Vec::with_capacity(self.embodiment.obs_dim());
        obs.extend([rx, ry]);
        d.iter().for_each(|p| obs.extend(p));
        obs.extend([libm::cosf(th), libm::sinf(th)]);
        obs.extend(d.map(|p| libm::hypotf(p[0] - rx, p[1] - ry) / D_MAX));
        obs.extend(d.map(|p| (1.0 - p[1]).abs() / D_MAX));
        if self.embodiment == Embodiment::Gripper {
            obs.push(self.finger_width());
        }
        let space = &self.spec.observation;
        obs.iter_mut().zip(space.low.iter().zip(&space.high)).for_each(|(x, (lo, hi))| *x = x.clamp(*lo, *hi));
        obs
    }

    /// One sub-step's drive: the capped force and torque that would bring the robot to the
    /// commanded velocity, and the debris' capped ground friction.
    fn apply_forces(&mut self, speed: f32, spin: f32, dt: f32) {
        let bodies = &mut self.world.bodies;
        // The drive moves the gripper's fingers with the disc.
        let fingers: f32 = self.fingers.iter().map(|f| bodies[f.0].mass()).sum();
        let robot = &mut bodies[self.robot];
        let th = robot.rotation().angle();
        let want = Vector::new(-libm::sinf(th), libm::cosf(th)) * speed;
        let mass = robot.mass() + fingers;
        let force = cap((want - robot.linvel()) * (mass / dt), DRIVE_FORCE);
        let inertia = 1.0 / robot.mass_properties().effective_world_inv_inertia.max(1e-9);
        let torque = ((spin - robot.angvel()) * inertia / dt).clamp(-DRIVE_TORQUE, DRIVE_TORQUE);
        robot.reset_forces(true);
        robot.reset_torques(true);
        robot.add_force(force, true);
        robot.add_torque(torque, true);
        for &d in &self.debris {
            let b = &mut bodies[d];
            let inertia = 1.0 / b.mass_properties().effective_world_inv_inertia.max(1e-9);
            let stop = cap(-b.linvel() * (DEBRIS_MASS / dt), DEBRIS_FORCE);
            let stop_turn = (-b.angvel() * inertia / dt).clamp(-DEBRIS_TORQUE, DEBRIS_TORQUE);
            b.reset_forces(true);
            b.reset_torques(true);
            b.add_force(stop, true);
            b.add_torque(stop_turn, true);
        }
    }

    /// Drives each finger's relative angle toward its opening `target_open` (π/8 open … 0 closed).
    fn drive_fingers(&mut self, target_open: f32) {
        for i in 0..self.fingers.len() {
            // Left (i = 0) opens toward +π/8, right toward −π/8.
            let side = if i == 0 { 1.0 } else { -1.0 };
            let rel = self.finger_angle(i);
            let rate = (FINGER_GAIN * (side * target_open - rel)).clamp(-FINGER_RATE, FINGER_RATE);
            if let Some(j) = self.world.impulse_joints.get_mut(self.fingers[i].1, true) {
                j.data.set_motor_velocity(JointAxis::AngX, rate, FINGER_DAMPING);
            }
        }
    }
}

/// Whether a debris with this centre and heading lies wholly above [`GOAL_BOTTOM`].
pub fn in_goal((p, th): ([f32; 2], f32)) -> bool {
    let reach = DEBRIS_HALF * (libm::fabsf(libm::cosf(th)) + libm::fabsf(libm::sinf(th)));
    p[1] - reach >= GOAL_BOTTOM
}

impl Env for Sweep {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.reset_to(&SweepLayout::sample(seed))
    }

    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        let (speed, turn, close) = if self.embodiment == Embodiment::Gripper {
            let a: [f32; 3] = checked_action(action)?;
            (a[0], a[1], a[2])
        } else {
            let a: [f32; 2] = checked_action(action)?;
            (a[0], a[1], 0.0)
        };
        let speed = speed.clamp(-MAX_SPEED, MAX_SPEED);
        let dt = self.world.integration_parameters.dt;
        // x-magical sets the control body `turn` radians ahead and closes the gap in one
        // sub-step, capped at the gear joint's bias: a spin of turn/dt, at most 2.5 rad/s.
        let spin = (turn.clamp(-MAX_TURN, MAX_TURN) / dt).clamp(-DRIVE_SPIN, DRIVE_SPIN);
        // Positive commands close: fully open at ≤ 0, fully closed at ≥ π/8.
        let open = (FINGER_TRAVEL - close).clamp(0.0, FINGER_TRAVEL);
        for _ in 0..self.substeps {
            self.apply_forces(speed, spin, dt);
            self.drive_fingers(open);
            self.world.step();
        }
        let swept = self.in_goal();
        let score = swept as f32 / DEBRIS as f32;
        self.solved |= swept == DEBRIS;
        Ok(StepResult::task(self.observe(), score, self.solved))
    }
}

fn collider(b: ColliderBuilder, friction: f32) -> ColliderBuilder {
    b.friction(friction).friction_combine_rule(CoefficientCombineRule::Multiply).restitution(0.0)
}

/// One of a finger's two convex parts in the finger's frame (its root at the origin, closed
/// position): the upper arm 0.05 × 0.22 along +y, or the forearm 0.05 × 0.14 hinged at the upper
/// arm's outer top corner and tilted π/8 inward. `side` is −1 for the left finger.
fn finger_part(side: f32, forearm: bool) -> ColliderBuilder {
    let pts: Vec<[f32; 2]> = if forearm {
        vec![[0.0748, 0.3302], [0.0286, 0.3493], [-0.025, 0.22], [0.0212, 0.2009]]
    } else {
        vec![[-0.025, 0.0], [0.025, 0.0], [0.025, 0.22], [-0.025, 0.22]]
    };
    // The forearm's vertices are the left finger's; the right one is its mirror image.
    let pts: Vec<Vector> = pts.iter().map(|p| Vector::new(-side * p[0], p[1])).collect();
    ColliderBuilder::convex_hull(&pts).expect("a finger part is a convex quadrilateral")
}

fn cap(v: Vector, most: f32) -> Vector {
    let n = v.length();
    if n > most { v * (most / n) } else { v }
}

/// An angle in (−π, π] (exact for angles already in it).
pub fn wrap_angle(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    let r = a - t * libm::floorf((a + std::f32::consts::PI) / t);
    if r <= -std::f32::consts::PI { r + t } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(e: Embodiment) -> Sweep {
        let mut env = Sweep::new(e);
        // Debris out of the way, low in the corners.
        env.reset_to(&SweepLayout { debris: [[-0.9, -0.9], [0.9, -0.9], [0.9, 0.3]] });
        env
    }

    #[test]
    fn the_drive_reaches_its_speed_and_spin_limits() {
        let mut e = env(Embodiment::Shortstick);
        for _ in 0..8 {
            e.step(&[1.0, 0.0]).unwrap();
        }
        let y0 = e.robot().0[1];
        e.step(&[1.0, 0.0]).unwrap();
        // 0.8 units/s for 0.125 s, forward = +y at heading 0.
        let dy = e.robot().0[1] - y0;
        assert!((dy - 0.1).abs() < 0.005, "{dy}");
        let th0 = e.robot().1;
        e.step(&[0.0, 1.0]).unwrap();
        e.step(&[0.0, 1.0]).unwrap();
        let turned = e.robot().1 - th0;
        // Up to 2.5 rad/s, counter-clockwise for a positive turn.
        assert!(turned > 0.4 && turned <= 2.0 * 2.5 * 0.125 + 1e-3, "{turned}");
    }

    #[test]
    fn a_pushed_debris_stops_when_the_push_stops() {
        let mut e = env(Embodiment::Shortstick);
        e.place_debris(0, [0.0, -0.3]);
        for _ in 0..6 {
            e.step(&[1.0, 0.0]).unwrap();
        }
        let moved = e.debris(0).0[1];
        assert!(moved > -0.3 + 0.05, "pushed: {moved}");
        for _ in 0..3 {
            e.step(&[-1.0, 0.0]).unwrap();
        }
        let a = e.debris(0).0;
        e.step(&[-1.0, 0.0]).unwrap();
        let b = e.debris(0).0;
        assert!(libm::hypotf(b[0] - a[0], b[1] - a[1]) < 1e-3, "{a:?} → {b:?}");
    }

    #[test]
    fn the_gripper_closes_and_opens_its_fingers() {
        let mut e = env(Embodiment::Gripper);
        assert!((e.finger_width() - 1.0).abs() < 0.02, "{}", e.finger_width());
        assert_eq!(e.observe().len(), 17);
        for _ in 0..4 {
            e.step(&[0.0, 0.0, 1.0]).unwrap();
        }
        assert!(e.finger_width() < 0.05, "closed: {}", e.finger_width());
        for _ in 0..4 {
            e.step(&[0.0, 0.0, -1.0]).unwrap();
        }
        assert!(e.finger_width() > 0.95, "open: {}", e.finger_width());
    }

    #[test]
    fn the_gripper_fingers_hold_against_a_push_below_their_torque_cap() {
        let mut e = env(Embodiment::Gripper);
        // A closing push of half the motor's cap on the open left finger; rapier keeps a body's
        // user torque across steps until it is reset.
        let finger = e.fingers[0].0;
        e.world.bodies[finger].add_torque(-0.5 * FINGER_TORQUE, true);
        for _ in 0..4 {
            e.step(&[0.0, 0.0, -1.0]).unwrap();
        }
        assert!(e.finger_width() > 0.9, "pushed closed: {}", e.finger_width());
    }

    #[test]
    fn debris_count_once_wholly_inside_the_band() {
        assert!(in_goal(([0.0, 0.87], 0.0)));
        assert!(!in_goal(([0.0, 0.86], 0.0)));
        // Turned 45°, its box reaches 0.153 down.
        assert!(!in_goal(([0.0, 0.9], std::f32::consts::FRAC_PI_4)));
        let mut e = env(Embodiment::Longstick);
        e.place_debris(0, [0.0, 0.95]);
        e.place_debris(1, [-0.5, 0.95]);
        e.place_debris(2, [0.5, 0.95]);
        let r = e.step(&[0.0, 0.0]).unwrap();
        assert!(r.info.success && r.reward == 1.0);
    }

    #[test]
    fn test_layouts_share_one_row_on_distinct_slots() {
        for seed in 0..32 {
            let l = SweepLayout::sample(seed);
            assert!(l.debris.iter().all(|d| d[1] == l.debris[0][1] && (-0.1..0.5).contains(&d[1])));
            let mut xs: Vec<f32> = l.debris.iter().map(|d| d[0]).collect();
            xs.sort_by(f32::total_cmp);
            xs.dedup();
            assert_eq!(xs.len(), 3);
        }
    }
}
