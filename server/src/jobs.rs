//! Training and evaluation jobs run by the server: one blocking thread each,
//! a run folder under `runs_dir`, events broadcast to websocket subscribers.
//!
//! A job's folder is an ordinary `tr2 train` run folder plus `job.json`, so a
//! job's run can be resumed from the CLI, and the server lists it after a restart.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;
use tr2_core::controller::PolicyController;
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::player::Player;
use tr2_core::ppo::EpochMetrics;
use tr2_core::rollout::{self, EpisodeOptions};
use tr2_core::traj_env::TrajConfig;

use crate::train::{TrainArgs, load_config, write_atomic};

/// Episodes an eval job runs between checks of its cancel flag.
const EVAL_CHUNK: usize = 16;

/// What builds an eval job's controller for each env.
type Controllers<'a> =
    dyn Fn(&tr2_core::traj_env::TrajectoryEnv) -> Box<dyn tr2_core::controller::Controller> + Sync + 'a;

/// Most `--set` overrides one job may carry.
pub const MAX_OVERRIDES: usize = 32;
/// Most episodes one eval job may run.
pub const MAX_EVAL_EPISODES: usize = 1024;
/// Most jobs running at once: each one keeps both cores of the reference machine busy.
pub const MAX_RUNNING_JOBS: usize = 2;

/// Why a job could not be resumed.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// No such job.
    #[error("no such job")]
    Unknown,
    /// Not a stopped training job with a committed epoch.
    #[error("only a stopped training job with a committed epoch can be resumed")]
    NotResumable,
    /// [`MAX_RUNNING_JOBS`] are running.
    #[error(transparent)]
    TooMany(#[from] TooManyJobs),
    /// The thread could not start.
    #[error("starting the job's thread: {0}")]
    Start(String),
}

/// A job refused because [`MAX_RUNNING_JOBS`] are running (HTTP 429).
#[derive(Debug, thiserror::Error)]
#[error("{MAX_RUNNING_JOBS} jobs are running, the most at once; stop one or wait for it")]
pub struct TooManyJobs;

/// `POST /api/jobs` body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum JobSpec {
    /// PPO training from a config preset (`server/configs/<preset>.toml`) with `key=value` overrides.
    Train {
        /// The preset's name, e.g. `box-pusher-gpt2`.
        preset: String,
        /// Overrides in `--set` syntax, e.g. `ppo.lr=1e-4`.
        #[serde(default)]
        overrides: Vec<String>,
        /// Training seed (the preset's when absent).
        #[serde(default)]
        seed: Option<u64>,
    },
    /// `tr2 eval` of a checkpoint (see `GET /api/checkpoints`) or of the oracle.
    Eval {
        /// Checkpoint name, or `oracle`.
        checkpoint: String,
        /// Task id.
        task: String,
        /// Episodes (seeds `seed..seed + episodes`).
        episodes: usize,
        /// First seed.
        #[serde(default)]
        seed: u64,
    },
}

/// Where a job stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Running now.
    Running,
    /// Finished all its work.
    Done,
    /// Cancelled (or stopped by a server shutdown); a training run can be resumed.
    Cancelled,
    /// Ended with an error.
    Failed,
    /// Was running when its server stopped without saying so (a kill or a crash); a training run
    /// resumes from its last committed epoch (`POST /api/jobs/{id}/resume`).
    Interrupted,
}

/// A job as the API shows it (and as `job.json` stores it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JobInfo {
    /// The job's id, also its run folder's name.
    pub id: String,
    /// What it runs.
    pub spec: JobSpec,
    /// Where it stands.
    pub status: JobStatus,
    /// Epochs committed (training).
    pub epoch: usize,
    /// The eval report (eval jobs, once done).
    pub result: Option<serde_json::Value>,
    /// The error of a failed job.
    pub error: Option<String>,
}

/// What subscribers of a job receive.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum JobEvent {
    /// A status change.
    Status {
        /// The job.
        job: String,
        /// Its new status and details.
        info: JobInfo,
    },
    /// One committed training epoch.
    Metrics {
        /// The job.
        job: String,
        /// The epoch's metrics.
        metrics: EpochMetrics,
    },
    /// A deterministic episode of the job's latest policy (agent and box positions per step).
    Rollout {
        /// The job.
        job: String,
        /// The epoch the policy comes from.
        epoch: usize,
        /// The plan followed (full resolution).
        plan: Vec<Vec<f32>>,
        /// The scene at the start.
        scene: serde_json::Value,
        /// Per step: the high-level state.
        states: Vec<Vec<f32>>,
        /// Whether it succeeded.
        success: bool,
    },
}

impl JobEvent {
    /// The job the event belongs to.
    pub fn job(&self) -> &str {
        match self {
            Self::Status { job, .. } | Self::Metrics { job, .. } | Self::Rollout { job, .. } => job,
        }
    }
}

struct Running {
    info: JobInfo,
    stop: Arc<AtomicBool>,
}

/// The server's jobs: those started in this process and those found on disk.
pub struct Jobs {
    runs_dir: PathBuf,
    configs_dir: PathBuf,
    models_dir: PathBuf,
    jobs: Mutex<BTreeMap<String, Running>>,
    events: broadcast::Sender<JobEvent>,
    counter: std::sync::atomic::AtomicU64,
    /// The job threads this process started, joined at shutdown so no run stops mid-save.
    threads: Mutex<Vec<std::thread::JoinHandle<()>>>,
}

impl Jobs {
    /// Jobs kept under `runs_dir`, presets from `configs_dir`, shipped checkpoints in `models_dir`.
    pub fn new(runs_dir: PathBuf, configs_dir: PathBuf, models_dir: PathBuf) -> Self {
        Self {
            runs_dir,
            configs_dir,
            models_dir,
            jobs: Mutex::new(BTreeMap::new()),
            events: broadcast::channel(1024).0,
            counter: Default::default(),
            threads: Mutex::new(Vec::new()),
        }
    }

    /// The folder of shipped checkpoints.
    pub fn models_dir(&self) -> &Path {
        &self.models_dir
    }

    /// The folder of runs.
    pub fn runs_dir(&self) -> &Path {
        &self.runs_dir
    }

    /// A receiver of every job's events.
    pub fn subscribe(&self) -> broadcast::Receiver<JobEvent> {
        self.events.subscribe()
    }

    /// The preset names (config files) a training job may start from.
    pub fn presets(&self) -> Vec<String> {
        let mut out: Vec<String> = std::fs::read_dir(&self.configs_dir)
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".toml").map(str::to_string))
            .collect();
        out.sort();
        out
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, Running>> {
        // A panicking job thread cannot leave the map half-written: entries are replaced whole.
        self.jobs.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Every job: this process's, then those in `runs_dir` (newest id last).
    pub fn list(&self) -> Vec<JobInfo> {
        let mut all: BTreeMap<String, JobInfo> = BTreeMap::new();
        for entry in std::fs::read_dir(&self.runs_dir).into_iter().flatten().flatten() {
            if let Some(info) = read_job(&entry.path()) {
                all.insert(info.id.clone(), info);
            }
        }
        for (id, r) in self.lock().iter() {
            all.insert(id.clone(), r.info.clone());
        }
        all.into_values().collect()
    }

    /// One job by id.
    pub fn get(&self, id: &str) -> Option<JobInfo> {
        if let Some(r) = self.lock().get(id) {
            return Some(r.info.clone());
        }
        valid_id(id).then(|| read_job(&self.runs_dir.join(id))).flatten()
    }

    /// A job's committed metrics.
    pub fn metrics(&self, id: &str) -> Option<Vec<EpochMetrics>> {
        self.get(id)?;
        Some(crate::train::read_metrics(&self.runs_dir.join(id)).unwrap_or_default())
    }

    /// Asks a running job to stop after its current epoch; false if it is not running.
    pub fn cancel(&self, id: &str) -> bool {
        match self.lock().get(id) {
            Some(r) if r.info.status == JobStatus::Running => {
                r.stop.store(true, Ordering::SeqCst);
                true
            }
            _ => false,
        }
    }

    /// Lists `job` as running, unless [`MAX_RUNNING_JOBS`] already are.
    fn admit(&self, id: &str, job: Running) -> Result<(), TooManyJobs> {
        let mut jobs = self.lock();
        if jobs.values().filter(|r| r.info.status == JobStatus::Running).count() >= MAX_RUNNING_JOBS {
            return Err(TooManyJobs);
        }
        jobs.insert(id.to_string(), job);
        Ok(())
    }

    /// Resumes a stopped training job from its last committed epoch, in its own folder.
    pub fn resume(self: &Arc<Self>, id: &str) -> Result<JobInfo, ResumeError> {
        let mut info = self.get(id).ok_or(ResumeError::Unknown)?;
        let resumable = matches!(info.spec, JobSpec::Train { .. })
            && matches!(info.status, JobStatus::Cancelled | JobStatus::Interrupted | JobStatus::Failed)
            && self.runs_dir.join(id).join("progress.json").exists();
        if !resumable {
            return Err(ResumeError::NotResumable);
        }
        let dir = self.runs_dir.join(id);
        let stop = Arc::new(AtomicBool::new(false));
        info.status = JobStatus::Running;
        info.error = None;
        self.admit(id, Running { info: info.clone(), stop: stop.clone() })?;
        self.publish_status(&info, &dir);
        let jobs = self.clone();
        let job = info.clone();
        match std::thread::Builder::new().name(format!("job {id}")).spawn(move || jobs.run_as(job, dir, stop, true)) {
            Ok(handle) => self.threads.lock().unwrap_or_else(|p| p.into_inner()).push(handle),
            Err(e) => {
                self.lock().remove(id);
                return Err(ResumeError::Start(e.to_string()));
            }
        }
        Ok(info)
    }

    /// Stops every running job (server shutdown); their runs stay resumable.
    pub fn cancel_all(&self) {
        for r in self.lock().values() {
            r.stop.store(true, Ordering::SeqCst);
        }
    }

    /// Waits for every job thread to end (after [`Self::cancel_all`]: each finishes its epoch and
    /// its save), so that the process never exits mid-save.
    pub fn wait_all(&self) {
        let threads = std::mem::take(&mut *self.threads.lock().unwrap_or_else(|p| p.into_inner()));
        let running = threads.iter().filter(|t| !t.is_finished()).count();
        if running > 0 {
            eprintln!("waiting for {running} running job(s) to finish their epoch");
        }
        for t in threads {
            let _ = t.join();
        }
    }

    /// Checks `spec` and starts it on its own thread; returns the new job.
    pub fn start(self: &Arc<Self>, spec: JobSpec) -> Result<JobInfo> {
        let name = match &spec {
            JobSpec::Train { preset, overrides, seed } => {
                if overrides.len() > MAX_OVERRIDES {
                    bail!("at most {MAX_OVERRIDES} overrides");
                }
                let path = self.preset_path(preset)?;
                load_config(&path, overrides, *seed)?;
                preset.clone()
            }
            JobSpec::Eval { checkpoint, task, episodes, .. } => {
                tr2_core::task::make(task)?;
                if *episodes == 0 || *episodes > MAX_EVAL_EPISODES {
                    bail!("episodes must be in 1..={MAX_EVAL_EPISODES}");
                }
                if checkpoint != "oracle" {
                    self.checkpoint_path(checkpoint)?;
                }
                // A task id may carry a custom layout (`stack-custom:[…]`); ids keep its name only.
                let family: String =
                    task.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').take(48).collect();
                format!("eval-{family}")
            }
        };
        let stamp = web_time::SystemTime::now().duration_since(web_time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        let n = self.counter.fetch_add(1, Ordering::SeqCst);
        let id = format!("{name}-{stamp}-{n}");
        let dir = self.runs_dir.join(&id);
        std::fs::create_dir_all(&self.runs_dir).with_context(|| format!("creating {}", self.runs_dir.display()))?;
        let info = JobInfo { id: id.clone(), spec, status: JobStatus::Running, epoch: 0, result: None, error: None };
        let stop = Arc::new(AtomicBool::new(false));
        // The folder first: a job is listed only once it has somewhere to write.
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        if let Err(e) = self.admit(&id, Running { info: info.clone(), stop: stop.clone() }) {
            let _ = std::fs::remove_dir(&dir);
            return Err(e.into());
        }
        self.publish_status(&info, &dir);
        let jobs = self.clone();
        let job = info.clone();
        match std::thread::Builder::new().name(format!("job {id}")).spawn(move || jobs.run(job, dir, stop)) {
            Ok(handle) => self.threads.lock().unwrap_or_else(|p| p.into_inner()).push(handle),
            Err(e) => {
                self.lock().remove(&id);
                return Err(e).context("starting the job's thread");
            }
        }
        Ok(info)
    }

    fn run(self: Arc<Self>, info: JobInfo, dir: PathBuf, stop: Arc<AtomicBool>) {
        self.run_as(info, dir, stop, false)
    }

    fn run_as(self: Arc<Self>, mut info: JobInfo, dir: PathBuf, stop: Arc<AtomicBool>, resume: bool) {
        // A panic in a job (a bug, not bad input) must end it as failed, not leave it running.
        let work = std::panic::AssertUnwindSafe(|| match info.spec.clone() {
            JobSpec::Train { preset, overrides, seed } => {
                let fresh = (!resume).then_some((overrides, seed));
                self.train(&info.id, &preset, fresh, &dir, &stop).map(|()| None)
            }
            JobSpec::Eval { checkpoint, task, episodes, seed } => {
                self.eval(&checkpoint, &task, episodes, seed, &stop).map(Some)
            }
        });
        let outcome = std::panic::catch_unwind(work).unwrap_or_else(|panic| {
            let why = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("no message");
            Err(anyhow::anyhow!("the job panicked: {why}"))
        });
        let outcome = outcome.map(|result| {
            info.result = result.flatten();
        });
        info.epoch = crate::train::committed_epochs(&dir).unwrap_or(0);
        match outcome {
            Ok(()) if stop.load(Ordering::SeqCst) => info.status = JobStatus::Cancelled,
            Ok(()) => info.status = JobStatus::Done,
            Err(e) => {
                eprintln!("job {} failed: {e:#}", info.id);
                info.status = JobStatus::Failed;
                info.error = Some(format!("{e:#}"));
            }
        }
        if let Some(r) = self.lock().get_mut(&info.id) {
            r.info = info.clone();
        }
        self.publish_status(&info, &dir);
    }

    fn publish_status(&self, info: &JobInfo, dir: &Path) {
        if dir.is_dir()
            && let Ok(bytes) = serde_json::to_vec_pretty(info)
            && let Err(e) = write_atomic(&dir.join("job.json"), &bytes)
        {
            eprintln!("job {}: {e:#}", info.id);
        }
        // Nobody listening is fine.
        let _ = self.events.send(JobEvent::Status { job: info.id.clone(), info: info.clone() });
    }

    /// Trains a new run from `preset` with `fresh`'s overrides and seed, or, with `fresh` None,
    /// resumes the run in `dir` on its own config from its last commit.
    fn train(
        &self,
        id: &str,
        preset: &str,
        fresh: Option<(Vec<String>, Option<u64>)>,
        dir: &Path,
        stop: &Arc<AtomicBool>,
    ) -> Result<()> {
        let resume = fresh.is_none();
        let (overrides, seed) = fresh.unwrap_or_default();
        let args = TrainArgs {
            config: Some(self.preset_path(preset)?),
            run_dir: dir.to_path_buf(),
            seed,
            overrides,
            resume,
            init_from: None,
            warm_start_after_init: false,
            max_epochs: None,
            progress: false,
        };
        let mut sink = std::io::sink();
        crate::train::train(&args, &mut sink, stop.clone(), &mut |m, ck| {
            if let Some(r) = self.lock().get_mut(id) {
                r.info.epoch = m.epoch;
            }
            let _ = self.events.send(JobEvent::Metrics { job: id.into(), metrics: m.clone() });
            if let Some(ev) = live_rollout(id, m.epoch, ck) {
                let _ = self.events.send(ev);
            }
        })
    }

    /// Runs an eval job in chunks of [`EVAL_CHUNK`] episodes, so that a cancel takes effect within
    /// a chunk; a cancelled eval reports nothing (`None`).
    fn eval(
        &self,
        checkpoint: &str,
        task: &str,
        episodes: usize,
        seed: u64,
        stop: &AtomicBool,
    ) -> Result<Option<serde_json::Value>> {
        let opts = EpisodeOptions::default();
        let policy = if checkpoint == "oracle" {
            None
        } else {
            let device = crate::device();
            let ck = Checkpoint::load(&self.checkpoint_path(checkpoint)?, &device)?;
            ck.check_task(tr2_core::task::make(task)?.as_ref())?;
            Some((ck, device))
        };
        let (traj, make): (TrajConfig, Box<Controllers>) = match &policy {
            None => (
                TrajConfig { early_success: true, ..TrajConfig::default() },
                Box::new(|env: &tr2_core::traj_env::TrajectoryEnv| tr2_core::controller::oracle(env.task())),
            ),
            Some((ck, device)) => {
                let m = ck.header.model.clone();
                (
                    TrajConfig::for_policy(&m),
                    Box::new(
                        move |_: &tr2_core::traj_env::TrajectoryEnv| -> Box<dyn tr2_core::controller::Controller> {
                            Box::new(PolicyController::new(ck.net.clone(), m.clone(), device))
                        },
                    ),
                )
            }
        };
        let mut done = Vec::with_capacity(episodes);
        while done.len() < episodes {
            if stop.load(Ordering::SeqCst) {
                return Ok(None);
            }
            let n = EVAL_CHUNK.min(episodes - done.len());
            let (_, chunk) =
                rollout::evaluate(task, &traj, n, seed.wrapping_add(done.len() as u64), &opts, make.as_ref())?;
            done.extend(chunk);
        }
        Ok(Some(serde_json::to_value(rollout::EvalReport::from_episodes(task, seed, &done))?))
    }

    fn preset_path(&self, preset: &str) -> Result<PathBuf> {
        let known = self.presets();
        if !known.iter().any(|p| p == preset) {
            bail!("unknown preset `{preset}`; presets: {}", known.join(", "));
        }
        Ok(self.configs_dir.join(format!("{preset}.toml")))
    }

    /// Resolves a checkpoint name: `runs/<job>/<file>.safetensors` in the runs folder, else a shipped one.
    pub fn checkpoint_path(&self, name: &str) -> Result<PathBuf> {
        let found = match name.strip_prefix("runs/") {
            Some(rest) => resolve_inside(&self.runs_dir, rest),
            None => resolve_inside(&self.models_dir, name),
        };
        found.with_context(|| format!("no checkpoint `{name}`"))
    }
}

/// Resolves a checkpoint name inside `root`, refusing anything that would leave it.
pub fn resolve_inside(root: &Path, name: &str) -> Option<PathBuf> {
    let safe = !name.is_empty()
        && name.len() <= 256
        && name.split('/').all(|part| !part.is_empty() && part != "." && part != "..")
        && name.chars().all(|c| c.is_ascii_alphanumeric() || "-_./".contains(c));
    if !safe || !name.ends_with(".safetensors") {
        return None;
    }
    let path = root.join(name).canonicalize().ok()?;
    path.starts_with(root.canonicalize().ok()?).then_some(path)
}

/// A job id is what `start` makes: letters, digits and dashes.
pub fn valid_id(id: &str) -> bool {
    !id.is_empty() && id.len() <= 128 && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
}

fn read_job(dir: &Path) -> Option<JobInfo> {
    let mut info: JobInfo = serde_json::from_slice(&std::fs::read(dir.join("job.json")).ok()?).ok()?;
    // A job that was running when its server stopped is resumable, not running.
    if info.status == JobStatus::Running {
        info.status = JobStatus::Interrupted;
    }
    // progress.json is the commit point, and tiny: listing jobs never parses their metrics.
    info.epoch = crate::train::committed_epochs(dir).unwrap_or(info.epoch);
    Some(info)
}

/// One deterministic episode of the epoch's policy on a fixed seed, for the live view.
fn live_rollout(id: &str, epoch: usize, ck: &Checkpoint) -> Option<JobEvent> {
    let mut player = Player::with_policy(&ck.header.task, 0, ck.clone(), &crate::device(), false).ok()?;
    let first = player.frame();
    let scene = player.scene();
    let mut states = vec![player.env().task().high_level_state()];
    let mut success = false;
    while !player.env().is_over() {
        let f = player.step(1).ok()?;
        success = f.last().is_some_and(|f| f.success);
        states.push(player.env().task().high_level_state());
    }
    Some(JobEvent::Rollout { job: id.into(), epoch, plan: first.plan, scene, states, success })
}
