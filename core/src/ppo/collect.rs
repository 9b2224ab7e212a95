//! One epoch's experience: vectorised rollouts through the plan prefix cache into a buffer of
//! transitions, each sample referring to its plan by id.

use burn::module::Module;
use burn::tensor::{Device, Tensor};
use rand::RngExt;
use rand::distr::weighted::WeightedIndex;
use rand_distr::{Distribution, StandardNormal};

use super::{Trainer, host};
use crate::controller::{Controller, Inputs, gather_inputs, step_input};
use crate::model::policy::{StepInput, tensor2};
use crate::model::{ActorCritic, ModelConfig, PlanBatch, PolicyCache};
use crate::plan::PlanFamily;
use crate::ppo::math;
use crate::rollout::{Pool, TRAIN_SEED_BASE};
use crate::task;
use crate::traj_env::{TrajConfig, TrajObs, TrajectoryEnv};

/// This epoch's streams of episode starts: pool entries and plan families.
pub(super) struct Starts {
    pub(super) pool: Option<(Pool, crate::Rng)>,
    pub(super) plans: Option<(WeightedIndex<f32>, crate::Rng)>,
}

/// How one training episode starts.
pub(super) struct Start {
    pub(super) seed: u64,
    pub(super) family: PlanFamily,
    pub(super) draw: u64,
}

/// An epoch's transitions, the plans they refer to by id, and episode statistics.
pub(super) type Collected = (Buffer, Vec<Vec<Vec<f32>>>, EpochEpisodes);

/// The epoch's transitions, sample `s = t·n_envs + env`.
#[derive(Default)]
pub(super) struct Buffer {
    pub(super) frames: Vec<f32>,
    pub(super) mask: Vec<bool>,
    pub(super) flat: Vec<f32>,
    pub(super) actions: Vec<f32>,
    /// The oracle's action at each sample (`[S, act_dim]`), only under `ppo.bc_coef`.
    pub(super) labels: Vec<f32>,
    pub(super) logp: Vec<f32>,
    pub(super) plan_id: Vec<usize>,
    pub(super) traj: Vec<math::Trajectory>,
}

/// The model inputs of a minibatch: each distinct plan once, the samples grouped by it.
pub(super) struct Minibatch {
    pub(super) plans: PlanBatch,
    pub(super) input: StepInput,
    pub(super) actions: Tensor<2>,
    pub(super) labels: Option<Tensor<2>>,
}

impl Buffer {
    /// Gathers samples `idx` into model inputs, numbering their plans in order of first appearance.
    pub(super) fn minibatch(
        &self,
        idx: &[usize],
        plans: &[Vec<Vec<f32>>],
        m: &ModelConfig,
        device: &Device,
    ) -> Minibatch {
        let mut local: Vec<usize> = Vec::new();
        let mut remap = std::collections::HashMap::new();
        let plan_of: Vec<usize> = idx
            .iter()
            .map(|&s| {
                *remap.entry(self.plan_id[s]).or_insert_with(|| {
                    local.push(self.plan_id[s]);
                    local.len() - 1
                })
            })
            .collect();
        let rows = |v: &[f32], w: usize| -> Vec<f32> {
            idx.iter().flat_map(|&s| v[s * w..(s + 1) * w].iter().copied()).collect()
        };
        let inp = Inputs {
            frames: rows(&self.frames, m.k * m.frame_dim()),
            mask: idx.iter().flat_map(|&s| self.mask[s * m.k..(s + 1) * m.k].iter().copied()).collect(),
            flat: if self.flat.is_empty() { Vec::new() } else { rows(&self.flat, m.flat_dim) },
        };
        let refs: Vec<&[Vec<f32>]> = local.iter().map(|&u| plans[u].as_slice()).collect();
        Minibatch {
            plans: PlanBatch::new(&refs, 0, device),
            input: step_input(m, inp, plan_of, device),
            actions: tensor2(rows(&self.actions, m.act_dim), idx.len(), m.act_dim, device),
            labels: (!self.labels.is_empty())
                .then(|| tensor2(rows(&self.labels, m.act_dim), idx.len(), m.act_dim, device)),
        }
    }
}

#[derive(Default)]
pub(super) struct EpisodeStats {
    pub(super) returns: Vec<f64>,
    pub(super) successes: usize,
    pub(super) match_frac: f64,
}

impl EpisodeStats {
    pub(super) fn record(&mut self, ret: f64, success: bool, frac: f64) {
        self.returns.push(ret);
        self.successes += success as usize;
        self.match_frac += frac;
    }

    pub(super) fn finish(self) -> EpochEpisodes {
        let n = self.returns.len().max(1) as f64;
        EpochEpisodes {
            return_mean: self.returns.iter().sum::<f64>() / n,
            success_rate: self.successes as f64 / n,
            match_frac: self.match_frac / n,
        }
    }
}

pub(super) struct EpochEpisodes {
    pub(super) return_mean: f64,
    pub(super) success_rate: f64,
    pub(super) match_frac: f64,
}

pub(super) fn prefill(
    net: &ActorCritic,
    plans: &[Vec<Vec<f32>>],
    plan_of_env: &[usize],
    device: &Device,
) -> PolicyCache {
    let refs: Vec<&[Vec<f32>]> = plan_of_env.iter().map(|&u| plans[u].as_slice()).collect();
    net.prefill(&PlanBatch::new(&refs, 0, device))
}

pub(super) fn values_of(
    net: &ActorCritic,
    cache: &PolicyCache,
    m: &ModelConfig,
    envs: &[TrajectoryEnv],
    obs: &[TrajObs],
    device: &Device,
) -> Vec<f32> {
    let inp = gather_inputs(m.model, envs, obs);
    host(net.forward(cache, &step_input(m, inp, (0..envs.len()).collect(), device), false).value)
}

pub(super) type Stepped = (TrajObs, crate::env::StepResult);

/// The oracle's action at `obs` as a training label: clamped to the action range the policy's mean can reach.
pub(super) fn oracle_label(oracle: &mut dyn Controller, env: &TrajectoryEnv, obs: &TrajObs) -> Vec<f32> {
    oracle.act(env, obs).iter().map(|a| a.clamp(-1.0, 1.0)).collect()
}

/// Steps every env with its slice of `actions`; in parallel where rayon is on.
pub(super) fn step_all(envs: &mut [TrajectoryEnv], actions: &[f32], act_dim: usize) -> Result<Vec<Stepped>, String> {
    let skip = vec![false; envs.len()];
    crate::vec_env::step_some(envs, actions, act_dim, &skip)
        .into_iter()
        .map(|r| r.expect("no env was skipped").map_err(|e| e.to_string()))
        .collect()
}

impl Trainer {
    /// Seeds of this run's epoch `e`, env `i`, episode `j`: above [`TRAIN_SEED_BASE`], so never an eval seed.
    pub(super) fn env_seed(&self, env: usize, episode: usize) -> u64 {
        let n = self.cfg.ppo.n_envs as u64;
        let per_epoch = (self.cfg.ppo.steps_per_epoch as u64 / n).max(1);
        let mixed = self.cfg.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40;
        TRAIN_SEED_BASE
            + mixed * (1 << 40) % (1 << 60)
            + ((self.epoch as u64 * n + env as u64) * per_epoch + episode as u64)
    }

    /// This epoch's training pool and the stream its entries are drawn from; `None` without one.
    pub(super) fn pool(&self) -> Option<(Pool, crate::Rng)> {
        let layouts = self.cfg.env.train_pool;
        let variants = task::make(&self.cfg.task).ok()?.info().plan_variants;
        let stream = self.cfg.seed ^ 0x706f_6f6c ^ (self.epoch as u64).wrapping_mul(0xd6e8_feb8_6659_fd93);
        (layouts > 0).then(|| (Pool::new(layouts, self.cfg.env.pool_variants, variants), crate::rng(stream)))
    }

    /// This epoch's stream of plan families, on a stream of its own so that a run without a mix
    /// draws its layouts exactly as before; `None` for the heuristic alone.
    pub(super) fn plan_mix(&self) -> Option<(WeightedIndex<f32>, crate::Rng)> {
        let stream = self.cfg.seed ^ 0x706c_616e ^ (self.epoch as u64).wrapping_mul(0x8ebc_6af0_9c88_c6e3);
        // `validate` has checked the weights.
        self.cfg.plan.index().ok().flatten().map(|index| (index, crate::rng(stream)))
    }

    /// How env `env`'s `episode`-th episode this epoch starts: its env seed, from a fresh layout
    /// or a uniform draw from the pool, and its plan: the heuristic's variant (`seed % 4`, as
    /// [`TrajectoryEnv::reset`], or the pool entry's), or a family drawn from the mix.
    pub(super) fn episode_start(&self, env: usize, episode: usize, starts: &mut Starts) -> Start {
        let (seed, variant) = match &mut starts.pool {
            Some((pool, rng)) => pool.entry(rng.random_range(0..pool.len() as u64)),
            None => {
                let seed = self.env_seed(env, episode);
                (seed, (seed % 4) as usize)
            }
        };
        match &mut starts.plans {
            Some((index, rng)) => {
                let family = self.cfg.plan.generators[index.sample(rng)];
                let draw = if family.is_heuristic() { variant as u64 } else { rng.random() };
                Start { seed, family, draw }
            }
            None => Start { seed, family: PlanFamily::Heuristic, draw: variant as u64 },
        }
    }

    pub(super) fn collect(&mut self) -> Result<Collected, String> {
        let p = self.cfg.ppo.clone();
        let m = self.cfg.model.clone();
        let steps = p.steps_per_epoch / p.n_envs;
        let net = self.net.valid();
        let infer = self.device.clone().inner();
        let mut rng = crate::rng(self.cfg.seed ^ (self.epoch as u64).wrapping_mul(0xa076_1d64_78bd_642f));
        let traj_cfg = TrajConfig { early_success: false, ..TrajConfig::for_policy(&m) };
        let mut envs: Vec<TrajectoryEnv> = Vec::with_capacity(p.n_envs);
        let mut obs = Vec::with_capacity(p.n_envs);
        let mut episodes = vec![0usize; p.n_envs];
        let mut starts = Starts { pool: self.pool(), plans: self.plan_mix() };
        for i in 0..p.n_envs {
            let mut env = self.cfg.make_env(traj_cfg.clone())?;
            let st = self.episode_start(i, 0, &mut starts);
            obs.push(env.reset_drawn(st.seed, st.family, st.draw).map_err(|e| e.to_string())?);
            envs.push(env);
        }
        // Guided runs label every state the policy visits; an oracle may keep per-episode state.
        let guided = p.bc_coef > 0.0;
        let mut oracles: Vec<Box<dyn Controller>> =
            if guided { envs.iter().map(|e| crate::controller::oracle(e.task())).collect() } else { Vec::new() };
        // Every plan of the epoch gets an id; samples refer to their plan by it.
        let mut plans: Vec<Vec<Vec<f32>>> = envs.iter().map(|e| e.policy_tokens().to_vec()).collect();
        let mut plan_of_env: Vec<usize> = (0..p.n_envs).collect();
        let mut cache = prefill(&net, &plans, &plan_of_env, &infer);
        let n = p.n_envs;
        let mut buf = Buffer {
            frames: Vec::with_capacity(steps * n * m.k * m.frame_dim()),
            mask: Vec::with_capacity(steps * n * m.k),
            flat: Vec::new(),
            actions: Vec::with_capacity(steps * n * m.act_dim),
            labels: Vec::with_capacity(if guided { steps * n * m.act_dim } else { 0 }),
            logp: Vec::with_capacity(steps * n),
            plan_id: Vec::with_capacity(steps * n),
            traj: vec![math::Trajectory::default(); n],
        };
        let std: Vec<f32> = host(net.log_std()).iter().map(|l| l.exp()).collect();
        let log_std = host(net.log_std());
        let oracle_only: Vec<bool> = (0..m.act_dim).map(|a| p.bc_only && p.bc_dims.contains(&a)).collect();
        let mut stats = EpisodeStats::default();
        let mut ep_return = vec![0.0f64; n];
        // Whether the last step's next values wait for this step's forward.
        let mut pending_next = false;
        for _t in 0..steps {
            let inp = gather_inputs(m.model, &envs, &obs);
            buf.frames.extend_from_slice(&inp.frames);
            buf.mask.extend_from_slice(&inp.mask);
            buf.flat.extend_from_slice(&inp.flat);
            let out = net.forward(&cache, &step_input(&m, inp, (0..n).collect(), &infer), false);
            let mean = out.mean.into_data().iter::<f32>().collect::<Vec<f32>>();
            let values = host(out.value);
            let mut actions = vec![0.0f32; n * m.act_dim];
            for i in 0..n {
                let mut lp = 0.0f32;
                for a in 0..m.act_dim {
                    let z: f32 = StandardNormal.sample(&mut rng);
                    if oracle_only[a] {
                        actions[i * m.act_dim + a] = mean[i * m.act_dim + a];
                        continue;
                    }
                    actions[i * m.act_dim + a] = mean[i * m.act_dim + a] + std[a] * z;
                    lp += -0.5 * z * z - log_std[a] - 0.5 * (2.0 * std::f32::consts::PI).ln();
                }
                buf.logp.push(lp);
                buf.plan_id.push(plan_of_env[i]);
                if pending_next {
                    *buf.traj[i].next_values.last_mut().expect("a step was taken") = values[i];
                }
                buf.traj[i].values.push(values[i]);
            }
            buf.actions.extend_from_slice(&actions);
            for (oracle, (env, o)) in oracles.iter_mut().zip(envs.iter().zip(&obs)) {
                buf.labels.extend(oracle_label(oracle.as_mut(), env, o));
            }
            let results = step_all(&mut envs, &actions, m.act_dim)?;
            let mut ended = Vec::new();
            for (i, (o, r)) in results.into_iter().enumerate() {
                buf.traj[i].rewards.push(r.reward);
                buf.traj[i].terminated.push(r.terminated);
                buf.traj[i].episode_end.push(r.terminated || r.truncated);
                ep_return[i] += r.reward as f64;
                obs[i] = o;
                if r.terminated || r.truncated {
                    let ms = envs[i].match_state();
                    stats.record(
                        ep_return[i],
                        r.info.success,
                        ms.farthest as f64 / (envs[i].plan().full.len().max(2) - 1) as f64,
                    );
                    ep_return[i] = 0.0;
                    ended.push(i);
                }
            }
            // V(s_{t+1}) is the next step's own value, which that step's forward computes from the
            // same inputs and cache; only when an episode ends does its final observation need a
            // forward of its own, with the old plans, before the envs reset.
            if ended.is_empty() {
                for tr in buf.traj.iter_mut() {
                    tr.next_values.push(f32::NAN);
                }
                pending_next = true;
            } else {
                let next_values = values_of(&net, &cache, &m, &envs, &obs, &infer);
                for (tr, v) in buf.traj.iter_mut().zip(next_values) {
                    tr.next_values.push(v);
                }
                pending_next = false;
                for &i in &ended {
                    episodes[i] += 1;
                    let st = self.episode_start(i, episodes[i], &mut starts);
                    obs[i] = envs[i].reset_drawn(st.seed, st.family, st.draw).map_err(|e| e.to_string())?;
                    if guided {
                        oracles[i] = crate::controller::oracle(envs[i].task());
                    }
                    plans.push(envs[i].policy_tokens().to_vec());
                    plan_of_env[i] = plans.len() - 1;
                }
                cache = prefill(&net, &plans, &plan_of_env, &infer);
                // The value of the next step's observation is recomputed with the new plans next step.
            }
        }
        // The epoch cut is a truncation: its next value is V(current obs).
        if pending_next {
            let last = values_of(&net, &cache, &m, &envs, &obs, &infer);
            for (tr, v) in buf.traj.iter_mut().zip(last) {
                *tr.next_values.last_mut().expect("a step was taken") = v;
            }
        }
        for tr in buf.traj.iter_mut() {
            if let Some(last) = tr.episode_end.last_mut() {
                *last = true;
            }
        }
        Ok((buf, plans, stats.finish()))
    }
}
