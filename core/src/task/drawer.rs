//! Open Drawer as tasks (reference §2.4): procedural cabinets from a training generator, cabinets
//! from held-out generator families, the two-drawer test with its re-plans, and custom cabinets.

use rand::RngExt;
use serde::Deserialize;

use super::{TaskEnv, TaskError, TaskInfo};
use crate::env::drawer::{Cabinet, CabinetError, DrawerConfig, DrawerLayout, DrawerSpec, Handle, OpenDrawer};
use crate::env::{Env, EnvError, EnvSpec, Intervention, StepResult, TimeLimit};
use crate::plan::drawer::{self as drawer_plan, DrawerScene};
use crate::plan::{PlanConfig, PlanError};
use crate::reward::RewardConfig;

/// Which cabinets a drawer task draws.
#[derive(Clone, Debug, PartialEq)]
pub enum DrawerBuild {
    /// `drawer-train`: the training generator (bar and knob handles).
    Train,
    /// `drawer-unseen`: held-out generator families (lips, thicker bars, taller knobs, wider
    /// and deeper cabinets) the training generator never draws.
    Unseen,
    /// `drawer-two`: two drawers of a 2–3 drawer training cabinet, top one first, re-planning
    /// when one is open.
    Two,
    /// `drawer-custom:{…}`: one given cabinet and target.
    Custom(CustomCabinet),
}

/// A cabinet given as JSON, and the drawer to open.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomCabinet {
    /// The cabinet.
    pub cabinet: Cabinet,
    /// The drawer to open (0 = the bottom one).
    #[serde(default)]
    pub target: usize,
}

/// Episode length of the single-drawer tasks, in env steps (the reference's 200).
pub const MAX_STEPS: usize = 200;
/// Episode length of the two-drawer test (the reference's 2000).
pub const TWO_STEPS: usize = 2000;

/// A drawer task: the physics env, its build, and the move-away of the episode's plans.
pub struct DrawerTask {
    env: TimeLimit<OpenDrawer>,
    info: TaskInfo,
    build: DrawerBuild,
    /// Where the hand goes after releasing, relative to the release (drawn per episode).
    away: [f32; 3],
}

/// `drawer-train`, `drawer-unseen`, `drawer-two`, `drawer-custom:{"cabinet": {…}, "target": i}`.
pub fn parse(id: &str) -> Option<Result<DrawerBuild, TaskError>> {
    let rest = id.strip_prefix("drawer-")?;
    match rest {
        "train" => Some(Ok(DrawerBuild::Train)),
        "unseen" => Some(Ok(DrawerBuild::Unseen)),
        "two" => Some(Ok(DrawerBuild::Two)),
        _ => {
            let json = rest.strip_prefix("custom:")?;
            let custom = serde_json::from_str::<CustomCabinet>(json)
                .map_err(|e| {
                    TaskError::Layout(format!("a custom cabinet is {{\"cabinet\": {{…}}, \"target\": i}}: {e}"))
                })
                .and_then(|c| {
                    c.cabinet.check(&DrawerConfig::default()).map_err(|e| TaskError::Layout(e.to_string()))?;
                    if c.target >= c.cabinet.drawers.len() {
                        let e = CabinetError::Target(c.target, c.cabinet.drawers.len());
                        return Err(TaskError::Layout(e.to_string()));
                    }
                    Ok(c)
                });
            Some(custom.map(DrawerBuild::Custom))
        }
    }
}

impl DrawerTask {
    /// The task for `build`.
    pub fn new(build: DrawerBuild) -> Self {
        let (id, description, max_steps) = match &build {
            DrawerBuild::Train => {
                ("drawer-train".to_string(), "Open one drawer of a cabinet (training task)".to_string(), MAX_STEPS)
            }
            DrawerBuild::Unseen => (
                "drawer-unseen".to_string(),
                "Open one drawer of a cabinet whose handle and proportions training never drew".to_string(),
                MAX_STEPS,
            ),
            DrawerBuild::Two => {
                ("drawer-two".to_string(), "Open two drawers, re-planning when one is open".to_string(), TWO_STEPS)
            }
            DrawerBuild::Custom(c) => (
                format!(
                    "drawer-custom:{}",
                    serde_json::to_string(&c.cabinet)
                        .map(|j| format!("{{\"cabinet\":{j},\"target\":{}}}", c.target))
                        .unwrap_or_default()
                ),
                format!("Open drawer {} of a custom cabinet", c.target),
                MAX_STEPS,
            ),
        };
        let info = TaskInfo {
            id,
            description,
            max_steps,
            layout: drawer_plan::layout(),
            plan: PlanConfig { epsilon: 0.05, stride: 2, max_len: 32 },
            reward: RewardConfig {
                eps_agent: 0.1,
                eps_world: 0.1,
                max_skip: 15,
                w: 30.0,
                end_bonus: 10.0,
                end_window: 1,
                task_weight: 0.02,
                mode: crate::reward::RewardMode::Trajectory,
            },
            sub_goal_ahead: 10,
            replan_after: MAX_STEPS,
            goal_dim: 6,
            plan_variants: 1,
        };
        let cfg = DrawerConfig::default();
        let first = sample(&build, 0, &cfg).0;
        Self { env: TimeLimit::new(OpenDrawer::new(cfg, first), max_steps), info, build, away: [0.0; 3] }
    }

    /// The underlying physics env.
    pub fn env(&self) -> &OpenDrawer {
        self.env.inner()
    }

    fn scene_for_plan(&self) -> DrawerScene {
        let e = self.env();
        let t = e.target();
        DrawerScene {
            hand: e.hand(),
            aabb: e.handle_aabb(t),
            open: e.opening(t),
            range: e.layout().cabinet.drawers[t].range,
            away: self.away,
            end_at_start: self.build == DrawerBuild::Two,
        }
    }
}

/// The episode of `seed`: its layout and the plans' move-away.
fn sample(build: &DrawerBuild, seed: u64, cfg: &DrawerConfig) -> (DrawerLayout, [f32; 3]) {
    let mut rng = crate::rng(seed);
    let mut u = |lo: f32, hi: f32| rng.random_range(lo..=hi);
    let hand = [u(-0.6, -0.4), u(-0.25, 0.25), u(0.2, 0.5)];
    // The reference's move-away: U(0, 1)³ · 0.25, its x negated (away from the cabinet).
    let away = [-0.25 * u(0.0, 1.0), 0.25 * u(0.0, 1.0), 0.25 * u(0.0, 1.0)];
    let (cabinet, targets) = match build {
        DrawerBuild::Custom(c) => (c.cabinet.clone(), vec![c.target]),
        DrawerBuild::Two => {
            let n = 2 + u(0.0, 1.999) as usize;
            let cabinet = generate(&mut u, n, false, cfg);
            let n = cabinet.drawers.len();
            // The reference re-plans to the last drawer not yet open: the top one first.
            let second = u(0.0, (n - 1) as f32 - 0.001) as usize;
            (cabinet, vec![n - 1, second])
        }
        DrawerBuild::Train | DrawerBuild::Unseen => {
            let n = 1 + u(0.0, 2.999) as usize;
            let cabinet = generate(&mut u, n, *build == DrawerBuild::Unseen, cfg);
            let target = u(0.0, n as f32 - 0.001) as usize;
            (cabinet, vec![target])
        }
    };
    let open = vec![0.0; cabinet.drawers.len()];
    (DrawerLayout { cabinet, targets, hand, open }, away)
}

/// A cabinet of `n` drawers from the training generator, or from the held-out families.
fn generate(u: &mut impl FnMut(f32, f32) -> f32, n: usize, unseen: bool, cfg: &DrawerConfig) -> Cabinet {
    let (width, depth) = if unseen { (u(0.6, 0.8), u(0.45, 0.55)) } else { (u(0.4, 0.6), u(0.35, 0.45)) };
    let mut drawers = Vec::with_capacity(n);
    let mut bottom = 0.05;
    for _ in 0..n {
        let height = if unseen { u(0.18, 0.24) } else { u(0.12, 0.18) };
        let kind = u(0.0, 1.0);
        let handle = match (unseen, kind) {
            (false, k) if k < 0.5 => Handle::Bar {
                length: u(0.1, 0.2).min(width - 0.05),
                thickness: u(0.012, 0.02),
                standoff: u(0.02, 0.035),
            },
            (false, _) => Handle::Knob { width: u(0.025, 0.04), height: u(0.015, 0.025), depth: u(0.025, 0.035) },
            (true, k) if k < 0.5 => {
                Handle::Lip { length: u(0.2, 0.4), thickness: u(0.008, 0.014), depth: u(0.02, 0.03) }
            }
            (true, k) if k < 0.75 => {
                Handle::Bar { length: u(0.2, 0.35), thickness: u(0.022, 0.028), standoff: u(0.04, 0.05) }
            }
            (true, _) => Handle::Knob { width: u(0.045, 0.06), height: u(0.028, 0.035), depth: u(0.035, 0.045) },
        };
        let handle_z = match handle {
            // An edge pull sits on the top edge of the front.
            Handle::Lip { thickness, .. } => height - thickness / 2.0 - 0.004,
            _ => height / 2.0 + u(-0.02, 0.02),
        };
        drawers.push(DrawerSpec {
            bottom,
            height,
            range: u(0.6, 0.8) * depth,
            handle,
            handle_z,
            friction: u(0.05, 0.15),
            damping: u(5.0, 20.0),
        });
        bottom += height + 0.01;
    }
    let cabinet = Cabinet { width, depth, height: bottom + 0.03, drawers };
    debug_assert!(cabinet.check(cfg).is_ok(), "{:?}", cabinet.check(cfg));
    cabinet
}

impl Env for DrawerTask {
    fn spec(&self) -> &EnvSpec {
        self.env.spec()
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        let (layout, away) = sample(&self.build, seed, self.env().config());
        self.away = away;
        self.env.inner_mut().set_next_layout(layout);
        self.env.reset(seed)
    }
    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        self.env.step(action)
    }
}

impl TaskEnv for DrawerTask {
    fn info(&self) -> &TaskInfo {
        &self.info
    }
    fn high_level_state(&self) -> Vec<f32> {
        let e = self.env();
        e.hand().iter().chain(&e.handle_aabb(e.target())).copied().collect()
    }
    /// The handle's AABB where the heuristic plan leaves it (pulled to about 0.95 of the range).
    fn goal(&self) -> Vec<f32> {
        match drawer_plan::open(&self.scene_for_plan()) {
            Ok(plan) => plan[plan.len() - 1][3..].to_vec(),
            Err(_) => self.high_level_state()[3..].to_vec(),
        }
    }
    fn plan(&self, _variant: usize) -> Result<Vec<Vec<f32>>, PlanError> {
        drawer_plan::open(&self.scene_for_plan())
    }
    fn plan_from_sketch(&self, _sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
        Err(PlanError::Settings("Open Drawer plans cannot be sketched in 2-D; use the heuristic plan".into()))
    }
    fn scene(&self) -> serde_json::Value {
        let e = self.env();
        let cfg = e.config();
        let mut scene = self.scene_dynamic();
        let cabinet = &e.layout().cabinet;
        scene["carcass"] =
            serde_json::json!({ "width": cabinet.width, "depth": cabinet.depth, "height": cabinet.height });
        let drawers: Vec<serde_json::Value> = (0..e.drawers())
            .map(|i| {
                let (origin, boxes) = e.drawer_shape(i);
                serde_json::json!({ "origin": origin, "boxes": boxes, "handle": cabinet.drawers[i].handle.kind() })
            })
            .collect();
        scene["drawers"] = drawers.into();
        scene["panel"] = cfg.panel.into();
        scene["pad_half"] = serde_json::json!(cfg.pad_half);
        scene["targets"] = serde_json::json!(e.layout().targets);
        scene
    }
    fn scene_dynamic(&self) -> serde_json::Value {
        let e = self.env();
        let open: Vec<f32> = (0..e.drawers()).map(|i| e.opening(i)).collect();
        serde_json::json!({
            "kind": "drawer",
            "hand": e.hand(),
            "agent": e.hand(),
            "openings": e.openings(),
            "open": open,
            "target": e.target(),
            "aabb": e.handle_aabb(e.target()),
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
    /// `place` on `drawer<i>` slides that drawer so that its front is at x = `xy[0]` (−opening;
    /// 0 is shut), clamped to its range: a person pushing it shut, or pulling it out.
    fn intervene(&mut self, iv: &Intervention) -> Result<(), EnvError> {
        iv.check()?;
        let e = self.env.inner_mut();
        let i = super::indexed_body(iv, "drawer", e.drawers())?;
        match iv {
            Intervention::Place { xy, .. } => e.set_opening(i, -xy[0]),
            Intervention::Impulse { impulse, .. } => {
                let open = e.opening(i) - impulse[0].clamp(-1.0, 1.0) * 0.1;
                e.set_opening(i, open);
            }
        }
        Ok(())
    }
    /// The two-drawer test: once the target drawer is open, the next one becomes the target and
    /// the wrapper installs a plan for it (the reference's `need_replan`).
    fn advance_part(&mut self, _plan_end: &[f32]) -> bool {
        let e = self.env.inner_mut();
        if !e.is_open(e.target()) {
            return false;
        }
        e.next_target()
    }
    fn part(&self) -> usize {
        self.env().layout().targets.iter().position(|&t| t == self.env().target()).unwrap_or(0)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::check::check_env;

    #[test]
    fn the_drawer_tasks_pass_check_env() {
        for id in ["drawer-train", "drawer-unseen", "drawer-two"] {
            let mut task = crate::task::make(id).unwrap();
            check_env(task.as_mut(), 3, 2100).unwrap_or_else(|e| panic!("{id}: {e}"));
        }
    }

    #[test]
    fn generated_cabinets_pass_their_checks_and_the_families_differ() {
        let cfg = DrawerConfig::default();
        let mut kinds = [std::collections::BTreeSet::new(), std::collections::BTreeSet::new()];
        for seed in 0..200 {
            for (k, build) in [DrawerBuild::Train, DrawerBuild::Unseen].iter().enumerate() {
                let (layout, _) = sample(build, seed, &cfg);
                layout.cabinet.check(&cfg).unwrap();
                kinds[k].extend(layout.cabinet.drawers.iter().map(|d| d.handle.kind()));
            }
        }
        assert_eq!(kinds[0], ["bar", "knob"].into_iter().collect());
        assert!(kinds[1].contains("lip"), "unseen cabinets have edge pulls");
    }

    /// The oracle's episode on drawer-train seed 7, as `tr2 rollout --task drawer-train --seed 7`
    /// reports it: a change to the env, the planner or the oracle shows here.
    const GOLDEN_ORACLE: &str = "0292a6a1d980b87bec14c0cb0b0a1149568a2e3ed81c6d9cc6ec77f57ad60a43";

    #[test]
    fn golden_digest_of_the_oracle_episode() {
        let r = crate::rollout::oracle_episode("drawer-train", &Default::default(), 7).unwrap();
        assert!(r.success);
        assert_eq!(r.digest, GOLDEN_ORACLE, "{r:?}");
    }

    #[test]
    fn custom_cabinets_are_tasks_and_bad_ones_are_refused() {
        let ok = r#"drawer-custom:{"cabinet": {"width": 0.5, "depth": 0.4, "height": 0.3, "drawers": [{"bottom": 0.05, "height": 0.2, "range": 0.3, "handle": {"kind": "bar", "length": 0.2, "thickness": 0.02, "standoff": 0.03}, "handle_z": 0.1, "friction": 0.1, "damping": 10.0}]}}"#;
        let task = crate::task::make(ok).unwrap();
        assert_eq!(task.info().max_steps, MAX_STEPS);
        for bad in [
            ok.replace("\"width\": 0.5", "\"width\": 0.0"),
            ok.replace("]}}", "]}, \"target\": 3}"),
            ok.replace("\"height\": 0.2", "\"height\": NaN"),
            "drawer-custom:{".to_string(),
        ] {
            assert!(matches!(crate::task::make(&bad), Err(TaskError::Layout(_))), "{bad}");
        }
    }
}
