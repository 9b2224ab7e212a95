//! Benchmarks that print what they measure in the same run.

use std::collections::BTreeMap;

use anyhow::Result;
use tr2_core::burn::optim::{AdamConfig, GradientsParams};
use tr2_core::burn::tensor::Device;
use tr2_core::env::Env;
use tr2_core::model::policy::{StepInput, tensor2};
use tr2_core::model::{ActorCritic, Arch, FrameBatch, ModelConfig, PlanBatch};
use tr2_core::task;
use web_time::Instant;

/// Raw env steps per second for each registered task, on the calling thread,
/// with the time limit resetting episodes as training does.
pub fn env_steps_per_second(seconds: f64) -> Result<BTreeMap<String, f64>> {
    let mut rates = BTreeMap::new();
    for id in task::task_ids() {
        rates.insert(id.to_string(), steps_per_second(task::make(id)?.as_mut(), seconds)?);
    }
    Ok(rates)
}

/// Steps per second of `env` on the calling thread over `seconds`, after a warm-up, resetting
/// when an episode ends.
fn steps_per_second(env: &mut dyn Env, seconds: f64) -> Result<f64> {
    let act_dim = env.spec().action.dim();
    let mut seed = 0u64;
    env.reset(seed);
    // Warm up caches and the CPU clock before timing.
    for _ in 0..20_000 {
        if env.step(&vec![0.5; act_dim]).is_err() {
            env.reset(seed);
        }
    }
    env.reset(seed);
    let (mut steps, start) = (0u64, Instant::now());
    let mut action = vec![0.0f32; act_dim];
    while start.elapsed().as_secs_f64() < seconds {
        for _ in 0..1000 {
            // A cheap deterministic action pattern keeps the bodies moving and colliding.
            for (i, a) in action.iter_mut().enumerate() {
                *a = (((steps as usize) * 7 + i * 3) % 21) as f32 / 10.0 - 1.0;
            }
            let r = env.step(&action)?;
            steps += 1;
            if r.terminated || r.truncated {
                seed += 1;
                env.reset(seed);
            }
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// Block Stacking's physics variants: (sub-steps per control step, solver iterations). The first is
/// the env's own; each other one changes one constant.
pub const STACK_VARIANTS: [(usize, usize); 5] = [(25, 4), (25, 2), (15, 4), (10, 4), (5, 4)];

/// What each Block Stacking physics variant costs and buys, measured in this run: env steps/s on
/// one core (as `tr2 bench env`), and the success on `stack-tower-4` of the scripted oracle and of
/// `policy` (the shipped checkpoint), `episodes` episodes from `seed` each, deterministic.
pub fn stack_physics_figures(
    policy: &std::path::Path,
    episodes: usize,
    seed: u64,
    seconds: f64,
    device: &Device,
) -> Result<BTreeMap<String, f64>> {
    use tr2_core::controller::{Controller, PolicyController, oracle};
    use tr2_core::env::stack::StackConfig;
    use tr2_core::model::checkpoint::Checkpoint;
    use tr2_core::rollout::{EpisodeOptions, evaluate_tasks};
    use tr2_core::task::{Build, StackTask, TaskEnv};
    use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};

    let ck = Checkpoint::load(policy, device)?;
    let (net, model) = (ck.net, ck.header.model.clone());
    let opts = EpisodeOptions::default();
    let mut m = BTreeMap::new();
    for (substeps, iterations) in STACK_VARIANTS {
        let cfg = StackConfig { substeps, solver_iterations: iterations, ..StackConfig::default() };
        let name = format!("sub{substeps}_it{iterations}");
        let make =
            || -> Result<Box<dyn TaskEnv>, _> { Ok(Box::new(StackTask::with_config(Build::Tower(4), cfg.clone()))) };
        m.insert(format!("{name}_steps_per_s"), steps_per_second(make()?.as_mut(), seconds)?);
        let rate = |traj: TrajConfig, controller: &(dyn Fn(&TrajectoryEnv) -> Box<dyn Controller> + Sync)| {
            evaluate_tasks("stack-tower-4", &make, &traj, episodes, seed, &opts, controller)
                .map(|(r, _)| r.success_rate)
        };
        m.insert(format!("{name}_oracle_success"), rate(TrajConfig::default(), &|env| oracle(env.task()))?);
        let policy_rate = rate(TrajConfig::for_policy(&model), &|_| {
            Box::new(PolicyController::new(net.clone(), model.clone(), device))
        })?;
        m.insert(format!("{name}_policy_success"), policy_rate);
    }
    Ok(m)
}

/// Median wall-clock milliseconds of `f` over `iters` runs, after `warmup` runs.
fn median_ms(warmup: usize, iters: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..warmup {
        f();
    }
    let mut times: Vec<f64> = (0..iters)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Synthetic policy inputs: `u` plans of lengths in `[max_len/3, max_len]`, `n` samples over them.
pub struct Inputs {
    pub plans: Vec<Vec<Vec<f32>>>,
    pub plan_of: Vec<usize>,
    frames: Vec<f32>,
    mask: Vec<bool>,
    pub actions: Vec<f32>,
}

pub fn inputs(cfg: &ModelConfig, u: usize, n: usize, seed: u64) -> Inputs {
    use rand::RngExt;
    let mut rng = tr2_core::rng(seed);
    let plans = (0..u)
        .map(|_| {
            let len = rng.random_range(cfg.max_len / 3..=cfg.max_len);
            (0..len).map(|_| (0..cfg.plan_dim).map(|_| rng.random_range(-1.0..1.0f32)).collect()).collect()
        })
        .collect();
    Inputs {
        plans,
        plan_of: (0..n).map(|i| i % u).collect(),
        frames: (0..n * cfg.k * cfg.frame_dim()).map(|_| rng.random_range(-1.0..1.0f32)).collect(),
        mask: vec![true; n * cfg.k],
        actions: (0..n * cfg.act_dim).map(|_| rng.random_range(-1.0..1.0f32)).collect(),
    }
}

impl Inputs {
    pub fn plan_batch(&self, pad_to: usize, device: &Device) -> PlanBatch {
        let refs: Vec<&[Vec<f32>]> = self.plans.iter().map(|p| p.as_slice()).collect();
        PlanBatch::new(&refs, pad_to, device)
    }

    pub fn step_input(&self, cfg: &ModelConfig, device: &Device) -> StepInput {
        StepInput {
            frames: FrameBatch::new(self.frames.clone(), self.mask.clone(), self.plan_of.clone(), cfg.k, device),
            flat: None,
        }
    }
}

/// Milliseconds of one policy step (actor and critic, read back to the host) for `n` envs, each with its own plan.
fn step_ms(cfg: &ModelConfig, n: usize, cached: bool, device: &Device) -> f64 {
    let net = ActorCritic::new(cfg, 0, device);
    let inp = inputs(cfg, n, n, 1);
    // The cache is built once per episode; the per-step cost is what rollouts pay 200 times.
    let cache = net.prefill(&inp.plan_batch(0, device));
    let iters = if n == 1 { 200 } else { 40 };
    median_ms(5, iters, || {
        let input = inp.step_input(cfg, device);
        let out = if cached {
            net.forward(&cache, &input, false)
        } else {
            net.forward_full(&inp.plan_batch(cfg.max_len, device), &input, false).expect("gpt2")
        };
        let _ = (out.mean.into_data(), out.value.into_data());
    })
}

/// Milliseconds of one acting step of a single env against its cached plan: the actor alone, as
/// players and evaluations act, or actor and critic, as they did before `ActorCritic::act`.
fn act_ms(cfg: &ModelConfig, actor_only: bool, device: &Device) -> f64 {
    let net = ActorCritic::new(cfg, 0, device);
    let inp = inputs(cfg, 1, 1, 1);
    let plans = inp.plan_batch(0, device);
    let (cache, actor) = (net.prefill(&plans), net.prefill_actor(&plans));
    median_ms(5, 200, || {
        let input = inp.step_input(cfg, device);
        let mean = if actor_only { net.act(&actor, &input, false).0 } else { net.forward(&cache, &input, false).mean };
        let _ = mean.into_data();
    })
}

/// Samples per second of a PPO-style update (forward, backward, Adam) on minibatches of `batch`.
/// `plans` distinct plans are spread over the minibatch, as in a 20,000-step epoch of 200-step episodes.
fn update_sps(cfg: &ModelConfig, batch: usize, plans: usize, shared: bool, device: &Device) -> f64 {
    let device = device.clone().autodiff();
    let mut net = ActorCritic::new(cfg, 0, &device);
    let mut optim = AdamConfig::new().init();
    let inp = inputs(cfg, plans, batch, 2);
    let actions = tensor2(inp.actions.clone(), batch, cfg.act_dim, &device);
    let ms = median_ms(1, 3, || {
        let input = inp.step_input(cfg, &device);
        let out = if shared {
            net.forward(&net.prefill(&inp.plan_batch(0, &device)), &input, false)
        } else {
            // Unshared: every sample carries its own copy of its plan, padded to max_len.
            let per_sample: Vec<&[Vec<f32>]> = inp.plan_of.iter().map(|&p| inp.plans[p].as_slice()).collect();
            let own = StepInput {
                frames: FrameBatch::new(inp.frames.clone(), inp.mask.clone(), (0..batch).collect(), cfg.k, &device),
                flat: None,
            };
            net.forward_full(&PlanBatch::new(&per_sample, cfg.max_len, &device), &own, false).expect("gpt2")
        };
        let logp = net.log_prob(out.mean, actions.clone());
        let loss = logp.mean().neg() + out.value.powi_scalar(2).mean();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(3e-4, net.clone(), grads);
    });
    batch as f64 / (ms / 1e3)
}

/// The model benchmark's figures (milliseconds and samples per second), all measured in this run.
pub fn model_figures(device: &Device) -> BTreeMap<String, f64> {
    let boxc = ModelConfig::box_pusher(Arch::Gpt2);
    let couch = ModelConfig::couch(Arch::Gpt2);
    let mut m = BTreeMap::new();
    m.insert("box_step_cached_ms_b1".into(), step_ms(&boxc, 1, true, device));
    m.insert("box_step_uncached_ms_b1".into(), step_ms(&boxc, 1, false, device));
    m.insert("box_step_cached_ms_b20".into(), step_ms(&boxc, 20, true, device));
    m.insert("box_step_uncached_ms_b20".into(), step_ms(&boxc, 20, false, device));
    m.insert("couch_step_cached_ms_b20".into(), step_ms(&couch, 20, true, device));
    m.insert("couch_step_uncached_ms_b20".into(), step_ms(&couch, 20, false, device));
    m.insert("couch_act_actor_ms_b1".into(), act_ms(&couch, true, device));
    m.insert("couch_act_actor_critic_ms_b1".into(), act_ms(&couch, false, device));
    m.insert("box_update_shared_sps".into(), update_sps(&boxc, 1024, 100, true, device));
    m.insert("box_update_unshared_sps".into(), update_sps(&boxc, 1024, 100, false, device));
    let ratio = |a: &str, b: &str, m: &BTreeMap<String, f64>| m[a] / m[b];
    let r1 = ratio("box_step_uncached_ms_b20", "box_step_cached_ms_b20", &m);
    let r2 = ratio("couch_step_uncached_ms_b20", "couch_step_cached_ms_b20", &m);
    let r3 = ratio("box_update_shared_sps", "box_update_unshared_sps", &m);
    let r4 = ratio("couch_act_actor_critic_ms_b1", "couch_act_actor_ms_b1", &m);
    m.insert("couch_act_speedup_b1".into(), r4);
    m.insert("box_step_speedup_b20".into(), r1);
    m.insert("couch_step_speedup_b20".into(), r2);
    m.insert("box_update_speedup".into(), r3);
    m
}

/// The training benchmark: rollout env-steps/s of the Box Pusher GPT2 config, update samples/s
/// with and without the shared prefix (minibatch 1,024 over 100 plans), and the wall-clock of one
/// real 20,000-step epoch (rollout plus 60 minibatch updates), the same epoch with `gelu_new`, and
/// an X-Magical long-stick epoch with and without the plans in 4 blocks, all measured in this run.
pub fn train_figures(device: &Device) -> Result<BTreeMap<String, f64>> {
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/box-pusher-gpt2.toml"));
    let cfg = crate::train::load_config(path, &[], None)?;
    // One real epoch of a fresh run of `cfg`.
    let one_epoch = |cfg: tr2_core::ppo::TrainConfig| -> Result<tr2_core::ppo::EpochMetrics> {
        let mut trainer = tr2_core::ppo::Trainer::new(cfg, device).map_err(anyhow::Error::msg)?;
        trainer.run_epoch().map_err(anyhow::Error::msg)
    };
    let mut trainer = tr2_core::ppo::Trainer::new(cfg.clone(), device).map_err(anyhow::Error::msg)?;
    let rollout = trainer.rollout_steps_per_second().map_err(anyhow::Error::msg)?;
    let epoch = trainer.run_epoch().map_err(anyhow::Error::msg)?;
    let shared = update_sps(&cfg.model, 1024, 100, true, device);
    let unshared = update_sps(&cfg.model, 1024, 100, false, device);
    let mut m = BTreeMap::new();
    m.insert("rollout_sps".into(), rollout);
    m.insert("update_shared_sps".into(), shared);
    m.insert("update_unshared_sps".into(), unshared);
    m.insert("update_speedup".into(), shared / unshared);
    m.insert("epoch_s".into(), epoch.wall_s);
    m.insert("epoch_rollout_s".into(), epoch.rollout_s);
    m.insert("epoch_update_s".into(), epoch.update_s);
    // The same epoch with the reference's `gelu_new` in place of the exact GELU.
    let mut tanh_cfg = cfg.clone();
    tanh_cfg.model.activation = tr2_core::model::Activation::GeluNew;
    let tanh_epoch = one_epoch(tanh_cfg)?;
    m.insert("epoch_s_gelu_new".into(), tanh_epoch.wall_s);
    m.insert("epoch_update_s_gelu_new".into(), tanh_epoch.update_s);
    m.insert("gelu_new_speedup".into(), epoch.wall_s / tanh_epoch.wall_s);
    // X-Magical's long stick, whose 50-step episodes give an epoch ~400 plans: one epoch with
    // the reference's sampler and one with the plans dealt into 4 blocks (`ppo.plan_blocks`).
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/xmagical-longstick-gpt2.toml"));
    let xm = crate::train::load_config(path, &[], None)?;
    let mut blocks = xm.clone();
    blocks.ppo.plan_blocks = 4;
    let (plain, grouped) = (one_epoch(xm)?, one_epoch(blocks)?);
    m.insert("xmagical_epoch_s".into(), plain.wall_s);
    m.insert("xmagical_epoch_update_s".into(), plain.update_s);
    m.insert("xmagical_epoch_s_plan_blocks_4".into(), grouped.wall_s);
    m.insert("xmagical_epoch_update_s_plan_blocks_4".into(), grouped.update_s);
    m.insert("plan_blocks_4_speedup".into(), plain.wall_s / grouped.wall_s);
    Ok(m)
}

/// The checkpoint listing the player loads on every page and task change (`GET /api/checkpoints`
/// without runs): the shipped registry, headers only. Milliseconds per call, mean of 50 calls.
pub fn api_figures() -> BTreeMap<String, f64> {
    let dir = &crate::registry::shipped_models_dir();
    let calls = 50;
    let start = web_time::Instant::now();
    let mut rows = 0;
    for _ in 0..calls {
        rows = std::hint::black_box(crate::http::registered_checkpoints(dir)).len();
    }
    let mut m = BTreeMap::new();
    m.insert("checkpoints_list_ms".into(), start.elapsed().as_secs_f64() * 1e3 / calls as f64);
    m.insert("checkpoints_listed".into(), rows as f64);
    m
}

/// The load check: a Box Pusher GPT2 training job served on a loopback port, its epochs timed
/// with no viewer and with `viewers` websocket clients subscribed to it, in alternating phases of
/// `epochs` epochs (`rounds` of each). Seconds per epoch of each kind, their ratio, and the events
/// each viewer received (so the viewers demonstrably did their work).
pub fn viewer_figures(viewers: usize, epochs: usize, rounds: usize) -> Result<BTreeMap<String, f64>> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::time::Duration;

    use crate::jobs::{JobSpec, JobStatus};

    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let runs = std::env::temp_dir().join(format!("tr2-bench-viewers-{}", std::process::id()));
    let state = crate::http::AppState::new(root.join("static"), runs.clone(), None);
    let jobs = state.jobs.clone();
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build()?;
    let listener = rt.block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))?;
    let addr = listener.local_addr()?;
    rt.spawn(async move { axum::serve(listener, crate::http::app(state)).await });

    // Short epochs (one live rollout and one metrics event each), so that many fit in the run.
    let overrides = ["ppo.steps_per_epoch=2000", "ppo.epochs=100000", "validation.every=0"];
    let spec = JobSpec::Train {
        preset: "box-pusher-gpt2".into(),
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        seed: None,
    };
    let id = jobs.start(spec)?.id;
    let epoch = || jobs.get(&id).map_or(0, |j| j.epoch);
    // Polls the job until it has committed `target` epochs; an error if it stops first.
    let reach = |target: usize| -> Result<usize> {
        loop {
            let e = epoch();
            if e >= target {
                return Ok(e);
            }
            anyhow::ensure!(jobs.get(&id).is_some_and(|j| j.status == JobStatus::Running), "the training job stopped");
            std::thread::sleep(Duration::from_millis(5));
        }
    };
    // Seconds per epoch over the next `n` epochs, timed from one epoch boundary to another.
    let wait_epochs = |n: usize| -> Result<f64> {
        let from = reach(epoch() + 1)?;
        let t0 = Instant::now();
        reach(from + n)?;
        Ok(t0.elapsed().as_secs_f64() / n as f64)
    };
    // Warm-up: the first epochs fault in memory and fill caches.
    wait_epochs(2)?;

    let received = Arc::new(AtomicU64::new(0));
    let (mut without, mut with) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        without.push(wait_epochs(epochs)?);
        let stop = Arc::new(AtomicBool::new(false));
        let subscribed = Arc::new(AtomicU64::new(0));
        let clients: Vec<_> = (0..viewers)
            .map(|_| {
                let (stop, subscribed, received, id) = (stop.clone(), subscribed.clone(), received.clone(), id.clone());
                std::thread::spawn(move || -> Result<()> {
                    let (mut ws, _) = tungstenite::connect(format!("ws://{addr}/api/ws"))?;
                    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
                        s.set_read_timeout(Some(Duration::from_millis(100)))?;
                    }
                    ws.send(tungstenite::Message::text(serde_json::json!({ "subscribe": id }).to_string()))?;
                    while !stop.load(Ordering::Relaxed) {
                        match ws.read() {
                            Ok(tungstenite::Message::Text(t)) if t.contains("\"subscribed\"") => {
                                subscribed.fetch_add(1, Ordering::Relaxed);
                            }
                            Ok(tungstenite::Message::Text(_)) => {
                                received.fetch_add(1, Ordering::Relaxed);
                            }
                            Ok(_) => {}
                            Err(tungstenite::Error::Io(e))
                                if matches!(
                                    e.kind(),
                                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                                ) => {}
                            Err(e) => return Err(e.into()),
                        }
                    }
                    let _ = ws.close(None);
                    Ok(())
                })
            })
            .collect();
        while subscribed.load(Ordering::Relaxed) < viewers as u64 {
            anyhow::ensure!(!clients.iter().any(|c| c.is_finished()), "a viewer failed to connect");
            std::thread::sleep(Duration::from_millis(5));
        }
        with.push(wait_epochs(epochs)?);
        stop.store(true, Ordering::Relaxed);
        for c in clients {
            c.join().map_err(|_| anyhow::anyhow!("a viewer thread panicked"))??;
        }
    }
    jobs.cancel(&id);
    jobs.wait_all();
    drop(rt);
    let _ = std::fs::remove_dir_all(&runs);

    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut m = BTreeMap::new();
    m.insert("viewers".into(), viewers as f64);
    m.insert("epochs_per_phase".into(), epochs as f64);
    m.insert("rounds".into(), rounds as f64);
    m.insert("epoch_s_without_viewers".into(), mean(&without));
    m.insert("epoch_s_with_viewers".into(), mean(&with));
    m.insert("slowdown".into(), mean(&with) / mean(&without));
    m.insert(
        "events_per_viewer".into(),
        received.load(Ordering::Relaxed) as f64 / viewers.max(1) as f64 / rounds as f64,
    );
    Ok(m)
}
