//! Command-line parsing and the subcommands. Each subcommand writes to `out`,
//! so tests can run them in-process and read what a user would see.

use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use serde_json::json;
use tr2_core::controller::{Controller, PolicyController, RandomController};
use tr2_core::env::{Dynamics, Physics};
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::plan::PlanFamily;
use tr2_core::rollout::{self, EpisodeOptions, PoolSpec};
use tr2_core::task::{self, KnockTo};
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};

/// tr2: abstract-to-executable trajectory translation (TR², ICML 2023).
#[derive(Parser, Debug)]
#[command(name = "tr2", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Serve the workbench (the default when no command is given).
    Serve {
        /// Address to bind; localhost by default.
        #[arg(long, default_value = "127.0.0.1:8080")]
        addr: std::net::SocketAddr,
        /// Folder of training runs.
        #[arg(long, default_value = "runs")]
        runs_dir: PathBuf,
        /// Folder of the UI's files and shipped checkpoints.
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../static"))]
        static_dir: PathBuf,
        /// Serve the last built wasm player instead of rebuilding it (needs no cargo).
        #[arg(long)]
        skip_web_build: bool,
        /// Also answer requests for this host name (repeatable); localhost, 127.0.0.1, [::1] and
        /// the bound address are always answered, any other `Host` gets 403.
        #[arg(long = "allow-host")]
        allow_host: Vec<String>,
    },
    /// List the registered tasks.
    Envs {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Make an abstract plan (heuristic, or from a sketch) and print or save it as JSON.
    Plan {
        /// Task id (see `tr2 envs`).
        #[arg(long)]
        task: String,
        /// Env seed of the initial state.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A JSON file with a sketch: `[[x, y], ...]` agent positions.
        #[arg(long)]
        sketch: Option<PathBuf>,
        /// Write the plan here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run one episode and report success, steps, return and a digest.
    Rollout {
        /// Task id.
        #[arg(long)]
        task: String,
        /// Who acts.
        #[arg(long, value_enum, default_value_t = ControllerKind::Oracle)]
        controller: ControllerKind,
        /// Env seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A checkpoint to act with (its deterministic mean action); overrides --controller.
        #[arg(long)]
        checkpoint: Option<PathBuf>,
        #[command(flatten)]
        episode: EpisodeArgs,
        /// Write the episode here as JSON lines: first the plan (full resolution and the policy's
        /// tokens), then one line per step (action, observation, reward terms, the matcher's indices).
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure the success rate over fixed seeds `seed..seed+episodes`.
    Eval {
        /// Task id.
        #[arg(long)]
        task: String,
        /// Who acts.
        #[arg(long, value_enum, default_value_t = ControllerKind::Oracle)]
        controller: ControllerKind,
        /// Number of episodes.
        #[arg(long, default_value_t = 128)]
        episodes: usize,
        /// First env seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A policy checkpoint, or a folder of them (one per training seed): implies `--controller policy`.
        #[arg(long)]
        checkpoint: Option<PathBuf>,
        #[command(flatten)]
        episode: EpisodeArgs,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Train a policy with PPO (resumable: stop with Ctrl-C, continue with --resume).
    Train {
        /// Experiment config (TOML), e.g. server/configs/box-pusher-gpt2.toml.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Run folder: config, metrics and checkpoints go here.
        #[arg(long)]
        run_dir: PathBuf,
        /// Seed (overrides the config's).
        #[arg(long)]
        seed: Option<u64>,
        /// Override a config value, e.g. `--set ppo.lr=1e-4` (repeatable).
        #[arg(long = "set")]
        set: Vec<String>,
        /// Continue the run in --run-dir from its last completed epoch.
        #[arg(long)]
        resume: bool,
        /// Start a new run from this checkpoint's weights (log_std included) with fresh optimiser
        /// state and no warm start: the paper's fine-tuning stage.
        #[arg(long, conflicts_with = "resume")]
        init_from: Option<PathBuf>,
        /// With --init-from: run the config's [warm_start] on those weights first (more DAgger
        /// rounds for a clone; `warm_start.first_round` sets where the takeover schedule resumes).
        #[arg(long, requires = "init_from")]
        warm_start: bool,
        /// Stop after this many more epochs.
        #[arg(long)]
        max_epochs: Option<usize>,
        /// Print one line per epoch instead of a progress bar.
        #[arg(long)]
        no_progress: bool,
    },
    /// Benchmarks, measured in this run.
    Bench {
        #[command(subcommand)]
        what: BenchKind,
    },
    /// Evaluate every model of the registry (static/models/index.json) on its family's tasks, then
    /// write Table 1 beside ours (docs/results.md) and the learning curves (docs/img/*.svg).
    Report {
        /// Use the results recorded in the registry instead of evaluating.
        #[arg(long)]
        cached: bool,
        /// Episodes per model and task.
        #[arg(long, default_value_t = 128)]
        episodes: usize,
        /// First env seed (the default is the report range, which no selection touches).
        #[arg(long, default_value_t = crate::report::REPORT_SEED)]
        seed: u64,
        /// Output folder.
        #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs"))]
        out: PathBuf,
    },
}

#[derive(clap::Args, Debug)]
struct EpisodeArgs {
    /// Re-plan from the current state on timeout or when the plan's end is reached without success.
    #[arg(long)]
    replan: bool,
    /// Most plans per episode (with --replan).
    #[arg(long, default_value_t = 4)]
    max_plans: usize,
    /// Steps on one plan before a forced re-plan (with --replan); defaults to the task's
    /// (100; Block Stacking 200).
    #[arg(long)]
    replan_after: Option<usize>,
    /// Episode length (defaults to the task's).
    #[arg(long)]
    max_steps: Option<usize>,
    /// Plan stride override, for the granularity ablation (defaults to the task's).
    #[arg(long)]
    stride: Option<usize>,
    /// Plan resampling ε override, world units (defaults to the task's).
    #[arg(long)]
    epsilon: Option<f32>,
    /// Knock K placed blocks off per episode (Block Stacking), each right after it is placed.
    #[arg(long, default_value_t = 0)]
    interventions: usize,
    /// Where knocked blocks land: `spawn` (back in the spawn area, the reference's) or `random`
    /// (anywhere on the table off the build, clear of the other blocks).
    #[arg(long, default_value_t = KnockTo::Spawn)]
    knock_to: KnockTo,
    /// Run K = 0…4 interventions, each without and with re-planning, for both knock targets, and
    /// print the table (the paper's Fig. 5, left); ignores --interventions, --replan and --knock-to.
    #[arg(long)]
    intervention_table: bool,
    /// Evaluate on a training pool's layouts (the paper's protocol for its train rows) instead of
    /// unseen ones: N layouts × the task's plan variants, as `env.train_pool = N` trains on.
    /// `--pool` alone means 1000, the reference's pool.
    #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "1000")]
    pool: Option<usize>,
    /// With --pool: plan variants per layout, as `env.pool_variants` trains on (0: all).
    #[arg(long, default_value_t = 0, requires = "pool")]
    pool_variants: usize,
    /// Box Pusher's dynamics, `rapier` or the reference's `physx`; defaults to the checkpoint's
    /// own (rapier for the oracle and unlabelled checkpoints).
    #[arg(long)]
    dynamics: Option<Dynamics>,
    /// Box Pusher's world half-width in metres (its walls; the reference has none, and 10 puts
    /// them out of reach); defaults to the checkpoint's own (1 for the oracle and unlabelled ones).
    #[arg(long, value_name = "M")]
    world_half: Option<f32>,
    /// Block Stacking's physics steps per control step (25, 500 Hz, is the task's; 5 runs about
    /// 5× faster); defaults to the checkpoint's own (the task's for the oracle and unlabelled ones).
    #[arg(long, value_name = "N")]
    substeps: Option<usize>,
    /// Which plans the episodes follow: `heuristic` (the paper's), or a generated family of the
    /// shapes people draw: `line`, `bend`, or `arc` (held out: no shipped config trains on it).
    #[arg(long, default_value_t = PlanFamily::Heuristic)]
    plans: PlanFamily,
    /// Run every episode to its time limit, as training does, instead of stopping at the first
    /// success: the mean return is then the counterpart of a training run's (success is the
    /// sticky success of the last step).
    #[arg(long)]
    full_episodes: bool,
}

impl EpisodeArgs {
    fn options(&self) -> EpisodeOptions {
        self.options_with(self.replan, self.interventions, self.knock_to)
    }

    /// The options for a checkpoint: its own physics unless `--dynamics`, `--world-half` or `--substeps` say otherwise.
    fn options_for(&self, ck: &Checkpoint) -> EpisodeOptions {
        EpisodeOptions { physics: Some(self.physics_for(Some(ck))), ..self.options() }
    }

    /// The physics the flags ask for, each falling back to the checkpoint's, then the task's.
    fn physics_for(&self, ck: Option<&Checkpoint>) -> Physics {
        let own = ck.map(|ck| ck.header.physics()).unwrap_or_default();
        Physics {
            dynamics: self.dynamics.unwrap_or(own.dynamics),
            world_half: self.world_half.or(own.world_half),
            substeps: self.substeps.or(own.substeps),
        }
    }

    /// The options with re-planning and the knocks set explicitly (the intervention table).
    fn options_with(&self, replan: bool, interventions: usize, knock_to: KnockTo) -> EpisodeOptions {
        EpisodeOptions {
            stop_on_success: !self.full_episodes,
            replan,
            replan_after: self.replan_after,
            max_plans: if replan { self.max_plans.max(1) } else { 1 },
            max_steps: self.max_steps,
            stride: self.stride,
            epsilon: self.epsilon,
            interventions,
            knock_to,
            pool: self.pool.map(|layouts| PoolSpec { layouts, variants: self.pool_variants }),
            physics: Some(self.physics_for(None)).filter(|p| !p.is_default()),
            plans: self.plans,
        }
    }
}

#[derive(Subcommand, Debug)]
enum BenchKind {
    /// Env steps per second for each task, on one core.
    Env {
        /// Print JSON: task id → steps/s.
        #[arg(long)]
        json: bool,
        /// Seconds to measure each task.
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
    },
    /// Rollout and update throughput of Box Pusher GPT2 training, its epoch time, and an X-Magical epoch with and without plan blocks.
    Train {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// `GET /api/checkpoints`' listing of the shipped registry, milliseconds per call.
    Api {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A training job's epoch time with and without websocket viewers subscribed (the load check).
    Viewers {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Viewers subscribed during the loaded phases.
        #[arg(long, default_value_t = 50)]
        viewers: usize,
        /// Epochs timed per phase.
        #[arg(long, default_value_t = 5)]
        epochs: usize,
        /// Phases of each kind, alternating (without, with, without, with, …).
        #[arg(long, default_value_t = 3)]
        rounds: usize,
    },
    /// Block Stacking's physics variants (fewer sub-steps, fewer solver iterations): env steps/s
    /// and what the oracle and the shipped policy solve on stack-tower-4 with each.
    Stack {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Episodes per variant and controller.
        #[arg(long, default_value_t = 64)]
        episodes: usize,
        /// First episode seed (the report's range: no choice touched it).
        #[arg(long, default_value_t = crate::report::REPORT_SEED)]
        seed: u64,
        /// Seconds of stepping per variant for the steps/s figure.
        #[arg(long, default_value_t = 2.0)]
        seconds: f64,
    },
    /// Policy step latency (cached vs uncached) and update throughput (shared vs unshared prefix).
    Model {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ControllerKind {
    /// The task's scripted plan follower.
    Oracle,
    /// Uniformly random actions.
    Random,
    /// A trained policy (needs --checkpoint).
    Policy,
}

fn make_controller(kind: ControllerKind, env: &TrajectoryEnv, seed: u64) -> Box<dyn Controller> {
    match kind {
        ControllerKind::Oracle | ControllerKind::Policy => tr2_core::controller::oracle(env.task()),
        ControllerKind::Random => Box::new(RandomController::new(seed)),
    }
}

/// Loads a checkpoint and checks it against the task it will run on.
fn load_policy(path: &Path, task_id: &str) -> Result<Checkpoint> {
    let ck = Checkpoint::load(path, &crate::device()).with_context(|| format!("loading {}", path.display()))?;
    ck.check_task(task::make(task_id)?.as_ref())?;
    Ok(ck)
}

/// The checkpoints a path names: the file itself, or each seed's checkpoint in a folder
/// (`*.safetensors` files, else `*/best_return.safetensors` run folders).
fn checkpoint_files(path: &Path) -> Result<Vec<PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(path)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "safetensors"))
        .collect();
    if files.is_empty() {
        files = std::fs::read_dir(path)?
            .filter_map(|e| e.ok().map(|e| e.path().join("best_return.safetensors")))
            .filter(|p| p.exists())
            .collect();
    }
    files.sort();
    if files.is_empty() {
        bail!("{} holds no checkpoints", path.display());
    }
    Ok(files)
}

/// Parses `args` (program name first) and runs the subcommand, writing its output to `out`.
pub fn run<I, T>(args: I, out: &mut dyn Write) -> Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            write!(out, "{e}")?;
            return Ok(());
        }
        // clap's message starts with its own "error: "; main adds that prefix for every error.
        Err(e) => bail!("{}", e.to_string().trim_start_matches("error: ").trim_end()),
    };
    match cli.command {
        None => serve(
            "127.0.0.1:8080".parse()?,
            PathBuf::from("runs"),
            PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../static")),
            false,
            Vec::new(),
        ),
        Some(Command::Report { cached, episodes, seed, out: out_dir }) => {
            if episodes == 0 {
                bail!("--episodes must be at least 1");
            }
            let args = crate::report::ReportArgs {
                cached,
                episodes,
                seed,
                models_dir: crate::registry::shipped_models_dir(),
                out_dir,
            };
            for file in crate::report::run(&args, out)? {
                writeln!(out, "wrote {}", file.display())?;
            }
            Ok(())
        }
        Some(Command::Serve { addr, runs_dir, static_dir, skip_web_build, allow_host }) => {
            serve(addr, runs_dir, static_dir, skip_web_build, allow_host)
        }
        Some(Command::Envs { json }) => envs(json, out),
        Some(Command::Plan { task, seed, sketch, out: path }) => {
            plan(&task, seed, sketch.as_deref(), path.as_deref(), out)
        }
        Some(Command::Rollout { task, controller, seed, checkpoint, episode, trace, json }) => {
            rollout_one(&task, controller, seed, checkpoint.as_deref(), &episode, trace.as_deref(), json, out)
        }
        Some(Command::Eval { task, controller, episodes, seed, checkpoint, episode, json }) => {
            if episodes == 0 {
                bail!("--episodes must be at least 1");
            }
            if episode.intervention_table {
                return intervention_table(
                    &task,
                    controller,
                    checkpoint.as_deref(),
                    episodes,
                    seed,
                    &episode,
                    json,
                    out,
                );
            }
            match checkpoint {
                Some(path) => eval_checkpoints(&task, &path, episodes, seed, &episode, json, out),
                None if controller == ControllerKind::Policy => bail!("--controller policy needs --checkpoint"),
                None => eval(&task, controller, episodes, seed, &episode, json, out),
            }
        }
        Some(Command::Train { config, run_dir, seed, set, resume, init_from, warm_start, max_epochs, no_progress }) => {
            let args = crate::train::TrainArgs {
                config,
                run_dir,
                seed,
                overrides: set,
                resume,
                init_from,
                warm_start_after_init: warm_start,
                max_epochs,
                progress: !no_progress,
            };
            crate::train::train(&args, out, crate::train::stop_on_ctrl_c(), &mut |_, _| {})
        }
        Some(Command::Bench { what: BenchKind::Env { json, seconds } }) => {
            let rates = crate::bench::env_steps_per_second(seconds)?;
            if json {
                writeln!(out, "{}", serde_json::to_string(&rates)?)?;
            } else {
                for (id, sps) in &rates {
                    writeln!(out, "{id:<24} {sps:>12.0} steps/s (1 core, release={})", !cfg!(debug_assertions))?;
                }
            }
            Ok(())
        }
        Some(Command::Bench { what: BenchKind::Api { json } }) => {
            print_figures(&crate::bench::api_figures(), json, out)
        }
        Some(Command::Bench { what: BenchKind::Viewers { json, viewers, epochs, rounds } }) => {
            anyhow::ensure!(
                viewers > 0 && epochs > 0 && rounds > 0,
                "--viewers, --epochs and --rounds must be positive"
            );
            print_figures(&crate::bench::viewer_figures(viewers, epochs, rounds)?, json, out)
        }
        Some(Command::Bench { what: BenchKind::Stack { json, episodes, seed, seconds } }) => {
            anyhow::ensure!(episodes > 0, "--episodes must be positive");
            let models = crate::registry::shipped_models_dir();
            let reg = crate::registry::Registry::load(&models)?;
            let policy = reg.default.get("stack").context("the registry names no default stack policy")?;
            let figures =
                crate::bench::stack_physics_figures(&models.join(policy), episodes, seed, seconds, &crate::device())?;
            print_figures(&figures, json, out)
        }
        Some(Command::Bench { what: BenchKind::Model { json } }) => {
            print_figures(&crate::bench::model_figures(&crate::device()), json, out)
        }
        Some(Command::Bench { what: BenchKind::Train { json } }) => {
            print_figures(&crate::bench::train_figures(&crate::device())?, json, out)
        }
    }
}

fn envs(json: bool, out: &mut dyn Write) -> Result<()> {
    let mut rows = Vec::new();
    for id in task::task_ids() {
        let t = task::make(id)?;
        let spec = t.spec();
        rows.push(json!({
            "id": id,
            "description": t.info().description,
            "obs_dim": spec.observation.dim(),
            "obs_names": spec.observation_names,
            "action_dim": spec.action.dim(),
            "max_steps": t.info().max_steps,
            "high_level_state": t.info().layout.names,
        }));
    }
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
    } else {
        for r in &rows {
            writeln!(
                out,
                "{:<24} obs {:>2}  act {}  steps {:>3}  {}",
                r["id"].as_str().unwrap_or(""),
                r["obs_dim"],
                r["action_dim"],
                r["max_steps"],
                r["description"].as_str().unwrap_or("")
            )?;
        }
    }
    Ok(())
}

/// Reads a sketch: either `[[x, y], ...]` or `{"sketch": [[x, y], ...]}`.
pub fn read_sketch(path: &Path) -> Result<Vec<[f32; 2]>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading sketch {}", path.display()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("sketch {} is not JSON", path.display()))?;
    let points = value.get("sketch").unwrap_or(&value);
    let points: Vec<[f64; 2]> = serde_json::from_value(points.clone()).context("a sketch is a list of [x, y] pairs")?;
    Ok(points.into_iter().map(|[x, y]| [x as f32, y as f32]).collect())
}

fn plan(task_id: &str, seed: u64, sketch: Option<&Path>, path: Option<&Path>, out: &mut dyn Write) -> Result<()> {
    let mut env = TrajectoryEnv::new(task::make(task_id)?, TrajConfig::default());
    let obs = match sketch {
        Some(p) => env.reset_with_sketch(seed, &read_sketch(p)?)?,
        None => env.reset(seed)?,
    };
    let t = env.task();
    let plan = env.plan();
    let doc = json!({
        "task": task_id,
        "seed": seed,
        "source": if sketch.is_some() { "sketch" } else { "heuristic" },
        "layout": t.info().layout.names,
        "epsilon": plan.epsilon,
        "states": plan.full,
        "tokens": plan.tokens,
        "initial_obs": obs.obs,
        "initial_state": t.high_level_state(),
        "goal": t.goal(),
        "scene": t.scene(),
    });
    let text = serde_json::to_string_pretty(&doc)?;
    match path {
        Some(p) => {
            std::fs::write(p, text + "\n").with_context(|| format!("writing {}", p.display()))?;
            writeln!(out, "wrote {} ({} states, {} tokens)", p.display(), plan.full.len(), plan.tokens.len())?;
        }
        None => writeln!(out, "{text}")?,
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn rollout_one(
    task_id: &str,
    kind: ControllerKind,
    seed: u64,
    checkpoint: Option<&Path>,
    args: &EpisodeArgs,
    trace: Option<&Path>,
    json: bool,
    out: &mut dyn Write,
) -> Result<()> {
    let (mut env, mut controller, who, opts) = match checkpoint {
        Some(path) => {
            let ck = load_policy(path, task_id)?;
            let opts = args.options_for(&ck);
            let m = ck.header.model.clone();
            let env = TrajectoryEnv::new(task::make(task_id)?, TrajConfig::for_policy(&m));
            let policy: Box<dyn Controller> = Box::new(PolicyController::new(ck.net, m, &crate::device()));
            (env, policy, path.display().to_string(), opts)
        }
        None => {
            let env =
                TrajectoryEnv::new(task::make(task_id)?, TrajConfig { early_success: true, ..Default::default() });
            let c = make_controller(kind, &env, seed);
            (env, c, format!("{kind:?}").to_lowercase(), args.options())
        }
    };
    let report = match trace {
        None => rollout::run_episode(&mut env, controller.as_mut(), seed, &opts)?,
        Some(path) => {
            let mut steps = Vec::new();
            let report =
                rollout::run_episode_traced(&mut env, controller.as_mut(), seed, &opts, Some(&mut |s| steps.push(s)))?;
            // The plan is the one followed at the end (a re-plan replaces the first).
            let plan = env.plan();
            let mut text = serde_json::to_string(&json!({"plan": plan.full, "tokens": plan.tokens}))?;
            for s in &steps {
                text.push('\n');
                text.push_str(&serde_json::to_string(s)?);
            }
            std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
            report
        }
    };
    if json {
        writeln!(out, "{}", serde_json::to_string(&json!({"task": task_id, "controller": who, "report": report}))?)?;
    } else {
        writeln!(
            out,
            "{task_id} seed {seed}: success={} steps={} return={:.2} plans={} matched={}/{} digest={}",
            report.success,
            report.steps,
            report.ret,
            report.plans,
            report.matched,
            report.plan_len.saturating_sub(1),
            &report.digest[..16]
        )?;
    }
    Ok(())
}

fn eval(
    task_id: &str,
    kind: ControllerKind,
    episodes: usize,
    seed: u64,
    args: &EpisodeArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<()> {
    task::make(task_id)?;
    let traj = TrajConfig { early_success: true, ..Default::default() };
    let (report, _) =
        rollout::evaluate(task_id, &traj, episodes, seed, &args.options(), &|env| make_controller(kind, env, seed))?;
    if json {
        writeln!(out, "{}", serde_json::to_string(&report)?)?;
    } else {
        writeln!(out, "{}", summary(&format!("{kind:?}"), &report, args))?;
    }
    Ok(())
}

/// Success with K = 0…4 knocks, without and with re-planning, for one controller or checkpoint.
#[allow(clippy::too_many_arguments)]
fn intervention_table(
    task_id: &str,
    kind: ControllerKind,
    checkpoint: Option<&Path>,
    episodes: usize,
    seed: u64,
    args: &EpisodeArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<()> {
    let device = crate::device();
    let policy = checkpoint.map(|p| load_policy(p, task_id)).transpose()?;
    let traj = match &policy {
        Some(ck) => TrajConfig::for_policy(&ck.header.model),
        None => TrajConfig { early_success: true, ..Default::default() },
    };
    let make = |env: &TrajectoryEnv| -> Box<dyn Controller> {
        match &policy {
            Some(ck) => Box::new(PolicyController::new(ck.net.clone(), ck.header.model.clone(), &device)),
            None => make_controller(kind, env, seed),
        }
    };
    if !json {
        writeln!(out, "{task_id}, {episodes} episodes from seed {seed}: success with K knocks")?;
        writeln!(
            out,
            "| K | to spawn, without re-planning | to spawn, with re-planning | anywhere, without re-planning | anywhere, with re-planning |"
        )?;
        writeln!(out, "|---|---|---|---|---|")?;
    }
    for k in 0..=4 {
        let mut row: Vec<rollout::EvalReport> = Vec::new();
        for to in KnockTo::ALL {
            for replan in [false, true] {
                // With no knocks the target changes nothing: measure it once.
                if k == 0 && to != KnockTo::Spawn {
                    let same = row[usize::from(replan)].clone();
                    row.push(same);
                    continue;
                }
                let opts = EpisodeOptions {
                    physics: Some(args.physics_for(policy.as_ref())),
                    ..args.options_with(replan, k, to)
                };
                row.push(rollout::evaluate(task_id, &traj, episodes, seed, &opts, &make)?.0);
            }
        }
        if json {
            let v = json!({
                "interventions": k,
                "spawn": {"without_replan": row[0], "with_replan": row[1]},
                "random": {"without_replan": row[2], "with_replan": row[3]},
            });
            writeln!(out, "{}", serde_json::to_string(&v)?)?;
        } else {
            let cell = |r: &rollout::EvalReport| format!("{:.1}% ± {:.1}%", 100.0 * r.success_rate, 100.0 * r.stderr);
            let cells: Vec<String> = row.iter().map(cell).collect();
            writeln!(out, "| {k} | {} |", cells.join(" | "))?;
        }
    }
    Ok(())
}

fn eval_checkpoints(
    task_id: &str,
    path: &Path,
    episodes: usize,
    seed: u64,
    args: &EpisodeArgs,
    json: bool,
    out: &mut dyn Write,
) -> Result<()> {
    let device = crate::device();
    let mut reports = Vec::new();
    for file in checkpoint_files(path)? {
        let ck = load_policy(&file, task_id)?;
        let opts = args.options_for(&ck);
        let (report, _) = rollout::evaluate_policy(task_id, &ck.net, &ck.header.model, episodes, seed, &opts, &device)?;
        reports.push((file, report));
    }
    if reports.len() == 1 {
        let (file, r) = &reports[0];
        if json {
            let mut v = serde_json::to_value(r)?;
            v["checkpoint"] = json!(file.display().to_string());
            writeln!(out, "{}", serde_json::to_string(&v)?)?;
        } else {
            writeln!(out, "{}", summary(&format!("policy {}", file.display()), r, args))?;
        }
        return Ok(());
    }
    // Across training seeds: mean ± s.e. of the per-seed success rates, as the paper reports.
    let rates: Vec<f64> = reports.iter().map(|(_, r)| r.success_rate).collect();
    let n = rates.len() as f64;
    let mean = rates.iter().sum::<f64>() / n;
    let sd = (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let stderr = sd / n.sqrt();
    let successes: usize = reports.iter().map(|(_, r)| r.successes).sum();
    if json {
        let per_seed: Vec<_> = reports.iter().map(|(f, r)| json!({"checkpoint": f.display().to_string(), "success_rate": r.success_rate, "stderr": r.stderr})).collect();
        writeln!(
            out,
            "{}",
            serde_json::to_string(
                &json!({"task": task_id, "episodes": episodes, "seed": seed, "successes": successes, "success_rate": mean, "stderr": stderr, "seeds": per_seed})
            )?
        )?;
    } else {
        writeln!(
            out,
            "{task_id}: {} policies, success {:.1}% ± {:.1}% (mean ± s.e. over seeds; {episodes} episodes each, seeds {seed}..{}{})",
            reports.len(),
            100.0 * mean,
            100.0 * stderr,
            seed.wrapping_add(episodes as u64),
            pool_note(args)
        )?;
    }
    Ok(())
}

fn print_figures(figures: &std::collections::BTreeMap<String, f64>, json: bool, out: &mut dyn Write) -> Result<()> {
    if json {
        writeln!(out, "{}", serde_json::to_string(figures)?)?;
    } else {
        for (k, v) in figures {
            writeln!(out, "{k:<28} {v:>12.3}")?;
        }
    }
    Ok(())
}

/// With --pool the seeds pick entries of the pool, so a summary says which layouts it measured.
fn pool_note(args: &EpisodeArgs) -> String {
    match args.pool {
        Some(n) if args.pool_variants == 1 => format!(" on the pool's {n} layouts × 1 variant"),
        Some(n) if args.pool_variants > 1 => format!(" on the pool's {n} layouts × {} variants", args.pool_variants),
        Some(n) => format!(" on the pool's {n} layouts"),
        None => String::new(),
    }
}

/// The one-line human summary of an evaluation; full-length episodes all run to the time limit,
/// so their length says nothing.
fn summary(who: &str, r: &rollout::EvalReport, args: &EpisodeArgs) -> String {
    let layouts = pool_note(args);
    let mut line = format!(
        "{}: {who} success {:.1}% ± {:.1}% ({}/{} episodes, seeds {}..{}{layouts}), mean return {:.1}",
        r.task,
        100.0 * r.success_rate,
        100.0 * r.stderr,
        r.successes,
        r.episodes,
        r.seed,
        r.seed.wrapping_add(r.episodes as u64),
        r.return_mean
    );
    if args.full_episodes {
        line += " over full-length episodes";
    } else if r.successes > 0 {
        line += &format!("; solved in {:.0} steps on average", r.success_steps_mean);
    }
    if r.successes < r.episodes {
        line += &format!("; the failures matched {:.0}% of their plan", 100.0 * r.failed_progress_mean);
    }
    line
}

fn serve(
    addr: std::net::SocketAddr,
    runs_dir: PathBuf,
    static_dir: PathBuf,
    skip_web_build: bool,
    allow_host: Vec<String>,
) -> Result<()> {
    if !static_dir.is_dir() {
        bail!("the UI folder {} does not exist (set --static-dir)", static_dir.display());
    }
    let root = crate::webbuild::workspace_root();
    let pkg = crate::webbuild::pkg_dir(&root);
    if !skip_web_build {
        eprintln!("building the wasm player (the first build takes a few minutes)…");
        crate::webbuild::build(&root, &pkg)
            .context("building the wasm player (use --skip-web-build to serve without it)")?;
    }
    let mut state = crate::http::AppState::new(static_dir, runs_dir, pkg.is_dir().then_some(pkg));
    state.allowed_hosts = allow_host;
    tokio::runtime::Builder::new_multi_thread().enable_all().build()?.block_on(crate::http::serve(addr, state))
}
