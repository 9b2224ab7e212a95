//! What the handlers share: the server's state, its error type, and the Host allow-list.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use axum::Json;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde_json::json;
use tr2_core::task;

use crate::jobs::Jobs;

/// Largest request body accepted.
pub const MAX_BODY: usize = 1 << 20;

/// What the handlers share.
#[derive(Clone)]
pub struct AppState {
    /// The UI's files (`static/`); shipped checkpoints live in its `models/` folder.
    pub static_dir: PathBuf,
    /// The generated wasm player and its JS glue, served at `/pkg`.
    pub pkg_dir: Option<PathBuf>,
    /// Training and eval jobs (their runs live in the runs folder).
    pub jobs: Arc<Jobs>,
    /// Host names answered besides localhost, 127.0.0.1 and [::1] (`--allow-host`, the bound address).
    pub allowed_hosts: Vec<String>,
}

impl AppState {
    /// State for the UI in `static_dir`, runs in `runs_dir`, presets from `server/configs`.
    pub fn new(static_dir: PathBuf, runs_dir: PathBuf, pkg_dir: Option<PathBuf>) -> Self {
        let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
        let jobs = Arc::new(Jobs::new(runs_dir, configs, static_dir.join("models")));
        Self { static_dir, pkg_dir, jobs, allowed_hosts: Vec::new() }
    }
}

/// An error answered as `{"error": message}` with its status code.
#[derive(Debug)]
pub struct ApiError(pub StatusCode, pub String);

impl ApiError {
    pub(crate) fn bad(msg: impl ToString) -> Self {
        Self(StatusCode::BAD_REQUEST, msg.to_string())
    }
    pub(crate) fn not_found(msg: impl ToString) -> Self {
        Self(StatusCode::NOT_FOUND, msg.to_string())
    }
}

impl From<task::TaskError> for ApiError {
    /// An unknown task id is a missing resource; a malformed custom layout is bad content.
    fn from(e: task::TaskError) -> Self {
        match e {
            task::TaskError::Unknown { .. } => Self::not_found(e),
            task::TaskError::Layout(_) | task::TaskError::Physics { .. } | task::TaskError::BadPhysics(_) => {
                Self(StatusCode::UNPROCESSABLE_ENTITY, e.to_string())
            }
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(json!({ "error": self.1 }))).into_response()
    }
}

pub(crate) type ApiResult<T> = Result<T, ApiError>;

/// Whether a `Host` header names this server: localhost, 127.0.0.1, [::1] or an allowed host,
/// with any port. Refusing every other name stops a web page from reaching the workbench through
/// a DNS name rebound to 127.0.0.1.
pub fn host_allowed(host: &str, extra: &[String]) -> bool {
    let host = host.trim().to_ascii_lowercase();
    let name = match host.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or_default().to_string(),
        None => host.rsplit_once(':').map_or(host.as_str(), |(name, _)| name).to_string(),
    };
    ["localhost", "127.0.0.1", "::1"].contains(&name.as_str()) || extra.iter().any(|e| e.eq_ignore_ascii_case(&name))
}
