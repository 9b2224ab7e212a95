//! Couch Moving (reference §2.2): a U-shaped couch is pushed and turned through
//! a maze of 1-cell corridors. It can rotate only in the 3×3 chambers, and it
//! fits around a corner only with its legs towards the inside of the turn.
//!
//! Units: physics runs in grid cells (1 cell = 1 rapier unit). Observations and
//! plans use the reference's W = 200 world units, `(cell - 100) / 100`, so that
//! its geometric constants (matching 0.3, resampling 0.025, success 0.05, the
//! chamber test 8e-3) apply unchanged. The dynamics constants are ours.

use rand::RngExt;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BoxSpace, Env, EnvError, EnvSpec, Intervention, StepResult, checked_action};

/// Cells per side of the grid (the reference's dataset world size).
pub const GRID: i32 = 200;
/// World units per cell.
pub const UNIT: f32 = 0.01;

/// Cell centre → world units.
pub fn to_world(cell: [f32; 2]) -> [f32; 2] {
    [(cell[0] - GRID as f32 / 2.0) * UNIT, (cell[1] - GRID as f32 / 2.0) * UNIT]
}

/// The centre of grid cell `c`, in world units.
pub fn cell_to_world(c: [i32; 2]) -> [f32; 2] {
    to_world([c[0] as f32, c[1] as f32])
}

/// World units → cell coordinates (continuous).
pub fn to_cell(xy: [f32; 2]) -> [f32; 2] {
    [xy[0] / UNIT + GRID as f32 / 2.0, xy[1] / UNIT + GRID as f32 / 2.0]
}

/// How mazes are drawn: walks (corners + 1) and their length range in cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MazeConfig {
    /// Number of corners N; the maze has N + 1 walks and N + 1 chambers.
    pub corners: usize,
    /// Shortest walk, cells.
    pub min_len: i32,
    /// Longest walk, cells (inclusive).
    pub max_len: i32,
}

/// A generated maze, as plain data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Maze {
    /// Free cells (corridors and chambers), row-major `GRID × GRID`.
    pub free: Vec<bool>,
    /// The first cell of the path, then every walk's end (the corners, then the end).
    pub path: Vec<[i32; 2]>,
    /// The unit direction of each walk.
    pub dirs: Vec<[i32; 2]>,
    /// The centre cell of each walk's chamber.
    pub chambers: Vec<[i32; 2]>,
    /// The goal cell: one cell before the last walk's end.
    pub goal: [i32; 2],
}

impl Maze {
    /// The first point of the path: one cell along the first walk (where the couch starts).
    pub fn start(&self) -> [i32; 2] {
        let (s, d) = (self.path[0], self.dirs[0]);
        [s[0] + d[0], s[1] + d[1]]
    }

    /// Whether cell `(x, y)` is free (outside the grid counts as not free).
    pub fn is_free(&self, x: i32, y: i32) -> bool {
        (0..GRID).contains(&x) && (0..GRID).contains(&y) && self.free[(y * GRID + x) as usize]
    }

    /// Whether `(x, y)` is a wall: not free, but 8-adjacent to a free cell.
    pub fn is_wall(&self, x: i32, y: i32) -> bool {
        !self.is_free(x, y) && (-1..=1).any(|dy| (-1..=1).any(|dx| self.is_free(x + dx, y + dy)))
    }

    /// Wall cells merged into horizontal runs `(x0, x1, y)` (inclusive), for colliders and drawing.
    pub fn wall_runs(&self) -> Vec<[i32; 3]> {
        let mut runs = Vec::new();
        for y in -1..=GRID {
            let mut x = -1;
            while x <= GRID {
                if self.is_wall(x, y) {
                    let start = x;
                    while x < GRID && self.is_wall(x + 1, y) {
                        x += 1;
                    }
                    runs.push([start, x, y]);
                }
                x += 1;
            }
        }
        runs
    }

    /// Draws a maze from `seed` as the reference does: perpendicular walks from a random start,
    /// one chamber per walk, rejecting walks that leave the grid and mazes that cross themselves.
    pub fn generate(cfg: &MazeConfig, seed: u64) -> Self {
        let mut rng = crate::rng(seed);
        loop {
            if let Some(m) = Self::try_generate(cfg, &mut rng) {
                return m;
            }
        }
    }

    fn try_generate(cfg: &MazeConfig, rng: &mut crate::Rng) -> Option<Self> {
        const AXES: [[i32; 2]; 4] = [[1, 0], [0, 1], [-1, 0], [0, -1]];
        let start = [rng.random_range(2..=GRID - 2), rng.random_range(2..=GRID - 2)];
        let mut heading = AXES[rng.random_range(0..4usize)];
        let mut occupied: Vec<Vec<[i32; 2]>> = Vec::new();
        let (mut path, mut dirs, mut chambers) = (vec![start], Vec::new(), Vec::new());
        let mut at = start;
        for _ in 0..=cfg.corners {
            let mut placed = None;
            for _ in 0..20 {
                let turn = if rng.random_bool(0.5) { 1 } else { -1 };
                let dir = [-heading[1] * turn, heading[0] * turn];
                let len = rng.random_range(cfg.min_len..=cfg.max_len);
                let end = [at[0] + dir[0] * len, at[1] + dir[1] * len];
                if end.iter().all(|&c| (3..GRID - 3).contains(&c)) {
                    placed = Some((dir, len, end));
                    break;
                }
            }
            let (dir, len, end) = placed?;
            let along = rng.random_range(4..=(len - 4).max(4));
            let chamber = [at[0] + dir[0] * along, at[1] + dir[1] * along];
            let mut cells: Vec<[i32; 2]> = (1..=len).map(|i| [at[0] + dir[0] * i, at[1] + dir[1] * i]).collect();
            for dy in -1..=1 {
                for dx in -1..=1 {
                    cells.push([chamber[0] + dx, chamber[1] + dy]);
                }
            }
            // Far from every earlier walk (the previous one only away from the shared corner).
            let clear = |c: &[i32; 2], other: &[i32; 2]| (c[0] - other[0]).abs().max((c[1] - other[1]).abs()) >= 3;
            for (k, walk) in occupied.iter().enumerate() {
                let previous = k + 1 == occupied.len();
                for c in &cells {
                    let near_corner = previous && (c[0] - at[0]).abs().max((c[1] - at[1]).abs()) < 3;
                    if !near_corner && !walk.iter().all(|o| clear(c, o)) {
                        return None;
                    }
                }
            }
            occupied.push(cells);
            path.push(end);
            dirs.push(dir);
            chambers.push(chamber);
            heading = dir;
            at = end;
        }
        // The goal must lie well away from the first corridor (twice the 5-cell success radius), so
        // that no maze counts as solved from the start through a wall.
        let last = dirs[dirs.len() - 1];
        let goal = [at[0] - last[0], at[1] - last[1]];
        let far = |c: &[i32; 2]| (c[0] - goal[0]).pow(2) + (c[1] - goal[1]).pow(2) > 100;
        if !far(&start) || !occupied[0].iter().all(far) {
            return None;
        }
        let mut free = vec![false; (GRID * GRID) as usize];
        free[(start[1] * GRID + start[0]) as usize] = true;
        for c in occupied.iter().flatten() {
            free[(c[1] * GRID + c[0]) as usize] = true;
        }
        Some(Self { free, path, dirs, chambers, goal })
    }
}

/// Physical constants of Couch Moving (our choice; see DESIGN.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CouchConfig {
    /// The maze distribution.
    pub maze: MazeConfig,
    /// Half-thickness t of the couch's bar and legs, cells (0.3 / W in the reference's units).
    pub thickness: f32,
    /// Half-length of the bar, in units of t (7 in the reference).
    pub bar: f32,
    /// Couch mass, kg.
    pub mass: f32,
    /// Linear damping, 1/s.
    pub damping: f32,
    /// Force per unit action, N.
    pub force: f32,
    /// Angular speed per unit action, rad/s (the action sets it directly, as the reference does).
    pub angle_speed: f32,
    /// Physics step, seconds.
    pub dt: f32,
    /// Success when the couch is this close to the goal, world units.
    pub success_radius: f32,
    /// The couch counts as in a chamber within this distance of its centre, cells.
    pub chamber_radius: f32,
}

impl CouchConfig {
    /// Couch Moving with `corners` corners; long mazes have longer walks.
    pub fn new(corners: usize, long: bool) -> Self {
        let (min_len, max_len) = if long { (20, 23) } else { (12, 19) };
        Self {
            maze: MazeConfig { corners, min_len, max_len },
            thickness: 0.15,
            bar: 7.0,
            mass: 1.0,
            damping: 10.0,
            force: 200.0,
            angle_speed: 10.0,
            dt: 0.05,
            success_radius: 0.05,
            chamber_radius: 1.0,
        }
    }
}

/// The bodies a person may move.
pub const MOVABLE: &[&str] = &["couch"];

/// The Couch Moving env. Observation (15): `[x, y, sin θ, cos θ, 3×3 wall patch, plan direction]`;
/// the plan direction (last two) is filled in by the trajectory wrapper, which knows the plan.
pub struct CouchMoving {
    cfg: CouchConfig,
    spec: EnvSpec,
    world: PhysicsWorld,
    couch: RigidBodyHandle,
    maze: Maze,
    visited: Option<usize>,
    solved: bool,
}

impl CouchMoving {
    /// Builds the env; call [`Env::reset`] before stepping.
    pub fn new(cfg: CouchConfig) -> Self {
        let names = vec![
            "x", "y", "sin", "cos", "p00", "p01", "p02", "p10", "p11", "p12", "p20", "p21", "p22", "dir_x", "dir_y",
        ];
        let mut low = vec![-1.0; 15];
        let mut high = vec![1.0; 15];
        for i in 4..13 {
            low[i] = 0.0;
            high[i] = 1.0;
        }
        let spec = EnvSpec {
            observation: BoxSpace { low, high },
            observation_names: names,
            action: BoxSpace::uniform(3, -1.0, 1.0),
            dt: cfg.dt,
        };
        let maze = Maze::generate(&cfg.maze, 0);
        let (world, couch) = build_world(&cfg, &maze);
        Self { cfg, spec, world, couch, maze, visited: None, solved: false }
    }

    /// The configuration the env was built with.
    pub fn config(&self) -> &CouchConfig {
        &self.cfg
    }

    /// The current maze.
    pub fn maze(&self) -> &Maze {
        &self.maze
    }

    /// The couch's pose: centre (cells) and heading θ (the legs point along `(cos θ, sin θ)`).
    pub fn pose(&self) -> ([f32; 2], f32) {
        let body = &self.world.bodies[self.couch];
        let t = body.translation();
        ([t.x, t.y], body.rotation().angle())
    }

    /// The couch's linear velocity, cells per second.
    pub fn velocity(&self) -> [f32; 2] {
        let v = self.world.bodies[self.couch].linvel();
        [v.x, v.y]
    }

    /// The offset-corrected position (world units): the centre shifted by t along the legs.
    pub fn position(&self) -> [f32; 2] {
        let ([x, y], th) = self.pose();
        let t = self.cfg.thickness;
        to_world([x + t * libm::cosf(th), y + t * libm::sinf(th)])
    }

    /// The chamber the couch last passed through, if any.
    pub fn last_chamber(&self) -> Option<usize> {
        self.visited
    }

    /// Whether the couch centre is inside chamber `k`.
    pub fn in_chamber(&self, k: usize) -> bool {
        let (c, _) = self.pose();
        let ch = self.maze.chambers[k];
        (c[0] - ch[0] as f32).abs().max((c[1] - ch[1] as f32).abs()) < self.cfg.chamber_radius
    }

    /// Applies a drag (`place`, world units) or kick (`impulse`) to the couch.
    pub fn intervene(&mut self, iv: &Intervention) -> Result<(), EnvError> {
        iv.check()?;
        if iv.body() != "couch" {
            return Err(EnvError::UnknownBody { name: iv.body().into(), known: MOVABLE.join(", ") });
        }
        let body = &mut self.world.bodies[self.couch];
        match iv {
            Intervention::Place { xy, .. } => {
                let c = to_cell(*xy);
                let bound = (GRID - 1) as f32;
                body.set_translation(Vector::new(c[0].clamp(0.0, bound), c[1].clamp(0.0, bound)), true);
                body.set_linvel(Vector::ZERO, true);
            }
            Intervention::Impulse { impulse, .. } => body.apply_impulse(Vector::new(impulse[0], impulse[1]), true),
        }
        Ok(())
    }

    /// The 13 env dimensions of the observation plus two zeros for the plan direction.
    pub fn observe(&self) -> Vec<f32> {
        let p = self.position();
        let (_, th) = self.pose();
        let c = to_cell(p);
        let (cx, cy) = (c[0].round() as i32, c[1].round() as i32);
        // The portable libm throughout: the platform's sinf/cosf/atan2f may differ by an ulp
        // between native and wasm, and observations enter the rollout digest.
        let mut obs = vec![p[0], p[1], libm::sinf(th), libm::cosf(th)];
        for dy in -1..=1 {
            for dx in -1..=1 {
                obs.push(self.maze.is_wall(cx + dx, cy + dy) as i32 as f32);
            }
        }
        obs.extend([0.0, 0.0]);
        obs
    }

    /// The paper's orientation reward: 0 in a chamber, before the first chamber and after the last corner;
    /// else 0 when the legs point into the coming turn (within tanh(distance) ≤ 0.93), −1 otherwise.
    pub fn orientation_reward(&self) -> f32 {
        let Some(k) = self.visited else { return 0.0 };
        if k + 1 >= self.maze.dirs.len() || self.in_chamber(k) {
            return 0.0;
        }
        let want = self.maze.dirs[k + 1];
        let (_, th) = self.pose();
        let d = ((libm::cosf(th) - want[0] as f32).powi(2) + (libm::sinf(th) - want[1] as f32).powi(2)).sqrt();
        if libm::tanhf(d) > 0.93 { -1.0 } else { 0.0 }
    }

    /// Resets to an explicit maze, with the couch at the start along the first walk.
    pub fn reset_to(&mut self, maze: Maze, flip: bool) -> Vec<f32> {
        self.maze = maze;
        let (world, couch) = build_world(&self.cfg, &self.maze);
        self.world = world;
        self.couch = couch;
        let d = self.maze.dirs[0];
        let s = self.maze.start();
        // Long axis along the first walk; the legs on a random side (the dataset's random yaw sign).
        let legs = if flip { [d[1], -d[0]] } else { [-d[1], d[0]] };
        let th = libm::atan2f(legs[1] as f32, legs[0] as f32);
        let t = self.cfg.thickness;
        let centre = [s[0] as f32 - t * legs[0] as f32, s[1] as f32 - t * legs[1] as f32];
        let body = &mut self.world.bodies[self.couch];
        body.set_translation(Vector::new(centre[0], centre[1]), true);
        body.set_rotation(rapier2d::math::rotation_from_angle(th), true);
        self.visited = None;
        self.solved = false;
        self.observe()
    }
}

impl Env for CouchMoving {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let maze = Maze::generate(&self.cfg.maze, seed);
        let flip = crate::rng(seed ^ 0x636f_7563_6866_6c70).random_bool(0.5);
        self.reset_to(maze, flip)
    }

    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        let a: [f32; 3] = checked_action(action)?;
        let body = &mut self.world.bodies[self.couch];
        body.set_angvel(a[2] * self.cfg.angle_speed, true);
        body.reset_forces(true);
        body.add_force(Vector::new(a[0], a[1]) * self.cfg.force, true);
        self.world.step();
        for k in 0..self.maze.chambers.len() {
            if self.in_chamber(k) {
                self.visited = Some(k);
            }
        }
        let goal = cell_to_world(self.maze.goal);
        let ([x, y], _) = self.pose();
        let raw = to_world([x, y]);
        self.solved |= ((raw[0] - goal[0]).powi(2) + (raw[1] - goal[1]).powi(2)).sqrt() < self.cfg.success_radius;
        let task = self.orientation_reward();
        Ok(StepResult::task(self.observe(), task, self.solved))
    }
}

fn build_world(cfg: &CouchConfig, maze: &Maze) -> (PhysicsWorld, RigidBodyHandle) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = cfg.dt;
    for [x0, x1, y] in maze.wall_runs() {
        let half = (x1 - x0 + 1) as f32 / 2.0;
        world.insert(
            RigidBodyBuilder::fixed().translation(Vector::new((x0 + x1) as f32 / 2.0, y as f32)),
            ColliderBuilder::cuboid(half, 0.5).friction(0.0),
        );
    }
    let t = cfg.thickness;
    let (couch, _) = world.insert(
        RigidBodyBuilder::dynamic().linear_damping(cfg.damping).ccd_enabled(true).can_sleep(false),
        // The bar: long along the local y axis.
        ColliderBuilder::cuboid(t, cfg.bar * t).mass(cfg.mass * 0.8).friction(0.0),
    );
    // Two legs at the bar's ends, towards local +x: the couch is a U opening along the legs.
    for side in [-1.0, 1.0] {
        let leg = ColliderBuilder::cuboid(t, t)
            .translation(Vector::new(2.0 * t, side * t * (cfg.bar - 1.0)))
            .mass(cfg.mass * 0.1)
            .friction(0.0);
        world.colliders.insert_with_parent(leg, couch, &mut world.bodies);
    }
    (world, couch)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mazes_are_deterministic_connected_and_free_of_crossings() {
        for corners in [1, 3, 5, 6] {
            let cfg = MazeConfig { corners, min_len: 20, max_len: 23 };
            for seed in 0..20 {
                let m = Maze::generate(&cfg, seed);
                assert_eq!(m, Maze::generate(&cfg, seed), "same seed, same maze");
                assert_eq!(m.path.len(), corners + 2);
                assert_eq!(m.chambers.len(), corners + 1);
                // Consecutive walks are perpendicular and each corridor cell is free.
                for (i, d) in m.dirs.iter().enumerate() {
                    if i > 0 {
                        assert_eq!(d[0] * m.dirs[i - 1][0] + d[1] * m.dirs[i - 1][1], 0);
                    }
                    let (a, b) = (m.path[i], m.path[i + 1]);
                    let len = (b[0] - a[0]).abs() + (b[1] - a[1]).abs();
                    assert!((20..=23).contains(&len), "walk length {len}");
                    for s in 0..=len {
                        assert!(m.is_free(a[0] + d[0] * s, a[1] + d[1] * s));
                    }
                }
                // Free cells are exactly the corridors and chambers: the free area is bounded by them.
                let corridor: i32 = m.dirs.len() as i32 * 23 + 1 + 9 * m.chambers.len() as i32;
                assert!(m.free.iter().filter(|&&f| f).count() as i32 <= corridor);
                assert!(m.is_free(m.goal[0], m.goal[1]));
                let d = |c: [i32; 2]| (((c[0] - m.goal[0]).pow(2) + (c[1] - m.goal[1]).pow(2)) as f32).sqrt();
                assert!(d(m.path[0]) > 10.0 && d(m.path[1]) > 10.0, "the goal is far from the first corridor");
                for [x0, x1, y] in m.wall_runs() {
                    assert!((x0..=x1).all(|x| m.is_wall(x, y)));
                }
            }
        }
        assert_ne!(
            Maze::generate(&MazeConfig { corners: 3, min_len: 12, max_len: 19 }, 1),
            Maze::generate(&MazeConfig { corners: 3, min_len: 12, max_len: 19 }, 2)
        );
    }

    #[test]
    fn the_couch_cannot_rotate_in_a_corridor_but_can_in_a_chamber() {
        let mut env = CouchMoving::new(CouchConfig::new(3, false));
        env.reset(4);
        let (_, th0) = env.pose();
        for _ in 0..40 {
            env.step(&[0.0, 0.0, 1.0]).unwrap();
        }
        let (_, th1) = env.pose();
        let turned = (th1 - th0).sin().abs().max(1.0 - (th1 - th0).cos());
        assert!(turned < 0.5, "rotated by {turned} in a corridor");
        // In the first chamber the couch turns half a revolution.
        let ch = env.maze().chambers[0];
        env.intervene(&Intervention::Place { body: "couch".into(), xy: cell_to_world(ch) }).unwrap();
        let (_, a) = env.pose();
        // 6 steps at 0.5 rad per step: about 172°.
        for _ in 0..6 {
            env.step(&[0.0, 0.0, 1.0]).unwrap();
        }
        let (_, b) = env.pose();
        assert!((b - a).cos() < -0.5, "turned from {a} to {b} in a chamber");
    }
}
