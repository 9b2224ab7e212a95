//! The workbench server: JSON over REST (axum), static files for the UI.
//! Handlers are small shells over `tr2-core`; every input is validated and
//! every error is JSON with a 4xx code and a message.

use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::{DefaultBodyLimit, Path as UrlPath, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde::Deserialize;
use serde_json::{Value, json};
use tower_http::services::ServeDir;
use tower_http::timeout::TimeoutLayer;
use tr2_core::model::checkpoint::{Checkpoint, CheckpointError, read_bytes, read_header_file};
use tr2_core::plan::MAX_PLAN_POINTS;
use tr2_core::player::Player;
use tr2_core::ppo::EpochMetrics;
use tr2_core::rollout::RolloutError;
use tr2_core::task;
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};

pub use crate::jobs::resolve_inside;
use crate::jobs::{JobInfo, JobSpec, valid_id};
use crate::registry::{self, Registry};
use crate::state::ApiResult;
pub use crate::state::{ApiError, AppState, MAX_BODY, host_allowed};

/// The router, with the API under `/api` and the UI's files at `/`.
pub fn app(state: AppState) -> Router {
    let files = ServeDir::new(&state.static_dir);
    let api = Router::new()
        .route("/tasks", get(tasks))
        .route("/plan", post(plan))
        .route("/rollout", post(rollout))
        .route("/checkpoints", get(checkpoints))
        .route("/checkpoints/{*name}", get(checkpoint_bytes))
        .route("/presets", get(presets))
        .route("/jobs", get(list_jobs).post(start_job))
        .route("/jobs/{id}", get(get_job).delete(cancel_job))
        .route("/jobs/{id}/metrics", get(job_metrics))
        .route("/jobs/{id}/resume", post(resume_job))
        .route("/ws", get(crate::ws::upgrade))
        .fallback(|| async { ApiError::not_found("no such API route") });
    let mut router = Router::new().nest("/api", api);
    if let Some(pkg) = &state.pkg_dir {
        router = router.nest_service("/pkg", ServeDir::new(pkg));
    }
    let hosts: Arc<[String]> = state.allowed_hosts.iter().cloned().collect();
    router
        .fallback_service(files)
        .layer(axum::middleware::from_fn(move |req: axum::extract::Request, next: axum::middleware::Next| {
            let hosts = hosts.clone();
            async move {
                let host = req.headers().get(header::HOST).and_then(|h| h.to_str().ok()).unwrap_or_default();
                if host_allowed(host, &hosts) {
                    next.run(req).await
                } else {
                    ApiError(StatusCode::FORBIDDEN, format!("host `{host}` is not served (see --allow-host)"))
                        .into_response()
                }
            }
        }))
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .layer(TimeoutLayer::with_status_code(StatusCode::REQUEST_TIMEOUT, Duration::from_secs(30)))
        .with_state(Arc::new(state))
}

async fn tasks() -> ApiResult<Json<Value>> {
    let mut rows = Vec::new();
    for id in task::task_ids() {
        let mut t = task::make(id).map_err(ApiError::bad)?;
        t.reset(0);
        rows.push(json!({
            "id": id,
            "family": registry::family(id),
            "description": t.info().description,
            "obs_dim": t.spec().observation.dim(),
            "action_dim": t.spec().action.dim(),
            "max_steps": t.info().max_steps,
            "layout": t.info().layout.names,
            "scene": t.scene(),
        }));
    }
    Ok(Json(Value::Array(rows)))
}

/// `POST /api/plan` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanRequest {
    /// Task id.
    pub task: String,
    /// Env seed of the initial state.
    pub seed: u64,
    /// Optional agent polyline `[[x, y], …]`.
    pub sketch: Option<Vec<[f64; 2]>>,
}

async fn plan(body: Result<Json<PlanRequest>, axum::extract::rejection::JsonRejection>) -> ApiResult<Json<Value>> {
    let Json(req) = body.map_err(|e| ApiError(e.status(), e.body_text()))?;
    // A reset runs physics and a planner: CPU work, kept off the async workers.
    tokio::task::spawn_blocking(move || plan_blocking(req)).await.map_err(internal)?
}

fn plan_blocking(req: PlanRequest) -> ApiResult<Json<Value>> {
    let t = task::make(&req.task)?;
    let mut env = TrajectoryEnv::new(t, TrajConfig::default());
    let obs = match &req.sketch {
        Some(points) => {
            if points.len() > MAX_PLAN_POINTS {
                return Err(ApiError::bad(format!("a sketch holds at most {MAX_PLAN_POINTS} points")));
            }
            let sketch: Vec<[f32; 2]> = points.iter().map(|[x, y]| [*x as f32, *y as f32]).collect();
            env.reset_with_sketch(req.seed, &sketch)
        }
        None => env.reset(req.seed),
    }
    .map_err(|e| ApiError(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()))?;
    let p = env.plan();
    Ok(Json(json!({
        "task": req.task,
        "seed": req.seed,
        "source": if req.sketch.is_some() { "sketch" } else { "heuristic" },
        "layout": env.task().info().layout.names,
        "epsilon": p.epsilon,
        "states": p.full,
        "tokens": p.tokens,
        "initial_obs": obs.obs,
        "goal": env.task().goal(),
        "scene": env.task().scene(),
    })))
}

/// Most steps one rollout request may ask for.
pub const MAX_ROLLOUT_STEPS: usize = 1000;

/// `POST /api/rollout` body: run a controller on a task server-side and return every frame.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RolloutRequest {
    /// Task id.
    pub task: String,
    /// Env seed.
    pub seed: u64,
    /// Optional sketch to follow instead of the heuristic plan.
    pub sketch: Option<Vec<[f64; 2]>>,
    /// `"oracle"`, or the name of a shipped checkpoint (see `GET /api/checkpoints`).
    pub controller: String,
    /// Most steps to run (≤ 1000).
    pub steps: Option<usize>,
}

async fn rollout(
    State(state): State<Arc<AppState>>,
    body: Result<Json<RolloutRequest>, axum::extract::rejection::JsonRejection>,
) -> ApiResult<Json<Value>> {
    let Json(req) = body.map_err(|e| ApiError(e.status(), e.body_text()))?;
    let steps = req.steps.unwrap_or(MAX_ROLLOUT_STEPS);
    if steps == 0 || steps > MAX_ROLLOUT_STEPS {
        return Err(ApiError::bad(format!("steps must be in 1..={MAX_ROLLOUT_STEPS}")));
    }
    if req.sketch.as_ref().is_some_and(|s| s.len() > MAX_PLAN_POINTS) {
        return Err(ApiError::bad(format!("a sketch holds at most {MAX_PLAN_POINTS} points")));
    }
    let checkpoint = match req.controller.as_str() {
        "oracle" => None,
        name => Some(state.jobs.checkpoint_path(name).map_err(ApiError::not_found)?),
    };
    // Physics and inference are CPU work: keep them off the async workers.
    tokio::task::spawn_blocking(move || -> ApiResult<Value> {
        let unprocessable = |e: &dyn std::fmt::Display| ApiError(StatusCode::UNPROCESSABLE_ENTITY, e.to_string());
        let player = match &checkpoint {
            Some(path) => {
                let ck = Checkpoint::load(path, &crate::device()).map_err(|e| unprocessable(&e))?;
                Player::with_policy(&req.task, req.seed, ck, &crate::device(), false)
            }
            None => Player::new(&req.task, req.seed, TrajConfig::default()),
        };
        let mut player = player.map_err(|e| match e {
            RolloutError::Task(e) => e.into(),
            e => unprocessable(&e),
        })?;
        let first = match &req.sketch {
            Some(points) => {
                let sketch: Vec<[f32; 2]> = points.iter().map(|[x, y]| [*x as f32, *y as f32]).collect();
                player.set_sketch(&sketch).map_err(|e| unprocessable(&e))?
            }
            None => player.frame(),
        };
        let mut frames = vec![first];
        frames.extend(player.step(steps).map_err(|e| unprocessable(&e))?);
        let scene = player.scene();
        Ok(json!({ "task": req.task, "seed": req.seed, "controller": req.controller, "scene": scene, "frames": frames }))
    })
    .await
    .map_err(internal)?
    .map(Json)
}

/// Deepest folder level under the runs folder that the listing walks (a run's files sit at 1).
const MAX_LIST_DEPTH: usize = 4;

/// Every `.safetensors` under `dir`, by path, with what its header says (the weights are not read).
/// Symlinked folders are not followed, so a link loop cannot make the walk endless.
fn list_checkpoints(dir: &Path, root: &Path, out: &mut Vec<Value>, depth: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> =
        entries.filter_map(Result::ok).filter_map(|e| Some((e.path(), e.file_type().ok()?))).collect();
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    for (path, kind) in entries {
        if kind.is_dir() {
            if depth < MAX_LIST_DEPTH {
                list_checkpoints(&path, root, out, depth + 1);
            }
        } else if path.extension().is_some_and(|x| x == "safetensors") {
            let name = path.strip_prefix(root).unwrap_or(&path).to_string_lossy().replace('\\', "/");
            out.push(match read_header_file(&path) {
                Ok(h) => json!({
                    "name": name, "task": h.task, "family": registry::family(&h.task), "model": h.model.model,
                    "extra": h.extra,
                }),
                Err(e) => json!({"name": name, "error": e.to_string()}),
            });
        }
    }
}

/// The registry's models, each family's default first, then its other models: the shipped
/// policies the player offers. Without a registry, every checkpoint under `dir`.
pub fn registered_checkpoints(dir: &Path) -> Vec<Value> {
    let Ok(reg) = Registry::load(dir) else {
        let mut rows = Vec::new();
        list_checkpoints(dir, dir, &mut rows, 0);
        return rows;
    };
    let mut models: Vec<&registry::Model> = reg.models.iter().collect();
    let is_default = |m: &registry::Model| reg.default.values().any(|p| *p == m.path);
    models.sort_by_key(|m| !is_default(m));
    models
        .into_iter()
        .map(|m| {
            let mut row = json!({
                "name": m.path, "label": m.name, "task": m.task, "family": registry::family(&m.task), "model": m.model,
                "trained_by": m.trained_by, "results": m.results, "default": is_default(m),
                "scratch": reg.scratch.values().any(|p| *p == m.path),
            });
            if let Err(e) = read_header_file(&dir.join(&m.path)) {
                row["error"] = json!(e.to_string());
            }
            row
        })
        .collect()
}

async fn checkpoints(State(state): State<Arc<AppState>>) -> ApiResult<Json<Value>> {
    let dir = state.jobs.models_dir().to_path_buf();
    let runs = state.jobs.runs_dir().to_path_buf();
    let rows = tokio::task::spawn_blocking(move || {
        let mut rows = registered_checkpoints(&dir);
        let mut trained = Vec::new();
        list_checkpoints(&runs, &runs, &mut trained, 0);
        for mut row in trained {
            row["name"] = json!(format!("runs/{}", row["name"].as_str().unwrap_or_default()));
            row["trained"] = json!(true);
            rows.push(row);
        }
        rows
    })
    .await
    .map_err(internal)?;
    Ok(Json(Value::Array(rows)))
}

async fn checkpoint_bytes(State(state): State<Arc<AppState>>, UrlPath(name): UrlPath<String>) -> ApiResult<Response> {
    let path = state.jobs.checkpoint_path(&name).map_err(ApiError::not_found)?;
    let bytes =
        tokio::task::spawn_blocking(move || read_bytes(&path)).await.map_err(internal)?.map_err(|e| match e {
            CheckpointError::TooLarge { .. } => ApiError::bad(format!("checkpoint too large: {e}")),
            _ => ApiError::not_found(format!("no checkpoint `{name}`")),
        })?;
    Ok(([(header::CONTENT_TYPE, "application/octet-stream")], bytes).into_response())
}

async fn presets(State(state): State<Arc<AppState>>) -> Json<Vec<String>> {
    Json(state.jobs.presets())
}

async fn list_jobs(State(state): State<Arc<AppState>>) -> ApiResult<Json<Vec<JobInfo>>> {
    let jobs = state.jobs.clone();
    tokio::task::spawn_blocking(move || jobs.list()).await.map(Json).map_err(internal)
}

async fn start_job(
    State(state): State<Arc<AppState>>,
    body: Result<Json<JobSpec>, axum::extract::rejection::JsonRejection>,
) -> ApiResult<(StatusCode, Json<JobInfo>)> {
    let Json(spec) = body.map_err(|e| ApiError(e.status(), e.body_text()))?;
    let jobs = state.jobs.clone();
    let info = tokio::task::spawn_blocking(move || jobs.start(spec)).await.map_err(internal)?.map_err(|e| {
        let code = if e.is::<crate::jobs::TooManyJobs>() {
            StatusCode::TOO_MANY_REQUESTS
        } else {
            StatusCode::UNPROCESSABLE_ENTITY
        };
        ApiError(code, format!("{e:#}"))
    })?;
    Ok((StatusCode::CREATED, Json(info)))
}

async fn resume_job(State(state): State<Arc<AppState>>, UrlPath(id): UrlPath<String>) -> ApiResult<Json<JobInfo>> {
    job_id(&id)?;
    let jobs = state.jobs.clone();
    let info = tokio::task::spawn_blocking(move || jobs.resume(&id)).await.map_err(internal)?.map_err(|e| {
        use crate::jobs::ResumeError;
        let code = match e {
            ResumeError::Unknown => StatusCode::NOT_FOUND,
            ResumeError::NotResumable => StatusCode::CONFLICT,
            ResumeError::TooMany(_) => StatusCode::TOO_MANY_REQUESTS,
            ResumeError::Start(_) => StatusCode::INTERNAL_SERVER_ERROR,
        };
        ApiError(code, e.to_string())
    })?;
    Ok(Json(info))
}

fn job_id(id: &str) -> ApiResult<&str> {
    if valid_id(id) { Ok(id) } else { Err(ApiError::bad("a job id holds only letters, digits and dashes")) }
}

async fn get_job(State(state): State<Arc<AppState>>, UrlPath(id): UrlPath<String>) -> ApiResult<Json<JobInfo>> {
    let id = job_id(&id)?;
    state.jobs.get(id).map(Json).ok_or_else(|| ApiError::not_found(format!("no job `{id}`")))
}

async fn cancel_job(State(state): State<Arc<AppState>>, UrlPath(id): UrlPath<String>) -> ApiResult<Json<Value>> {
    let id = job_id(&id)?;
    let info = state.jobs.get(id).ok_or_else(|| ApiError::not_found(format!("no job `{id}`")))?;
    if !state.jobs.cancel(id) {
        return Err(ApiError(StatusCode::CONFLICT, format!("job `{id}` is not running ({:?})", info.status)));
    }
    Ok(Json(json!({"id": id, "cancelling": true})))
}

async fn job_metrics(
    State(state): State<Arc<AppState>>,
    UrlPath(id): UrlPath<String>,
) -> ApiResult<Json<Vec<EpochMetrics>>> {
    let id = job_id(&id)?.to_string();
    let jobs = state.jobs.clone();
    tokio::task::spawn_blocking(move || jobs.metrics(&id).ok_or_else(|| ApiError::not_found(format!("no job `{id}`"))))
        .await
        .map_err(internal)?
        .map(Json)
}

/// Logs an internal failure once and answers without its details.
fn internal(e: impl std::fmt::Display) -> ApiError {
    eprintln!("internal error: {e}");
    ApiError(StatusCode::INTERNAL_SERVER_ERROR, "internal error (see the server log)".into())
}

/// Serves `app` on `addr` until Ctrl-C, then stops running jobs (their runs stay resumable) and shuts down.
pub async fn serve(addr: SocketAddr, mut state: AppState) -> anyhow::Result<()> {
    let listener = tokio::net::TcpListener::bind(addr).await?;
    if !addr.ip().is_unspecified() {
        state.allowed_hosts.push(addr.ip().to_string());
    }
    eprintln!("tr2 workbench at http://{}", listener.local_addr()?);
    let jobs = state.jobs.clone();
    let shutdown = jobs.clone();
    axum::serve(listener, app(state))
        .with_graceful_shutdown(async move {
            let _ = tokio::signal::ctrl_c().await;
            shutdown.cancel_all();
        })
        .await?;
    tokio::task::spawn_blocking(move || jobs.wait_all()).await?;
    Ok(())
}
