//! wasm-bindgen bindings of `tr2-core` for the browser workbench. A thin shell:
//! every function converts JSON in and out and calls core.

use tr2_core::burn::tensor::Device;
use tr2_core::controller::PolicyController;
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::player::Player as CorePlayer;
use tr2_core::task;
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};
use wasm_bindgen::prelude::*;

fn js_err(e: impl ToString) -> JsError {
    JsError::new(&e.to_string())
}

/// The registered task ids, as a JSON array.
#[wasm_bindgen]
pub fn tasks() -> String {
    serde_json::to_string(&task::task_ids()).unwrap_or_else(|_| "[]".into())
}

/// The heuristic plan (full-resolution states, JSON) for `task_id` from the initial state of `seed`.
#[wasm_bindgen]
pub fn plan(task_id: &str, seed: u64) -> Result<String, JsError> {
    let task = task::make(task_id).map_err(js_err)?;
    let mut env = TrajectoryEnv::new(task, TrajConfig::default());
    env.reset(seed).map_err(js_err)?;
    serde_json::to_string(&env.plan().full).map_err(js_err)
}

/// One episode in the browser, driven by the oracle or by a checkpoint loaded from bytes.
#[wasm_bindgen]
pub struct Player {
    inner: CorePlayer,
    task: String,
    seed: u64,
}

#[wasm_bindgen]
impl Player {
    /// Starts `task_id` from `seed`, with the heuristic plan and the oracle in control.
    #[wasm_bindgen(constructor)]
    pub fn new(task_id: &str, seed: u64) -> Result<Player, JsError> {
        Ok(Self {
            inner: CorePlayer::new(task_id, seed, TrajConfig::default()).map_err(js_err)?,
            task: task_id.into(),
            seed,
        })
    }

    /// Loads a checkpoint (bytes fetched from `/api/checkpoints/{name}`) and hands it control;
    /// the episode restarts with the frame layout the policy expects.
    pub fn load_checkpoint(&mut self, bytes: &[u8]) -> Result<(), JsError> {
        let device = Device::flex();
        let ck = Checkpoint::from_bytes(bytes, &device).map_err(js_err)?;
        let t = task::make(&self.task).map_err(js_err)?;
        ck.check_layout(&t.spec().observation_names, &t.info().layout.names, t.spec().action.dim()).map_err(js_err)?;
        let m = ck.header.model.clone();
        let traj = TrajConfig { k: m.k, prev_action: m.prev_action, early_success: true };
        self.inner = CorePlayer::new(&self.task, self.seed, traj).map_err(js_err)?;
        self.inner.set_controller(Box::new(PolicyController::new(ck.net, m, &device)));
        Ok(())
    }

    /// Restarts and follows a sketch given as JSON `[[x, y], …]`.
    pub fn set_sketch(&mut self, sketch_json: &str) -> Result<String, JsError> {
        let points: Vec<[f32; 2]> = serde_json::from_str(sketch_json).map_err(js_err)?;
        serde_json::to_string(&self.inner.set_sketch(&points).map_err(js_err)?).map_err(js_err)
    }

    /// Steps up to `n` times; returns the frames as JSON.
    pub fn step(&mut self, n: usize) -> Result<String, JsError> {
        serde_json::to_string(&self.inner.step(n).map_err(js_err)?).map_err(js_err)
    }

    /// The current frame as JSON.
    pub fn frame(&self) -> Result<String, JsError> {
        serde_json::to_string(&self.inner.frame()).map_err(js_err)
    }
}
