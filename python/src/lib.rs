//! `tr2._tr2`: the native half of the Python package. A thin shell over tr2-core: a batch of
//! trajectory envs, plans, and checkpoint policies, with numpy arrays in and out. The Gymnasium
//! wrappers live in `python/tr2/__init__.py`.

use std::sync::Mutex;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tr2_core::burn::tensor::Device;
use tr2_core::controller::PolicyController;
use tr2_core::env::Intervention;
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::player::{AutoReplan, Player as CorePlayer};
use tr2_core::rollout::EpisodeDigest;
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};
use tr2_core::vec_env::{self, ObsBatch};

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The wrapper settings a policy of this checkpoint reads, or the defaults.
fn traj_config(k: usize, prev_action: bool) -> TrajConfig {
    TrajConfig { k, prev_action, ..TrajConfig::default() }
}

/// A batch of `num_envs` envs of one task with next-step autoreset; every array is float32 (masks
/// uint8, flags bool) and env-major.
#[pyclass(module = "tr2._tr2")]
struct VecEnv {
    inner: Mutex<vec_env::VecEnv>,
}

impl VecEnv {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, vec_env::VecEnv>> {
        self.inner.lock().map_err(|_| PyRuntimeError::new_err("the env panicked in an earlier call"))
    }
}

/// Moves a batch into numpy arrays without copying their buffers, shaped per env.
fn obs_dict<'py>(py: Python<'py>, b: ObsBatch, l: &vec_env::ObsLayout, n: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("plan", PyArray1::from_vec(py, b.plan).reshape([n, l.max_len, l.plan_dim])?)?;
    d.set_item("plan_mask", PyArray1::from_vec(py, b.plan_mask).reshape([n, l.max_len])?)?;
    d.set_item("frames", PyArray1::from_vec(py, b.frames).reshape([n, l.k, l.frame_dim])?)?;
    d.set_item("frame_mask", PyArray1::from_vec(py, b.frame_mask).reshape([n, l.k])?)?;
    d.set_item("gc", PyArray1::from_vec(py, b.gc).reshape([n, l.gc_dim])?)?;
    d.set_item("sgc", PyArray1::from_vec(py, b.sgc).reshape([n, l.sgc_dim])?)?;
    Ok(d)
}

#[pymethods]
impl VecEnv {
    /// `num_envs` envs of `task`, with a window of `k` frames (`prev_action`: frames carry the
    /// action taken from them, as Couch's GPT2 reads); `pool` > 0 draws every episode from that
    /// many layouts × `pool_variants` plan variants (0: all the planner's), as `env.train_pool`.
    #[new]
    #[pyo3(signature = (task, num_envs, k = 2, prev_action = false, pool = 0, pool_variants = 0))]
    fn new(
        task: &str,
        num_envs: usize,
        k: usize,
        prev_action: bool,
        pool: usize,
        pool_variants: usize,
    ) -> PyResult<Self> {
        if k == 0 {
            return Err(PyValueError::new_err("k must be at least 1"));
        }
        if pool > tr2_core::ppo::MAX_TRAIN_POOL {
            return Err(PyValueError::new_err(format!("pool must be at most {}", tr2_core::ppo::MAX_TRAIN_POOL)));
        }
        let mut inner = vec_env::VecEnv::new(task, num_envs, traj_config(k, prev_action)).map_err(value_err)?;
        if pool > 0 {
            inner.set_pool(Some(tr2_core::rollout::PoolSpec { layouts: pool, variants: pool_variants }));
        }
        Ok(Self { inner: Mutex::new(inner) })
    }

    /// The shapes of one env's inputs, as a dict.
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.lock()?;
        let l = g.layout();
        let d = PyDict::new(py);
        for (k, v) in [
            ("max_len", l.max_len),
            ("plan_dim", l.plan_dim),
            ("k", l.k),
            ("frame_dim", l.frame_dim),
            ("obs_dim", l.obs_dim),
            ("act_dim", l.act_dim),
            ("gc_dim", l.gc_dim),
            ("sgc_dim", l.sgc_dim),
            ("max_steps", l.max_steps),
            ("num_envs", g.len()),
        ] {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// Starts every env (env `i` from `seed + i`) and returns the observation dict.
    fn reset<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyDict>> {
        let mut g = self.lock()?;
        let env: &mut vec_env::VecEnv = &mut g;
        let b = py.detach(|| env.reset(seed)).map_err(value_err)?;
        let (l, n) = (g.layout().clone(), g.len());
        obs_dict(py, b, &l, n)
    }

    /// Steps every env with `actions` (`[num_envs, act_dim]`), the GIL released while Rust runs;
    /// returns `(obs, reward, terminated, truncated, success, reset)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyDict>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let mut g = self.lock()?;
        let (l, n) = (g.layout().clone(), g.len());
        if actions.shape() != [n, l.act_dim] {
            return Err(PyValueError::new_err(format!(
                "actions have shape {:?}, expected ({n}, {})",
                actions.shape(),
                l.act_dim
            )));
        }
        // A strided view is copied once into a contiguous buffer; a C-contiguous one is read in place.
        let owned;
        let flat: &[f32] = match actions.as_slice() {
            Ok(s) => s,
            Err(_) => {
                owned = actions.as_array().iter().copied().collect::<Vec<f32>>();
                &owned
            }
        };
        let env: &mut vec_env::VecEnv = &mut g;
        let s = py.detach(|| env.step(flat)).map_err(value_err)?;
        Ok((
            obs_dict(py, s.obs, &l, n)?,
            PyArray1::from_vec(py, s.reward),
            PyArray1::from_vec(py, s.terminated),
            PyArray1::from_vec(py, s.truncated),
            PyArray1::from_vec(py, s.success),
            PyArray1::from_vec(py, s.reset),
        ))
    }

    /// Env `i`'s scene as JSON (bodies, goal, obstacles), for viewers.
    fn scene(&self, i: usize) -> PyResult<String> {
        let g = self.lock()?;
        let e = g.envs().get(i).ok_or_else(|| PyValueError::new_err(format!("no env {i}")))?;
        Ok(e.task().scene().to_string())
    }
}

/// The abstract plan of `task` from `seed` (`[T, state_dim]`): the heuristic's, one of the
/// generated families (`line`, `bend`, `arc`, drawn from `draw`), or one dreamed from a sketch
/// of agent positions (`[S, 2]`).
#[pyfunction]
#[pyo3(signature = (task, seed, sketch = None, family = "heuristic", draw = None))]
fn plan<'py>(
    py: Python<'py>,
    task: &str,
    seed: u64,
    sketch: Option<PyReadonlyArray2<'py, f32>>,
    family: &str,
    draw: Option<u64>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mut t = tr2_core::task::make(task).map_err(value_err)?;
    t.reset(seed);
    let raw = match sketch {
        Some(s) => {
            if s.shape().len() != 2 || s.shape()[1] != 2 {
                return Err(PyValueError::new_err(format!("a sketch is [S, 2] points, got {:?}", s.shape())));
            }
            let pts: Vec<[f32; 2]> = s.as_array().rows().into_iter().map(|r| [r[0], r[1]]).collect();
            t.plan_from_sketch(&pts)
        }
        None => {
            let family = family.parse().map_err(PyValueError::new_err)?;
            t.plan_drawn(family, draw.unwrap_or(seed % 4))
        }
    }
    .map_err(value_err)?;
    let dim = t.info().layout.dim();
    let rows = raw.len();
    PyArray1::from_vec(py, raw.concat()).reshape([rows, dim])
}

/// The digest tr2 computes for one episode of `task` from `seed` under the given actions
/// (`[T, act_dim]`, stopping early if the episode ends), for checking the bindings against the
/// Rust env step for step.
#[pyfunction]
fn rust_digest(task: &str, seed: u64, actions: PyReadonlyArray2<'_, f32>) -> PyResult<String> {
    let mut env = TrajectoryEnv::new(tr2_core::task::make(task).map_err(value_err)?, TrajConfig::default());
    let obs = env.reset(seed).map_err(value_err)?;
    let mut digest = EpisodeDigest::new(&obs.obs);
    for a in actions.as_array().rows() {
        let a: Vec<f32> = a.to_vec();
        let (next, r) = env.step(&a).map_err(value_err)?;
        digest.step(&a, &next.obs, r.reward);
        if r.terminated || r.truncated {
            break;
        }
    }
    Ok(digest.hex())
}

/// A trained checkpoint's deterministic policy, run on observation dicts.
#[pyclass(module = "tr2._tr2")]
struct Policy {
    inner: Mutex<PolicyController>,
    k: usize,
    prev_action: bool,
    arch: String,
    header: String,
}

#[pymethods]
impl Policy {
    /// Loads a checkpoint file; a truncated or corrupted one raises ValueError.
    #[staticmethod]
    fn load(path: &str) -> PyResult<Self> {
        let ck = Checkpoint::load(std::path::Path::new(path), &Device::flex()).map_err(value_err)?;
        let model = ck.header.model.clone();
        let header = serde_json::to_string(&ck.header).map_err(value_err)?;
        let arch = serde_json::to_value(model.model).map_err(value_err)?.as_str().unwrap_or_default().to_string();
        Ok(Self {
            k: model.k,
            prev_action: model.prev_action,
            arch,
            header,
            inner: Mutex::new(PolicyController::new(ck.net, model, &Device::flex())),
        })
    }

    /// The frames window the policy reads.
    #[getter]
    fn k(&self) -> usize {
        self.k
    }

    /// Whether its frames carry the previous action.
    #[getter]
    fn prev_action(&self) -> bool {
        self.prev_action
    }

    /// The architecture: `gpt2`, `lstm`, `gc` or `sgc`.
    #[getter]
    fn arch(&self) -> &str {
        &self.arch
    }

    /// The checkpoint's header (config, task, metrics) as JSON.
    #[getter]
    fn header(&self) -> &str {
        &self.header
    }

    /// The deterministic action of one env's observation: `plan` `[L, D]` with `plan_mask` `[L]`,
    /// `frames` `[k, F]` with `frame_mask` `[k]`, and `flat` (the GC or SGC input, empty for
    /// plan-reading models).
    fn act<'py>(
        &self,
        py: Python<'py>,
        plan: PyReadonlyArray2<'py, f32>,
        plan_mask: PyReadonlyArray1<'py, u8>,
        frames: PyReadonlyArray2<'py, f32>,
        frame_mask: PyReadonlyArray1<'py, u8>,
        flat: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mask = plan_mask.as_array();
        if plan.shape()[0] != mask.len() || frames.shape()[0] != self.k || frame_mask.len() != self.k {
            return Err(PyValueError::new_err(format!(
                "plan {:?} / plan_mask {:?} / frames {:?} / frame_mask {:?} do not fit a policy of k = {}",
                plan.shape(),
                plan_mask.shape(),
                frames.shape(),
                frame_mask.shape(),
                self.k
            )));
        }
        let tokens: Vec<Vec<f32>> = plan
            .as_array()
            .rows()
            .into_iter()
            .zip(mask.iter())
            .filter(|(_, m)| **m != 0)
            .map(|(r, _)| r.to_vec())
            .collect();
        if tokens.is_empty() && matches!(self.arch.as_str(), "gpt2" | "lstm") {
            return Err(PyValueError::new_err("the plan mask marks no valid token"));
        }
        let frames: Vec<f32> = frames.as_array().iter().copied().collect();
        if frames.iter().chain(tokens.iter().flatten()).any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err("the observation holds NaN or an infinity"));
        }
        let fm: Vec<bool> = frame_mask.as_array().iter().map(|&m| m != 0).collect();
        let flat: Vec<f32> =
            if matches!(self.arch.as_str(), "gc" | "sgc") { flat.as_array().to_vec() } else { Vec::new() };
        let mut g = self.inner.lock().map_err(|_| PyRuntimeError::new_err("the policy panicked in an earlier call"))?;
        let policy: &mut PolicyController = &mut g;
        let a = py.detach(|| policy.act_on(&tokens, frames, fm, flat));
        Ok(PyArray1::from_vec(py, a))
    }
}

/// One episode driven step by step, as the workbench's player: the task's oracle or a
/// checkpoint's policy, automatic re-planning, interventions. Frames and scenes come as JSON.
#[pyclass(module = "tr2._tr2")]
struct Player {
    inner: Mutex<CorePlayer>,
}

impl Player {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, CorePlayer>> {
        self.inner.lock().map_err(|_| PyRuntimeError::new_err("the player panicked in an earlier call"))
    }
}

fn to_json(v: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(v).map_err(value_err)
}

#[pymethods]
impl Player {
    /// `task` from `seed` with its heuristic plan, driven by `checkpoint`'s policy (the oracle
    /// without one); `auto_replan` re-plans when the plan ends unsolved or the plan is stale.
    #[new]
    #[pyo3(signature = (task, seed, checkpoint = None, auto_replan = true))]
    fn new(task: &str, seed: u64, checkpoint: Option<&str>, auto_replan: bool) -> PyResult<Self> {
        let device = Device::flex();
        let mut inner = match checkpoint {
            None => CorePlayer::new(task, seed, TrajConfig::default()).map_err(value_err)?,
            Some(path) => {
                let ck = Checkpoint::load(std::path::Path::new(path), &device).map_err(value_err)?;
                CorePlayer::with_policy(task, seed, ck, &device, true).map_err(value_err)?
            }
        };
        if auto_replan {
            inner.set_auto_replan(AutoReplan { on_final: true, ..AutoReplan::default() });
        }
        Ok(Self { inner: Mutex::new(inner) })
    }

    /// The static scene (walls, goals, sizes) as JSON.
    fn scene(&self) -> PyResult<String> {
        to_json(&self.lock()?.scene())
    }

    /// The current frame as JSON.
    fn frame(&self) -> PyResult<String> {
        to_json(&self.lock()?.frame())
    }

    /// Runs up to `n` steps (the GIL released) and returns their frames as a JSON list.
    fn step(&self, py: Python<'_>, n: usize) -> PyResult<String> {
        let mut g = self.lock()?;
        let player: &mut CorePlayer = &mut g;
        let frames = py.detach(|| player.step(n)).map_err(value_err)?;
        to_json(&frames)
    }

    /// Restarts the episode with the heuristic plan.
    fn restart(&self) -> PyResult<String> {
        to_json(&self.lock()?.restart().map_err(value_err)?)
    }

    /// Re-plans from the current state.
    fn replan(&self) -> PyResult<String> {
        to_json(&self.lock()?.replan().map_err(value_err)?)
    }

    /// Applies an intervention given as JSON (`{"kind": "place", "body": "block0", "xy": [x, y]}`
    /// or `{"kind": "impulse", ...}`); a refused one raises ValueError and changes nothing.
    fn intervene(&self, json: &str) -> PyResult<String> {
        let iv: Intervention = serde_json::from_str(json).map_err(value_err)?;
        to_json(&self.lock()?.intervene(&iv).map_err(value_err)?)
    }

    /// The policy's last attention (`{"weights": [layers][heads][tokens], "plan_tokens": n}`), or None.
    fn attention(&self) -> PyResult<Option<String>> {
        self.lock()?.attention().map(to_json).transpose()
    }

    /// The episode's digest so far.
    fn digest(&self) -> PyResult<String> {
        Ok(self.lock()?.digest())
    }
}

/// The registered task ids.
#[pyfunction]
fn task_ids() -> Vec<&'static str> {
    tr2_core::task::task_ids()
}

/// Runs the task's scripted oracle for one episode from `seed` and returns (success, steps).
#[pyfunction]
fn oracle_episode(task: &str, seed: u64) -> PyResult<(bool, usize)> {
    let traj = TrajConfig { early_success: true, ..TrajConfig::default() };
    let r = tr2_core::rollout::oracle_episode(task, &traj, seed).map_err(value_err)?;
    Ok((r.success, r.steps))
}

#[pymodule]
fn _tr2(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VecEnv>()?;
    m.add_class::<Policy>()?;
    m.add_class::<Player>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(rust_digest, m)?)?;
    m.add_function(wrap_pyfunction!(task_ids, m)?)?;
    m.add_function(wrap_pyfunction!(oracle_episode, m)?)?;
    m.add("MAX_VEC_ENVS", vec_env::MAX_VEC_ENVS)?;
    Ok(())
}
