//! Warm start: clone the task's scripted oracle into the actor before PPO (DAgger).
//!
//! This is not in the paper, which trains TR² by PPO alone. It is an option
//! (`[warm_start]` in a run's config) for CPU budgets far below the paper's 40 M
//! steps: round 0 records the oracle's own episodes; each later round lets the
//! actor drive (the oracle's action is still the label, and it still takes over
//! with probability `0.5^round`), so the data covers the states the actor
//! reaches by its own mistakes. The actor's mean is fitted by MSE on the whole
//! aggregate; its `log_std` is then set to the per-dimension RMS residual, the
//! Gaussian maximum-likelihood value, capped at the config's initial value.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Tensor, TensorData};
use rand::RngExt;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::collect::{Buffer, oracle_label, prefill};
use super::{Trainer, host};
use crate::controller::{Controller, gather_inputs, step_input};
use crate::rollout::TRAIN_SEED_BASE;
use crate::task;
use crate::traj_env::{PlaneAxes, TrajConfig};

/// Settings of the DAgger warm start (all rounds together take `rounds · episodes` episodes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WarmStartConfig {
    /// Data-collection rounds; round 0 is the oracle alone.
    pub rounds: usize,
    /// Episodes per round.
    pub episodes: usize,
    /// Adam steps on the aggregate after each round.
    pub steps: usize,
    /// Samples per Adam step.
    pub batch: usize,
    /// Adam learning rate of the cloning steps.
    pub lr: f64,
    /// If set, each round's rate falls from `lr` to this on a cosine; a rate that ends low fits the
    /// oracle's thresholds (release within 12 mm) more finely than a constant one. Unset: constant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_lr: Option<f64>,
    /// Index of the first round: the oracle takes over with probability `0.5^round`, so a warm
    /// start that continues a clone (`tr2 train --init-from … --warm-start`) can skip the
    /// oracle-only rounds.
    #[serde(default)]
    pub first_round: usize,
    /// If > 0, each cloning sample's scene is moved by a random `(dx, dy)`, each uniform in
    /// `±shift_xy` m: every plan and observation dimension named `*_x` or `*_y`. Only for tasks
    /// whose oracle and physics do not care where on the plane the scene is (Block Stacking's
    /// table, not a maze's walls); the label, a function of relative positions, stays.
    #[serde(default)]
    pub shift_xy: f32,
    /// If > 0, each cloning sample's scene is raised by a random `dz`, uniform in `±shift_z` m:
    /// every plan and observation dimension named `*_z` (not in the paper). The table moves with
    /// it, so no absolute height tells the clone when to stop lowering or closing; only heights
    /// relative to the block and to the plan do, and those are what a taller tower keeps.
    #[serde(default)]
    pub shift_z: f32,
    /// Roll every episode to its time limit, as the reference's training episodes do, instead
    /// of ending it at the first success. The clone then also learns what follows success: going
    /// home, which the next part of a multi-block build waits for. Off keeps the shipped runs'
    /// recipe.
    #[serde(default)]
    pub full_episodes: bool,
}

impl WarmStartConfig {
    /// Checks the values; names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.rounds == 0 || self.episodes == 0 || self.steps == 0 || self.batch == 0 {
            return Err("warm_start.rounds, episodes, steps and batch must be at least 1".into());
        }
        if !self.lr.is_finite() || self.lr <= 0.0 {
            return Err("warm_start.lr must be a finite number > 0".into());
        }
        if !self.shift_xy.is_finite() || self.shift_xy < 0.0 {
            return Err("warm_start.shift_xy must be a finite number >= 0".into());
        }
        if !self.shift_z.is_finite() || self.shift_z < 0.0 {
            return Err("warm_start.shift_z must be a finite number >= 0".into());
        }
        if self.final_lr.is_some_and(|f| !f.is_finite() || f <= 0.0 || f > self.lr) {
            return Err("warm_start.final_lr must be a finite number in (0, warm_start.lr]".into());
        }
        Ok(())
    }

    /// The learning rate of cloning step `step` of a round.
    fn lr_at(&self, step: usize) -> f64 {
        match self.final_lr {
            None => self.lr,
            Some(end) => {
                let t = step as f64 / (self.steps.max(2) - 1) as f64;
                end + 0.5 * (self.lr - end) * (1.0 + (std::f64::consts::PI * t.min(1.0)).cos())
            }
        }
    }
}

/// What one warm-start round measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundReport {
    /// Round index (0 = oracle only).
    pub round: usize,
    /// Samples in the aggregate after this round.
    pub samples: usize,
    /// Fraction of this round's episodes that succeeded (driven by the mixture).
    pub success_rate: f64,
    /// MSE of the actor's mean on the aggregate's last minibatches, after fitting.
    pub mse: f64,
    /// The actor's `log_std` after the round.
    pub log_std: Vec<f32>,
    /// Wall-clock seconds since the warm start began, this round included.
    #[serde(default)]
    pub wall_s: f64,
}

/// The error of a warm start that was asked to stop.
pub const WARM_START_STOPPED: &str = "the warm start was stopped";

/// Seeds of warm-start episodes: a block of the training range no PPO epoch reaches first.
fn seed_of(run_seed: u64, round: usize, episode: usize) -> u64 {
    TRAIN_SEED_BASE + (1 << 61) + (run_seed % (1 << 20)) * (1 << 32) + (round as u64) * (1 << 24) + episode as u64
}

impl Trainer {
    /// Runs the warm start of the run's config (if any) on the actor; `on_round` sees each round.
    /// `stop` is asked between batches of episodes: once it says stop, the warm start ends with
    /// [`WARM_START_STOPPED`] (a cancelled job does not wait for the round).
    pub fn warm_start(
        &mut self,
        on_round: &mut dyn FnMut(&RoundReport),
        stop: &dyn Fn() -> bool,
    ) -> Result<Vec<RoundReport>, String> {
        // `Trainer::new` validated the config, warm start included.
        let Some(ws) = self.cfg.warm_start.clone() else { return Ok(Vec::new()) };
        let n = self.cfg.ppo.n_envs;
        let mut buf = Buffer::default();
        let mut plans: Vec<Vec<Vec<f32>>> = Vec::new();
        let mut rng = crate::rng(self.cfg.seed ^ 0xc10e);
        // Its own Adam: PPO starts with fresh optimiser state, as the reference's fine-tune stage does.
        let mut optim: ModuleOptimizer = AdamConfig::new().init();
        let start = web_time::Instant::now();
        let mut reports = Vec::new();
        for round in ws.first_round..ws.first_round + ws.rounds {
            let takeover = 0.5f64.powi(round as i32);
            let mut successes = 0usize;
            for first in (0..ws.episodes).step_by(n) {
                if stop() {
                    return Err(WARM_START_STOPPED.into());
                }
                let count = n.min(ws.episodes - first);
                let seeds: Vec<u64> = (first..first + count).map(|e| seed_of(self.cfg.seed, round, e)).collect();
                successes += self.record(&seeds, takeover, &mut rng, &mut buf, &mut plans)?;
            }
            let mse = self.fit(&ws, &buf, &plans, &mut optim, &mut rng)?;
            let report = RoundReport {
                round,
                samples: buf.plan_id.len(),
                success_rate: successes as f64 / ws.episodes as f64,
                mse,
                log_std: host(self.net.log_std().inner()),
                wall_s: start.elapsed().as_secs_f64(),
            };
            on_round(&report);
            reports.push(report);
        }
        Ok(reports)
    }

    /// Plays one episode per seed side by side; records every step with the oracle's action as
    /// label, executing it with probability `takeover` and the actor's mean otherwise. Returns the successes.
    fn record(
        &self,
        seeds: &[u64],
        takeover: f64,
        rng: &mut crate::Rng,
        buf: &mut Buffer,
        plans: &mut Vec<Vec<Vec<f32>>>,
    ) -> Result<usize, String> {
        let m = &self.cfg.model;
        let infer = self.device.clone().inner();
        let net = self.net.valid();
        let full = self.cfg.warm_start.as_ref().is_some_and(|ws| ws.full_episodes);
        let traj_cfg = TrajConfig { early_success: !full, ..TrajConfig::for_policy(m) };
        let mut envs = Vec::with_capacity(seeds.len());
        let mut obs = Vec::with_capacity(seeds.len());
        let mut oracles: Vec<Box<dyn Controller>> = Vec::with_capacity(seeds.len());
        for &seed in seeds {
            let mut env = self.cfg.make_env(traj_cfg.clone())?;
            obs.push(env.reset(seed).map_err(|e| e.to_string())?);
            oracles.push(crate::controller::oracle(env.task()));
            envs.push(env);
        }
        let mut versions: Vec<u64> = obs.iter().map(|o| o.plan_version).collect();
        let mut plan_of: Vec<usize> = Vec::with_capacity(seeds.len());
        for env in &envs {
            plans.push(env.policy_tokens().to_vec());
            plan_of.push(plans.len() - 1);
        }
        let mut cache = prefill(&net, plans, &plan_of, &infer);
        let mut live: Vec<bool> = vec![true; seeds.len()];
        let mut successes = 0;
        while live.iter().any(|&l| l) {
            // One gather per step: its rows are the recorded samples and, when the actor drives, its input.
            let inp = gather_inputs(m.model, &envs, &obs);
            let (fw, flat_w) = (m.k * m.frame_dim(), if inp.flat.is_empty() { 0 } else { m.flat_dim });
            for i in (0..envs.len()).filter(|&i| live[i]) {
                buf.frames.extend_from_slice(&inp.frames[i * fw..(i + 1) * fw]);
                buf.mask.extend_from_slice(&inp.mask[i * m.k..(i + 1) * m.k]);
                buf.flat.extend_from_slice(&inp.flat[i * flat_w..(i + 1) * flat_w]);
            }
            let means = if takeover < 1.0 {
                let out = net.forward(&cache, &step_input(m, inp, (0..envs.len()).collect(), &infer), false);
                out.mean.into_data().iter::<f32>().collect::<Vec<f32>>()
            } else {
                Vec::new()
            };
            for i in 0..envs.len() {
                if !live[i] {
                    continue;
                }
                let label = oracle_label(oracles[i].as_mut(), &envs[i], &obs[i]);
                buf.actions.extend_from_slice(&label);
                buf.plan_id.push(plan_of[i]);
                let action = if rng.random::<f64>() < takeover {
                    label
                } else {
                    means[i * m.act_dim..(i + 1) * m.act_dim].to_vec()
                };
                let (next, r) = envs[i].step(&action).map_err(|e| e.to_string())?;
                obs[i] = next;
                if r.terminated || r.truncated {
                    live[i] = false;
                    successes += r.info.success as usize;
                }
            }
            // A part switch or re-plan changes the plan mid-episode; later samples refer to the new one.
            let changed: Vec<usize> =
                (0..envs.len()).filter(|&i| live[i] && obs[i].plan_version != versions[i]).collect();
            for &i in &changed {
                versions[i] = obs[i].plan_version;
                plans.push(envs[i].policy_tokens().to_vec());
                plan_of[i] = plans.len() - 1;
            }
            if !changed.is_empty() {
                cache = prefill(&net, plans, &plan_of, &infer);
            }
        }
        Ok(successes)
    }

    /// Fits the actor's mean to the labels (MSE, Adam), then sets `log_std` to the RMS residual.
    /// Returns the mean MSE of the last tenth of the steps.
    fn fit(
        &mut self,
        ws: &WarmStartConfig,
        buf: &Buffer,
        plans: &[Vec<Vec<f32>>],
        optim: &mut ModuleOptimizer,
        rng: &mut crate::Rng,
    ) -> Result<f64, String> {
        let m = self.cfg.model.clone();
        let total = buf.plan_id.len();
        let batch = ws.batch.min(total);
        let mut order = plan_chunked_order(&buf.plan_id, rng);
        let shifts = ws.shift_xy > 0.0 || ws.shift_z > 0.0;
        let axes = if shifts { Some(ShiftAxes::of_task(&self.cfg.task, &m)?) } else { None };
        let mut cursor = 0;
        let tail = (ws.steps / 10).max(1);
        let mut sq = vec![0.0f64; m.act_dim];
        let mut counted = 0usize;
        for step in 0..ws.steps {
            if cursor + batch > total {
                order = plan_chunked_order(&buf.plan_id, rng);
                cursor = 0;
            }
            let idx = &order[cursor..cursor + batch];
            cursor += batch;
            let mb = match &axes {
                Some(axes) => {
                    let (sub, sub_plans) = axes.shifted(buf, idx, plans, &m, [ws.shift_xy, ws.shift_z], rng);
                    sub.minibatch(&(0..idx.len()).collect::<Vec<_>>(), &sub_plans, &m, &self.device)
                }
                None => buf.minibatch(idx, plans, &m, &self.device),
            };
            let err = self.net.actor_mean(&mb.plans, &mb.input) - mb.actions;
            if step + tail >= ws.steps {
                let e: Vec<f32> = err.clone().inner().into_data().iter::<f32>().collect();
                for (j, v) in e.iter().enumerate() {
                    sq[j % m.act_dim] += (*v as f64).powi(2);
                }
                counted += batch;
            }
            let loss = err.powi_scalar(2).mean();
            let grads = GradientsParams::from_grads(loss.backward(), &self.net);
            self.net = optim.step(ws.lr_at(step), self.net.clone(), grads);
        }
        let per_dim: Vec<f32> = sq.iter().map(|s| (s / counted.max(1) as f64) as f32).collect();
        let log_std: Vec<f32> = per_dim.iter().map(|v| (0.5 * v.max(1e-8).ln()).clamp(-3.0, m.log_std_init)).collect();
        let device = self.device.clone();
        self.net = self.net.clone().with_log_std(Tensor::from_data(TensorData::new(log_std, [m.act_dim]), &device));
        Ok(per_dim.iter().map(|&v| v as f64).sum::<f64>() / m.act_dim as f64)
    }
}

/// The input dimensions `warm_start.shift_xy` and `shift_z` move: the task's [`PlaneAxes`],
/// checked against the model's input sizes.
struct ShiftAxes {
    plane: PlaneAxes,
}

impl ShiftAxes {
    /// The plane and height dimensions of the task's plan and observation layouts.
    fn of_task(task_id: &str, m: &crate::model::ModelConfig) -> Result<Self, String> {
        let t = task::make(task_id).map_err(|e| e.to_string())?;
        let plane = PlaneAxes::of(t.as_ref());
        let fits = plane.plan.iter().all(|&(i, _)| i < m.plan_dim)
            && plane.obs.iter().all(|&(i, _)| i < m.frame_dim())
            && plane.plan_z.iter().all(|&i| i < m.plan_dim)
            && plane.obs_z.iter().all(|&i| i < m.frame_dim());
        if !fits {
            return Err(format!("{task_id}'s layouts do not fit the model's input sizes"));
        }
        Ok(Self { plane })
    }

    /// The samples `idx`, in order, each plan copy and its samples' frames moved by one random
    /// shift (a plan that appears in two chunks of the batch gets two shifts, as two copies):
    /// `(dx, dy)` within `±max[0]`, `dz` within `±max[1]`; a zero bound draws nothing.
    fn shifted(
        &self,
        buf: &Buffer,
        idx: &[usize],
        plans: &[Vec<Vec<f32>>],
        m: &crate::model::ModelConfig,
        max: [f32; 2],
        rng: &mut crate::Rng,
    ) -> (Buffer, Vec<Vec<Vec<f32>>>) {
        let (fd, k) = (m.frame_dim(), m.k);
        let mut out = Buffer::default();
        let mut out_plans: Vec<Vec<Vec<f32>>> = Vec::new();
        for chunk in idx.chunk_by(|a, b| buf.plan_id[*a] == buf.plan_id[*b]) {
            let mut draw = |m: f32| if m > 0.0 { rng.random_range(-m..=m) } else { 0.0 };
            let d = [draw(max[0]), draw(max[0])];
            let dz = draw(max[1]);
            let mut plan = plans[buf.plan_id[chunk[0]]].clone();
            for token in &mut plan {
                self.plane.move_state(token, d, dz);
            }
            out_plans.push(plan);
            for &s in chunk {
                let mut frames = buf.frames[s * k * fd..(s + 1) * k * fd].to_vec();
                for (f, mask) in frames.chunks_mut(fd).zip(&buf.mask[s * k..(s + 1) * k]) {
                    // Masked frames are padding the model never reads; leave them as they are.
                    if *mask {
                        self.plane.move_obs(f, d, dz);
                    }
                }
                out.frames.extend(frames);
                out.mask.extend_from_slice(&buf.mask[s * k..(s + 1) * k]);
                out.actions.extend_from_slice(&buf.actions[s * m.act_dim..(s + 1) * m.act_dim]);
                out.plan_id.push(out_plans.len() - 1);
            }
        }
        (out, out_plans)
    }
}

/// Samples taken together from one plan in a cloning minibatch.
const SAMPLES_PER_PLAN: usize = 16;

/// A random order of all samples in which runs of [`SAMPLES_PER_PLAN`] share a plan, so that a
/// minibatch computes a few plan prefixes rather than one per sample (cloning data holds
/// hundreds of short episodes, each its own plan; the prefill would dominate otherwise).
fn plan_chunked_order(plan_id: &[usize], rng: &mut crate::Rng) -> Vec<usize> {
    let mut by_plan: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    for (s, &p) in plan_id.iter().enumerate() {
        by_plan.entry(p).or_default().push(s);
    }
    let mut chunks: Vec<Vec<usize>> = Vec::new();
    for mut samples in by_plan.into_values() {
        samples.shuffle(rng);
        chunks.extend(samples.chunks(SAMPLES_PER_PLAN).map(<[usize]>::to_vec));
    }
    chunks.shuffle(rng);
    chunks.concat()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Arch, ModelConfig};
    use crate::ppo::{PpoConfig, TrainConfig};
    use burn::tensor::Device;

    /// One round of one episode and one step of one sample: only the values a test changes matter.
    fn tiny() -> WarmStartConfig {
        WarmStartConfig {
            rounds: 1,
            episodes: 1,
            steps: 1,
            batch: 1,
            lr: 1e-3,
            final_lr: None,
            first_round: 0,
            shift_xy: 0.0,
            shift_z: 0.0,
            full_episodes: false,
        }
    }

    /// A Box Pusher GPT2 run of `ws` on `n_envs` envs (PPO never runs in these tests).
    fn box_pusher_clone(ws: WarmStartConfig, n_envs: usize) -> TrainConfig {
        TrainConfig {
            task: "box-pusher".into(),
            seed: 4,
            model: ModelConfig::box_pusher(Arch::Gpt2),
            ppo: PpoConfig { n_envs, steps_per_epoch: 100 * n_envs, minibatch: 100, ..PpoConfig::default() },
            warm_start: Some(ws),
            validation: Default::default(),
            env: Default::default(),
            plan: Default::default(),
        }
    }

    #[test]
    fn a_warm_start_fits_the_oracle_and_narrows_the_policy() {
        let ws = WarmStartConfig { rounds: 2, episodes: 8, steps: 150, batch: 128, ..tiny() };
        let mut trainer = Trainer::new(box_pusher_clone(ws, 4), &Device::flex()).unwrap();
        let mut seen = Vec::new();
        let reports = trainer.warm_start(&mut |r| seen.push(r.round), &|| false).unwrap();
        assert_eq!(seen, vec![0, 1]);
        // Round 0 is the oracle driving: it solves these training seeds.
        assert!(reports[0].success_rate >= 0.75, "oracle round: {:?}", reports[0]);
        assert!(reports[1].samples > reports[0].samples);
        // An untrained actor's tanh mean is far from the oracle's saturated pushes (MSE ≈ 0.5);
        // a fitted one is not, and its log_std follows the residual below the initial -0.5.
        assert!(reports[1].mse < 0.3, "{:?}", reports[1]);
        assert!(reports[1].log_std.iter().all(|&l| (-3.0..-0.5).contains(&l)), "{:?}", reports[1]);
    }

    #[test]
    fn a_stop_ends_the_warm_start_and_the_validation_between_episodes() {
        let ws = WarmStartConfig { rounds: 2, episodes: 8, steps: 150, batch: 128, ..tiny() };
        let mut cfg = box_pusher_clone(ws, 4);
        cfg.validation =
            crate::ppo::ValidationConfig { every: 1, episodes: 40, seed: crate::ppo::VALIDATION_SEED_BASE };
        let mut trainer = Trainer::new(cfg.clone(), &Device::flex()).unwrap();
        // Round 0 is two batches of 4 episodes: stopped when asked before the second, it never finishes.
        let asked = std::cell::Cell::new(0);
        let mut seen = Vec::new();
        let err = trainer.warm_start(&mut |r| seen.push(r.round), &|| {
            asked.set(asked.get() + 1);
            asked.get() > 1
        });
        assert_eq!(err.unwrap_err(), WARM_START_STOPPED);
        assert!(seen.is_empty() && asked.get() == 2);
        // Validation: stopped before its first chunk gives nothing; never stopped, its chunks add
        // up to the one evaluation of all its episodes.
        assert!(trainer.validate_until(&|| true).unwrap().is_none());
        let chunked = trainer.validate().unwrap();
        let (net, device) = (trainer.net.valid(), Device::flex());
        let opts = crate::rollout::EpisodeOptions {
            physics: Some(cfg.env.physics()),
            max_steps: cfg.env.max_steps,
            ..Default::default()
        };
        let whole =
            crate::rollout::evaluate_policy("box-pusher", &net, &cfg.model, 40, cfg.validation.seed, &opts, &device)
                .unwrap()
                .0;
        assert_eq!(chunked, whole);
    }

    /// The oracle solves box-pusher seeds well inside its 200 steps; full episodes record all 200.
    #[test]
    fn full_episodes_run_past_success_to_the_time_limit() {
        let run = |full_episodes| {
            let ws = WarmStartConfig { episodes: 2, full_episodes, ..tiny() };
            let mut trainer = Trainer::new(box_pusher_clone(ws, 2), &Device::flex()).unwrap();
            trainer.warm_start(&mut |_| {}, &|| false).unwrap().remove(0)
        };
        let (short, full) = (run(false), run(true));
        assert_eq!(short.success_rate, 1.0);
        assert_eq!(full.success_rate, 1.0, "success is still counted once the episode runs on");
        assert!(short.samples < 2 * 200, "{short:?}");
        assert_eq!(full.samples, 2 * 200, "{full:?}");
    }

    #[test]
    fn a_scene_shift_moves_the_plane_positions_of_plan_and_frames_together() {
        let stack = ModelConfig { plan_dim: 6, obs_dim: 17, act_dim: 4, k: 5, ..ModelConfig::box_pusher(Arch::Gpt2) };
        let axes = ShiftAxes::of_task("stack-train", &stack).unwrap();
        assert_eq!(axes.plane.plan, vec![(0, 0), (1, 1), (3, 0), (4, 1)], "hand and block x, y; no heights");
        assert_eq!(axes.plane.obs, vec![(0, 0), (1, 1), (10, 0), (11, 1)], "no velocities, openings or angles");
        let ws = WarmStartConfig { shift_xy: 0.1, ..tiny() };
        let gc = TrainConfig {
            task: "box-pusher".into(),
            seed: 1,
            model: ModelConfig::box_pusher(Arch::Gc),
            ppo: PpoConfig::default(),
            warm_start: Some(WarmStartConfig { shift_xy: 0.0, ..ws.clone() }),
            validation: Default::default(),
            env: Default::default(),
            plan: Default::default(),
        };
        gc.validate().unwrap();
        let shifted = TrainConfig { warm_start: Some(ws), ..gc };
        assert!(shifted.validate().is_err_and(|e| e.contains("shift_xy")));
        // In the goal frame every goal sits at the origin; a shift would move it off.
        let framed = ModelConfig { goal_frame: true, ..ModelConfig::box_pusher(Arch::Gpt2) };
        let both = TrainConfig { model: framed.clone(), ..shifted.clone() };
        assert!(both.validate().is_err_and(|e| e.contains("goal_frame")));
        let gc_framed = TrainConfig { model: ModelConfig { model: Arch::Gc, ..framed }, warm_start: None, ..shifted };
        assert!(gc_framed.validate().is_err_and(|e| e.contains("model.goal_frame")));

        // Box Pusher: every dim is a plane position; k = 2 frames of 4, two plans.
        let m = ModelConfig::box_pusher(Arch::Gpt2);
        let axes = ShiftAxes::of_task("box-pusher", &m).unwrap();
        let plans = vec![vec![vec![0.0; 4]; 3], vec![vec![1.0; 4]; 2]];
        let buf = Buffer {
            frames: (0..3 * 8).map(|v| v as f32).collect(),
            mask: vec![false, true, true, true, true, true],
            actions: vec![0.5, -0.5, 0.25, -0.25, 1.0, -1.0],
            plan_id: vec![0, 0, 1],
            ..Buffer::default()
        };
        let (out, out_plans) = axes.shifted(&buf, &[1, 0, 2], &plans, &m, [0.1, 0.0], &mut crate::rng(3));
        assert_eq!(out_plans.len(), 2, "one copy per run of a plan");
        assert_eq!(out.plan_id, vec![0, 0, 1]);
        assert_eq!(out.actions, [&buf.actions[2..4], &buf.actions[..2], &buf.actions[4..]].concat(), "labels stay");
        assert_eq!(out.mask, [&buf.mask[2..4], &buf.mask[..2], &buf.mask[4..]].concat());
        let d = [out_plans[0][0][0], out_plans[0][0][1]];
        assert!(d.iter().all(|v| v.abs() <= 0.1 && *v != 0.0), "{d:?}");
        assert!(out_plans[0].iter().all(|t| t == &vec![d[0], d[1], d[0], d[1]]));
        // Sample 1 (first out): both frames valid and moved by the plan's shift.
        let moved: Vec<f32> = (8..16).map(|v| v as f32 + d[v % 2]).collect();
        assert!(out.frames[..8].iter().zip(&moved).all(|(a, b)| (a - b).abs() < 1e-6));
        // Sample 0: its first frame is padding and stays; its second moves.
        assert_eq!(&out.frames[8..12], &buf.frames[..4]);
        assert!((out.frames[12] - (4.0 + d[0])).abs() < 1e-6 && (out.frames[13] - (5.0 + d[1])).abs() < 1e-6);
        let e = out_plans[1][0][0] - 1.0;
        assert!((out.frames[16] - (16.0 + e)).abs() < 1e-6 && e != d[0], "the other plan has its own shift");
    }

    #[test]
    fn a_height_shift_raises_the_heights_of_plan_and_frames_together() {
        let m = ModelConfig { plan_dim: 6, obs_dim: 17, act_dim: 4, k: 2, ..ModelConfig::box_pusher(Arch::Gpt2) };
        let axes = ShiftAxes::of_task("stack-train", &m).unwrap();
        assert_eq!(
            (axes.plane.plan_z.clone(), axes.plane.obs_z.clone()),
            (vec![2, 5], vec![2, 12]),
            "hand and block heights"
        );
        let plans = vec![vec![vec![0.0; 6]; 3]];
        let buf = Buffer {
            frames: (0..2 * 17).map(|v| v as f32).collect(),
            mask: vec![false, true],
            actions: vec![0.1; 4],
            plan_id: vec![0],
            ..Buffer::default()
        };
        let (out, out_plans) = axes.shifted(&buf, &[0], &plans, &m, [0.0, 0.12], &mut crate::rng(5));
        let dz = out_plans[0][0][2];
        assert!(dz != 0.0 && dz.abs() <= 0.12, "{dz}");
        assert!(out_plans[0].iter().all(|t| t == &vec![0.0, 0.0, dz, 0.0, 0.0, dz]), "plane positions stay");
        assert_eq!(&out.frames[..17], &buf.frames[..17], "padding stays");
        for (i, (a, b)) in out.frames[17..].iter().zip(&buf.frames[17..]).enumerate() {
            let want = if i == 2 || i == 12 { b + dz } else { *b };
            assert!((a - want).abs() < 1e-6, "dim {i}: {a} vs {want}");
        }
        let framed_z = ModelConfig { goal_frame: true, goal_frame_z: true, ..m.clone() };
        let cfg = TrainConfig {
            task: "stack-train".into(),
            seed: 1,
            model: framed_z,
            ppo: PpoConfig::default(),
            warm_start: Some(WarmStartConfig { shift_z: 0.1, ..tiny() }),
            validation: Default::default(),
            env: Default::default(),
            plan: Default::default(),
        };
        assert!(cfg.validate().is_err_and(|e| e.contains("shift_z")), "the height frame pins the goal at 0");
    }

    #[test]
    fn the_cloning_order_is_a_permutation_in_runs_of_one_plan() {
        let plan_id: Vec<usize> = (0..256).map(|s| s / 64).collect();
        let order = plan_chunked_order(&plan_id, &mut crate::rng(1));
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..256).collect::<Vec<_>>());
        let distinct = |w: &[usize]| w.iter().map(|&s| plan_id[s]).collect::<std::collections::BTreeSet<_>>().len();
        assert!(order.chunks(16).all(|w| distinct(w) == 1));
        assert!(order.chunks(64).any(|w| distinct(w) > 1), "chunks are shuffled across plans");
    }

    #[test]
    fn seeds_stay_apart_from_eval_and_between_rounds() {
        let a = seed_of(1332, 0, 0);
        assert!(a >= TRAIN_SEED_BASE);
        assert_ne!(seed_of(1332, 1, 0), a);
        assert_ne!(seed_of(1332, 0, 1), a);
    }

    #[test]
    fn bad_warm_start_values_are_named() {
        let ws = WarmStartConfig { rounds: 0, ..tiny() };
        assert!(ws.validate().unwrap_err().contains("warm_start.rounds"));
        let ws = WarmStartConfig { lr: f64::NAN, ..tiny() };
        assert!(ws.validate().unwrap_err().contains("warm_start.lr"));
        let ws = WarmStartConfig { final_lr: Some(1e-2), ..tiny() };
        assert!(ws.validate().unwrap_err().contains("warm_start.final_lr"));
        let ws = WarmStartConfig { final_lr: None, shift_xy: -0.1, ..ws };
        assert!(ws.validate().unwrap_err().contains("warm_start.shift_xy"));
        let ws = WarmStartConfig { shift_xy: 0.0, shift_z: f32::NAN, ..ws };
        assert!(ws.validate().unwrap_err().contains("warm_start.shift_z"));
    }

    #[test]
    fn the_cloning_rate_falls_on_a_cosine_when_asked() {
        let ws = WarmStartConfig { steps: 101, final_lr: Some(1e-5), ..tiny() };
        assert!((ws.lr_at(0) - 1e-3).abs() < 1e-12);
        assert!((ws.lr_at(50) - (1e-5 + 0.5 * (1e-3 - 1e-5))).abs() < 1e-9);
        assert!((ws.lr_at(100) - 1e-5).abs() < 1e-12);
        let constant = WarmStartConfig { final_lr: None, ..ws };
        assert_eq!(constant.lr_at(77), 1e-3);
    }
}
