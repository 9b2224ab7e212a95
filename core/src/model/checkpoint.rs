//! Checkpoints: one safetensors file holding the weights plus a JSON header
//! (format version, model config, the observation and plan layouts, the task).
//!
//! Loading never panics on bad input: size, header, version, layout, tensor
//! names and shapes, and finiteness are all checked, each with its own error.

use std::path::Path;

use burn::module::{Module, ModuleVisitor, Param};
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::{ActorCritic, ModelConfig};
use crate::env::{Dynamics, Physics};

/// The checkpoint format this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Largest checkpoint accepted, in bytes.
pub const MAX_BYTES: usize = 64 << 20;
const HEADER_KEY: &str = "tr2";

/// Everything about a checkpoint except its weights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointHeader {
    /// [`FORMAT_VERSION`] at the time of writing.
    pub format_version: u32,
    /// The model's sizes and architecture.
    pub model: ModelConfig,
    /// The task the policy was trained on.
    pub task: String,
    /// Names of the observation dimensions the policy expects.
    pub obs_names: Vec<String>,
    /// Names of the high-level state dimensions of its plans.
    pub plan_layout: Vec<String>,
    /// The physics' dynamics the policy was trained on (by name in the JSON); a header without
    /// the field means `rapier`, what every policy before the physics audit used.
    #[serde(default)]
    pub dynamics: Dynamics,
    /// Box Pusher's world half-width the policy was trained in; absent means the task's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world_half: Option<f32>,
    /// Block Stacking's physics steps per control step the policy was trained on; absent means
    /// the task's own (25, what every stacking policy before the option used).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substeps: Option<usize>,
    /// Free-form facts about the run (epoch, env steps, seed, …).
    pub extra: serde_json::Value,
}

impl CheckpointHeader {
    /// The physics the policy was trained on, which evaluation runs it on again.
    pub fn physics(&self) -> Physics {
        Physics { dynamics: self.dynamics, world_half: self.world_half, substeps: self.substeps }
    }
}

/// A policy with its header.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The header.
    pub header: CheckpointHeader,
    /// The networks.
    pub net: ActorCritic,
}

/// Why a checkpoint could not be saved or loaded.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    #[error("checkpoint I/O: {0}")]
    Io(std::io::Error),
    /// The file is larger than [`MAX_BYTES`].
    #[error("checkpoint is {size} bytes; at most {MAX_BYTES} are accepted")]
    TooLarge {
        /// Its size.
        size: u64,
    },
    /// The bytes are not a readable safetensors file with a tr2 header (truncated or corrupted).
    #[error("checkpoint is truncated or corrupted: {0}")]
    Corrupt(String),
    /// Written by another format version.
    #[error("checkpoint format version {found}, this build reads version {FORMAT_VERSION}")]
    Version {
        /// The version found.
        found: u32,
    },
    /// The header contradicts itself (layout vs config) or the expected layout.
    #[error("checkpoint layout mismatch: {0}")]
    Layout(String),
    /// Tensors missing from the file, unexpected ones, or wrong shapes.
    #[error("checkpoint tensors do not match the model: {0}")]
    Tensors(String),
    /// A weight is NaN or infinite.
    #[error("checkpoint tensor `{0}` holds non-finite values")]
    NonFinite(String),
}

// The message carries the cause, so a `{:#}` chain must not print it again as a source.
impl From<std::io::Error> for CheckpointError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

impl Checkpoint {
    /// Serialises to bytes (safetensors with the header in its metadata).
    pub fn to_bytes(&self) -> Result<Vec<u8>, CheckpointError> {
        let header = serde_json::to_string(&self.header).map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
        let mut store = SafetensorsStore::from_bytes(None).metadata(HEADER_KEY, header);
        self.net.save_into(&mut store).map_err(|e| CheckpointError::Tensors(e.to_string()))?;
        store.get_bytes().map_err(|e| CheckpointError::Tensors(e.to_string()))
    }

    /// Writes atomically: a temp file beside `path`, then a rename.
    pub fn save(&self, path: &Path) -> Result<(), CheckpointError> {
        let bytes = self.to_bytes()?;
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, &bytes)?;
        std::fs::rename(&tmp, path).inspect_err(|_| {
            let _ = std::fs::remove_file(&tmp);
        })?;
        Ok(())
    }

    /// Reads and fully validates a checkpoint file.
    pub fn load(path: &Path, device: &Device) -> Result<Self, CheckpointError> {
        Self::from_bytes(&read_bytes(path)?, device)
    }

    /// Parses and fully validates checkpoint bytes (the browser fetches them).
    pub fn from_bytes(bytes: &[u8], device: &Device) -> Result<Self, CheckpointError> {
        if bytes.len() > MAX_BYTES {
            return Err(CheckpointError::TooLarge { size: bytes.len() as u64 });
        }
        let header = read_header(bytes)?;
        let mut net = ActorCritic::new(&header.model, 0, device);
        // Parse the whole file up front: a truncated tensor section fails here, not in burn.
        safetensors::SafeTensors::deserialize(bytes).map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
        let mut store = SafetensorsStore::from_bytes(Some(bytes.to_vec())).validate(true).allow_partial(true);
        let result = net.load_from(&mut store).map_err(|e| CheckpointError::Tensors(e.to_string()))?;
        if !result.errors.is_empty() {
            return Err(CheckpointError::Tensors(format!("{:?}", result.errors)));
        }
        if !result.missing.is_empty() {
            let names: Vec<&str> = result.missing.iter().map(|(p, _)| p.as_str()).collect();
            return Err(CheckpointError::Tensors(format!("missing {}", names.join(", "))));
        }
        if !result.unused.is_empty() {
            return Err(CheckpointError::Tensors(format!("unexpected {}", result.unused.join(", "))));
        }
        let mut finite = FiniteCheck::default();
        net.visit(&mut finite);
        if let Some(name) = finite.bad {
            return Err(CheckpointError::NonFinite(name));
        }
        Ok(Self { header, net })
    }

    /// Checks the policy's expected layouts against `task`'s, before running it there.
    pub fn check_task(&self, task: &dyn crate::task::TaskEnv) -> Result<(), CheckpointError> {
        self.check_layout(&task.spec().observation_names, &task.info().layout.names, task.spec().action.dim())
    }

    /// Checks the policy's expected layouts against an env's, before running it there.
    pub fn check_layout(
        &self,
        obs_names: &[&str],
        plan_layout: &[&str],
        act_dim: usize,
    ) -> Result<(), CheckpointError> {
        let h = &self.header;
        if h.obs_names != obs_names {
            return Err(CheckpointError::Layout(format!(
                "policy observes {:?}, env gives {:?}",
                h.obs_names, obs_names
            )));
        }
        if h.plan_layout != plan_layout {
            return Err(CheckpointError::Layout(format!(
                "policy plans in {:?}, env in {:?}",
                h.plan_layout, plan_layout
            )));
        }
        if h.model.act_dim != act_dim {
            return Err(CheckpointError::Layout(format!("policy acts in {} dims, env in {act_dim}", h.model.act_dim)));
        }
        Ok(())
    }
}

fn read_header(bytes: &[u8]) -> Result<CheckpointHeader, CheckpointError> {
    let (_, meta) =
        safetensors::SafeTensors::read_metadata(bytes).map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
    let text = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(HEADER_KEY))
        .ok_or_else(|| CheckpointError::Corrupt("no tr2 header in the metadata".into()))?;
    parse_header(text)
}

/// A checkpoint file's bytes, their contents not yet validated: its size is compared with [`MAX_BYTES`] before anything
/// is read, and the read stops past the bound should the file grow meanwhile.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, CheckpointError> {
    use std::io::Read;
    let file = std::fs::File::open(path)?;
    let size = file.metadata()?.len();
    if size > MAX_BYTES as u64 {
        return Err(CheckpointError::TooLarge { size });
    }
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(MAX_BYTES as u64 + 1).read_to_end(&mut bytes)?;
    if bytes.len() > MAX_BYTES {
        return Err(CheckpointError::TooLarge { size: bytes.len() as u64 });
    }
    Ok(bytes)
}

/// Reads only the header of a checkpoint file: its first bytes, never the weights. For listings;
/// [`Checkpoint::load`] still validates everything before a policy runs.
pub fn read_header_file(path: &Path) -> Result<CheckpointHeader, CheckpointError> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let mut len = [0u8; 8];
    file.read_exact(&mut len).map_err(|_| CheckpointError::Corrupt("shorter than a safetensors header".into()))?;
    let n = u64::from_le_bytes(len);
    if n > MAX_BYTES as u64 {
        return Err(CheckpointError::Corrupt(format!("a safetensors header of {n} bytes")));
    }
    let mut head = vec![0u8; n as usize];
    file.read_exact(&mut head).map_err(|_| CheckpointError::Corrupt("truncated inside its header".into()))?;
    let outer: serde_json::Value =
        serde_json::from_slice(&head).map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
    let text = outer
        .get("__metadata__")
        .and_then(|m| m.get(HEADER_KEY))
        .and_then(|t| t.as_str())
        .ok_or_else(|| CheckpointError::Corrupt("no tr2 header in the metadata".into()))?;
    parse_header(text)
}

fn parse_header(text: &str) -> Result<CheckpointHeader, CheckpointError> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
    let found = value.get("format_version").and_then(|v| v.as_u64()).unwrap_or(0) as u32;
    if found != FORMAT_VERSION {
        return Err(CheckpointError::Version { found });
    }
    let header: CheckpointHeader =
        serde_json::from_value(value).map_err(|e| CheckpointError::Corrupt(e.to_string()))?;
    header.model.validate().map_err(CheckpointError::Layout)?;
    if header.obs_names.len() != header.model.obs_dim {
        return Err(CheckpointError::Layout(format!(
            "{} observation names for obs_dim {}",
            header.obs_names.len(),
            header.model.obs_dim
        )));
    }
    if header.plan_layout.len() != header.model.plan_dim {
        return Err(CheckpointError::Layout(format!(
            "{} plan names for plan_dim {}",
            header.plan_layout.len(),
            header.model.plan_dim
        )));
    }
    Ok(header)
}

/// Finds the first parameter holding a non-finite value.
#[derive(Default)]
struct FiniteCheck {
    path: Vec<String>,
    bad: Option<String>,
}

impl ModuleVisitor for FiniteCheck {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if self.bad.is_some() {
            return;
        }
        let data = param.val().into_data();
        if data.iter::<f32>().any(|v| !v.is_finite()) {
            self.bad = Some(self.path.join("."));
        }
    }
}
