//! X-Magical's SweepToTop as tasks, one per embodiment (`xmagical-<embodiment>`): one plan
//! family, four bodies (reference §2.5 and §8).

use rand::RngExt;

use super::{TaskEnv, TaskInfo, indexed_body};
use crate::env::xmagical::{self, DEBRIS, Embodiment, Sweep};
use crate::env::{Env, EnvError, EnvSpec, Intervention, StepResult, TimeLimit};
use crate::plan::{self, PlanConfig, PlanError};
use crate::reward::RewardConfig;

/// SweepToTop with one embodiment.
pub struct XMagicalTask {
    env: TimeLimit<Sweep>,
    info: TaskInfo,
    /// The order the episode's plans take the debris in (the reference shuffles it per plan).
    order: [usize; DEBRIS],
}

/// `xmagical-<embodiment>` → the embodiment.
pub fn parse(id: &str) -> Option<Embodiment> {
    Embodiment::from_name(id.strip_prefix("xmagical-")?)
}

impl XMagicalTask {
    /// The task for `embodiment`.
    pub fn new(embodiment: Embodiment) -> Self {
        let max_steps = embodiment.max_steps();
        let body = match embodiment.stick_width() {
            Some(w) => format!("a stick {:.1} r wide", w / xmagical::ROBOT_RADIUS),
            None => "a two-fingered gripper".to_string(),
        };
        let info = TaskInfo {
            id: format!("xmagical-{}", embodiment.name()),
            description: format!("X-Magical SweepToTop: sweep three debris into the top band with {body}"),
            max_steps,
            layout: plan::xmagical::layout(),
            // Reference §8: resampled at 0.1, every third state a token (skip 2), at most 48.
            plan: PlanConfig { epsilon: 0.1, stride: 3, max_len: 48 },
            reward: RewardConfig {
                eps_agent: 0.4,
                eps_world: 0.2,
                max_skip: 999,
                w: 30.0,
                end_bonus: 10.0,
                end_window: 1,
                task_weight: 0.2,
                mode: crate::reward::RewardMode::Trajectory,
            },
            sub_goal_ahead: 10,
            replan_after: max_steps,
            goal_dim: 2 * DEBRIS,
            plan_variants: 1,
        };
        Self { env: TimeLimit::new(Sweep::new(embodiment), max_steps), info, order: [0, 1, 2] }
    }

    /// The underlying physics env.
    pub fn env(&self) -> &Sweep {
        self.env.inner()
    }

    fn state(&self) -> ([f32; 2], [[f32; 2]; DEBRIS]) {
        let e = self.env();
        (e.robot().0, std::array::from_fn(|i| e.debris(i).0))
    }
}

impl Env for XMagicalTask {
    fn spec(&self) -> &EnvSpec {
        self.env.spec()
    }
    fn reset(&mut self, seed: u64) -> Vec<f32> {
        // Its own stream, so that the layout of a seed does not depend on the order.
        let mut rng = crate::rng(seed ^ 0x006f_7264_6572);
        let mut left = vec![0, 1, 2];
        self.order = std::array::from_fn(|_| left.remove(rng.random_range(0..left.len())));
        self.env.reset(seed)
    }
    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        self.env.step(action)
    }
}

impl TaskEnv for XMagicalTask {
    fn info(&self) -> &TaskInfo {
        &self.info
    }
    fn high_level_state(&self) -> Vec<f32> {
        let (agent, debris) = self.state();
        plan::xmagical::state(agent, &debris)
    }
    /// The reference's matching (`lcs_dense2`, what every released X-Magical command trains
    /// with): a debris already in the band counts as lying where the plan leaves it, so where in
    /// the band a push left it does not discount the rest of the plan.
    fn matched_state(&self, plan_end: &[f32]) -> Vec<f32> {
        let mut s = self.high_level_state();
        for i in (0..DEBRIS).filter(|&i| xmagical::in_goal(self.env().debris(i))) {
            s[2 + 2 * i..4 + 2 * i].copy_from_slice(&plan_end[2 + 2 * i..4 + 2 * i]);
        }
        s
    }
    /// Each debris' spot in the band above where it lies (what the GC baseline is given).
    fn goal(&self) -> Vec<f32> {
        let (_, debris) = self.state();
        debris.iter().flat_map(|d| [d[0], 1.0]).collect()
    }
    fn plan(&self, _variant: usize) -> Result<Vec<Vec<f32>>, PlanError> {
        let (agent, debris) = self.state();
        plan::xmagical::heuristic(agent, debris, self.order)
    }
    fn plan_from_sketch(&self, sketch: &[[f32; 2]]) -> Result<Vec<Vec<f32>>, PlanError> {
        let (agent, debris) = self.state();
        plan::xmagical::from_sketch(agent, debris, sketch)
    }
    fn scene(&self) -> serde_json::Value {
        let mut scene = self.scene_dynamic();
        let e = self.env();
        scene["arena_half"] = xmagical::ARENA_HALF.into();
        scene["goal_bottom"] = xmagical::GOAL_BOTTOM.into();
        scene["debris_half"] = xmagical::DEBRIS_HALF.into();
        scene["robot_radius"] = xmagical::ROBOT_RADIUS.into();
        scene["stick"] = e.embodiment().stick_width().map(|w| [w, xmagical::STICK_DEPTH]).into();
        scene["embodiment"] = e.embodiment().name().into();
        // The canvas view's shared fields: the world's half-width and the success band.
        scene["world_half"] = xmagical::ARENA_HALF.into();
        scene
    }
    fn scene_dynamic(&self) -> serde_json::Value {
        let e = self.env();
        let (agent, heading) = e.robot();
        let debris: Vec<serde_json::Value> = (0..DEBRIS)
            .map(|i| {
                let (at, angle) = e.debris(i);
                serde_json::json!({ "at": at, "angle": angle, "in_goal": xmagical::in_goal(e.debris(i)) })
            })
            .collect();
        serde_json::json!({
            "kind": "xmagical",
            "agent": agent,
            "heading": heading,
            "fingers": e.finger_polygons(),
            "debris": debris,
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
        let i = indexed_body(iv, "debris", DEBRIS)?;
        self.env.inner_mut().intervene(i, iv)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests {
    /// Each embodiment's oracle episode on seed 7 (short, medium, long stick, gripper): a change
    /// means the physics, the plan or the oracle changed.
    const GOLDEN: [&str; 4] = [
        "b490d9a91a51548a04482f2206b9d36cd0da17c9631f9f6e9e0f7f9952a74fdc",
        "ec434f1f296436b25ebc16664412277c6c8d5ccc946a2adf191bdb20d96c3c2c",
        "e9943d1a87bd02c191d92c77400ec4729a199916adcf876d8ab528024db4210b",
        "64233376c05cc917e8f9ef91769daafdca33515ce30867d06754ff7d7a81f0f8",
    ];

    #[test]
    fn golden_digests_of_the_oracle_episodes() {
        let ids = ["xmagical-shortstick", "xmagical-mediumstick", "xmagical-longstick", "xmagical-gripper"];
        let got: Vec<String> =
            ids.iter().map(|id| crate::rollout::oracle_episode(id, &Default::default(), 7).unwrap().digest).collect();
        assert_eq!(got, GOLDEN);
    }

    /// A swept debris matches where the plan leaves it, wherever in the band it lies; the
    /// others and the agent keep their true positions.
    #[test]
    fn a_swept_debris_matches_the_plans_end() {
        use crate::task::TaskEnv;
        let mut t = super::XMagicalTask::new(super::Embodiment::Mediumstick);
        crate::env::Env::reset(&mut t, 3);
        let end = t.plan(0).unwrap().last().unwrap().clone();
        assert_eq!(t.matched_state(&end), t.high_level_state(), "nothing swept yet");
        t.env.inner_mut().place_debris(1, [-0.5, 0.95]);
        let (truth, matched) = (t.high_level_state(), t.matched_state(&end));
        assert_eq!(&matched[2..4], &truth[2..4]);
        assert_eq!(&matched[4..6], &end[4..6]);
        assert_ne!(&truth[4..6], &end[4..6]);
        assert_eq!(&matched[6..8], &truth[6..8]);
        assert_eq!(&matched[..2], &truth[..2]);
    }

    #[test]
    fn one_plan_drives_every_embodiment() {
        let plans: Vec<Vec<Vec<f32>>> = ["shortstick", "mediumstick", "longstick", "gripper"]
            .iter()
            .map(|e| {
                let mut t = crate::task::make(&format!("xmagical-{e}")).unwrap();
                t.reset(3);
                t.plan(0).unwrap()
            })
            .collect();
        assert!(plans.windows(2).all(|w| w[0] == w[1]), "the same layout gives the same plan for every body");
    }
}
