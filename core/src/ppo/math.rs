//! PPO's maths as small named functions on plain slices (CleanRL-style), each
//! checked against a plain scalar loop and one case worked by hand.

/// One env's transitions, in time order.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Reward of step t.
    pub rewards: Vec<f32>,
    /// V(s_t).
    pub values: Vec<f32>,
    /// The value to bootstrap step t from: V(s_{t+1}), or V(final obs) when step t was
    /// truncated (time limit or the epoch's end). Ignored when `terminated[t]`.
    pub next_values: Vec<f32>,
    /// Step t reached a terminal state (no bootstrap).
    pub terminated: Vec<bool>,
    /// Step t ended the episode (terminated or truncated): the advantage chain is cut there.
    pub episode_end: Vec<bool>,
}

/// Generalised advantage estimation with correct truncation handling.
///
/// `δ_t = r_t + γ·(1 - term_t)·next_v_t - v_t`, `A_t = δ_t + γλ·(1 - end_t)·A_{t+1}`.
/// Returns `(advantages, returns = A + V)`.
pub fn gae(t: &Trajectory, gamma: f32, lambda: f32) -> (Vec<f32>, Vec<f32>) {
    let n = t.rewards.len();
    let mut adv = vec![0.0f32; n];
    let mut next_adv = 0.0f32;
    for i in (0..n).rev() {
        let bootstrap = if t.terminated[i] { 0.0 } else { t.next_values[i] };
        let delta = t.rewards[i] + gamma * bootstrap - t.values[i];
        let carry = if t.episode_end[i] { 0.0 } else { next_adv };
        adv[i] = delta + gamma * lambda * carry;
        next_adv = adv[i];
    }
    let ret = adv.iter().zip(&t.values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// Discounted reward-to-go per step, each episode's tail bootstrapped from `next_values` where
/// it was truncated (0 where it terminated): the GAE return at λ = 1.
pub fn reward_to_go(t: &Trajectory, gamma: f32) -> Vec<f32> {
    let mut ret = vec![0.0f32; t.rewards.len()];
    let mut next = 0.0f32;
    for i in (0..t.rewards.len()).rev() {
        let tail = if t.terminated[i] {
            0.0
        } else if t.episode_end[i] {
            t.next_values[i]
        } else {
            next
        };
        ret[i] = t.rewards[i] + gamma * tail;
        next = ret[i];
    }
    ret
}

/// `(x - mean) / (std + 1e-8)` with the population standard deviation.
pub fn normalize(x: &mut [f32]) {
    if x.is_empty() {
        return;
    }
    let n = x.len() as f64;
    let mean = x.iter().map(|v| *v as f64).sum::<f64>() / n;
    let var = x.iter().map(|v| (*v as f64 - mean).powi(2)).sum::<f64>() / n;
    let std = var.sqrt() + 1e-8;
    for v in x.iter_mut() {
        *v = ((*v as f64 - mean) / std) as f32;
    }
}

/// The clipped surrogate loss `-mean(min(r·A, clip(r, 1-ε, 1+ε)·A))` with `r = exp(logp - logp_old)`.
pub fn clipped_surrogate(logp: &[f32], logp_old: &[f32], adv: &[f32], clip: f32) -> f32 {
    let n = logp.len() as f32;
    -logp
        .iter()
        .zip(logp_old)
        .zip(adv)
        .map(|((lp, lo), a)| {
            let r = (lp - lo).exp();
            (r * a).min(r.clamp(1.0 - clip, 1.0 + clip) * a)
        })
        .sum::<f32>()
        / n
}

/// The approximate KL `mean((r - 1) - log r)`, `log r = logp - logp_old` (always ≥ 0).
pub fn approx_kl(logp: &[f32], logp_old: &[f32]) -> f32 {
    let n = logp.len() as f32;
    logp.iter().zip(logp_old).map(|(lp, lo)| (lp - lo).exp() - 1.0 - (lp - lo)).sum::<f32>() / n
}

/// Fraction of samples whose ratio left `[1-ε, 1+ε]`.
pub fn clip_fraction(logp: &[f32], logp_old: &[f32], clip: f32) -> f32 {
    let n = logp.len() as f32;
    logp.iter().zip(logp_old).filter(|(lp, lo)| ((*lp - *lo).exp() - 1.0).abs() > clip).count() as f32 / n
}

/// `1 - Var(returns - values) / Var(returns)`; NaN-free (0 when the returns are constant).
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f32 {
    let var = |x: &mut dyn Iterator<Item = f64>, n: f64| {
        let v: Vec<f64> = x.collect();
        let m = v.iter().sum::<f64>() / n;
        v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / n
    };
    let n = returns.len() as f64;
    if n == 0.0 {
        return 0.0;
    }
    let vr = var(&mut returns.iter().map(|r| *r as f64), n);
    if vr == 0.0 {
        return 0.0;
    }
    let vd = var(&mut returns.iter().zip(values).map(|(r, v)| (*r - *v) as f64), n);
    (1.0 - vd / vr) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_by_hand_with_truncation_inside_the_batch() {
        // Two episodes in one env's row: steps 0-1 (truncated at 1), then 2 (cut by the epoch).
        let t = Trajectory {
            rewards: vec![1.0, 2.0, 3.0],
            values: vec![0.5, 1.0, 2.0],
            // Step 1 was truncated: bootstrap from V(final obs) = 4, not from V(reset obs) = 2.
            next_values: vec![1.0, 4.0, 6.0],
            terminated: vec![false, false, false],
            episode_end: vec![false, true, true],
        };
        let (g, l) = (0.9f32, 0.5f32);
        let (adv, ret) = gae(&t, g, l);
        let d2 = 3.0 + g * 6.0 - 2.0;
        let d1 = 2.0 + g * 4.0 - 1.0;
        let d0 = 1.0 + g * 1.0 - 0.5;
        let want = [d0 + g * l * d1, d1, d2];
        for (a, w) in adv.iter().zip(want) {
            assert!((a - w).abs() < 1e-6, "{adv:?} vs {want:?}");
        }
        assert!((ret[0] - (want[0] + 0.5)).abs() < 1e-6);
        // A terminal step does not bootstrap.
        let term = Trajectory { terminated: vec![false, true, false], ..t.clone() };
        assert!((gae(&term, g, l).0[1] - (2.0 - 1.0)).abs() < 1e-6);
        // The reference's target: discounted rewards to each cut, then V(final obs) there.
        let rtg = reward_to_go(&t, g);
        let want = [1.0 + g * (2.0 + g * 4.0), 2.0 + g * 4.0, 3.0 + g * 6.0];
        for (r, w) in rtg.iter().zip(want) {
            assert!((r - w).abs() < 1e-5, "{rtg:?} vs {want:?}");
        }
        assert!((reward_to_go(&term, g)[1] - 2.0).abs() < 1e-6);
        // It is the GAE return at λ = 1, whatever the values.
        for (a, b) in reward_to_go(&term, g).iter().zip(gae(&term, g, 1.0).1) {
            assert!((a - b).abs() < 1e-5);
        }
    }

    #[test]
    fn gae_matches_a_plain_discounted_loop_when_lambda_is_one() {
        // With λ = 1 and no bootstrapping inside an episode, A_t + V_t is the discounted return-to-go.
        let r = vec![0.3f32, -1.0, 2.0, 0.5, 1.5];
        let v = vec![0.1f32, 0.2, 0.3, 0.4, 0.5];
        let mut next = v[1..].to_vec();
        next.push(0.7);
        let t = Trajectory {
            rewards: r.clone(),
            values: v,
            next_values: next,
            terminated: vec![false; 5],
            episode_end: vec![false, false, false, false, true],
        };
        let (_, ret) = gae(&t, 0.99, 1.0);
        let mut g = 0.7f32;
        for i in (0..5).rev() {
            g = r[i] + 0.99 * g;
            assert!((ret[i] - g).abs() < 1e-4, "step {i}: {} vs {g}", ret[i]);
        }
    }

    #[test]
    fn clipped_loss_and_kl_by_hand() {
        let lo = [0.0f32, 0.0, 0.0];
        let lp = [0.5f32.ln(), 1.5f32.ln(), 1.0f32.ln()];
        let adv = [1.0f32, 1.0, -2.0];
        // r = 0.5, 1.5, 1.0 with ε = 0.2: min(0.5, 0.8)=0.5, min(1.5, 1.2)=1.2, min(-2, -2)=-2.
        let loss = clipped_surrogate(&lp, &lo, &adv, 0.2);
        assert!((loss - -(0.5 + 1.2 - 2.0) / 3.0).abs() < 1e-6);
        let kl = approx_kl(&lp, &lo);
        let want = ((0.5 - 1.0 - 0.5f32.ln()) + (1.5 - 1.0 - 1.5f32.ln())) / 3.0;
        assert!((kl - want).abs() < 1e-6);
        assert!((clip_fraction(&lp, &lo, 0.2) - 2.0 / 3.0).abs() < 1e-6);
        assert_eq!(approx_kl(&lo, &lo), 0.0);
    }

    #[test]
    fn normalize_and_explained_variance() {
        let mut x = vec![1.0f32, 2.0, 3.0, 4.0];
        normalize(&mut x);
        assert!(x.iter().sum::<f32>().abs() < 1e-6);
        assert!((x.iter().map(|v| v * v).sum::<f32>() / 4.0 - 1.0).abs() < 1e-5);
        assert_eq!(explained_variance(&[1.0, 2.0], &[1.0, 2.0]), 1.0);
        assert_eq!(explained_variance(&[0.0, 0.0], &[1.0, 1.0]), 0.0);
    }
}
