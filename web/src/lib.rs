//! wasm-bindgen bindings of `tr2-core` for the browser workbench. A thin shell:
//! every function converts JSON in and out and calls core.

use tr2_core::task;
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};
use wasm_bindgen::prelude::*;

/// The registered task ids, as a JSON array.
#[wasm_bindgen]
pub fn tasks() -> String {
    serde_json::to_string(&task::task_ids()).unwrap_or_else(|_| "[]".into())
}

/// The heuristic plan (full-resolution states, JSON) for `task_id` from the initial state of `seed`.
#[wasm_bindgen]
pub fn plan(task_id: &str, seed: u64) -> Result<String, JsError> {
    let task = task::make(task_id).map_err(|e| JsError::new(&e.to_string()))?;
    let mut env = TrajectoryEnv::new(task, TrajConfig::default());
    env.reset(seed).map_err(|e| JsError::new(&e.to_string()))?;
    serde_json::to_string(&env.plan().full).map_err(|e| JsError::new(&e.to_string()))
}
