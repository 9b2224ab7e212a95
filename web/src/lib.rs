//! wasm-bindgen bindings of `tr2-core` for the browser workbench. A thin shell:
//! every function converts JSON in and out and calls core.

use tr2_core::burn::tensor::Device;
use tr2_core::env::Intervention;
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::player::{AutoReplan, Player as CorePlayer};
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

/// The plan dreamed from a sketch `[[x, y], …]` (JSON) from the initial state of `seed`: the live preview.
#[wasm_bindgen]
pub fn dream(task_id: &str, seed: u64, sketch_json: &str) -> Result<String, JsError> {
    let points: Vec<[f32; 2]> = serde_json::from_str(sketch_json).map_err(js_err)?;
    let mut env = TrajectoryEnv::new(task::make(task_id).map_err(js_err)?, TrajConfig::default());
    env.reset_with_sketch(seed, &points).map_err(js_err)?;
    serde_json::to_string(&env.plan().full).map_err(js_err)
}

/// One episode in the browser, driven by the oracle or by a checkpoint loaded from bytes.
#[wasm_bindgen]
pub struct Player {
    inner: CorePlayer,
    task: String,
    seed: u64,
    auto: AutoReplan,
}

fn json<T: serde::Serialize>(v: &T) -> Result<String, JsError> {
    serde_json::to_string(v).map_err(js_err)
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
            auto: AutoReplan::default(),
        })
    }

    /// Loads a checkpoint (bytes fetched from `/api/checkpoints/{name}`) and hands it control,
    /// recording attention; the episode restarts with the frame layout the policy expects.
    pub fn load_checkpoint(&mut self, bytes: &[u8]) -> Result<(), JsError> {
        let device = Device::flex();
        let ck = Checkpoint::from_bytes(bytes, &device).map_err(js_err)?;
        self.inner = CorePlayer::with_policy(&self.task, self.seed, ck, &device, true).map_err(js_err)?;
        self.inner.set_auto_replan(self.auto.clone());
        Ok(())
    }

    /// Sets the auto-re-plan triggers from JSON `{on_final, timeout, lost_for, max_plans}` (fields optional).
    pub fn set_auto_replan(&mut self, json: &str) -> Result<(), JsError> {
        self.auto = serde_json::from_str(json).map_err(js_err)?;
        self.inner.set_auto_replan(self.auto.clone());
        Ok(())
    }

    /// Restarts and follows a sketch given as JSON `[[x, y], …]`; returns the first frame.
    pub fn set_sketch(&mut self, sketch_json: &str) -> Result<String, JsError> {
        let points: Vec<[f32; 2]> = serde_json::from_str(sketch_json).map_err(js_err)?;
        json(&self.inner.set_sketch(&points).map_err(js_err)?)
    }

    /// Restarts with the heuristic plan; returns the first frame.
    pub fn restart(&mut self) -> Result<String, JsError> {
        json(&self.inner.restart().map_err(js_err)?)
    }

    /// Re-plans from the current state; returns the frame.
    pub fn replan(&mut self) -> Result<String, JsError> {
        json(&self.inner.replan().map_err(js_err)?)
    }

    /// Applies `{"kind": "place", "body": "box", "xy": [x, y]}` or `{"kind": "impulse", "body", "impulse"}`.
    pub fn intervene(&mut self, json_iv: &str) -> Result<String, JsError> {
        let iv: Intervention = serde_json::from_str(json_iv).map_err(js_err)?;
        json(&self.inner.intervene(&iv).map_err(js_err)?)
    }

    /// Steps up to `n` times; returns the frames as JSON.
    pub fn step(&mut self, n: usize) -> Result<String, JsError> {
        json(&self.inner.step(n).map_err(js_err)?)
    }

    /// The whole scene (static parts such as maze walls included) as JSON; frames carry only the moving parts.
    pub fn scene(&self) -> Result<String, JsError> {
        json(&self.inner.scene())
    }

    /// The control period in seconds (1× plays 1/dt steps per second).
    pub fn dt(&self) -> f32 {
        self.inner.dt()
    }

    /// The current frame as JSON.
    pub fn frame(&self) -> Result<String, JsError> {
        json(&self.inner.frame())
    }

    /// The last step's attention `{weights: [layer][head][token], plan_tokens}` as JSON, or `null`.
    pub fn attention(&self) -> Result<String, JsError> {
        json(&self.inner.attention())
    }

    /// The episode's rollout digest (equal to `tr2 rollout --json`'s for the same episode).
    pub fn digest(&self) -> String {
        self.inner.digest()
    }

    /// The actions taken so far, as JSON.
    pub fn actions(&self) -> Result<String, JsError> {
        json(&self.inner.actions())
    }
}
