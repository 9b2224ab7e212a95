//! An interactive episode for the workbench: a trajectory env, a controller,
//! interventions, automatic re-planning and the frames a viewer draws. The
//! browser (wasm) and the server share it.

use serde::{Deserialize, Serialize};

use burn::tensor::Device;

use crate::controller::{Attention, Controller, PolicyController};
use crate::env::{Intervention, StepInfo};
use crate::model::checkpoint::Checkpoint;
use crate::rollout::{EpisodeDigest, RolloutError};
use crate::task::{self, TaskEnv};
use crate::traj_env::{TrajConfig, TrajObs, TrajectoryEnv};

/// What a viewer draws after a step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frame {
    /// Steps taken in the episode.
    pub step: usize,
    /// The moving parts of the scene (bodies); [`Player::scene`] has the static rest.
    pub scene: serde_json::Value,
    /// The full-resolution plan being followed.
    pub plan: Vec<Vec<f32>>,
    /// The sub-sampled plan the policy reads (one state per plan token).
    pub tokens: Vec<Vec<f32>>,
    /// The matcher's farthest plan index.
    pub farthest: usize,
    /// The plan index matched on this step (0 when none).
    pub closest: usize,
    /// The last step's reward terms by name.
    pub terms: Vec<(&'static str, f32)>,
    /// The last step's reward.
    pub reward: f32,
    /// Whether the task is solved.
    pub success: bool,
    /// Whether the episode has ended.
    pub done: bool,
    /// Plans followed in this episode, the first included.
    pub plans: usize,
}

/// When the player re-plans by itself (paper §3.4), from f(current state) with the heuristic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AutoReplan {
    /// Re-plan when the plan's last state is matched but the task is not solved.
    pub on_final: bool,
    /// Re-plan after this many steps on one plan.
    pub timeout: Option<usize>,
    /// Re-plan after this many consecutive steps without any match.
    pub lost_for: Option<usize>,
    /// Most plans per episode, the first included.
    pub max_plans: usize,
}

impl Default for AutoReplan {
    fn default() -> Self {
        Self { on_final: false, timeout: None, lost_for: None, max_plans: 16 }
    }
}

impl AutoReplan {
    /// Whether any trigger is on.
    pub fn enabled(&self) -> bool {
        self.on_final || self.timeout.is_some() || self.lost_for.is_some()
    }
}

/// One episode of one task, driven step by step by a controller.
pub struct Player {
    env: TrajectoryEnv,
    controller: Box<dyn Controller>,
    obs: TrajObs,
    seed: u64,
    auto: AutoReplan,
    since_plan: usize,
    digest: EpisodeDigest,
    actions: Vec<Vec<f32>>,
    /// The last step's reward and info.
    last: Option<(f32, StepInfo)>,
}

impl Player {
    /// Starts `task_id` from `seed` with its heuristic plan; the task's oracle drives it.
    pub fn new(task_id: &str, seed: u64, traj: TrajConfig) -> Result<Self, RolloutError> {
        Self::start(task::make(task_id)?, seed, traj)
    }

    fn start(task: Box<dyn TaskEnv>, seed: u64, traj: TrajConfig) -> Result<Self, RolloutError> {
        let mut env = TrajectoryEnv::new(task, TrajConfig { early_success: true, ..traj });
        let obs = env.reset(seed)?;
        let controller = crate::controller::oracle(env.task());
        let digest = EpisodeDigest::new(&obs.obs);
        Ok(Self {
            env,
            controller,
            obs,
            seed,
            auto: AutoReplan::default(),
            since_plan: 0,
            digest,
            actions: Vec::new(),
            last: None,
        })
    }

    /// Starts `task_id` from `seed` driven by `ck`'s policy (recording its attention if asked),
    /// with the frame layout and the physics' dynamics the policy was trained on; a checkpoint
    /// made for another layout is refused.
    pub fn with_policy(
        task_id: &str,
        seed: u64,
        ck: Checkpoint,
        device: &Device,
        attention: bool,
    ) -> Result<Self, RolloutError> {
        let mut task = task::make(task_id)?;
        ck.check_task(task.as_ref())?;
        task.set_physics(ck.header.physics())?;
        let m = ck.header.model.clone();
        let mut player = Self::start(task, seed, TrajConfig::for_policy(&m))?;
        let policy = PolicyController::new(ck.net, m, device);
        player.set_controller(Box::new(if attention { policy.with_attention() } else { policy }));
        Ok(player)
    }

    /// Hands control to `controller` (the oracle, a policy, …); the episode goes on.
    pub fn set_controller(&mut self, controller: Box<dyn Controller>) {
        self.controller = controller;
    }

    /// Sets the automatic re-planning triggers.
    pub fn set_auto_replan(&mut self, auto: AutoReplan) {
        self.auto = auto;
    }

    /// Restarts the episode with the heuristic plan.
    pub fn restart(&mut self) -> Result<Frame, RolloutError> {
        let obs = self.env.reset(self.seed)?;
        self.restarted(obs);
        Ok(self.frame())
    }

    /// Restarts the episode and follows a plan dreamed from a sketch; the old episode goes on if the sketch is refused.
    pub fn set_sketch(&mut self, sketch: &[[f32; 2]]) -> Result<Frame, RolloutError> {
        // Dream from the episode's initial state, so that the sketch is checked before anything is lost.
        let mut probe = TrajectoryEnv::new(task::make(&self.env.task().info().id)?, self.env.config().clone());
        probe.reset(self.seed)?;
        let raw = probe.task().plan_from_sketch(sketch)?;
        probe.set_plan(&raw)?;
        let obs = self.env.reset_with_sketch(self.seed, sketch)?;
        self.restarted(obs);
        Ok(self.frame())
    }

    /// Re-plans from the current state with the heuristic.
    pub fn replan(&mut self) -> Result<Frame, RolloutError> {
        self.obs = self.env.replan(self.seed as usize % 4)?;
        self.since_plan = 0;
        Ok(self.frame())
    }

    /// Drags or kicks a body mid-episode.
    pub fn intervene(&mut self, iv: &Intervention) -> Result<Frame, RolloutError> {
        self.obs = self.env.intervene(iv)?;
        Ok(self.frame())
    }

    /// Runs up to `n` steps (fewer if the episode ends) and returns the frame after each.
    pub fn step(&mut self, n: usize) -> Result<Vec<Frame>, RolloutError> {
        let mut frames = Vec::with_capacity(n);
        for _ in 0..n {
            if self.env.is_over() {
                break;
            }
            let action = self.controller.act(&self.env, &self.obs);
            let (obs, r) = self.env.step(&action)?;
            self.digest.step(&action, &obs.obs, r.reward);
            self.actions.push(action);
            self.obs = obs;
            self.since_plan += 1;
            let success = r.info.success;
            self.last = Some((r.reward, r.info));
            if !self.env.is_over() && self.replan_due(success) {
                self.replan()?;
            }
            frames.push(self.frame());
        }
        Ok(frames)
    }

    fn replan_due(&self, success: bool) -> bool {
        let a = &self.auto;
        a.enabled()
            && self.env.plans_made() < a.max_plans
            && ((a.on_final && (self.env.plan_done() || self.env.plan_stale()) && !success)
                || a.timeout.is_some_and(|t| self.since_plan >= t)
                || a.lost_for.is_some_and(|m| self.env.unmatched_steps() >= m))
    }

    fn restarted(&mut self, obs: TrajObs) {
        self.digest = EpisodeDigest::new(&obs.obs);
        self.obs = obs;
        self.actions.clear();
        self.since_plan = 0;
        self.last = None;
    }

    /// The current frame.
    pub fn frame(&self) -> Frame {
        let ms = self.env.match_state();
        let (reward, info) = self.last.clone().unwrap_or_default();
        Frame {
            step: self.env.task().steps(),
            scene: self.env.task().scene_dynamic(),
            plan: self.env.plan().full.clone(),
            tokens: self.env.plan().tokens.clone(),
            farthest: ms.farthest,
            closest: ms.closest,
            terms: info.terms,
            reward,
            success: info.success,
            done: self.env.is_over(),
            plans: self.env.plans_made(),
        }
    }

    /// The whole scene now, static parts (walls, goal, …) included.
    pub fn scene(&self) -> serde_json::Value {
        self.env.task().scene()
    }

    /// The control period in seconds: one step of the player is this much simulated time.
    pub fn dt(&self) -> f32 {
        self.env.task().spec().dt
    }

    /// What the controller attended to at the last step (transformer policies recording attention).
    pub fn attention(&self) -> Option<&Attention> {
        self.controller.attention()
    }

    /// SHA-256 of the episode so far, as `tr2 rollout` computes it.
    pub fn digest(&self) -> String {
        self.digest.hex()
    }

    /// The actions taken since the episode started.
    pub fn actions(&self) -> &[Vec<f32>] {
        &self.actions
    }

    /// The episode's env seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The trajectory env (for attention maps, inputs, …).
    pub fn env(&self) -> &TrajectoryEnv {
        &self.env
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::{EpisodeOptions, run_episode};

    #[test]
    fn the_oracle_plays_an_episode_to_success() {
        let mut p = Player::new("box-pusher", 7, TrajConfig::default()).unwrap();
        let frames = p.step(300).unwrap();
        let last = frames.last().unwrap();
        assert!(last.success && last.done, "{last:?}");
        assert!(frames.len() < 200);
        // Once over, stepping returns no frames rather than an error.
        assert!(p.step(5).unwrap().is_empty());
        assert!(frames.windows(2).all(|w| w[1].farthest >= w[0].farthest));
    }

    #[test]
    fn the_player_digest_equals_the_rollout_digest() {
        for seed in [0, 5] {
            let mut p = Player::new("box-pusher", seed, TrajConfig::default()).unwrap();
            p.step(300).unwrap();
            let mut env = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::default());
            let mut oracle = crate::controller::oracle(env.task());
            let report = run_episode(&mut env, oracle.as_mut(), seed, &EpisodeOptions::default()).unwrap();
            assert_eq!(p.digest(), report.digest);
            assert_eq!(p.actions().len(), report.steps);
        }
    }

    #[test]
    fn a_policy_plays_on_the_physics_it_was_trained_on() {
        use crate::controller::PolicyController;
        use crate::env::{Dynamics, Physics};
        use crate::model::checkpoint::{CheckpointHeader, FORMAT_VERSION};
        use crate::model::{ActorCritic, Arch, ModelConfig};
        let device = Device::default();
        let cfg = ModelConfig::box_pusher(Arch::Gc);
        let t = task::make("box-pusher").unwrap();
        let ck = |physics: Physics| Checkpoint {
            header: CheckpointHeader {
                format_version: FORMAT_VERSION,
                model: cfg.clone(),
                task: "box-pusher".into(),
                obs_names: t.spec().observation_names.iter().map(|s| s.to_string()).collect(),
                plan_layout: t.info().layout.names.iter().map(|s| s.to_string()).collect(),
                dynamics: physics.dynamics,
                world_half: physics.world_half,
                substeps: physics.substeps,
                extra: serde_json::json!({}),
            },
            net: ActorCritic::new(&cfg, 3, &device),
        };
        let open = Physics { dynamics: Dynamics::Rapier, world_half: Some(10.0), substeps: None };
        let mut digests = Vec::new();
        for physics in
            Dynamics::ALL.map(|dynamics| Physics { dynamics, ..Physics::default() }).into_iter().chain([open])
        {
            let mut p = Player::with_policy("box-pusher", 4, ck(physics), &device, false).unwrap();
            p.step(200).unwrap();
            let mut env = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::for_policy(&cfg));
            let mut policy = PolicyController::new(ck(physics).net, cfg.clone(), &device);
            let opts = EpisodeOptions { physics: Some(physics), ..Default::default() };
            let report = run_episode(&mut env, &mut policy, 4, &opts).unwrap();
            assert_eq!(p.digest(), report.digest, "{physics}");
            digests.push(report.digest);
        }
        // An untrained policy drifts into a wall within 200 steps, so each physics plays its own episode.
        assert!(digests[0] != digests[1] && digests[0] != digests[2], "{digests:?}");
    }

    #[test]
    fn sketches_restart_the_episode_and_bad_ones_keep_it() {
        let mut p = Player::new("box-pusher", 3, TrajConfig::default()).unwrap();
        p.step(10).unwrap();
        let before = p.frame();
        assert!(p.set_sketch(&[[0.0, 0.0], [f32::NAN, 0.0]]).is_err());
        assert!(p.set_sketch(&[]).is_err());
        assert_eq!(p.frame(), before, "a refused sketch changes nothing");
        let f = p.set_sketch(&[[0.1, 0.1], [0.4, 0.4]]).unwrap();
        assert_eq!((f.step, f.plans), (0, 1));
        assert_ne!(f.plan, before.plan);
        assert!(p.actions().is_empty());
    }

    #[test]
    fn dragging_the_box_is_seen_at_once_and_bad_drags_are_refused() {
        let mut p = Player::new("box-pusher", 4, TrajConfig::default()).unwrap();
        p.step(5).unwrap();
        let f = p.intervene(&Intervention::Place { body: "box".into(), xy: [0.3, -0.2] }).unwrap();
        let moved: [f32; 2] = serde_json::from_value(f.scene["box"].clone()).unwrap();
        assert_eq!(moved, [0.3, -0.2]);
        assert!(p.env().task().observe().ends_with(&[0.3, -0.2]));
        let err = p.intervene(&Intervention::Place { body: "goal".into(), xy: [0.0, 0.0] }).unwrap_err();
        assert!(err.to_string().contains("unknown body `goal`"), "{err}");
        let err = p.intervene(&Intervention::Impulse { body: "box".into(), impulse: [f32::NAN, 0.0] }).unwrap_err();
        assert!(err.to_string().contains("non-finite"), "{err}");
        // A kick to +x leaves the agent further along x than the same step without it.
        let mut twin = Player::new("box-pusher", 4, TrajConfig::default()).unwrap();
        twin.step(5).unwrap();
        twin.intervene(&Intervention::Place { body: "box".into(), xy: [0.3, -0.2] }).unwrap();
        p.intervene(&Intervention::Impulse { body: "agent".into(), impulse: [50.0, 0.0] }).unwrap();
        p.step(1).unwrap();
        twin.step(1).unwrap();
        let x = |p: &Player| p.frame().scene["agent"][0].as_f64().unwrap();
        assert!(x(&p) > x(&twin) + 1e-3, "{} vs {}", x(&p), x(&twin));
    }

    #[test]
    fn moving_the_box_away_triggers_auto_replanning() {
        let mut p = Player::new("box-pusher", 2, TrajConfig::default()).unwrap();
        p.set_auto_replan(AutoReplan { lost_for: Some(5), ..AutoReplan::default() });
        p.step(20).unwrap();
        assert_eq!(p.frame().plans, 1);
        assert!(!p.frame().done);
        let scene = p.frame().scene;
        let away = [-scene["goal"][0].as_f64().unwrap() as f32, -scene["goal"][1].as_f64().unwrap() as f32];
        p.intervene(&Intervention::Place { body: "box".into(), xy: away }).unwrap();
        let frames = p.step(400).unwrap();
        let last = frames.last().unwrap();
        assert!(last.plans >= 2, "plans {}", last.plans);
        assert!(last.success, "the oracle follows the new plan to the goal");
    }

    #[test]
    fn a_block_dragged_off_the_tower_lands_where_dropped_and_the_plan_starts_there() {
        let mut p = Player::new("stack-tower-3", 1, TrajConfig::default()).unwrap();
        p.set_auto_replan(AutoReplan { on_final: true, ..AutoReplan::default() });
        // Play until block 0 is placed and block 1 is being worked on.
        let part = |p: &Player| p.env().task().part();
        while part(&p) == 0 {
            assert!(!p.step(1).unwrap().is_empty(), "block 0 was never placed");
        }
        let goal = p.env().task().as_any().downcast_ref::<crate::task::StackTask>().unwrap().env().layout().goals[0];
        // Into block 1 (still at its spawn): refused, and nothing moves.
        let b1 = p.frame().scene["blocks"][1]["at"].clone();
        let onto: [f32; 2] = [b1[0].as_f64().unwrap() as f32, b1[1].as_f64().unwrap() as f32];
        let err = p.intervene(&Intervention::Place { body: "block0".into(), xy: onto }).unwrap_err();
        assert!(err.to_string().contains("`block1` stands in the way"), "{err}");
        // Behind the tower, where no spawn is: it lands there.
        let behind = [goal[0], goal[1] + 0.15];
        let f = p.intervene(&Intervention::Place { body: "block0".into(), xy: behind }).unwrap();
        let at = &f.scene["blocks"][0]["at"];
        assert!((at[0].as_f64().unwrap() as f32 - behind[0]).abs() < 1e-5);
        assert!((at[1].as_f64().unwrap() as f32 - behind[1]).abs() < 1e-5);
        let plans = f.plans;
        p.step(1).unwrap();
        let f = p.frame();
        assert_eq!(f.plans, plans + 1, "the knock made the plan stale: the player re-planned");
        // The new plan picks block 0 up from where it was dropped.
        let start = &f.plan[0];
        assert!((start[3] - behind[0]).abs() < 0.01 && (start[4] - behind[1]).abs() < 0.01, "{start:?}");
        let frames = p.step(1500).unwrap();
        assert!(frames.last().unwrap().success, "the oracle rebuilds the tower from the new plan");
    }
}
