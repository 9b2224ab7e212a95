//! One epoch's update: advantages and value targets per env, then the clipped-surrogate and value
//! steps over shuffled minibatches, each distinct plan's prefix computed once per minibatch.

use burn::optim::{GradientsAccumulator, GradientsParams};
use burn::tensor::{Tensor, TensorData};
use rand::seq::SliceRandom;

use super::collect::{Buffer, Minibatch};
use super::{Trainer, host, math};
use crate::model::policy::gaussian_log_prob_dims;
use crate::ppo::ValueTarget;

pub(super) struct UpdateStats {
    pub(super) policy_loss: f64,
    pub(super) value_loss: f64,
    pub(super) approx_kl: f64,
    pub(super) clipfrac: f64,
    pub(super) entropy: f64,
    pub(super) explained_variance: f64,
    pub(super) bc_mse: f64,
}

/// Sums of the per-minibatch losses and diagnostics of the steps taken.
#[derive(Default)]
pub(super) struct LossSums {
    pub(super) pl: f64,
    pub(super) vl: f64,
    pub(super) kl: f64,
    pub(super) cf: f64,
    pub(super) bc: f64,
    pub(super) count: usize,
}

impl LossSums {
    pub(super) fn add(&mut self, pl: f64, vl: f64, kl: f64, cf: f64, bc: f64) {
        self.pl += pl;
        self.vl += vl;
        self.kl += kl;
        self.cf += cf;
        self.bc += bc;
        self.count += 1;
    }

    pub(super) fn merge(&mut self, o: LossSums) {
        self.pl += o.pl;
        self.vl += o.vl;
        self.kl += o.kl;
        self.cf += o.cf;
        self.bc += o.bc;
        self.count += o.count;
    }
}

/// The actor's PPO loss, the clipped surrogate `−mean(min(r·A, clip(r, 1 − ε, 1 + ε)·A))` with
/// `r = exp(logp − logp_old)`.
pub fn surrogate_loss(logp: Tensor<1>, logp_old: Tensor<1>, adv: Tensor<1>, clip: f32) -> Tensor<1> {
    let ratio = (logp - logp_old).exp();
    (ratio.clone() * adv.clone()).min_pair(ratio.clamp(1.0 - clip, 1.0 + clip) * adv).mean().neg()
}

/// Each plan's sample indices, in sample order.
fn samples_by_plan(plan_id: &[usize], plans: usize) -> Vec<Vec<usize>> {
    let mut groups = vec![Vec::new(); plans];
    for (s, &u) in plan_id.iter().enumerate() {
        groups[u].push(s);
    }
    groups.retain(|g| !g.is_empty());
    groups
}

/// `order` becomes every sample once: the plans (`groups`) dealt at random into `blocks` blocks,
/// each block's samples shuffled, one block after another.
fn block_order(groups: &[Vec<usize>], blocks: usize, order: &mut Vec<usize>, rng: &mut crate::Rng) {
    let mut g: Vec<usize> = (0..groups.len()).collect();
    g.shuffle(rng);
    order.clear();
    for block in g.chunks(groups.len().div_ceil(blocks.max(1)).max(1)) {
        let start = order.len();
        order.extend(block.iter().flat_map(|&i| groups[i].iter().copied()));
        order[start..].shuffle(rng);
    }
}

/// The critic's loss: the mean squared error to its targets (no value clipping, as the reference).
pub fn value_loss(values: Tensor<1>, targets: Tensor<1>) -> Tensor<1> {
    (values - targets).powi_scalar(2).mean()
}

impl Trainer {
    pub(super) fn update(&mut self, buf: Buffer, plans: &[Vec<Vec<f32>>]) -> Result<UpdateStats, String> {
        let p = self.cfg.ppo.clone();
        let m = self.cfg.model.clone();
        let n = p.n_envs;
        let total = buf.logp.len();
        let steps = total / n;
        // Per-env GAE, then back to sample order s = t·n + i.
        let mut adv = vec![0.0f32; total];
        let mut ret = vec![0.0f32; total];
        let mut values = vec![0.0f32; total];
        for (i, tr) in buf.traj.iter().enumerate() {
            let (a, gae_return) = math::gae(tr, p.gamma, p.lambda);
            let r = match p.value_target {
                ValueTarget::Gae => gae_return,
                ValueTarget::RewardToGo => math::reward_to_go(tr, p.gamma),
            };
            for t in 0..steps {
                adv[t * n + i] = a[t];
                ret[t * n + i] = r[t];
                values[t * n + i] = tr.values[t];
            }
        }
        let explained_variance = math::explained_variance(&values, &ret) as f64;
        math::normalize(&mut adv);
        let mut rng = crate::rng(self.cfg.seed ^ 0x5eed ^ (self.epoch as u64).wrapping_mul(0x2545_f491_4f6c_dd1d));
        let by_plan = (p.plan_blocks > 1).then(|| samples_by_plan(&buf.plan_id, plans.len()));
        let mut order: Vec<usize> = Vec::with_capacity(total);
        let permute = |order: &mut Vec<usize>, rng: &mut crate::Rng| match &by_plan {
            Some(groups) => block_order(groups, p.plan_blocks, order, rng),
            None => {
                order.clear();
                order.extend(0..total);
                order.shuffle(rng);
            }
        };
        permute(&mut order, &mut rng);
        let mut cursor = 0;
        let per_pass = total.div_ceil(p.minibatch);
        let mut sums = LossSums::default();
        let threshold = p.kl_stop * p.target_kl;
        let critic_lr = p.critic_rate();
        // Under accumulation each minibatch's losses are scaled so that a pass sums to their mean.
        let scale = if p.accumulate_grads { 1.0 / per_pass as f32 } else { 1.0 };
        let actor_learns = self.epoch >= p.critic_warmup;
        // A 0/1 row over the action dims for a guided subset, with the subset's size.
        let bc_mask = (!p.bc_dims.is_empty()).then(|| {
            let a = m.act_dim;
            let row: Vec<f32> = (0..a).map(|d| if p.bc_dims.contains(&d) { 1.0 } else { 0.0 }).collect();
            let n = row.iter().filter(|&&v| v > 0.0).count();
            (Tensor::<2>::from_data(TensorData::new(row, [1, a]), &self.device), n)
        });
        // Under `bc_only` the surrogate sees the other dims only (the complement of the BC mask).
        let pg_mask = bc_mask.as_ref().filter(|_| p.bc_only).map(|(mask, _)| mask.clone().neg().add_scalar(1.0));
        'passes: for _ in 0..p.passes {
            // Under accumulation: this pass's sums and gradients, committed at its end.
            let mut pass = LossSums::default();
            let (mut acc_pi, mut acc_v) = (GradientsAccumulator::new(), GradientsAccumulator::new());
            for _ in 0..per_pass {
                // Consecutive slices of one permutation; re-permute when a slice would overrun.
                if cursor + p.minibatch > total {
                    permute(&mut order, &mut rng);
                    cursor = 0;
                }
                let idx = &order[cursor..cursor + p.minibatch];
                cursor += p.minibatch;
                let Minibatch { plans: plan_batch, input, actions, labels } =
                    buf.minibatch(idx, plans, &m, &self.device);
                let b = idx.len();
                let vec1 = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [b]), &self.device);
                let logp_old_h: Vec<f32> = idx.iter().map(|&s| buf.logp[s]).collect();
                let logp_old = vec1(logp_old_h.clone());
                let adv_t = vec1(idx.iter().map(|&s| adv[s]).collect());
                let ret_t = vec1(idx.iter().map(|&s| ret[s]).collect());
                // The actor and the critic are separate networks with separate losses, so their
                // passes run side by side (one per core); each then takes its own Adam step.
                let net = &self.net;
                let actor = || -> Result<(f64, f32, f32, f64, GradientsParams), String> {
                    let mean = net.actor_mean(&plan_batch, &input);
                    let logp = match &pg_mask {
                        None => net.log_prob(mean.clone(), actions.clone()),
                        Some(mask) => (gaussian_log_prob_dims(mean.clone(), net.log_std(), actions.clone())
                            * mask.clone())
                        .sum_dim(1)
                        .reshape([b]),
                    };
                    let logp_h = host(logp.clone().inner());
                    let kl = math::approx_kl(&logp_h, &logp_old_h);
                    let clipfrac = math::clip_fraction(&logp_h, &logp_old_h, p.clip);
                    let mut loss = surrogate_loss(logp, logp_old.clone(), adv_t.clone(), p.clip);
                    let value = host(loss.clone().inner())[0] as f64;
                    let mut bc_mse = 0.0;
                    if let Some(labels) = &labels {
                        let mse = match &bc_mask {
                            None => (mean - labels.clone()).powi_scalar(2).mean(),
                            Some((mask, n)) => {
                                ((mean - labels.clone()).powi_scalar(2) * mask.clone()).sum().div_scalar((b * n) as f32)
                            }
                        };
                        bc_mse = host(mse.clone().inner())[0] as f64;
                        loss = loss + mse.mul_scalar(p.bc_coef);
                    }
                    let grads = loss.mul_scalar(scale).backward();
                    Ok((value, kl, clipfrac, bc_mse, GradientsParams::from_grads(grads, net)))
                };
                let critic = || -> (f64, GradientsParams) {
                    let loss = value_loss(net.critic_value(&plan_batch, &input), ret_t.clone());
                    let value = host(loss.clone().inner())[0] as f64;
                    (value, GradientsParams::from_grads(loss.mul_scalar(scale).backward(), net))
                };
                #[cfg(feature = "parallel")]
                let (a, (v_loss, v_grads)) = rayon::join(actor, critic);
                #[cfg(not(feature = "parallel"))]
                let (a, (v_loss, v_grads)) = (actor(), critic());
                let (p_loss, mb_kl, clipfrac, bc_mse, p_grads) = a?;
                if p.accumulate_grads {
                    pass.add(p_loss, v_loss, mb_kl as f64, clipfrac as f64, bc_mse);
                    acc_pi.accumulate(&self.net, p_grads);
                    acc_v.accumulate(&self.net, v_grads);
                    continue;
                }
                // The KL check precedes the step: past the threshold neither network is updated.
                if mb_kl > threshold {
                    break 'passes;
                }
                sums.add(p_loss, v_loss, mb_kl as f64, clipfrac as f64, bc_mse);
                if actor_learns {
                    self.net = self.optim.step(p.lr, self.net.clone(), p_grads);
                }
                self.net = self.optim.step(critic_lr, self.net.clone(), v_grads);
            }
            if p.accumulate_grads {
                if pass.kl / pass.count.max(1) as f64 > threshold as f64 {
                    break 'passes;
                }
                sums.merge(pass);
                if actor_learns {
                    self.net = self.optim.step(p.lr, self.net.clone(), acc_pi.grads());
                }
                self.net = self.optim.step(critic_lr, self.net.clone(), acc_v.grads());
            }
        }
        let c = sums.count.max(1) as f64;
        let entropy = host(self.net.entropy().inner())[0] as f64;
        Ok(UpdateStats {
            policy_loss: sums.pl / c,
            value_loss: sums.vl / c,
            approx_kl: sums.kl / c,
            clipfrac: sums.cf / c,
            entropy,
            explained_variance,
            bc_mse: sums.bc / c,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{block_order, samples_by_plan};

    #[test]
    fn plan_blocks_take_every_sample_once_and_each_plan_whole() {
        // Sample s = t·n + env: 3 envs, the middle one re-planned at t = 2 (plan 3).
        let plan_id = [0, 1, 2, 0, 1, 2, 0, 3, 2, 0, 3, 2];
        let groups = samples_by_plan(&plan_id, 5);
        assert_eq!(groups, vec![vec![0, 3, 6, 9], vec![1, 4], vec![2, 5, 8, 11], vec![7, 10]]);
        for blocks in [2, 4] {
            let mut order = Vec::new();
            block_order(&groups, blocks, &mut order, &mut crate::rng(7));
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..plan_id.len()).collect::<Vec<_>>());
            // A plan's samples all lie in one block: after a plan's last sample it never recurs.
            let spans: Vec<(usize, usize)> = (0..4)
                .map(|u| {
                    let at: Vec<usize> = (0..order.len()).filter(|&i| plan_id[order[i]] == u).collect();
                    (at[0], *at.last().unwrap())
                })
                .collect();
            let per_block = 4 / blocks;
            for (u, &(first, last)) in spans.iter().enumerate() {
                let inside = (first..=last).map(|i| plan_id[order[i]]).collect::<std::collections::BTreeSet<_>>();
                assert!(inside.len() <= per_block, "blocks {blocks}: plan {u} spans {inside:?} in {order:?}");
            }
        }
    }
}
