//! `check_env`: the checks every registered task must pass (after Gymnasium's env checker).

use super::{Env, EnvError};

/// Runs the env checks on `env`: seeded determinism of reset and step, observations
/// inside the space, finite rewards, and refusal of steps after the episode ends.
/// Returns a description of the first failure.
pub fn check_env(env: &mut dyn Env, seed: u64, max_steps: usize) -> Result<(), String> {
    let spec = env.spec().clone();
    let act_dim = spec.action.dim();
    let actions: Vec<Vec<f32>> =
        (0..max_steps).map(|t| (0..act_dim).map(|i| (((t * 7 + i * 13) % 17) as f32 / 8.0) - 1.0).collect()).collect();
    let run = |env: &mut dyn Env| -> Result<Vec<u32>, String> {
        let obs = env.reset(seed);
        let mut bits: Vec<u32> = obs.iter().map(|x| x.to_bits()).collect();
        if !spec.observation.contains(&obs) {
            return Err(format!("reset observation {obs:?} is outside the observation space"));
        }
        for (t, a) in actions.iter().enumerate() {
            let r = env.step(a).map_err(|e| format!("step {t} failed: {e}"))?;
            if !spec.observation.contains(&r.obs) {
                return Err(format!("step {t}: observation {:?} is outside the observation space", r.obs));
            }
            if !r.reward.is_finite() || r.info.terms.iter().any(|(_, v)| !v.is_finite()) {
                return Err(format!("step {t}: non-finite reward"));
            }
            bits.extend(r.obs.iter().map(|x| x.to_bits()));
            bits.push(r.reward.to_bits());
            if r.terminated || r.truncated {
                return match env.step(a) {
                    Err(EnvError::EpisodeOver) => Ok(bits),
                    other => Err(format!("stepping a finished episode gave {other:?}")),
                };
            }
        }
        Err(format!("the episode did not end within {max_steps} steps"))
    };
    let first = run(env)?;
    let second = run(env)?;
    if first != second {
        return Err("two runs with the same seed and actions differ".into());
    }
    if env.step(&vec![0.0; act_dim + 1]).is_ok() {
        return Err("a wrong-sized action was accepted".into());
    }
    let _ = env.reset(seed);
    if env.step(&vec![0.0; act_dim + 1]) != Err(EnvError::ActionDim { expected: act_dim, got: act_dim + 1 }) {
        return Err("a wrong-sized action was not refused with ActionDim".into());
    }
    if env.step(&vec![f32::NAN; act_dim]) != Err(EnvError::NonFiniteAction) {
        return Err("a NaN action was not refused".into());
    }
    Ok(())
}
