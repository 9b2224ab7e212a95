//! Benchmarks that print what they measure in the same run.

use std::collections::BTreeMap;

use anyhow::Result;
use tr2_core::task;
use web_time::Instant;

/// Raw env steps per second for each registered task, on the calling thread,
/// with the time limit resetting episodes as training does.
pub fn env_steps_per_second(seconds: f64) -> Result<BTreeMap<String, f64>> {
    let mut rates = BTreeMap::new();
    for id in task::task_ids() {
        let mut env = task::make(id)?;
        let act_dim = env.spec().action.dim();
        let mut seed = 0u64;
        env.reset(seed);
        let (mut steps, start) = (0u64, Instant::now());
        let mut action = vec![0.0f32; act_dim];
        while start.elapsed().as_secs_f64() < seconds {
            for _ in 0..1000 {
                // A cheap deterministic action pattern keeps the bodies moving and colliding.
                for (i, a) in action.iter_mut().enumerate() {
                    *a = (((steps as usize) * 7 + i * 3) % 21) as f32 / 10.0 - 1.0;
                }
                let r = env.step(&action)?;
                steps += 1;
                if r.terminated || r.truncated {
                    seed += 1;
                    env.reset(seed);
                }
            }
        }
        rates.insert(id.to_string(), steps as f64 / start.elapsed().as_secs_f64());
    }
    Ok(rates)
}
