//! Any sketch or plan — NaN, infinities, wrong dimensions, huge counts — is dreamed into a plan
//! or refused with a `PlanError`, on each task that takes sketches.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tr2_core::plan;
use tr2_core::task;
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};

const TASKS: [&str; 3] = ["box-pusher", "box-pusher-obstacles", "couch-short-3"];

fuzz_target!(|data: &[u8]| {
    let Some((&head, rest)) = data.split_first() else { return };
    let task_id = TASKS[head as usize % TASKS.len()];
    // Raw f32 bits, so every special value is reachable.
    let values: Vec<f32> = rest.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    let mut env = TrajectoryEnv::new(task::make(task_id).expect("a built-in task"), TrajConfig::default());
    // A plan of the task's state dimension, checked as the API checks one.
    let layout = env.task().info().layout.clone();
    let dim = 1 + (head as usize / TASKS.len()) % (layout.dim() + 1);
    let points: Vec<&[f32]> = values.chunks(dim).collect();
    let _ = plan::validate(&points, &layout);
    // A sketch, dreamed into a plan from seed 0.
    let sketch: Vec<[f32; 2]> = values.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let _ = env.reset_with_sketch(u64::from(head), &sketch);
});
