//! Headless Chromium against the real workbench: the wasm player is built as
//! `tr2 serve` builds it, the server runs on a loopback port, and
//! `tests/e2e/workbench.mjs` (playwright-core) drives the page. Under `CI=true`
//! a missing browser or node fails the test instead of skipping it.

use tr2_core::burn::tensor::Device;
use tr2_core::controller::{Controller, PolicyController};
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::player::Player;
use tr2_core::rollout::{EpisodeDigest, EpisodeOptions, EpisodeReport, evaluate};
use tr2_core::task;
use tr2_core::traj_env::{TrajConfig, TrajectoryEnv};
use tr2_tests::chromium::{browser_setup, root, run_script};

const POLICY: &str = "box-pusher-gpt2-sketch/best_validation.safetensors";
const COUCH_POLICY: &str = "couch-gpt2-ft/best_validation.safetensors";
const STACK_POLICY: &str = "stack-gpt2-lift-home-plinth-247/latest.safetensors";
const DRAWER_POLICY: &str = "drawer-gpt2-warm/latest.safetensors";
const XMAGICAL_POLICY: &str = "xmagical-longstick-gpt2/best_validation.safetensors";
/// Trained on the reference's PhysX step, which the browser must run too.
const SILO_PUSH_POLICY: &str = "silo-obstacle-push-gpt2-physx/best_validation.safetensors";

/// How far a browser action may be from the native one: burn-flex's native (AVX/FMA, rayon) and
/// wasm simd128 kernels sum in different orders, so the last bits of an action may differ.
const ACTION_TOLERANCE: f32 = 1e-4;

/// The native episodes of the shipped checkpoint on seeds 0..128 (the same mean-action rollouts the browser runs).
fn policy_episodes() -> Vec<EpisodeReport> {
    let device = Device::flex();
    let ck = Checkpoint::load(&root().join("static/models").join(POLICY), &device).unwrap();
    let m = ck.header.model.clone();
    let make = |_: &TrajectoryEnv| -> Box<dyn Controller> {
        Box::new(PolicyController::new(ck.net.clone(), m.clone(), &device))
    };
    evaluate("box-pusher", &TrajConfig::for_policy(&m), 128, 0, &EpisodeOptions::default(), &make).unwrap().1
}

/// A sketch as a person draws it on Box Pusher seed `seed`: a straight stroke to the box, then a
/// curve to the goal (the agent's path, 1 cm apart, kept the box's attach offset short of the goal
/// so that the carried box ends on it); `None` where the layout leaves no room for a curve.
fn diagonal_then_curve(seed: u64) -> Option<Vec<[f32; 2]>> {
    let mut env = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::default());
    env.reset(seed).unwrap();
    let scene = env.task().scene();
    let xy = |k: &str| [scene[k][0].as_f64().unwrap() as f32, scene[k][1].as_f64().unwrap() as f32];
    let (a, b, g) = (xy("agent"), xy("box"), xy("goal"));
    let sub = |p: [f32; 2], q: [f32; 2]| [p[0] - q[0], p[1] - q[1]];
    let len = |v: [f32; 2]| v[0].hypot(v[1]);
    if len(sub(b, a)) < 0.3 || len(sub(g, b)) < 0.5 {
        return None;
    }
    let u = sub(b, a).map(|v| v / len(sub(b, a)));
    let attach = [b[0] - 0.13 * u[0], b[1] - 0.13 * u[1]];
    let end = [g[0] - 0.13 * u[0], g[1] - 0.13 * u[1]];
    // Bow the carry toward the world's centre by a quarter of its length.
    let d = sub(end, attach);
    let mut n = [-d[1] / len(d), d[0] / len(d)];
    let mid = [(attach[0] + end[0]) / 2.0, (attach[1] + end[1]) / 2.0];
    if n[0] * mid[0] + n[1] * mid[1] > 0.0 {
        n = [-n[0], -n[1]];
    }
    let c = [mid[0] + n[0] * 0.25 * len(d), mid[1] + n[1] * 0.25 * len(d)];
    let mut path = Vec::new();
    let steps = (len(sub(attach, a)) / 0.01).ceil() as usize;
    path.extend((0..=steps).map(|i| {
        let t = i as f32 / steps as f32;
        [a[0] + (attach[0] - a[0]) * t, a[1] + (attach[1] - a[1]) * t]
    }));
    let steps = (1.2 * len(d) / 0.01).ceil() as usize;
    path.extend((1..=steps).map(|i| {
        let t = i as f32 / steps as f32;
        let (p, q, r) = ((1.0 - t) * (1.0 - t), 2.0 * (1.0 - t) * t, t * t);
        [p * attach[0] + q * c[0] + r * end[0], p * attach[1] + q * c[1] + r * end[1]]
    }));
    path.iter().all(|p| p[0].abs() < 0.9 && p[1].abs() < 0.9).then_some(path)
}

/// The shipped policy's native episode on `seed` following `sketch`: success and digest.
fn sketch_episode(seed: u64, sketch: &[[f32; 2]]) -> (bool, String) {
    let device = Device::flex();
    let ck = Checkpoint::load(&root().join("static/models").join(POLICY), &device).unwrap();
    let m = ck.header.model.clone();
    let mut env = TrajectoryEnv::new(task::make("box-pusher").unwrap(), TrajConfig::for_policy(&m));
    let mut obs = env.reset_with_sketch(seed, sketch).unwrap();
    let mut policy = PolicyController::new(ck.net.clone(), m, &device);
    let mut digest = EpisodeDigest::new(&obs.obs);
    loop {
        let a = policy.act(&env, &obs);
        let (next, r) = env.step(&a).unwrap();
        digest.step(&a, &next.obs, r.reward);
        obs = next;
        if r.terminated || r.truncated {
            return (r.info.success, digest.hex());
        }
    }
}

/// The browser tests run one at a time: two Chromiums on two cores would skew the timings.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn block_stacking_works_in_headless_chromium() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };
    let result = run_script("stack.mjs", &chromium, &e2e, pkg, &[]);
    eprintln!("block stacking in the browser: {result:#}");
    assert!(result["plans_after"].as_u64() > result["plans_before_knock"].as_u64());
}

/// The scripted oracle's episode of `task_id` from `seed`, natively, without re-planning (as the
/// browser scripts play it).
fn native_oracle_episode(task_id: &str, seed: u64) -> EpisodeReport {
    tr2_core::rollout::oracle_episode(task_id, &TrajConfig::default(), seed).unwrap()
}

#[test]
fn open_drawer_works_in_headless_chromium() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };
    let seed = 3;
    let native = native_oracle_episode("drawer-train", seed);
    let result = run_script(
        "drawer.mjs",
        &chromium,
        &e2e,
        pkg,
        &[("SEED", seed.to_string()), ("ORACLE_DIGEST", native.digest.clone()), ("POLICY", DRAWER_POLICY.to_string())],
    );
    eprintln!("open drawer in the browser: {result:#}");
    assert_eq!(result["oracle_digest"], native.digest.as_str());
    assert!(result["after_shut"].as_f64() < Some(0.03));
}

#[test]
fn silo_tasks_play_in_headless_chromium_as_natively() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };
    let cases: Vec<serde_json::Value> = [("silo-obstacle-push", 7u64), ("silo-pick-place", 3)]
        .iter()
        .map(|&(id, seed)| {
            let r = native_oracle_episode(id, seed);
            serde_json::json!({"task": id, "seed": seed, "policy": "oracle", "digest": r.digest, "success": r.success})
        })
        .collect();
    let result = run_script("policy.mjs", &chromium, &e2e, pkg, &[("CASES", serde_json::json!(cases).to_string())]);
    eprintln!("silo in the browser: {result:#}");
    for (native, browser) in cases.iter().zip(result.as_array().expect("one result per case")) {
        assert_eq!(native["digest"], browser["digest"], "{}", native["task"]);
        assert_eq!(native["success"], browser["success"], "{}", native["task"]);
    }
}

#[test]
fn xmagical_bodies_switch_and_match_native_in_headless_chromium() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };
    let seed = 2;
    let (short, gripper) = (
        native_oracle_episode("xmagical-shortstick", seed).digest,
        native_oracle_episode("xmagical-gripper", seed).digest,
    );
    let result = run_script(
        "xmagical.mjs",
        &chromium,
        &e2e,
        pkg,
        &[("SEED", seed.to_string()), ("SHORT_DIGEST", short.clone()), ("GRIPPER_DIGEST", gripper.clone())],
    );
    eprintln!("x-magical in the browser: {result:#}");
    assert_eq!(result["short"]["digest"], short.as_str());
    assert_eq!(result["gripper"]["digest"], gripper.as_str());
    assert!(result["plans_after_drag"].as_u64() >= Some(2));
}

#[test]
fn the_workbench_works_in_headless_chromium() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };

    // Native references: the oracle's digest, a seed the checkpoint solves, and one it runs to the time limit.
    let oracle_seed = 7;
    let oracle = native_oracle_episode("box-pusher", oracle_seed);
    let episodes = policy_episodes();
    let solved = episodes.iter().find(|r| r.success).expect("the shipped checkpoint solves no seed in 0..128");
    let long = episodes.iter().find(|r| !r.success).expect("a full-length episode for timing");
    let (sketch_seed, sketch) = (0..128)
        .filter_map(|seed| diagonal_then_curve(seed).map(|p| (seed, p)))
        .find(|(seed, p)| sketch_episode(*seed, p).0)
        .expect("the shipped policy follows no diagonal-then-curved sketch on seeds 0..128");

    let result = run_script(
        "workbench.mjs",
        &chromium,
        &e2e,
        pkg,
        &[
            ("ORACLE_SEED", oracle_seed.to_string()),
            ("ORACLE_DIGEST", oracle.digest.clone()),
            ("POLICY", POLICY.to_string()),
            ("COUCH_POLICY", COUCH_POLICY.to_string()),
            ("POLICY_SEED", solved.seed.to_string()),
            ("POLICY_DIGEST", solved.digest.clone()),
            ("BENCH_SEED", long.seed.to_string()),
            ("SKETCH_SEED", sketch_seed.to_string()),
            ("SKETCH_PATH", serde_json::to_string(&sketch).unwrap()),
        ],
    );
    // The benchmark part: printed for the record, never asserted.
    eprintln!("browser measurements: {result:#}");
    assert_eq!(result["oracle_digest_browser"], oracle.digest.as_str());
    // The policy's digest may differ in the last bits (see DESIGN.md), but not its outcome.
    assert_eq!(result["policy_success"], true);
    eprintln!("policy episode: native {} steps, browser {} steps", solved.steps, result["policy_steps"]);
    assert!(result["chart_points"].as_u64() >= Some(2));
    // The sketch the page recorded from the mouse, replayed natively, succeeds as it did there.
    let recorded: Vec<[f32; 2]> = serde_json::from_value(result["sketch_recorded"].clone()).unwrap();
    assert!(recorded.len() >= 10, "the stroke was recorded: {recorded:?}");
    let (native_success, native_digest) = sketch_episode(sketch_seed, &recorded);
    assert!(native_success && result["sketch_policy_success"] == true);
    eprintln!(
        "sketch episode (seed {sketch_seed}): digests {} (native {native_digest})",
        if result["sketch_policy_digest"] == native_digest.as_str() { "equal" } else { "differ in the last bits" }
    );
}

/// A policy episode as the core player plays it natively: success, steps, digest.
fn native_player_episode(task_id: &str, policy: &str, seed: u64) -> (bool, usize, String) {
    let device = Device::flex();
    let ck = Checkpoint::load(&root().join("static/models").join(policy), &device).unwrap();
    let mut player = Player::with_policy(task_id, seed, ck, &device, true).unwrap();
    let frames = player.step(10_000).unwrap();
    let last = frames.last().expect("at least one step");
    (last.success, last.step, player.digest())
}

/// Replays `actions` natively on the player's env and, at each state, asks the native policy for
/// its own action: the replay's success, steps and digest, and the largest action difference.
fn native_replay(task_id: &str, policy: &str, seed: u64, actions: &[Vec<f32>]) -> (bool, usize, String, f32) {
    let device = Device::flex();
    let ck = Checkpoint::load(&root().join("static/models").join(policy), &device).unwrap();
    let m = ck.header.model.clone();
    let traj = TrajConfig { early_success: true, ..TrajConfig::for_policy(&m) };
    let mut env = TrajectoryEnv::new(task::make(task_id).unwrap(), traj);
    env.task_mut().set_physics(ck.header.physics()).unwrap();
    let mut obs = env.reset(seed).unwrap();
    let mut policy = PolicyController::new(ck.net, m, &device);
    let mut digest = EpisodeDigest::new(&obs.obs);
    let (mut success, mut worst) = (false, 0.0f32);
    for (t, a) in actions.iter().enumerate() {
        let native = policy.act(&env, &obs);
        assert_eq!(native.len(), a.len());
        worst = native.iter().zip(a).map(|(x, y)| (x - y).abs()).fold(worst, f32::max);
        let (next, r) = env.step(a).unwrap();
        digest.step(a, &next.obs, r.reward);
        obs = next;
        success = r.info.success;
        if r.terminated || r.truncated {
            assert_eq!(t + 1, actions.len(), "the replay ended before the browser's episode did");
        }
    }
    (success, actions.len(), digest.hex(), worst)
}

#[test]
fn shipped_policies_act_in_the_browser_as_natively() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };
    // (task, policy, seed, whether the native closed loop keeps the browser's outcome). SILO's
    // free-turning box on the PhysX step amplifies the last bits: on seed 3 the two closed loops
    // part ways (the browser's solves in 38 steps, the native one not in 50), so that case stands
    // on the replay alone.
    let cases = [
        ("box-pusher", POLICY, 3u64, true),
        ("couch-short-3", COUCH_POLICY, 3, true),
        ("stack-train", STACK_POLICY, 3, true),
        ("drawer-train", DRAWER_POLICY, 3, true),
        ("xmagical-longstick", XMAGICAL_POLICY, 3, true),
        ("silo-obstacle-push", SILO_PUSH_POLICY, 3, false),
    ];
    let json: Vec<_> =
        cases.iter().map(|(t, p, s, _)| serde_json::json!({"task": t, "policy": p, "seed": s})).collect();
    let result = run_script("policy.mjs", &chromium, &e2e, pkg, &[("CASES", serde_json::json!(json).to_string())]);
    for (task_id, policy, seed, closed_loop_holds) in cases {
        let b = result.as_array().unwrap().iter().find(|r| r["task"] == task_id).expect("a browser episode per case");
        let actions: Vec<Vec<f32>> = serde_json::from_value(b["actions"].clone()).unwrap();
        let steps = b["steps"].as_u64().unwrap() as usize;
        assert_eq!(actions.len(), steps, "{task_id}: one action per step");
        // The env is bit-identical on both targets: the browser's actions replayed natively give its digest.
        let (success, replay_steps, digest, worst) = native_replay(task_id, policy, seed, &actions);
        assert_eq!(b["digest"], digest.as_str(), "{task_id} seed {seed}: the replay's digest");
        assert_eq!((b["success"].as_bool(), steps), (Some(success), replay_steps), "{task_id} seed {seed}");
        // The policy agrees to summation order in every state of the browser's episode.
        assert!(worst <= ACTION_TOLERANCE, "{task_id} seed {seed}: an action differs by {worst} from the native one");
        // Closed loop, those last bits compound; the outcome holds on these seeds.
        let (native_success, native_steps, native_digest) = native_player_episode(task_id, policy, seed);
        eprintln!(
            "{task_id} seed {seed}: browser {steps} steps, native {native_steps}, success {success}, \
             largest action difference {worst:.2e}, closed-loop digests {}",
            if native_digest == digest { "equal" } else { "differ" }
        );
        if closed_loop_holds {
            assert_eq!(native_success, success, "{task_id} seed {seed}: the native closed loop's outcome");
        }
    }
}
