//! Whole episodes: run a controller in a trajectory env, re-plan when asked,
//! and summarise many episodes as a success rate with its standard error.

use serde::Serialize;
use sha2::{Digest, Sha256};

use burn::tensor::Device;

use crate::controller::{Controller, PolicyController};
use crate::env::{EnvError, Physics};
use crate::model::{ActorCritic, ModelConfig};
use crate::plan::{PlanError, PlanFamily};
use crate::task::{self, KnockTo, TaskEnv, TaskError};
use crate::traj_env::{TrajConfig, TrajectoryEnv};

/// Training env seeds start here; evaluation seeds stay below it, so the two never overlap.
pub const TRAIN_SEED_BASE: u64 = 1 << 32;

/// Layout seeds of a training pool start here, above every fresh-layout training seed.
pub const POOL_SEED_BASE: u64 = TRAIN_SEED_BASE + (1 << 61);

/// A fixed training set, as the reference trains Box Pusher (1000 layouts × its 4 heuristic
/// variants): entry `j` is layout `l = j / variants` planned with variant `j % variants`. A pool
/// that keeps fewer variants than the planner has gives layout `l` the variants from `l` on, so
/// that every variant still appears across the pool.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Pool {
    /// Distinct layouts (env seeds from [`POOL_SEED_BASE`]).
    pub layouts: usize,
    /// Plan variants per layout.
    pub variants: usize,
    /// The planner's variants ([`crate::task::TaskInfo::plan_variants`]).
    pub plan_variants: usize,
}

impl Pool {
    /// A pool of `layouts` layouts with `variants` of the planner's `plan_variants` plans each
    /// (0 or more than the planner has: all of them).
    pub fn new(layouts: usize, variants: usize, plan_variants: usize) -> Self {
        let plan_variants = plan_variants.max(1);
        let variants = if variants == 0 { plan_variants } else { variants.min(plan_variants) };
        Self { layouts: layouts.max(1), variants, plan_variants }
    }

    /// Entries in the pool.
    pub fn len(&self) -> usize {
        self.layouts * self.variants
    }

    /// Never true: a pool holds at least one entry.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The env seed and plan variant of entry `j` (modulo the pool's size).
    pub fn entry(&self, j: u64) -> (u64, usize) {
        let j = j % self.len() as u64;
        let (layout, k) = (j / self.variants as u64, (j % self.variants as u64) as usize);
        let variant = if self.variants == self.plan_variants { k } else { (layout as usize + k) % self.plan_variants };
        (POOL_SEED_BASE + layout, variant)
    }

    /// The entry evaluation episode `seed` runs: a hash of the seed, so that consecutive seeds
    /// spread over the whole pool as the reference's shuffled eval ids do.
    pub fn eval_entry(&self, seed: u64) -> (u64, usize) {
        self.entry(splitmix64(seed))
    }
}

/// Which pool an evaluation runs on: `layouts` layouts with `variants` plans each (0: all).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct PoolSpec {
    /// Distinct layouts.
    pub layouts: usize,
    /// Plan variants per layout; 0 means all the planner's.
    pub variants: usize,
}

/// SplitMix64's finaliser: a fixed bijective mix of the bits of `x`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// How one episode is run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeOptions {
    /// Stop at the first success (evaluation) instead of running the full length (training);
    /// when false the env does not terminate at success either, whatever the [`TrajConfig`] says.
    pub stop_on_success: bool,
    /// Re-plan from the current state when the plan's last state is matched without success,
    /// or after `replan_after` steps on one plan.
    pub replan: bool,
    /// Steps on one plan before a forced re-plan (when `replan` is on); `None` keeps the task's.
    pub replan_after: Option<usize>,
    /// Most plans per episode, the first included.
    pub max_plans: usize,
    /// Episode length; `None` keeps the task's.
    pub max_steps: Option<usize>,
    /// Plan stride override (the granularity ablation); `None` keeps the task's.
    pub stride: Option<usize>,
    /// Plan resampling ε override; `None` keeps the task's.
    pub epsilon: Option<f32>,
    /// Knock this many placed blocks off during each episode (Block Stacking; 0 elsewhere).
    pub interventions: usize,
    /// Where the knocked blocks land.
    pub knock_to: KnockTo,
    /// Run the episodes on a training pool of this many layouts (× the task's plan variants)
    /// instead of fresh layouts: episode seed `s` runs entry [`Pool::eval_entry`]`(s)`.
    pub pool: Option<PoolSpec>,
    /// The physics (Box Pusher's dynamics and walls); `None` keeps the task's.
    pub physics: Option<Physics>,
    /// Which family the episode's plans come from (re-plans included); episode seed `s` draws
    /// the heuristic's variant as before, and seeds a generated shape with `s` itself.
    pub plans: PlanFamily,
}

impl Default for EpisodeOptions {
    fn default() -> Self {
        Self {
            stop_on_success: true,
            replan: false,
            replan_after: None,
            max_plans: 1,
            max_steps: None,
            stride: None,
            epsilon: None,
            interventions: 0,
            knock_to: KnockTo::Spawn,
            pool: None,
            physics: None,
            plans: PlanFamily::Heuristic,
        }
    }
}

/// What one episode did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeReport {
    /// The env seed.
    pub seed: u64,
    /// Whether the task was solved.
    pub success: bool,
    /// Steps taken.
    pub steps: usize,
    /// Sum of rewards.
    #[serde(rename = "return")]
    pub ret: f32,
    /// Plans followed (1 without re-planning).
    pub plans: usize,
    /// The farthest index the matcher reached on the plan followed at the end (for a build in
    /// parts, the current part's plan).
    pub matched: usize,
    /// That plan's length in full-resolution states.
    pub plan_len: usize,
    /// SHA-256 (hex) over every observation, action and reward bit of the episode.
    pub digest: String,
}

impl EpisodeReport {
    /// The fraction of the final plan matched, 0…1.
    pub fn progress(&self) -> f64 {
        if self.plan_len < 2 { 0.0 } else { self.matched as f64 / (self.plan_len - 1) as f64 }
    }
}

/// Why an episode could not run.
#[derive(Debug, thiserror::Error)]
pub enum RolloutError {
    /// The task id is unknown.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The plan was refused.
    #[error("plan: {0}")]
    Plan(PlanError),
    /// The env refused a step (e.g. a controller returned a bad action).
    #[error("env: {0}")]
    Env(EnvError),
    /// The task does not support what the options asked for.
    #[error("{0}")]
    Unsupported(String),
    /// A checkpoint does not fit the task it was asked to drive.
    #[error(transparent)]
    Checkpoint(#[from] crate::model::checkpoint::CheckpointError),
}

// The messages above already carry their cause, so these are plain conversions and not error
// sources: a `{:#}` chain would print the cause twice.
impl From<PlanError> for RolloutError {
    fn from(e: PlanError) -> Self {
        Self::Plan(e)
    }
}

impl From<EnvError> for RolloutError {
    fn from(e: EnvError) -> Self {
        Self::Env(e)
    }
}

/// SHA-256 over every observation, action and reward bit of an episode, in step order:
/// equal digests mean bit-identical rollouts (native and wasm alike).
#[derive(Clone)]
pub struct EpisodeDigest(Sha256);

impl EpisodeDigest {
    /// Starts from the reset observation.
    pub fn new(obs: &[f32]) -> Self {
        let mut d = Self(Sha256::new());
        d.floats(obs);
        d
    }

    /// Adds one step: the action taken, the observation and the reward it led to.
    pub fn step(&mut self, action: &[f32], obs: &[f32], reward: f32) {
        self.floats(action);
        self.floats(obs);
        self.floats(&[reward]);
    }

    /// The digest so far, as lowercase hex.
    pub fn hex(&self) -> String {
        self.0.clone().finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    fn floats(&mut self, xs: &[f32]) {
        for x in xs {
            self.0.update(x.to_bits().to_le_bytes());
        }
    }
}

/// One step of an episode as [`run_episode_traced`] records it: what the matcher saw and paid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceStep {
    /// Steps taken so far, this one included.
    pub t: usize,
    /// The action the controller chose.
    pub action: Vec<f32>,
    /// The observation this step reached.
    pub obs: Vec<f32>,
    /// The step's reward.
    pub reward: f32,
    /// Each reward term by name.
    pub terms: Vec<(&'static str, f32)>,
    /// The matcher after the step: the farthest plan index reached so far.
    pub farthest: usize,
    /// The plan index matched on this step (0 when nothing matched).
    pub closest: usize,
    /// The plan followed, counted from 1 (a re-plan starts the next).
    pub plan: usize,
    /// Whether the task is solved in the state reached.
    pub success: bool,
}

/// Runs one episode of `controller` from `seed`, following the heuristic plan.
pub fn run_episode(
    env: &mut TrajectoryEnv,
    controller: &mut dyn Controller,
    seed: u64,
    opts: &EpisodeOptions,
) -> Result<EpisodeReport, RolloutError> {
    run_episode_traced(env, controller, seed, opts, None)
}

/// [`run_episode`], handing every step to `on_step` when given (for `tr2 rollout --trace`).
pub fn run_episode_traced(
    env: &mut TrajectoryEnv,
    controller: &mut dyn Controller,
    seed: u64,
    opts: &EpisodeOptions,
    mut on_step: Option<&mut dyn FnMut(TraceStep)>,
) -> Result<EpisodeReport, RolloutError> {
    let max_steps = opts.max_steps.unwrap_or(env.task().info().max_steps);
    if max_steps == 0 {
        return Err(RolloutError::Unsupported("an episode needs at least 1 step (max_steps 0)".into()));
    }
    env.task_mut().set_max_steps(max_steps);
    let mut plan_cfg = env.task().info().plan.clone();
    plan_cfg.stride = opts.stride.unwrap_or(plan_cfg.stride);
    plan_cfg.epsilon = opts.epsilon.unwrap_or(plan_cfg.epsilon);
    env.set_plan_config(plan_cfg);
    if let Some(p) = opts.physics {
        env.task_mut().set_physics(p)?;
    }
    if !env.task_mut().set_interventions(opts.interventions, opts.knock_to) && opts.interventions > 0 {
        return Err(RolloutError::Unsupported(format!("{} has no scripted interventions", env.task().info().id)));
    }
    let (reset_seed, variant) = match opts.pool {
        Some(p) => Pool::new(p.layouts, p.variants, env.task().info().plan_variants).eval_entry(seed),
        None => (seed, (seed % 4) as usize),
    };
    // A generated shape is drawn from the episode's seed; a pool entry's variant picks the heuristic's.
    let draw = if opts.plans.is_heuristic() { variant as u64 } else { reset_seed };
    let mut obs = env.reset_drawn(reset_seed, opts.plans, draw)?;
    let replan_after = opts.replan_after.unwrap_or(env.task().info().replan_after);
    let mut digest = EpisodeDigest::new(&obs.obs);
    let (mut ret, mut steps, mut since_plan) = (0.0f32, 0usize, 0usize);
    let success = loop {
        let action = controller.act(env, &obs);
        let (next, r) = env.step(&action)?;
        digest.step(&action, &next.obs, r.reward);
        ret += r.reward;
        steps += 1;
        // A new part of a multi-part build restarts the re-plan timeout.
        since_plan = if next.plan_version == obs.plan_version { since_plan + 1 } else { 0 };
        if let Some(f) = on_step.as_mut() {
            let m = env.match_state();
            f(TraceStep {
                t: steps,
                action,
                obs: next.obs.clone(),
                reward: r.reward,
                terms: r.info.terms.clone(),
                farthest: m.farthest,
                closest: m.closest,
                plan: env.plans_made(),
                success: r.info.success,
            });
        }
        obs = next;
        if r.terminated || r.truncated || (opts.stop_on_success && r.info.success) {
            break r.info.success;
        }
        let stuck = (env.plan_done() || env.plan_stale()) && !r.info.success;
        if opts.replan && env.plans_made() < opts.max_plans && (stuck || since_plan >= replan_after) {
            // A re-plan of a generated family draws a new shape from where the episode stands.
            let draw = if opts.plans.is_heuristic() { draw } else { draw.wrapping_add(env.plans_made() as u64) };
            obs = env.replan_drawn(opts.plans, draw)?;
            since_plan = 0;
        }
    };
    Ok(EpisodeReport {
        seed,
        success,
        steps,
        ret,
        plans: env.plans_made(),
        matched: env.match_state().farthest,
        plan_len: env.plan().full.len(),
        digest: digest.hex(),
    })
}

/// A success rate over fixed seeds, with the fields the CLI prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalReport {
    /// The task id.
    pub task: String,
    /// Number of episodes.
    pub episodes: usize,
    /// Episode i uses env seed `seed + i`.
    pub seed: u64,
    /// Episodes solved.
    pub successes: usize,
    /// `successes / episodes`.
    pub success_rate: f64,
    /// Standard error `sqrt(p(1-p)/n)`.
    pub stderr: f64,
    /// Mean episode return.
    pub return_mean: f64,
    /// Mean length of the solved episodes (0 when none): how much of the time limit success needs.
    pub success_steps_mean: f64,
    /// Mean fraction of its plan a failed episode matched, `matched / (plan_len - 1)` (0 when none
    /// failed): whether failures stall early or run out of time near the end.
    pub failed_progress_mean: f64,
}

impl EvalReport {
    /// Summarises episode outcomes.
    pub fn from_episodes(task: &str, seed: u64, episodes: &[EpisodeReport]) -> Self {
        let n = episodes.len();
        let successes = episodes.iter().filter(|e| e.success).count();
        let p = if n == 0 { 0.0 } else { successes as f64 / n as f64 };
        let stderr = if n == 0 { 0.0 } else { (p * (1.0 - p) / n as f64).sqrt() };
        let mean = |xs: Vec<f64>| if xs.is_empty() { 0.0 } else { xs.iter().sum::<f64>() / xs.len() as f64 };
        let return_mean = mean(episodes.iter().map(|e| e.ret as f64).collect());
        let success_steps_mean = mean(episodes.iter().filter(|e| e.success).map(|e| e.steps as f64).collect());
        let failed_progress_mean = mean(episodes.iter().filter(|e| !e.success).map(EpisodeReport::progress).collect());
        Self {
            task: task.to_string(),
            episodes: n,
            seed,
            successes,
            success_rate: p,
            stderr,
            return_mean,
            success_steps_mean,
            failed_progress_mean,
        }
    }
}

/// Runs `episodes` episodes of the controllers `make_controller` builds, on env seeds `seed..seed+episodes`.
pub fn evaluate(
    task_id: &str,
    traj: &TrajConfig,
    episodes: usize,
    seed: u64,
    opts: &EpisodeOptions,
    make_controller: &(dyn Fn(&TrajectoryEnv) -> Box<dyn Controller> + Sync),
) -> Result<(EvalReport, Vec<EpisodeReport>), RolloutError> {
    evaluate_tasks(task_id, &|| Ok(task::make(task_id)?), traj, episodes, seed, opts, make_controller)
}

/// [`evaluate`] on tasks `make_task` builds, reported as `task_id`: a task the registry cannot
/// name, such as one on other physics constants (`tr2 bench stack`).
pub fn evaluate_tasks(
    task_id: &str,
    make_task: &(dyn Fn() -> Result<Box<dyn TaskEnv>, RolloutError> + Sync),
    traj: &TrajConfig,
    episodes: usize,
    seed: u64,
    opts: &EpisodeOptions,
    make_controller: &(dyn Fn(&TrajectoryEnv) -> Box<dyn Controller> + Sync),
) -> Result<(EvalReport, Vec<EpisodeReport>), RolloutError> {
    let traj = TrajConfig { early_success: traj.early_success && opts.stop_on_success, ..traj.clone() };
    let run = |i: u64| -> Result<EpisodeReport, RolloutError> {
        let mut env = TrajectoryEnv::new(make_task()?, traj.clone());
        let mut controller = make_controller(&env);
        run_episode(&mut env, controller.as_mut(), seed.wrapping_add(i), opts)
    };
    #[cfg(feature = "parallel")]
    let reports: Result<Vec<_>, _> = {
        use rayon::prelude::*;
        (0..episodes as u64).into_par_iter().map(run).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let reports: Result<Vec<_>, _> = (0..episodes as u64).map(run).collect();
    let reports = reports?;
    Ok((EvalReport::from_episodes(task_id, seed, &reports), reports))
}

/// [`evaluate`] with a policy's deterministic mean action (`net` holds inference weights), on the
/// trajectory settings its model config needs: what `tr2 eval --checkpoint` and training's
/// validation both run.
pub fn evaluate_policy(
    task_id: &str,
    net: &ActorCritic,
    model: &ModelConfig,
    episodes: usize,
    seed: u64,
    opts: &EpisodeOptions,
    device: &Device,
) -> Result<(EvalReport, Vec<EpisodeReport>), RolloutError> {
    let make = |_: &TrajectoryEnv| -> Box<dyn Controller> {
        Box::new(PolicyController::new(net.clone(), model.clone(), device))
    };
    evaluate(task_id, &TrajConfig::for_policy(model), episodes, seed, opts, &make)
}

/// The scripted oracle's episode of task `task_id` from `seed`, without re-planning: what the
/// golden digests pin down and the browser tests compare against.
pub fn oracle_episode(task_id: &str, traj: &TrajConfig, seed: u64) -> Result<EpisodeReport, RolloutError> {
    let mut env = TrajectoryEnv::new(task::make(task_id)?, traj.clone());
    let mut oracle = crate::controller::oracle(env.task());
    run_episode(&mut env, oracle.as_mut(), seed, &EpisodeOptions::default())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::RandomController;

    fn oracle_eval(task_id: &str, n: usize) -> EvalReport {
        evaluate(task_id, &TrajConfig::default(), n, 0, &EpisodeOptions::default(), &|env| {
            crate::controller::oracle(env.task())
        })
        .unwrap()
        .0
    }

    #[test]
    fn the_oracle_solves_box_pusher() {
        let r = oracle_eval("box-pusher", 32);
        assert!(r.success_rate >= 0.8, "oracle success {}", r.success_rate);
    }

    #[test]
    fn the_oracle_solves_box_pusher_on_the_reference_dynamics() {
        let physics = Physics { dynamics: crate::env::Dynamics::Physx, ..Physics::default() };
        let opts = EpisodeOptions { physics: Some(physics), ..Default::default() };
        let (r, _) =
            evaluate("box-pusher", &TrajConfig::default(), 32, 0, &opts, &|env| crate::controller::oracle(env.task()))
                .unwrap();
        assert!(r.success_rate >= 0.8, "oracle success {}", r.success_rate);
    }

    #[test]
    fn evaluation_without_stop_on_success_runs_to_the_time_limit() {
        let early = TrajConfig { early_success: true, ..Default::default() };
        let oracle = |env: &TrajectoryEnv| crate::controller::oracle(env.task());
        let (stop, eps) = evaluate("box-pusher", &early, 4, 0, &EpisodeOptions::default(), &oracle).unwrap();
        assert_eq!(stop.successes, 4);
        assert!(eps.iter().all(|e| e.steps < 200), "stops at success: {:?}", eps.iter().map(|e| e.steps));
        let opts = EpisodeOptions { stop_on_success: false, ..Default::default() };
        let (full, eps) = evaluate("box-pusher", &early, 4, 0, &opts, &oracle).unwrap();
        assert!(eps.iter().all(|e| e.steps == 200), "{:?}", eps.iter().map(|e| e.steps).collect::<Vec<_>>());
        // Success is sticky, and the steps past it add the end bonus to the return.
        assert_eq!(full.successes, 4);
        assert!(full.return_mean > stop.return_mean, "{} vs {}", full.return_mean, stop.return_mean);
    }

    #[test]
    fn a_pool_repeats_its_layouts_with_every_variant() {
        let pool = Pool::new(3, 0, 4);
        let entries: std::collections::HashSet<_> = (0..500).map(|s| pool.eval_entry(s)).collect();
        assert_eq!(entries.len(), 12, "every entry of a 3 × 4 pool is reached");
        let layouts: std::collections::HashSet<u64> = entries.iter().map(|e| e.0).collect();
        assert_eq!(layouts, (0..3).map(|j| POOL_SEED_BASE + j).collect());
        // The oracle is deterministic, so a one-layout pool gives at most its 4 episodes; fresh
        // layouts give one per seed.
        let digests = |pool: Option<usize>| {
            let opts =
                EpisodeOptions { pool: pool.map(|layouts| PoolSpec { layouts, variants: 0 }), ..Default::default() };
            let (_, eps) = evaluate("box-pusher", &TrajConfig::default(), 12, 0, &opts, &|env| {
                crate::controller::oracle(env.task())
            })
            .unwrap();
            eps.into_iter().map(|e| e.digest).collect::<std::collections::HashSet<_>>().len()
        };
        assert!(digests(Some(1)) <= 4);
        // One variant per layout still spreads the planner's variants over the layouts.
        let single = Pool::new(8, 1, 4);
        assert_eq!(single.len(), 8);
        let variants: std::collections::HashSet<usize> = (0..8).map(|j| single.entry(j).1).collect();
        assert_eq!(variants.len(), 4);
        assert_eq!(digests(None), 12);
    }

    #[test]
    fn random_actions_rarely_solve_box_pusher() {
        let (r, _) = evaluate("box-pusher", &TrajConfig::default(), 32, 0, &EpisodeOptions::default(), &|_| {
            Box::new(RandomController::new(9))
        })
        .unwrap();
        assert!(r.success_rate < 0.3, "random success {}", r.success_rate);
    }

    #[test]
    fn episodes_are_reproducible() {
        let run = || {
            let mut env = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::default());
            let mut c = crate::controller::oracle(env.task());
            run_episode(&mut env, c.as_mut(), 7, &EpisodeOptions::default()).unwrap()
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn a_zero_step_episode_is_refused() {
        let mut env = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::default());
        let mut c = crate::controller::oracle(env.task());
        let opts = EpisodeOptions { max_steps: Some(0), ..Default::default() };
        let err = run_episode(&mut env, c.as_mut(), 7, &opts).unwrap_err();
        assert!(err.to_string().contains("at least 1 step"), "{err}");
    }

    /// A hand that holds still never finishes its plan, so only the timeout re-plans: the task's
    /// (Block Stacking: 200 steps) unless the options name another.
    #[test]
    fn the_forced_re_plan_waits_for_the_task_s_timeout() {
        struct Still;
        impl Controller for Still {
            fn act(&mut self, _: &TrajectoryEnv, _: &crate::traj_env::TrajObs) -> Vec<f32> {
                vec![0.0, 0.0, 0.0, 1.0]
            }
        }
        let plans = |replan_after: Option<usize>| {
            let mut env = TrajectoryEnv::new(task::make("stack-tower-2").unwrap(), TrajConfig::default());
            let opts = EpisodeOptions { replan: true, max_plans: 8, replan_after, ..Default::default() };
            run_episode(&mut env, &mut Still, 1, &opts).unwrap().plans
        };
        assert_eq!(plans(None), 2, "one forced re-plan in 300 steps");
        assert_eq!(plans(Some(100)), 3);
    }

    #[test]
    fn stderr_by_hand() {
        let ep = |success, steps, matched| EpisodeReport {
            seed: 0,
            success,
            steps,
            ret: 1.0,
            plans: 1,
            matched,
            plan_len: 11,
            digest: String::new(),
        };
        let r = EvalReport::from_episodes(
            "t",
            0,
            &[ep(true, 40, 10), ep(false, 99, 2), ep(false, 99, 5), ep(false, 99, 8)],
        );
        assert_eq!(r.successes, 1);
        assert!((r.success_rate - 0.25).abs() < 1e-12);
        assert!((r.stderr - (0.25f64 * 0.75 / 4.0).sqrt()).abs() < 1e-12);
        assert_eq!(r.success_steps_mean, 40.0);
        assert!((r.failed_progress_mean - 0.5).abs() < 1e-12, "(0.2 + 0.5 + 0.8) / 3");
    }
}
