//! A batch of trajectory envs stepped together, with next-step autoreset (Gymnasium's
//! `AutoresetMode.NEXT_STEP`), that writes every policy input into flat row-major buffers:
//! what bindings to other languages (the Python package) hand out without per-env objects.

use serde::Serialize;

use crate::env::{EnvError, StepResult};
use crate::plan::{PlanError, PlanTokens};
use crate::rollout::{Pool, PoolSpec};
use crate::task::{self, TaskError};
use crate::traj_env::{TrajConfig, TrajObs, TrajectoryEnv};

/// Most envs in one batch.
pub const MAX_VEC_ENVS: usize = 4096;

/// Why a batch could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum VecEnvError {
    /// The task id is unknown or malformed.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// A plan could not be made for a reset.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// An env refused a step.
    #[error("env {index}: {source}")]
    Env {
        /// The env that refused.
        index: usize,
        /// Why.
        source: EnvError,
    },
    /// The batch size is 0 or above [`MAX_VEC_ENVS`].
    #[error("num_envs must be 1..={MAX_VEC_ENVS}, got {0}")]
    Size(usize),
    /// The actions do not fill `[num_envs, act_dim]`.
    #[error("actions hold {got} values, expected num_envs × act_dim = {expected}")]
    ActionShape {
        /// `num_envs · act_dim`.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// `step` before the first `reset`.
    #[error("call reset before step")]
    NotReset,
}

/// The shapes of one env's policy inputs.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ObsLayout {
    /// Plan tokens the model reads (padded).
    pub max_len: usize,
    /// Dimension of one plan token (the high-level state).
    pub plan_dim: usize,
    /// Frames in the window.
    pub k: usize,
    /// Dimension of one frame.
    pub frame_dim: usize,
    /// Dimension of the low-level observation.
    pub obs_dim: usize,
    /// Dimension of the action.
    pub act_dim: usize,
    /// Dimension of the GC baseline's input (observation + task goal).
    pub gc_dim: usize,
    /// Dimension of the SGC baseline's input (observation + sub-goal).
    pub sgc_dim: usize,
    /// Episode length limit.
    pub max_steps: usize,
}

/// Every env's policy inputs, row-major, env-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObsBatch {
    /// `[n, max_len, plan_dim]` plan tokens as the model reads them (zero past the plan).
    pub plan: Vec<f32>,
    /// `[n, max_len]`, 1 on valid tokens.
    pub plan_mask: Vec<u8>,
    /// `[n, k, frame_dim]` frames, oldest first.
    pub frames: Vec<f32>,
    /// `[n, k]`, 1 on valid frames.
    pub frame_mask: Vec<u8>,
    /// `[n, gc_dim]` GC inputs.
    pub gc: Vec<f32>,
    /// `[n, sgc_dim]` SGC inputs.
    pub sgc: Vec<f32>,
}

/// What one batched step returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepBatch {
    /// The observations after the step (after a reset for envs that were reset).
    pub obs: ObsBatch,
    /// `[n]` rewards (0 for envs that were reset).
    pub reward: Vec<f32>,
    /// `[n]` whether the episode terminated on this step.
    pub terminated: Vec<bool>,
    /// `[n]` whether the episode was cut by the time limit on this step.
    pub truncated: Vec<bool>,
    /// `[n]` whether the task is solved in the state reached.
    pub success: Vec<bool>,
    /// `[n]` whether the env was reset by this call (its action was ignored).
    pub reset: Vec<bool>,
}

/// `n` trajectory envs of one task with next-step autoreset: the step after an episode ends
/// resets that env, ignores its action, and returns its first observation with reward 0.
pub struct VecEnv {
    envs: Vec<TrajectoryEnv>,
    obs: Vec<Option<TrajObs>>,
    /// Each env's padded plan tokens and their mask, with the plan version they were made for:
    /// plans change a few times an episode, observations every step.
    tokens: Vec<(u64, Vec<f32>, Vec<u8>)>,
    ended: Vec<bool>,
    episodes: Vec<u64>,
    seed: u64,
    pool: Option<Pool>,
    layout: ObsLayout,
}

impl VecEnv {
    /// `n` envs of `task_id`, each wrapped with `traj`.
    pub fn new(task_id: &str, n: usize, traj: TrajConfig) -> Result<Self, VecEnvError> {
        if n == 0 || n > MAX_VEC_ENVS {
            return Err(VecEnvError::Size(n));
        }
        let envs: Vec<TrajectoryEnv> = (0..n)
            .map(|_| task::make(task_id).map(|t| TrajectoryEnv::new(t, traj.clone())))
            .collect::<Result<_, _>>()?;
        let e = &envs[0];
        let info = e.task().info();
        let spec = e.task().spec();
        let (obs_dim, plan_dim) = (spec.observation.dim(), info.layout.dim());
        let layout = ObsLayout {
            max_len: info.plan.max_len,
            plan_dim,
            k: traj.k,
            frame_dim: e.frame_dim(),
            obs_dim,
            act_dim: spec.action.dim(),
            gc_dim: obs_dim + info.goal_dim,
            sgc_dim: obs_dim + plan_dim,
            max_steps: info.max_steps,
        };
        Ok(Self {
            envs,
            obs: vec![None; n],
            tokens: vec![(u64::MAX, Vec::new(), Vec::new()); n],
            ended: vec![false; n],
            episodes: vec![0; n],
            seed: 0,
            pool: None,
            layout,
        })
    }

    /// The shapes of one env's inputs.
    pub fn layout(&self) -> &ObsLayout {
        &self.layout
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Never true: a batch holds at least one env.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The envs, for inspection (scenes, plans, digests).
    pub fn envs(&self) -> &[TrajectoryEnv] {
        &self.envs
    }

    /// Draws every later episode from a fixed training pool of the task's plans, as
    /// `env.train_pool` does for tr2's own PPO: the episode's seed picks one (layout, plan
    /// variant) entry uniformly.
    pub fn set_pool(&mut self, pool: Option<PoolSpec>) {
        let plan_variants = self.envs[0].task().info().plan_variants;
        self.pool = pool.map(|p| Pool::new(p.layouts, p.variants, plan_variants));
    }

    /// The env seed of env `i`'s `episode`-th episode: consecutive seeds across the batch first.
    fn seed_of(&self, i: usize, episode: u64) -> u64 {
        self.seed.wrapping_add(i as u64).wrapping_add(episode.wrapping_mul(self.envs.len() as u64))
    }

    /// Resets env `i` for its `episode`-th episode: from its seed, or from the pool entry the seed picks.
    fn reset_env(&mut self, i: usize, episode: u64) -> Result<TrajObs, VecEnvError> {
        let s = self.seed_of(i, episode);
        Ok(match &self.pool {
            Some(pool) => {
                let (seed, variant) = pool.eval_entry(s);
                self.envs[i].reset_variant(seed, variant)?
            }
            None => self.envs[i].reset(s)?,
        })
    }

    /// Starts every env: env `i` from seed `seed + i`, later episodes from `seed + i + n·e`.
    pub fn reset(&mut self, seed: u64) -> Result<ObsBatch, VecEnvError> {
        self.seed = seed;
        for i in 0..self.envs.len() {
            self.episodes[i] = 0;
            self.ended[i] = false;
            self.obs[i] = Some(self.reset_env(i, 0)?);
        }
        Ok(self.gather())
    }

    /// Steps every env with its row of `actions` (`[n, act_dim]`), in parallel where rayon is on;
    /// envs whose episode ended on the previous step are reset instead.
    pub fn step(&mut self, actions: &[f32]) -> Result<StepBatch, VecEnvError> {
        let (n, a) = (self.envs.len(), self.layout.act_dim);
        if actions.len() != n * a {
            return Err(VecEnvError::ActionShape { expected: n * a, got: actions.len() });
        }
        if self.obs.iter().any(Option::is_none) {
            return Err(VecEnvError::NotReset);
        }
        let ended = self.ended.clone();
        let results = step_some(&mut self.envs, actions, a, &ended);
        let mut out = StepBatch {
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            success: vec![false; n],
            reset: ended.clone(),
            ..StepBatch::default()
        };
        for (i, r) in results.into_iter().enumerate() {
            if ended[i] {
                self.episodes[i] += 1;
                self.obs[i] = Some(self.reset_env(i, self.episodes[i])?);
                self.ended[i] = false;
                continue;
            }
            let (obs, step) =
                r.expect("a live env was stepped").map_err(|source| VecEnvError::Env { index: i, source })?;
            out.reward[i] = step.reward;
            out.terminated[i] = step.terminated;
            out.truncated[i] = step.truncated;
            out.success[i] = step.info.success;
            self.ended[i] = step.terminated || step.truncated;
            self.obs[i] = Some(obs);
        }
        out.obs = self.gather();
        Ok(out)
    }

    fn gather(&mut self) -> ObsBatch {
        let l = &self.layout;
        let n = self.envs.len();
        let mut b = ObsBatch {
            plan: Vec::with_capacity(n * l.max_len * l.plan_dim),
            plan_mask: Vec::with_capacity(n * l.max_len),
            frames: Vec::with_capacity(n * l.k * l.frame_dim),
            frame_mask: Vec::with_capacity(n * l.k),
            gc: Vec::with_capacity(n * l.gc_dim),
            sgc: Vec::with_capacity(n * l.sgc_dim),
        };
        for ((env, obs), cached) in self.envs.iter().zip(&self.obs).zip(&mut self.tokens) {
            let obs = obs.as_ref().expect("gathered after a reset");
            if cached.0 != obs.plan_version {
                let tokens = PlanTokens::new(env.policy_tokens(), l.max_len);
                *cached = (obs.plan_version, tokens.values, tokens.mask.iter().map(|&m| u8::from(m)).collect());
            }
            b.plan.extend_from_slice(&cached.1);
            b.plan_mask.extend_from_slice(&cached.2);
            b.frames.extend_from_slice(&obs.frames);
            b.frame_mask.extend(obs.frame_mask.iter().map(|&m| u8::from(m)));
            b.gc.extend(env.gc_input());
            b.sgc.extend(env.sgc_input());
        }
        b
    }
}

/// One env's step, or `None` where it was skipped.
pub(crate) type Stepped = Option<Result<(TrajObs, StepResult), EnvError>>;

/// Steps the envs not marked `skip` with their rows of `actions`; in parallel where rayon is on
/// (PPO's rollout steps all of them through here too).
pub(crate) fn step_some(envs: &mut [TrajectoryEnv], actions: &[f32], act_dim: usize, skip: &[bool]) -> Vec<Stepped> {
    let one = |(e, (a, s)): (&mut TrajectoryEnv, (&[f32], &bool))| (!s).then(|| e.step(a));
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        envs.par_iter_mut().zip(actions.par_chunks(act_dim).zip(skip.par_iter())).map(one).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        envs.iter_mut().zip(actions.chunks(act_dim).zip(skip.iter())).map(one).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::EpisodeDigest;

    #[test]
    fn shapes_follow_the_layout_and_bad_input_is_refused() {
        let mut v = VecEnv::new("box-pusher", 3, TrajConfig::default()).unwrap();
        let l = v.layout().clone();
        assert_eq!((l.max_len, l.plan_dim, l.k, l.frame_dim, l.act_dim, l.gc_dim, l.sgc_dim), (32, 4, 2, 4, 2, 6, 8));
        assert!(matches!(v.step(&[0.0; 6]), Err(VecEnvError::NotReset)));
        let b = v.reset(10).unwrap();
        assert_eq!(b.plan.len(), 3 * 32 * 4);
        assert_eq!(b.frames.len(), 3 * 2 * 4);
        assert_eq!(b.gc.len(), 3 * 6);
        assert!(matches!(v.step(&[0.0; 5]), Err(VecEnvError::ActionShape { expected: 6, got: 5 })));
        let err = v.step(&[0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(err.to_string().starts_with("env 1:"), "{err}");
        assert!(matches!(VecEnv::new("box-pusher", 0, TrajConfig::default()), Err(VecEnvError::Size(0))));
        assert!(matches!(VecEnv::new("nope", 1, TrajConfig::default()), Err(VecEnvError::Task(_))));
    }

    /// With a pool, every episode starts from one of the pool's layouts with that entry's plan.
    #[test]
    fn a_pool_draws_every_episode_from_its_entries() {
        let pool = Pool::new(2, 1, 4);
        let start_of = |seed: u64, variant: usize| {
            let mut e = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::default());
            e.reset_variant(seed, variant).unwrap().obs
        };
        let entries: Vec<Vec<f32>> = (0..2).map(|j| start_of(pool.entry(j).0, pool.entry(j).1)).collect();
        let mut v = VecEnv::new("box-pusher", 3, TrajConfig::default()).unwrap();
        v.set_pool(Some(PoolSpec { layouts: 2, variants: 1 }));
        let mut seen = std::collections::BTreeSet::new();
        for seed in 0..10 {
            v.reset(seed).unwrap();
            for env in v.envs() {
                let j = entries.iter().position(|e| *e == env.task().observe()).expect("a pool layout");
                seen.insert(j);
            }
        }
        assert_eq!(seen.len(), 2, "both entries come up");
    }

    /// Each env of the batch runs exactly the episode a lone env runs from the same seed, and the
    /// step after an episode ends resets it (Gymnasium's next-step autoreset).
    #[test]
    fn the_batch_equals_lone_envs_and_resets_on_the_next_step() {
        let traj = TrajConfig::default();
        let mut v = VecEnv::new("box-pusher", 2, traj.clone()).unwrap();
        v.reset(100).unwrap();
        let mut lone = TrajectoryEnv::new(task::make("box-pusher").unwrap(), traj);
        let first = lone.reset(101).unwrap();
        let mut digest = EpisodeDigest::new(&first.obs);
        let mut vdigest = EpisodeDigest::new(&first.obs);
        let action = |t: usize| [(t as f32 * 0.1).sin(), (t as f32 * 0.07).cos()];
        let mut t = 0;
        loop {
            let a = action(t);
            let (obs, r) = lone.step(&a).unwrap();
            digest.step(&a, &obs.obs, r.reward);
            let mut both = [0.0; 4];
            both[2..].copy_from_slice(&a);
            let s = v.step(&both).unwrap();
            vdigest.step(&a, &v.envs()[1].task().observe(), s.reward[1]);
            assert_eq!(s.obs.frames[8..16], obs.frames[..], "step {t}");
            t += 1;
            if r.terminated || r.truncated {
                assert!(s.terminated[1] || s.truncated[1]);
                break;
            }
        }
        assert_eq!(t, 200, "a random walk runs to the time limit");
        assert_eq!(digest.hex(), vdigest.hex());
        // The next step resets env 1 from seed 100 + 1 + 2 and ignores its action.
        let s = v.step(&[0.0, 0.0, 1.0, 1.0]).unwrap();
        assert!(s.reset[1] && s.reset[0] && s.reward[1] == 0.0, "both ran to the limit");
        let fresh = lone.reset(103).unwrap();
        assert_eq!(s.obs.frames[8..16], fresh.frames[..]);
        // Its plan tokens are the new episode's, not the cached ones of the last.
        let tokens = PlanTokens::new(lone.policy_tokens(), 32);
        assert_eq!(s.obs.plan[128..256], tokens.values[..]);
    }
}
