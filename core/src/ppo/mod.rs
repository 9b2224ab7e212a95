//! PPO for translator policies (CleanRL's shape, the authors' settings).
//!
//! [`Trainer::run_epoch`] collects `steps_per_epoch` transitions from vectorised
//! trajectory envs (stepped in parallel with rayon on native), with batched policy
//! inference through the prefix cache, then runs the clipped-surrogate update on
//! minibatches whose samples share one prefix per distinct plan. The trainer takes
//! a burn `Device` and knows nothing of files or threads beyond rayon.

pub mod clone;
mod collect;
mod config;
pub mod math;
mod update;

pub use config::*;
pub use update::{surrogate_loss, value_loss};

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer, OptimizerRecord};
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::model::ActorCritic;
use crate::model::checkpoint::{Checkpoint, CheckpointHeader, FORMAT_VERSION};
use crate::rollout::{self, EpisodeOptions, EvalReport, RolloutError};
use crate::task::{self, TaskError};

/// Validation episodes run between two looks at a stop request.
pub const VALIDATION_CHUNK: usize = 16;

/// What one epoch measured (the fields of `metrics.jsonl`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochMetrics {
    /// Epochs completed, this one included.
    pub epoch: usize,
    /// Env steps so far.
    pub env_steps: u64,
    /// Env steps per second of this epoch (rollout and update).
    pub sps: f64,
    /// Mean return of the episodes that ended this epoch.
    pub return_mean: f64,
    /// Fraction of those episodes that succeeded.
    pub success_rate: f64,
    /// Mean of `farthest / (N - 1)` at the end of those episodes.
    pub match_frac: f64,
    /// Mean clipped-surrogate loss over the gradient steps taken.
    pub policy_loss: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Mean approx-KL.
    pub approx_kl: f64,
    /// Mean fraction of clipped ratios.
    pub clipfrac: f64,
    /// Entropy of the action distribution.
    pub entropy: f64,
    /// Explained variance of the values before the update.
    pub explained_variance: f64,
    /// Wall-clock seconds of training so far.
    pub wall_s: f64,
    /// Mean MSE of the actor's mean to the oracle's actions over the gradient steps (0 without `ppo.bc_coef`).
    #[serde(default)]
    pub bc_mse: f64,
    /// Seconds this epoch spent collecting experience.
    #[serde(default)]
    pub rollout_s: f64,
    /// Seconds this epoch spent in the update.
    #[serde(default)]
    pub update_s: f64,
}

/// The run's Adam: burn's, with the config's ε.
fn adam(p: &PpoConfig) -> ModuleOptimizer {
    AdamConfig::new().with_epsilon(p.adam_eps).init()
}

fn host(t: Tensor<1>) -> Vec<f32> {
    t.into_data().iter::<f32>().collect()
}

/// A PPO run in memory: networks, optimiser state and counters.
pub struct Trainer {
    cfg: TrainConfig,
    device: Device,
    net: ActorCritic,
    optim: ModuleOptimizer,
    epoch: usize,
    env_steps: u64,
    wall_s: f64,
}

impl Trainer {
    /// A fresh run; `device` is the inference device (training uses its autodiff form).
    pub fn new(cfg: TrainConfig, device: &Device) -> Result<Self, String> {
        cfg.validate()?;
        let device = device.clone().autodiff();
        let net = ActorCritic::new(&cfg.model, cfg.seed, &device);
        let optim = adam(&cfg.ppo);
        Ok(Self { cfg, device, net, optim, epoch: 0, env_steps: 0, wall_s: 0.0 })
    }

    /// A fresh run (epoch 0, fresh optimiser state, no warm start) whose actor and critic start from
    /// a checkpoint of the same model config: the reference's fine-tuning stage.
    pub fn from_checkpoint(cfg: TrainConfig, device: &Device, checkpoint: &[u8]) -> Result<Self, String> {
        let mut t = Self::new(cfg, device)?;
        let ck = Checkpoint::from_bytes(checkpoint, &t.device).map_err(|e| e.to_string())?;
        if ck.header.model != t.cfg.model {
            return Err("the checkpoint's model config differs from the run's config".into());
        }
        t.net = ck.net.train();
        Ok(t)
    }

    /// Continues a run from its latest checkpoint and optimiser state.
    pub fn resume(
        cfg: TrainConfig,
        device: &Device,
        latest: &[u8],
        optimizer: &[u8],
        progress: &Progress,
    ) -> Result<Self, String> {
        let mut t = Self::from_checkpoint(cfg, device, latest)?;
        let record = OptimizerRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(optimizer.to_vec()))
            .map_err(|e| format!("optimizer state: {e:?}"))?;
        t.optim = adam(&t.cfg.ppo).load_record(record);
        t.epoch = progress.epoch;
        t.env_steps = progress.env_steps;
        t.wall_s = progress.wall_s;
        Ok(t)
    }

    /// The resolved configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// Epochs completed.
    pub fn epoch(&self) -> usize {
        self.epoch
    }

    /// Counters to store beside the checkpoint for `resume`.
    pub fn progress(&self) -> Progress {
        Progress { epoch: self.epoch, env_steps: self.env_steps, wall_s: self.wall_s }
    }

    /// The current policy as a checkpoint (inference weights and header).
    pub fn checkpoint(&self, extra: serde_json::Value) -> Result<Checkpoint, TaskError> {
        let t = task::make(&self.cfg.task)?;
        Ok(Checkpoint {
            header: CheckpointHeader {
                format_version: FORMAT_VERSION,
                model: self.cfg.model.clone(),
                task: self.cfg.task.clone(),
                obs_names: t.spec().observation_names.iter().map(|s| s.to_string()).collect(),
                plan_layout: t.info().layout.names.iter().map(|s| s.to_string()).collect(),
                dynamics: self.cfg.env.dynamics,
                world_half: self.cfg.env.world_half,
                substeps: self.cfg.env.substeps,
                extra,
            },
            net: self.net.valid(),
        })
    }

    /// Whether this epoch count is due a validation (`validation.every` divides it).
    pub fn validation_due(&self) -> bool {
        let every = self.cfg.validation.every;
        every > 0 && self.epoch > 0 && self.epoch.is_multiple_of(every)
    }

    /// Runs the current deterministic policy on the validation seeds, as `tr2 eval` would (stop at
    /// the first success, the task's episode length).
    pub fn validate(&self) -> Result<EvalReport, RolloutError> {
        Ok(self.validate_until(&|| false)?.expect("never stopped"))
    }

    /// [`Self::validate`], in chunks of [`VALIDATION_CHUNK`] episodes with `stop` asked between
    /// them: `None` once it says stop (a cancelled job does not wait for the rest).
    pub fn validate_until(&self, stop: &dyn Fn() -> bool) -> Result<Option<EvalReport>, RolloutError> {
        let v = &self.cfg.validation;
        let (net, device) = (self.net.valid(), self.device.clone().inner());
        let opts = EpisodeOptions {
            physics: Some(self.cfg.env.physics()),
            max_steps: self.cfg.env.max_steps,
            ..Default::default()
        };
        let mut episodes = Vec::with_capacity(v.episodes);
        for first in (0..v.episodes).step_by(VALIDATION_CHUNK) {
            if stop() {
                return Ok(None);
            }
            let n = VALIDATION_CHUNK.min(v.episodes - first);
            let seed = v.seed.wrapping_add(first as u64);
            episodes
                .extend(rollout::evaluate_policy(&self.cfg.task, &net, &self.cfg.model, n, seed, &opts, &device)?.1);
        }
        Ok(Some(EvalReport::from_episodes(&self.cfg.task, v.seed, &episodes)))
    }

    /// The optimiser state, serialised.
    pub fn optimizer_bytes(&self) -> Result<Vec<u8>, String> {
        self.optim.to_record().into_bytes().map(|b| b.to_vec()).map_err(|e| format!("{e:?}"))
    }

    /// Collects one epoch of experience and updates the policy on it.
    pub fn run_epoch(&mut self) -> Result<EpochMetrics, String> {
        let start = web_time::Instant::now();
        if let (0, Some(l)) = (self.epoch, self.cfg.ppo.start_log_std) {
            let log_std = TensorData::new(vec![l; self.cfg.model.act_dim], [self.cfg.model.act_dim]);
            self.net = self.net.clone().with_log_std(Tensor::from_data(log_std, &self.device));
        }
        let (buffer, plans, stats) = self.collect()?;
        let rollout_s = start.elapsed().as_secs_f64();
        let update = self.update(buffer, &plans)?;
        self.epoch += 1;
        self.env_steps += self.cfg.ppo.steps_per_epoch as u64;
        let secs = start.elapsed().as_secs_f64();
        self.wall_s += secs;
        Ok(EpochMetrics {
            epoch: self.epoch,
            env_steps: self.env_steps,
            sps: self.cfg.ppo.steps_per_epoch as f64 / secs,
            return_mean: stats.return_mean,
            success_rate: stats.success_rate,
            match_frac: stats.match_frac,
            policy_loss: update.policy_loss,
            value_loss: update.value_loss,
            approx_kl: update.approx_kl,
            clipfrac: update.clipfrac,
            entropy: update.entropy,
            explained_variance: update.explained_variance,
            wall_s: self.wall_s,
            bc_mse: update.bc_mse,
            rollout_s,
            update_s: secs - rollout_s,
        })
    }

    /// Times one epoch's rollout alone (no update, counters unchanged): env steps per second.
    pub fn rollout_steps_per_second(&mut self) -> Result<f64, String> {
        let start = web_time::Instant::now();
        self.collect()?;
        Ok(self.cfg.ppo.steps_per_epoch as f64 / start.elapsed().as_secs_f64())
    }
}

/// The counters a resumed run continues from.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Epochs completed.
    pub epoch: usize,
    /// Env steps so far.
    pub env_steps: u64,
    /// Wall-clock seconds so far.
    pub wall_s: f64,
}

#[cfg(test)]
mod tests {
    use super::collect::{Start, Starts};
    use super::*;
    use crate::controller::{Controller, PolicyController};
    use crate::model::{Arch, ModelConfig};
    use crate::plan::PlanFamily;
    use crate::rollout::TRAIN_SEED_BASE;
    use crate::rollout::{EpisodeOptions, evaluate};
    use crate::traj_env::{TrajConfig, TrajectoryEnv};

    /// A TR²-GPT2 run on box-pusher with these PPO settings.
    fn box_pusher_run(seed: u64, ppo: PpoConfig) -> TrainConfig {
        TrainConfig {
            task: "box-pusher".into(),
            seed,
            model: ModelConfig::box_pusher(Arch::Gpt2),
            ppo,
            warm_start: None,
            validation: ValidationConfig::default(),
            env: EnvConfig::default(),
            plan: Default::default(),
        }
    }

    fn eval_return(net: &ActorCritic, cfg: &ModelConfig, device: &Device) -> f64 {
        let traj = TrajConfig::for_policy(cfg);
        let make = |_: &TrajectoryEnv| -> Box<dyn Controller> {
            Box::new(PolicyController::new(net.clone(), cfg.clone(), device))
        };
        evaluate("box-pusher", &traj, 32, 0, &EpisodeOptions::default(), &make).unwrap().0.return_mean
    }

    /// `env.reward = "task"` pays the task term alone while the matcher still follows the plan;
    /// the default pays the trajectory terms on the same episode.
    #[test]
    fn a_task_reward_run_pays_the_task_term_alone() {
        let env: EnvConfig = serde_json::from_str(r#"{"reward": "task"}"#).unwrap();
        let cfg =
            TrainConfig { model: ModelConfig::box_pusher(Arch::Gc), env, ..box_pusher_run(1, PpoConfig::default()) };
        assert_eq!(cfg.env.reward, crate::reward::RewardMode::Task);
        let traj = TrajConfig::for_policy(&cfg.model);
        let trajectory = TrainConfig { env: EnvConfig::default(), ..cfg.clone() };
        let run = |cfg: &TrainConfig| {
            let mut env = cfg.make_env(traj.clone()).unwrap();
            let mut obs = env.reset(7).unwrap();
            let mut oracle = crate::controller::oracle(env.task());
            let (mut plan_terms, mut task_terms, mut total) = (0.0, 0.0, 0.0);
            while !env.is_over() {
                let a = oracle.act(&env, &obs);
                let (next, r) = env.step(&a).unwrap();
                plan_terms += r.info.term("progress").unwrap() + r.info.term("end_bonus").unwrap();
                task_terms += r.info.term("task").unwrap();
                total += r.reward;
                obs = next;
            }
            (plan_terms, task_terms, total, env.match_state().farthest)
        };
        let (plan_terms, task_terms, total, farthest) = run(&cfg);
        assert_eq!(plan_terms, 0.0);
        assert!(task_terms < 0.0 && (total - task_terms).abs() < 1e-4, "task {task_terms}, total {total}");
        let (plan_default, task_default, _, farthest_default) = run(&trajectory);
        assert!(plan_default > 10.0, "the oracle's episode earns trajectory reward by default: {plan_default}");
        assert_eq!((task_default, farthest_default), (task_terms, farthest));
        assert!(farthest > 0);
    }

    /// Brax-style learning check: 20k env steps of PPO must lift the deterministic return on 32
    /// fixed eval seeds well above the untrained policy's (≈31) and a random policy's (≈27).
    #[test]
    fn a_short_ppo_run_learns_box_pusher() {
        let device = Device::flex();
        let ppo = PpoConfig {
            n_envs: 10,
            steps_per_epoch: 2000,
            minibatch: 500,
            passes: 4,
            lr: 1e-3,
            epochs: 10,
            ..Default::default()
        };
        let cfg = box_pusher_run(1332, ppo);
        let mut trainer = Trainer::new(cfg.clone(), &device).unwrap();
        let before = eval_return(&trainer.net.valid(), &cfg.model, &device);
        for _ in 0..cfg.ppo.epochs {
            trainer.run_epoch().unwrap();
        }
        let after = eval_return(&trainer.net.valid(), &cfg.model, &device);
        assert!(after > 45.0 && after > before + 15.0, "return before {before:.1}, after {after:.1}");
    }

    /// Under `bc_coef` every rollout state carries the oracle's action, and one update pulls the
    /// actor's mean on those states towards it, far more than the plain surrogate does.
    #[test]
    fn a_guided_update_pulls_the_actor_towards_the_oracle() {
        let device = Device::flex();
        let ppo =
            PpoConfig { n_envs: 4, steps_per_epoch: 800, minibatch: 200, lr: 1e-3, bc_coef: 5.0, ..Default::default() };
        let cfg = box_pusher_run(8, ppo);
        // The epoch's rollout is a function of the epoch and the weights, so a second collect
        // gives the same states to measure on.
        let mse_after_update = |cfg: TrainConfig| -> (f32, f32) {
            let mut trainer = Trainer::new(cfg.clone(), &device).unwrap();
            let (probe, plans, _) = trainer.collect().unwrap();
            let (buf, update_plans, _) = trainer.collect().unwrap();
            let idx: Vec<usize> = (0..probe.logp.len()).collect();
            let batch = probe.minibatch(&idx, &plans, &cfg.model, &device);
            let labels = batch.labels.clone().expect("a guided rollout labels every sample");
            let mse = |t: &Trainer| {
                let mean = t.net.actor_mean(&batch.plans, &batch.input);
                host((mean - labels.clone()).powi_scalar(2).mean().inner())[0]
            };
            let before = mse(&trainer);
            trainer.update(buf, &update_plans).unwrap();
            (before, mse(&trainer))
        };
        let (before, guided) = mse_after_update(cfg.clone());
        let plain = TrainConfig { ppo: PpoConfig { bc_coef: 0.0, ..cfg.ppo.clone() }, ..cfg.clone() };
        let mut trainer = Trainer::new(plain, &device).unwrap();
        assert!(trainer.collect().unwrap().0.labels.is_empty(), "unguided runs label nothing");
        assert_eq!(trainer.run_epoch().unwrap().bc_mse, 0.0);
        assert!(guided < 0.7 * before, "guided update: mse {before:.3} -> {guided:.3}");
    }

    /// A small Box Pusher run of `ppo` guided on action dim 1 only, and its trainer.
    fn guided_on_dim_one(ppo: PpoConfig) -> (TrainConfig, Trainer) {
        let cfg = box_pusher_run(8, PpoConfig { n_envs: 4, minibatch: 200, bc_dims: vec![1], ..ppo });
        let trainer = Trainer::new(cfg.clone(), &Device::flex()).unwrap();
        (cfg, trainer)
    }

    /// `bc_dims` guides only the listed action dimensions: the guided one moves to the oracle
    /// far more than the other, which only the surrogate moves.
    #[test]
    fn guidance_can_cover_one_action_dimension() {
        let device = Device::flex();
        let (cfg, mut trainer) =
            guided_on_dim_one(PpoConfig { steps_per_epoch: 800, lr: 1e-3, bc_coef: 5.0, ..Default::default() });
        let (probe, plans, _) = trainer.collect().unwrap();
        let (buf, update_plans, _) = trainer.collect().unwrap();
        let idx: Vec<usize> = (0..probe.logp.len()).collect();
        let batch = probe.minibatch(&idx, &plans, &cfg.model, &device);
        let labels = batch.labels.clone().expect("a guided rollout labels every sample");
        let per_dim = |t: &Trainer| -> Vec<f32> {
            let mean = t.net.actor_mean(&batch.plans, &batch.input);
            host((mean - labels.clone()).powi_scalar(2).mean_dim(0).flatten::<1>(0, 1).inner())
        };
        let before = per_dim(&trainer);
        trainer.update(buf, &update_plans).unwrap();
        let after = per_dim(&trainer);
        let fall = |d: usize| (before[d] - after[d]) / before[d];
        assert!(fall(1) > 0.3 && fall(1) > fall(0) + 0.2, "mse {before:?} -> {after:?}");
        let bad = TrainConfig { ppo: PpoConfig { bc_dims: vec![2], ..cfg.ppo.clone() }, ..cfg.clone() };
        assert!(bad.validate().unwrap_err().contains("ppo.bc_dims"));
    }

    /// Under `bc_only` the guided dim is acted on without noise and only the oracle teaches it: the
    /// surrogate leaves its log_std alone and moves the other's.
    #[test]
    fn oracle_only_dims_are_left_out_of_the_surrogate() {
        let device = Device::flex();
        let ppo = PpoConfig { steps_per_epoch: 400, lr: 1e-2, bc_coef: 1.0, bc_only: true, ..Default::default() };
        let (cfg, mut trainer) = guided_on_dim_one(ppo);
        let (buf, plans, _) = trainer.collect().unwrap();
        let idx: Vec<usize> = (0..buf.logp.len()).collect();
        let batch = buf.minibatch(&idx, &plans, &cfg.model, &device);
        let mean = host(trainer.net.actor_mean(&batch.plans, &batch.input).inner().flatten::<1>(0, 1));
        let acted: Vec<f32> = batch.actions.clone().into_data().iter::<f32>().collect();
        for (m, a) in mean.chunks(2).zip(acted.chunks(2)) {
            assert!((m[1] - a[1]).abs() < 1e-4, "the guided dim takes the mean: {m:?} {a:?}");
        }
        assert!(mean.chunks(2).zip(acted.chunks(2)).any(|(m, a)| (m[0] - a[0]).abs() > 1e-3), "dim 0 explores");
        let before = host(trainer.net.log_std().inner());
        trainer.update(buf, &plans).unwrap();
        let after = host(trainer.net.log_std().inner());
        assert_eq!(after[1], before[1]);
        assert_ne!(after[0], before[0]);
        let bad = TrainConfig { ppo: PpoConfig { bc_dims: vec![0, 1], ..cfg.ppo.clone() }, ..cfg.clone() };
        assert!(bad.validate().unwrap_err().contains("ppo.bc_only"));
    }

    /// Every float parameter of a module, flattened in visiting order.
    fn parameters(net: &ActorCritic) -> Vec<f32> {
        struct Collect(Vec<f32>);
        impl burn::module::ModuleVisitor for Collect {
            fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
                self.0.extend(param.val().into_data().iter::<f32>());
            }
        }
        let mut c = Collect(Vec::new());
        net.visit(&mut c);
        c.0
    }

    /// Adam's first step moves every parameter by at most its learning rate, so a fine-tuning update
    /// of one pass (one accumulated step over four minibatches) moves no weight further than `lr`,
    /// where the plain update's four steps move some further.
    #[test]
    fn accumulation_takes_one_step_per_pass() {
        let device = Device::flex();
        let lr = 1e-3;
        let ppo = PpoConfig { n_envs: 4, steps_per_epoch: 800, minibatch: 200, passes: 1, lr, ..Default::default() };
        let cfg = box_pusher_run(3, ppo);
        let moved = |accumulate_grads: bool| -> f64 {
            let cfg = TrainConfig { ppo: PpoConfig { accumulate_grads, ..cfg.ppo.clone() }, ..cfg.clone() };
            let mut trainer = Trainer::new(cfg, &device).unwrap();
            let before = parameters(&trainer.net);
            trainer.run_epoch().unwrap();
            let after = parameters(&trainer.net);
            before.iter().zip(&after).map(|(a, b)| (a - b).abs() as f64).fold(0.0, f64::max)
        };
        let (accumulated, plain) = (moved(true), moved(false));
        assert!(accumulated > 0.0 && accumulated <= lr * 1.01, "one accumulated step moved a weight by {accumulated}");
        assert!(plain > 1.5 * lr, "four plain steps moved no weight further than {plain}");
    }

    /// With the plans dealt into blocks an epoch still runs every pass and moves the weights; the
    /// same seed with the reference's sampler moves them differently (another minibatch order).
    #[test]
    fn plan_blocks_change_the_minibatches_not_the_update() {
        let device = Device::flex();
        let ppo = PpoConfig { n_envs: 4, steps_per_epoch: 800, minibatch: 200, passes: 2, ..Default::default() };
        let cfg = box_pusher_run(5, ppo);
        let after = |plan_blocks: usize| -> (Vec<f32>, Vec<f32>) {
            let cfg = TrainConfig { ppo: PpoConfig { plan_blocks, ..cfg.ppo.clone() }, ..cfg.clone() };
            let mut trainer = Trainer::new(cfg, &device).unwrap();
            let before = parameters(&trainer.net);
            let stats = trainer.run_epoch().unwrap();
            assert!(stats.update_s > 0.0 && stats.approx_kl.is_finite());
            (before, parameters(&trainer.net))
        };
        let ((b0, plain), (b1, blocked)) = (after(0), after(2));
        assert_eq!(b0, b1, "same seed, same initial weights");
        assert_ne!(plain, b0, "the reference's sampler moved nothing");
        assert_ne!(blocked, b1, "the blocked sampler moved nothing");
        assert_ne!(plain, blocked, "the blocks changed no minibatch");
    }

    #[test]
    fn a_run_can_start_from_another_runs_checkpoint() {
        let device = Device::flex();
        let ppo = PpoConfig { n_envs: 4, steps_per_epoch: 400, minibatch: 200, ..Default::default() };
        let cfg = box_pusher_run(11, ppo);
        let mut stage1 = Trainer::new(cfg.clone(), &device).unwrap();
        stage1.run_epoch().unwrap();
        let bytes = stage1.checkpoint(serde_json::json!({})).unwrap().to_bytes().unwrap();
        let tuned = Trainer::from_checkpoint(TrainConfig { seed: 12, ..cfg.clone() }, &device, &bytes).unwrap();
        assert_eq!(tuned.epoch(), 0);
        assert_eq!(host(tuned.net.log_std().inner()), host(stage1.net.log_std().inner()));
        let other = TrainConfig { model: ModelConfig { embed: 2 * cfg.model.embed, ..cfg.model.clone() }, ..cfg };
        let err = Trainer::from_checkpoint(other, &device, &bytes).err().unwrap();
        assert!(err.contains("model config differs"), "{err}");
        assert!(Trainer::from_checkpoint(stage1.cfg.clone(), &device, &bytes[..64]).is_err());
    }

    #[test]
    fn validation_runs_the_deterministic_policy_on_its_own_seeds() {
        let device = Device::flex();
        let ppo = PpoConfig { n_envs: 4, steps_per_epoch: 400, minibatch: 200, ..Default::default() };
        let validation = ValidationConfig { every: 2, episodes: 3, ..Default::default() };
        let cfg = TrainConfig { validation, ..box_pusher_run(13, ppo) };
        let mut trainer = Trainer::new(cfg.clone(), &device).unwrap();
        assert!(!trainer.validation_due(), "nothing to validate before the first epoch");
        trainer.run_epoch().unwrap();
        assert!(!trainer.validation_due());
        trainer.run_epoch().unwrap();
        assert!(trainer.validation_due());
        let report = trainer.validate().unwrap();
        assert_eq!((report.episodes, report.seed), (3, VALIDATION_SEED_BASE));
        // The same as evaluating the epoch's checkpoint by hand, as `tr2 eval` does.
        let ck = trainer.checkpoint(serde_json::json!({})).unwrap();
        let make = |_: &TrajectoryEnv| -> Box<dyn Controller> {
            Box::new(crate::controller::PolicyController::new(ck.net.clone(), cfg.model.clone(), &device))
        };
        let traj = TrajConfig::for_policy(&cfg.model);
        let by_hand =
            rollout::evaluate("box-pusher", &traj, 3, VALIDATION_SEED_BASE, &EpisodeOptions::default(), &make).unwrap();
        assert_eq!(report, by_hand.0);
        let bad = ValidationConfig { every: 1, seed: TRAIN_SEED_BASE - 1, episodes: 2 };
        let err = TrainConfig { validation: bad, ..cfg }.validate().unwrap_err();
        assert!(err.contains("validation"), "{err}");
    }

    #[test]
    fn during_the_critic_warmup_only_the_critic_learns() {
        let device = Device::flex();
        let ppo = PpoConfig { n_envs: 4, steps_per_epoch: 400, minibatch: 200, critic_warmup: 1, ..Default::default() };
        let cfg = box_pusher_run(6, ppo);
        let mut trainer = Trainer::new(cfg, &device).unwrap();
        let log_std = |t: &Trainer| host(t.net.log_std().inner());
        let start = log_std(&trainer);
        let m1 = trainer.run_epoch().unwrap();
        assert_eq!(log_std(&trainer), start, "the actor moved during the warm-up");
        assert!(m1.value_loss > 0.0);
        trainer.run_epoch().unwrap();
        assert_ne!(log_std(&trainer), start, "the actor never moved after it");
    }

    #[test]
    fn a_start_log_std_is_set_before_the_first_epoch_only() {
        let device = Device::flex();
        let ppo = PpoConfig {
            n_envs: 4,
            steps_per_epoch: 400,
            minibatch: 200,
            critic_warmup: 1,
            start_log_std: Some(-4.0),
            ..Default::default()
        };
        let cfg = box_pusher_run(6, ppo);
        let mut trainer = Trainer::new(cfg.clone(), &device).unwrap();
        trainer.run_epoch().unwrap();
        // The warm-up froze the actor, so what it holds is what the first rollout sampled with.
        assert_eq!(host(trainer.net.log_std().inner()), vec![-4.0; cfg.model.act_dim]);
        trainer.run_epoch().unwrap();
        assert_ne!(host(trainer.net.log_std().inner()), vec![-4.0; cfg.model.act_dim], "set again after epoch 1");
        let bad = PpoConfig { start_log_std: Some(f32::NAN), ..cfg.ppo.clone() };
        let err = TrainConfig { ppo: bad, ..cfg }.validate().unwrap_err();
        assert!(err.contains("start_log_std"), "{err}");
    }

    /// The update must see exactly what the rollout saw: before any step, every sample's
    /// log-prob recomputed through the shared-prefix training path equals the stored one.
    #[test]
    fn the_update_recomputes_the_rollout_log_probs() {
        let device = Device::flex();
        let ppo = PpoConfig { n_envs: 4, steps_per_epoch: 1200, minibatch: 300, ..Default::default() };
        let cfg = box_pusher_run(5, ppo);
        let mut trainer = Trainer::new(cfg.clone(), &device).unwrap();
        let (buf, plans, _) = trainer.collect().unwrap();
        let idx: Vec<usize> = (0..buf.logp.len()).step_by(7).collect();
        let distinct: std::collections::HashSet<usize> = idx.iter().map(|&s| buf.plan_id[s]).collect();
        assert!(distinct.len() > 4, "the epoch spans several plans per env");
        let batch = buf.minibatch(&idx, &plans, &cfg.model, &trainer.device);
        let net = &trainer.net;
        let logp = host(net.log_prob(net.actor_mean(&batch.plans, &batch.input), batch.actions).inner());
        for (j, &s) in idx.iter().enumerate() {
            assert!((logp[j] - buf.logp[s]).abs() < 1e-4, "sample {s}: {} vs {}", logp[j], buf.logp[s]);
        }
    }

    #[test]
    fn the_losses_training_calls_match_a_minibatch_by_hand() {
        let d = Device::flex().autodiff();
        let t = |v: [f32; 4]| Tensor::<1>::from_data(TensorData::new(v.to_vec(), [4]), &d);
        let logp = t([0.1, -0.2, 0.3, 0.0]).require_grad();
        let loss = surrogate_loss(logp.clone(), t([0.0; 4]), t([1.0, -1.0, 2.0, -0.5]), 0.2);
        // Ratios e^0.1, e^-0.2, e^0.3, 1: sample 2 is clipped to 1.2 (A > 0, r > 1 + ε); sample 1's
        // ratio 0.819 stays inside [0.8, 1.2].
        let (r0, r1) = (0.1f32.exp(), (-0.2f32).exp());
        let by_hand = -(r0 - r1 + 1.2 * 2.0 - 0.5) / 4.0;
        let got = loss.clone().into_data().iter::<f32>().next().unwrap();
        assert!((got - by_hand).abs() < 1e-6, "{got} vs {by_hand}");
        // The clipped sample passes no gradient; the others pass −r·A/n.
        let grads = loss.backward();
        let g: Vec<f32> = logp.grad(&grads).unwrap().into_data().iter::<f32>().collect();
        let want = [-r0 / 4.0, r1 / 4.0, 0.0, 0.5 / 4.0];
        for (a, b) in g.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{g:?} vs {want:?}");
        }
        // And the host-side copy the metrics use agrees.
        let host = math::clipped_surrogate(&[0.1, -0.2, 0.3, 0.0], &[0.0; 4], &[1.0, -1.0, 2.0, -0.5], 0.2);
        assert!((host - by_hand).abs() < 1e-6);
        let v = value_loss(t([1.0, 2.0, 3.0, 4.0]), t([1.5, 2.0, 2.0, 5.0])).into_data().iter::<f32>().next().unwrap();
        assert!((v - (0.25 + 0.0 + 1.0 + 1.0) / 4.0).abs() < 1e-6);
    }

    #[test]
    fn configs_are_validated_once_with_clear_messages() {
        let good = box_pusher_run(0, PpoConfig::default());
        good.validate().unwrap();
        let bad = TrainConfig { ppo: PpoConfig { n_envs: 7, ..PpoConfig::default() }, ..good.clone() };
        assert!(bad.validate().unwrap_err().contains("divisible by ppo.n_envs"));
        let bad = TrainConfig { model: ModelConfig::box_pusher(Arch::Sgc), ..good.clone() };
        bad.validate().unwrap();
        let bad = TrainConfig { ppo: PpoConfig { bc_coef: f32::NAN, ..PpoConfig::default() }, ..good.clone() };
        assert!(bad.validate().unwrap_err().contains("ppo.bc_coef"));
        let bad =
            TrainConfig { model: ModelConfig { flat_dim: 7, ..ModelConfig::box_pusher(Arch::Gc) }, ..good.clone() };
        assert!(bad.validate().unwrap_err().contains("model.flat_dim"));
        // Sizes that would exhaust the machine are refused before anything is built.
        let huge = ModelConfig { embed: 1 << 20, heads: 1, ..good.model.clone() };
        assert!(TrainConfig { model: huge, ..good.clone() }.validate().unwrap_err().contains("parameters"));
        let many = PpoConfig { n_envs: 1 << 20, steps_per_epoch: 1 << 20, ..PpoConfig::default() };
        assert!(TrainConfig { ppo: many, ..good.clone() }.validate().unwrap_err().contains("ppo.n_envs"));
        let env: EnvConfig = serde_json::from_str(r#"{"substeps": 0}"#).unwrap();
        assert!(TrainConfig { env, ..good.clone() }.validate().unwrap_err().contains("env.substeps is 0"));
        // A stacking run's rate reaches its env; Box Pusher has none to choose.
        let env: EnvConfig = serde_json::from_str(r#"{"substeps": 5}"#).unwrap();
        let stack = TrainConfig { task: "stack-train".into(), env, ..good.clone() };
        let task = stack.make_task().unwrap();
        let stack_env = task.as_any().downcast_ref::<crate::task::StackTask>().unwrap().env();
        assert_eq!(stack_env.config().substeps, 5);
        let refused = TrainConfig { task: "box-pusher".into(), ..stack }.make_task().err().unwrap();
        assert!(refused.contains("sub-steps"), "{refused}");
        // A run's episode length reaches its episodes; 0 is refused.
        let env: EnvConfig = serde_json::from_str(r#"{"max_steps": 7}"#).unwrap();
        let short = TrainConfig { env, ..good.clone() };
        let mut env = short.make_env(TrajConfig::for_policy(&short.model)).unwrap();
        env.reset(3).unwrap();
        let steps = std::iter::from_fn(|| (!env.is_over()).then(|| env.step(&[0.0, 0.0]).unwrap())).count();
        assert_eq!(steps, 7);
        let env: EnvConfig = serde_json::from_str(r#"{"max_steps": 0}"#).unwrap();
        assert!(TrainConfig { env, ..good.clone() }.validate().unwrap_err().contains("env.max_steps"));
    }

    #[test]
    fn a_plan_mix_draws_each_family_and_bad_mixes_are_refused() {
        let good = box_pusher_run(0, PpoConfig::default());
        let mixed =
            PlanMixConfig { generators: vec![PlanFamily::Heuristic, PlanFamily::Bend], weights: vec![1.0, 3.0] };
        let cfg = TrainConfig { plan: mixed.clone(), ..good.clone() };
        cfg.validate().unwrap();
        let trainer = Trainer::new(cfg.clone(), &Device::flex()).unwrap();
        let mut starts = Starts { pool: trainer.pool(), plans: trainer.plan_mix() };
        let drawn: Vec<Start> = (0..400).map(|e| trainer.episode_start(0, e, &mut starts)).collect();
        let bends = drawn.iter().filter(|s| s.family == PlanFamily::Bend).count();
        assert!((240..=360).contains(&bends), "weights 1:3 drew {bends} bends of 400");
        // Each bend has its own shape; the heuristic's draw is the layout's variant.
        let mut draws: Vec<u64> = drawn.iter().filter(|s| s.family == PlanFamily::Bend).map(|s| s.draw).collect();
        draws.dedup();
        assert!(draws.len() > 200);
        assert!(drawn.iter().filter(|s| s.family.is_heuristic()).all(|s| s.draw == s.seed % 4));
        // The mix leaves the layouts a run draws as they were without it.
        let plain = Trainer::new(good.clone(), &Device::flex()).unwrap();
        let mut plain_starts = Starts { pool: plain.pool(), plans: plain.plan_mix() };
        assert!(plain_starts.plans.is_none());
        for (e, st) in drawn.iter().enumerate().take(20) {
            assert_eq!(plain.episode_start(0, e, &mut plain_starts).seed, st.seed);
        }
        let bad = PlanMixConfig { weights: vec![1.0], ..mixed.clone() };
        assert!(TrainConfig { plan: bad, ..good.clone() }.validate().unwrap_err().contains("plan.weights"));
        let bad = PlanMixConfig { weights: vec![0.0, f32::NAN], ..mixed.clone() };
        assert!(TrainConfig { plan: bad, ..good.clone() }.validate().unwrap_err().contains("plan.weights"));
        let obstacles = TrainConfig { task: "box-pusher-obstacles".into(), plan: mixed, ..good };
        assert!(obstacles.validate().unwrap_err().contains("no `bend` plans"), "{:?}", obstacles.validate());
        // Configs name the families as people write them.
        let parsed: PlanMixConfig = serde_json::from_str(r#"{"generators": ["heuristic", "line", "bend"]}"#).unwrap();
        assert_eq!(parsed.generators, vec![PlanFamily::Heuristic, PlanFamily::Line, PlanFamily::Bend]);
    }
}
