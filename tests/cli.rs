//! The CLI as a user runs it: envs, plan (heuristic and sketch), rollout and eval.

use serde_json::Value;
use tr2_tests::tr2;

fn json(args: &[&str]) -> Value {
    let out = tr2(args).unwrap_or_else(|e| panic!("tr2 {args:?} failed: {e}"));
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("tr2 {args:?} printed non-JSON ({e}): {out}"))
}

#[test]
fn envs_lists_both_box_pusher_tasks() {
    let v = json(&["envs", "--json"]);
    let ids: Vec<&str> = v.as_array().unwrap().iter().map(|r| r["id"].as_str().unwrap()).collect();
    assert!(ids.contains(&"box-pusher") && ids.contains(&"box-pusher-obstacles"));
    assert_eq!(v[0]["obs_dim"], 4);
}

#[test]
fn plan_writes_a_complete_plan_file() {
    let dir = std::env::temp_dir().join(format!("tr2-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("plan.json");
    tr2(&["plan", "--task", "box-pusher", "--seed", "7", "--out", path.to_str().unwrap()]).unwrap();
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["task"], "box-pusher");
    assert_eq!(v["seed"], 7);
    assert_eq!(v["layout"].as_array().unwrap().len(), 4);
    let states = v["states"].as_array().unwrap();
    assert!(states.len() > 2);
    // The plan ends with the box at the goal and starts at the initial state.
    assert_eq!(states.last().unwrap()[2], v["goal"][0]);
    assert_eq!(states[0], v["initial_state"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sketches_make_plans_and_bad_sketches_are_refused() {
    let dir = std::env::temp_dir().join(format!("tr2-sketch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.json");
    std::fs::write(&good, "[[0.0, 0.0], [0.3, 0.3]]").unwrap();
    let v = json(&["plan", "--task", "box-pusher", "--seed", "1", "--sketch", good.to_str().unwrap()]);
    assert_eq!(v["source"], "sketch");
    let last = v["states"].as_array().unwrap().last().unwrap().clone();
    assert!((last[0].as_f64().unwrap() - 0.3).abs() < 1e-5);
    for (name, body, needle) in [
        ("inf.json", "[[0.0, 0.0], [1e300, 0.0]]", "non-finite"),
        ("outside.json", "[[0.0, 0.0], [3.0, 0.0]]", "outside the world"),
        ("empty.json", "[]", "empty"),
        ("dim.json", "[[0.0, 0.0, 1.0]]", "[x, y]"),
        ("garbage.json", "{not json", "not JSON"),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        let err = tr2(&["plan", "--task", "box-pusher", "--sketch", p.to_str().unwrap()]).unwrap_err();
        assert!(err.contains(needle), "{name}: {err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn rollout_is_deterministic_and_reports_a_digest() {
    let a = json(&["rollout", "--task", "box-pusher", "--controller", "oracle", "--seed", "7", "--json"]);
    let b = json(&["rollout", "--task", "box-pusher", "--controller", "oracle", "--seed", "7", "--json"]);
    assert_eq!(a, b);
    assert_eq!(a["report"]["digest"].as_str().unwrap().len(), 64);
    // The oracle solves this seed, so it got through most of its plan (success is the box at the
    // goal, which may come a state or two before the plan's last).
    assert_eq!(a["report"]["success"], true, "{a}");
    let (matched, len) = (a["report"]["matched"].as_u64().unwrap(), a["report"]["plan_len"].as_u64().unwrap());
    assert!(matched < len && 2 * matched >= len, "{a}");
}

/// `--trace` writes the plan, then one line per step whose rewards add up to the reported return
/// and whose matcher ends where the report says.
#[test]
fn rollout_trace_records_every_step() {
    let dir = std::env::temp_dir().join(format!("tr2-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("trace.jsonl");
    let v = json(&["rollout", "--task", "box-pusher", "--seed", "7", "--trace", path.to_str().unwrap(), "--json"]);
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let report = &v["report"];
    assert_eq!(lines[0]["plan"].as_array().unwrap().len() as u64, report["plan_len"].as_u64().unwrap());
    let steps = &lines[1..];
    assert_eq!(steps.len() as u64, report["steps"].as_u64().unwrap());
    for (i, s) in steps.iter().enumerate() {
        assert_eq!(s["t"].as_u64().unwrap(), i as u64 + 1);
        assert_eq!(s["obs"].as_array().unwrap().len(), 4);
    }
    let sum: f64 = steps.iter().map(|s| s["reward"].as_f64().unwrap()).sum();
    assert!((sum - report["return"].as_f64().unwrap()).abs() < 1e-3, "{sum} vs {report}");
    let last = steps.last().unwrap();
    assert_eq!(last["farthest"], report["matched"]);
    assert_eq!(last["success"], report["success"]);
    // A trace does not change the episode.
    let plain = json(&["rollout", "--task", "box-pusher", "--seed", "7", "--json"]);
    assert_eq!(plain["report"]["digest"], report["digest"]);
    std::fs::remove_dir_all(&dir).ok();
}

/// `--substeps` runs Block Stacking at another physics rate; out of range, or on a task without
/// sub-steps, it is refused by name.
#[test]
fn eval_takes_block_stacking_s_physics_rate() {
    let fast =
        json(&["eval", "--task", "stack-tower-2", "--episodes", "2", "--seed", "3", "--substeps", "5", "--json"]);
    let own = json(&["eval", "--task", "stack-tower-2", "--episodes", "2", "--seed", "3", "--json"]);
    assert_eq!(fast["successes"], 2, "{fast}");
    assert_ne!(fast["return_mean"], own["return_mean"], "other physics, other episodes");
    let err = tr2(&["eval", "--task", "stack-tower-2", "--episodes", "1", "--substeps", "0"]).unwrap_err();
    assert!(err.contains("substeps is 0"), "{err}");
    let err = tr2(&["eval", "--task", "box-pusher", "--episodes", "1", "--substeps", "5"]).unwrap_err();
    assert!(err.contains("5 sub-steps"), "{err}");
}

#[test]
fn eval_reports_the_documented_fields() {
    let v =
        json(&["eval", "--task", "box-pusher", "--controller", "oracle", "--episodes", "16", "--seed", "0", "--json"]);
    for key in [
        "task",
        "episodes",
        "seed",
        "successes",
        "success_rate",
        "stderr",
        "success_steps_mean",
        "failed_progress_mean",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["episodes"], 16);
    let steps = v["success_steps_mean"].as_f64().unwrap();
    assert!(steps > 0.0 && steps <= 200.0, "solved episodes fit box-pusher's 200 steps: {v}");
    let human = tr2(&["eval", "--task", "box-pusher", "--episodes", "4"]).unwrap();
    assert!(human.starts_with("box-pusher: Oracle success"), "{human}");
    assert!(!human.contains("pool"), "{human}");
    // The seeds of a pool evaluation pick pool entries; the line says which layouts were measured.
    let pooled = tr2(&["eval", "--task", "box-pusher", "--episodes", "4", "--pool", "8"]).unwrap();
    assert!(pooled.contains("seeds 0..4 on the pool's 8 layouts)"), "{pooled}");
    let one = tr2(&["eval", "--task", "box-pusher", "--episodes", "4", "--pool", "8", "--pool-variants", "1"]).unwrap();
    assert!(one.contains("on the pool's 8 layouts × 1 variant)"), "{one}");
}

#[test]
fn unknown_tasks_and_bad_numbers_are_clear_errors() {
    let err = tr2(&["eval", "--task", "nope"]).unwrap_err();
    assert!(err.contains("unknown task `nope`"), "{err}");
    let err = tr2(&["eval", "--task", "box-pusher", "--episodes", "0"]).unwrap_err();
    assert!(err.contains("at least 1"), "{err}");
    // main prefixes every error with "error: "; clap's own prefix must not double it.
    let err = tr2(&["eval"]).unwrap_err();
    assert!(err.starts_with("the following required arguments"), "{err}");
    // A tiny ε is refused by its bound, once (it exhausted memory before), and names the bound.
    let err = tr2(&["eval", "--task", "box-pusher", "--episodes", "1", "--epsilon", "1e-9"]).unwrap_err();
    assert!(err.contains("at most 100000") && err.matches("use a larger epsilon").count() == 1, "{err}");
}

#[test]
fn train_resume_and_eval_a_checkpoint() {
    let dir = std::env::temp_dir().join(format!("tr2-train-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../server/configs/box-pusher-gpt2.toml");
    let run = dir.join("run");
    let run_s = run.to_str().unwrap();
    let small = [
        "--set",
        "ppo.n_envs=2",
        "--set",
        "ppo.steps_per_epoch=400",
        "--set",
        "ppo.minibatch=200",
        "--set",
        "ppo.epochs=2",
    ];
    let mut args = vec!["train", "--config", config, "--run-dir", run_s, "--no-progress", "--max-epochs", "1"];
    args.extend(small);
    let out = tr2(&args).unwrap();
    assert!(out.contains("done after epoch 1"), "{out}");
    // A second fresh run into the same folder is refused rather than overwriting it.
    assert!(tr2(&args).unwrap_err().contains("already holds a run"));
    // An override on resume holds for the rest of the run: the folder's config records it.
    // Validation is switched on here, so epoch 2 is also evaluated on held-out seeds.
    let mut resume = vec!["train", "--run-dir", run_s, "--resume", "--no-progress", "--max-epochs", "1"];
    resume.extend(["--set", "ppo.epochs=3", "--set", "validation.every=1", "--set", "validation.episodes=2"]);
    let out = tr2(&resume).unwrap();
    assert!(out.contains("done after epoch 2") && out.contains("validation "), "{out}");
    let saved = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(saved.contains("epochs = 3") && saved.contains("every = 1"), "{saved}");
    let validation = std::fs::read_to_string(run.join("validation.jsonl")).unwrap();
    let line: Value = serde_json::from_str(validation.trim()).unwrap();
    assert_eq!((line["epoch"].as_u64(), line["episodes"].as_u64()), (Some(2), Some(2)), "{validation}");
    assert_eq!(line["seed"].as_u64(), Some(1 << 31));
    assert!(run.join("best_validation.safetensors").exists());
    // A fine-tuning stage: a new run from the first run's weights, with accumulated updates.
    let latest = run.join("latest.safetensors");
    let ft = dir.join("finetune");
    let mut args = vec!["train", "--config", config, "--run-dir", ft.to_str().unwrap(), "--no-progress"];
    args.extend(["--init-from", latest.to_str().unwrap(), "--set", "ppo.accumulate_grads=true", "--max-epochs", "1"]);
    args.extend(small);
    let out = tr2(&args).unwrap();
    assert!(out.contains("starting from the weights of") && out.contains("done after epoch 1"), "{out}");
    assert!(std::fs::read_to_string(ft.join("config.toml")).unwrap().contains("accumulate_grads = true"));
    let err = tr2(&["train", "--run-dir", run_s, "--resume", "--init-from", latest.to_str().unwrap()]).unwrap_err();
    assert!(err.contains("cannot be used with"), "{err}");
    let metrics = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    assert_eq!(metrics.lines().count(), 2);
    let first: Value = serde_json::from_str(metrics.lines().next().unwrap()).unwrap();
    for key in [
        "epoch",
        "env_steps",
        "sps",
        "return_mean",
        "success_rate",
        "match_frac",
        "policy_loss",
        "value_loss",
        "approx_kl",
        "clipfrac",
        "entropy",
        "explained_variance",
        "wall_s",
        "bc_mse",
    ] {
        assert!(first.get(key).is_some(), "metrics.jsonl lacks {key}");
    }
    assert_eq!(std::fs::read_to_string(run.join("metrics.csv")).unwrap().lines().count(), 3);
    for ck in ["latest", "best_return", "best_success"] {
        assert!(run.join(format!("{ck}.safetensors")).exists(), "{ck}");
    }
    let ck = run.join("best_return.safetensors");
    let v = json(&["eval", "--task", "box-pusher", "--checkpoint", ck.to_str().unwrap(), "--episodes", "2", "--json"]);
    assert_eq!(v["episodes"], 2);
    // A folder of run folders evaluates each seed and reports mean ± s.e. across them.
    std::fs::create_dir_all(dir.join("seeds")).unwrap();
    for s in ["a", "b"] {
        std::fs::create_dir_all(dir.join("seeds").join(s)).unwrap();
        std::fs::copy(&ck, dir.join("seeds").join(s).join("best_return.safetensors")).unwrap();
    }
    let v = json(&[
        "eval",
        "--task",
        "box-pusher",
        "--checkpoint",
        dir.join("seeds").to_str().unwrap(),
        "--episodes",
        "2",
        "--json",
    ]);
    assert_eq!(v["seeds"].as_array().unwrap().len(), 2);
    // A checkpoint is refused on a task whose layout differs, or when it is damaged.
    let bad = dir.join("bad.safetensors");
    std::fs::write(&bad, &std::fs::read(&ck).unwrap()[..100]).unwrap();
    let err =
        tr2(&["eval", "--task", "box-pusher", "--checkpoint", bad.to_str().unwrap(), "--episodes", "2"]).unwrap_err();
    assert!(err.contains("truncated or corrupted"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_warm_started_run_logs_its_rounds_then_trains() {
    let dir = std::env::temp_dir().join(format!("tr2-warm-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../server/configs/box-pusher-gpt2-warm.toml");
    let run_s = dir.to_str().unwrap();
    let mut args = vec!["train", "--config", config, "--run-dir", run_s, "--no-progress", "--max-epochs", "1"];
    for set in [
        "ppo.n_envs=2",
        "ppo.steps_per_epoch=400",
        "ppo.minibatch=200",
        "ppo.critic_warmup=1",
        "warm_start.rounds=2",
        "warm_start.episodes=4",
        "warm_start.steps=20",
        "warm_start.batch=64",
    ] {
        args.extend(["--set", set]);
    }
    let out = tr2(&args).unwrap();
    assert!(out.contains("warm start round 1:") && out.contains("done after epoch 1"), "{out}");
    let rounds = std::fs::read_to_string(dir.join("warm_start.jsonl")).unwrap();
    let last: Value = serde_json::from_str(rounds.lines().last().unwrap()).unwrap();
    assert_eq!(last["round"], 1);
    assert!(last["samples"].as_u64().unwrap() > 0 && last["log_std"].as_array().unwrap().len() == 2);
    // A resumed run goes on from its checkpoint and does not clone again.
    let out = tr2(&["train", "--run-dir", run_s, "--resume", "--no-progress", "--max-epochs", "1"]).unwrap();
    assert!(out.contains("done after epoch 2") && !out.contains("warm start"), "{out}");
    // More DAgger rounds on a clone's weights: a new run, numbered on from `first_round`.
    let latest = dir.join("latest.safetensors");
    let more = std::env::temp_dir().join(format!("tr2-warm-more-{}", std::process::id()));
    std::fs::remove_dir_all(&more).ok();
    let more_s = more.to_str().unwrap();
    let mut again = args.clone();
    again[4] = more_s;
    again.extend(["--init-from", latest.to_str().unwrap(), "--warm-start", "--set", "warm_start.first_round=3"]);
    let out = tr2(&again).unwrap();
    assert!(out.contains("starting from the weights of") && out.contains("warm start round 4:"), "{out}");
    assert!(!out.contains("warm start round 0:"), "{out}");
    // A config without a [warm_start] section has nothing to continue; nothing is written.
    let plain = concat!(env!("CARGO_MANIFEST_DIR"), "/../server/configs/box-pusher-gpt2.toml");
    let none = more.join("none");
    let err = tr2(&[
        "train",
        "--config",
        plain,
        "--run-dir",
        none.to_str().unwrap(),
        "--init-from",
        latest.to_str().unwrap(),
        "--warm-start",
    ])
    .unwrap_err();
    assert!(err.contains("--warm-start needs a [warm_start] section"), "{err}");
    assert!(!none.exists());
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&more).ok();
}

#[test]
fn the_intervention_table_has_a_row_per_knock_count() {
    let out = tr2(&[
        "eval",
        "--task",
        "stack-tower-2",
        "--controller",
        "oracle",
        "--episodes",
        "2",
        "--intervention-table",
        "--json",
    ])
    .unwrap();
    let rows: Vec<Value> = out.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(rows.len(), 5);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row["interventions"], k);
        assert_eq!(row["spawn"]["with_replan"]["episodes"], 2);
        assert_eq!(row["random"]["without_replan"]["episodes"], 2);
    }
    // Each knock adds a block's worth of steps, so the oracle rebuilds every time, wherever the
    // block lands.
    for row in &rows {
        for to in ["spawn", "random"] {
            assert_eq!(row[to]["with_replan"]["success_rate"], 1.0, "the oracle rebuilds after re-planning: {row}");
        }
    }
    // Tasks without scripted interventions say so.
    let err = tr2(&["eval", "--task", "box-pusher", "--episodes", "1", "--intervention-table"]).unwrap_err();
    assert!(err.to_string().contains("no scripted interventions"), "{err}");
}

/// The child half of [`a_run_killed_at_any_moment_resumes_to_the_same_weights`]: with
/// `TR2_CHILD_ARGS` set, this test binary runs `tr2` with those arguments and nothing else.
#[test]
fn child_train() {
    if let Ok(args) = std::env::var("TR2_CHILD_ARGS") {
        let args: Vec<String> = serde_json::from_str(&args).unwrap();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        tr2(&args).unwrap();
    }
}

/// Kill -9 a training process again and again, at moments that fall inside and outside its saves,
/// resuming it each time: it ends on the weights of a run that was never killed.
#[test]
fn a_run_killed_at_any_moment_resumes_to_the_same_weights() {
    let dir = std::env::temp_dir().join(format!("tr2-kill-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/../server/configs/box-pusher-gc.toml");
    let small = ["--set", "ppo.n_envs=2", "--set", "ppo.steps_per_epoch=400", "--set", "ppo.minibatch=200"];
    let epochs = 12;
    let run = |dir: &std::path::Path, resume: bool| -> Vec<String> {
        let mut a: Vec<String> =
            vec!["train".into(), "--run-dir".into(), dir.to_str().unwrap().into(), "--no-progress".into()];
        if resume {
            a.push("--resume".into());
        } else {
            a.extend(["--config".into(), config.into()]);
            a.extend(small.iter().map(|s| s.to_string()));
            a.extend(["--set".into(), format!("ppo.epochs={epochs}")]);
        }
        a
    };
    let never = dir.join("never");
    let args = run(&never, false);
    tr2(&args.iter().map(String::as_str).collect::<Vec<_>>()).unwrap();

    let killed = dir.join("killed");
    let exe = std::env::current_exe().unwrap();
    let mut kills = 0;
    // Delays spread over an epoch's length so that some land inside a save and some outside.
    for delay_ms in (0..40).map(|i| 30 + (i * 37) % 400) {
        let committed = tr2_server::train::committed_epochs(&killed).unwrap_or(0);
        if committed >= epochs {
            break;
        }
        let args = run(&killed, killed.join("progress.json").exists());
        let mut child = std::process::Command::new(&exe)
            .args(["--exact", "child_train", "--nocapture", "--test-threads", "1"])
            .env("TR2_CHILD_ARGS", serde_json::to_string(&args).unwrap())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        child.wait().unwrap();
    }
    assert!(kills >= 5, "only {kills} kills landed");
    if tr2_server::train::committed_epochs(&killed).unwrap_or(0) < epochs {
        let args = run(&killed, true);
        tr2(&args.iter().map(String::as_str).collect::<Vec<_>>()).unwrap();
    }
    // The same weights: every float of the network shapes an episode's digest. (The files' bytes
    // differ between any two runs, killed or not: the header holds wall times and burn's record
    // orders its tensors by a hash map. The optimiser state needs no check of its own: had a
    // resume restored it wrong, the later epochs would have moved the weights elsewhere.)
    let digests = |d: &std::path::Path| -> Vec<Value> {
        let ck = d.join("latest.safetensors");
        (0..3)
            .map(|seed| {
                let seed = seed.to_string();
                json(&[
                    "rollout",
                    "--task",
                    "box-pusher",
                    "--checkpoint",
                    ck.to_str().unwrap(),
                    "--seed",
                    &seed,
                    "--json",
                ])["report"]["digest"]
                    .clone()
            })
            .collect()
    };
    let never_digests = digests(&never);
    assert!(never_digests.iter().all(Value::is_string), "{never_digests:?}");
    assert_eq!(never_digests, digests(&killed), "the weights differ after {kills} kills");
    let lines = |d: &std::path::Path| std::fs::read_to_string(d.join("metrics.csv")).unwrap().lines().count();
    assert_eq!(lines(&killed), epochs + 1, "one metrics row per epoch, none repeated");
    std::fs::remove_dir_all(&dir).ok();
}
