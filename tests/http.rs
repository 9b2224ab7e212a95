//! The workbench server over real HTTP on a loopback port: tasks, plans,
//! checkpoints, static files, and the errors a bad request gets.

use std::net::SocketAddr;

use serde_json::{Value, json};
use tr2_server::http::{AppState, MAX_BODY, app, resolve_inside};

fn start() -> SocketAddr {
    start_with(std::env::temp_dir().join(format!("tr2-http-runs-{}", std::process::id())))
}

fn start_with(runs: std::path::PathBuf) -> SocketAddr {
    let static_dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../static"));
    let state = AppState::new(static_dir, runs, None);
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build().unwrap();
    let listener = rt.block_on(tokio::net::TcpListener::bind("127.0.0.1:0")).unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || rt.block_on(async { axum::serve(listener, app(state)).await.unwrap() }));
    addr
}

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder().http_status_as_error(false).build().into()
}

fn post(addr: SocketAddr, path: &str, body: &str) -> (u16, Value) {
    let mut res =
        agent().post(format!("http://{addr}{path}")).header("content-type", "application/json").send(body).unwrap();
    let status = res.status().as_u16();
    (status, res.body_mut().read_json().unwrap_or(Value::Null))
}

fn delete(addr: SocketAddr, path: &str) -> (u16, Value) {
    let mut res = agent().delete(format!("http://{addr}{path}")).call().unwrap();
    (res.status().as_u16(), res.body_mut().read_json().unwrap_or(Value::Null))
}

fn get_json(addr: SocketAddr, path: &str) -> (u16, Value) {
    let (status, body) = get(addr, path);
    (status, serde_json::from_str(&body).unwrap_or(Value::Null))
}

fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    let mut res = agent().get(format!("http://{addr}{path}")).call().unwrap();
    (res.status().as_u16(), res.body_mut().read_to_string().unwrap_or_default())
}

#[test]
fn tasks_plans_and_the_ui_are_served() {
    let addr = start();
    let (status, body) = get(addr, "/api/tasks");
    assert_eq!(status, 200);
    let tasks: Value = serde_json::from_str(&body).unwrap();
    assert!(tasks.as_array().unwrap().iter().any(|t| t["id"] == "box-pusher"));
    let (status, plan) = post(addr, "/api/plan", &json!({"task": "box-pusher", "seed": 7}).to_string());
    assert_eq!(status, 200, "{plan}");
    assert_eq!(plan["source"], "heuristic");
    assert!(plan["states"].as_array().unwrap().len() > 2);
    let (status, plan) = post(
        addr,
        "/api/plan",
        &json!({"task": "box-pusher", "seed": 7, "sketch": [[0.0, 0.0], [0.2, 0.3]]}).to_string(),
    );
    assert_eq!((status, plan["source"].as_str()), (200, Some("sketch")));
    // Block Stacking plans are 6-D (hand xyz, block xyz); a custom layout is a task id.
    let (status, plan) = post(addr, "/api/plan", &json!({"task": "stack-train", "seed": 3}).to_string());
    assert_eq!(status, 200, "{plan}");
    assert!(plan["states"].as_array().unwrap().iter().all(|s| s.as_array().unwrap().len() == 6));
    let custom = "stack-custom:[[0.07,0.0,0.02],[0.07,0.0,0.06]]";
    let (status, v) = post(
        addr,
        "/api/rollout",
        &json!({"task": custom, "seed": 1, "controller": "oracle", "steps": 400}).to_string(),
    );
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["frames"].as_array().unwrap().last().unwrap()["success"], true, "the oracle builds the custom tower");
    let (status, v) = post(addr, "/api/plan", &json!({"task": "stack-custom:[[9,9,9]]", "seed": 1}).to_string());
    assert_eq!(status, 422, "{v}");
    let (status, html) = get(addr, "/");
    assert_eq!(status, 200);
    assert!(html.contains("tr2 workbench"));
    // A layout whose first goal crowds the spawn area is refused, not left to hang a worker.
    let (status, v) =
        post(addr, "/api/plan", &json!({"task": "stack-custom:[[-0.01,-0.115,0.02]]", "seed": 1}).to_string());
    assert_eq!(status, 422, "{v}");
    // The player's list is the registry, defaults first, each with its name and measured success.
    let (status, cks) = get_json(addr, "/api/checkpoints");
    assert_eq!(status, 200);
    let rows = cks.as_array().unwrap();
    let first_policy = |family: &str| rows.iter().find(|r| r["task"].as_str().unwrap_or_default().starts_with(family));
    for family in ["box-pusher", "couch", "stack"] {
        let first = first_policy(family).unwrap_or_else(|| panic!("no {family} policy in {cks}"));
        assert_eq!(first["default"], true, "{family}: {first}");
        assert!(first["label"].as_str().is_some_and(|l| !l.is_empty()), "{first}");
        assert!(!first["results"].as_array().unwrap().is_empty(), "{first}");
    }
    assert_eq!(first_policy("box-pusher").unwrap()["name"], "box-pusher-gpt2-sketch/best_validation.safetensors");
}

#[test]
fn bad_requests_get_json_errors_with_4xx_codes() {
    let addr = start();
    let cases = [
        (json!({"task": "nope", "seed": 1}).to_string(), 404, "unknown task"),
        (
            json!({"task": "box-pusher", "seed": 1, "sketch": [[0.0, 0.0], [5.0, 0.0]]}).to_string(),
            422,
            "outside the world",
        ),
        (json!({"task": "box-pusher", "seed": 1, "sketch": []}).to_string(), 422, "empty"),
        (json!({"task": "box-pusher", "seed": -1}).to_string(), 422, "seed"),
        (json!({"task": "box-pusher", "seed": 1, "extra": 1}).to_string(), 422, "extra"),
        ("{not json".to_string(), 400, ""),
        // JSON has no NaN or infinity: both are refused before any handler runs.
        (r#"{"task": "box-pusher", "seed": 1, "sketch": [[NaN, 0.0], [0.2, 0.2]]}"#.to_string(), 400, ""),
        (r#"{"task": "box-pusher", "seed": 1, "sketch": [[1e999, 0.0], [0.2, 0.2]]}"#.to_string(), 400, ""),
    ];
    for (body, code, needle) in cases {
        let (status, v) = post(addr, "/api/plan", &body);
        assert_eq!(status, code, "{body}: {v}");
        assert!(v["error"].as_str().unwrap().contains(needle), "{body}: {v}");
    }
    // Bodies over 1 MiB are refused before parsing.
    let big = format!("{{\"task\": \"box-pusher\", \"seed\": 1, \"pad\": \"{}\"}}", "x".repeat(MAX_BODY + 10));
    let (status, _) = post(addr, "/api/plan", &big);
    assert_eq!(status, 413);
    let (status, body) = get(addr, "/api/checkpoints/../../Cargo.toml");
    assert!(status == 404 || status == 400, "{status} {body}");
    let (status, _) = get(addr, "/api/nothing");
    assert_eq!(status, 404);
}

/// The status line's code of a raw HTTP/1.1 GET sent with this `Host` header.
fn status_with_host(addr: SocketAddr, host: &str) -> u16 {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    write!(s, "GET /api/tasks HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n").unwrap();
    let mut head = [0u8; 12];
    s.read_exact(&mut head).unwrap();
    std::str::from_utf8(&head[9..12]).unwrap().parse().unwrap()
}

#[test]
fn only_local_host_names_are_served() {
    let addr = start();
    for host in [format!("127.0.0.1:{}", addr.port()), format!("localhost:{}", addr.port()), "[::1]:8080".into()] {
        assert_eq!(status_with_host(addr, &host), 200, "{host}");
    }
    // A page on another name (a DNS name rebound to 127.0.0.1) must not reach the API.
    for host in ["evil.example", "evil.example:8080", "127.0.0.1.evil.example", ""] {
        assert_eq!(status_with_host(addr, host), 403, "{host:?}");
    }
    assert!(tr2_server::http::host_allowed("lab-box:8080", &["lab-box".into()]));
    // Host names compare without case, however `--allow-host` spelled them.
    assert!(tr2_server::http::host_allowed("Lab-Box:8080", &["LAB-box".into()]));
    assert!(!tr2_server::http::host_allowed("lab-box.evil:8080", &["lab-box".into()]));
}

#[test]
fn checkpoint_names_never_escape_their_folder() {
    let root = std::env::temp_dir().join(format!("tr2-resolve-{}", std::process::id()));
    std::fs::create_dir_all(root.join("a")).unwrap();
    std::fs::write(root.join("a/p.safetensors"), b"x").unwrap();
    assert!(resolve_inside(&root, "a/p.safetensors").is_some());
    // A real checkpoint-named file outside the root, reached by `..` and by a symlink inside it.
    let outside = std::env::temp_dir().join(format!("tr2-outside-{}.safetensors", std::process::id()));
    std::fs::write(&outside, b"secret").unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&outside, root.join("a/link.safetensors")).unwrap();
    let up = format!("../{}", outside.file_name().unwrap().to_str().unwrap());
    for bad in [
        "../p.safetensors",
        "a/../../p.safetensors",
        up.as_str(),
        "a/link.safetensors",
        "/etc/passwd",
        "a/p.txt",
        "",
        "a//p.safetensors",
        "a/./p.safetensors",
    ] {
        assert!(resolve_inside(&root, bad).is_none(), "{bad}");
    }
    std::fs::remove_dir_all(&root).ok();
    std::fs::remove_file(&outside).ok();
}

#[test]
fn the_oracle_rolls_out_server_side() {
    let addr = start();
    let (status, v) =
        post(addr, "/api/rollout", &json!({"task": "box-pusher", "seed": 7, "controller": "oracle"}).to_string());
    assert_eq!(status, 200, "{v}");
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames[0]["step"], 0);
    let last = frames.last().unwrap();
    assert_eq!(last["success"], true);
    assert_eq!(last["done"], true);
    for (body, code) in [
        (json!({"task": "box-pusher", "seed": 7, "controller": "oracle", "steps": 0}), 400),
        (json!({"task": "box-pusher", "seed": 7, "controller": "oracle", "steps": 5000}), 400),
        (json!({"task": "box-pusher", "seed": 7, "controller": "../secret.safetensors"}), 404),
        (json!({"task": "nope", "seed": 7, "controller": "oracle"}), 404),
        (json!({"task": "box-pusher", "seed": 7, "controller": "oracle", "sketch": [[9.0, 9.0]]}), 422),
    ] {
        let (status, v) = post(addr, "/api/rollout", &body.to_string());
        assert_eq!(status, code, "{body}: {v}");
        assert!(v["error"].is_string());
    }
}

type Socket = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>;

fn ws(addr: SocketAddr, origin: Option<&str>) -> Result<Socket, tungstenite::Error> {
    use tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{addr}/api/ws").into_client_request().unwrap();
    if let Some(o) = origin {
        req.headers_mut().insert("origin", o.parse().unwrap());
    }
    let (socket, _) = tungstenite::connect(req)?;
    // A stuck job must fail the test, not hang CI: reads give up after this long.
    if let tungstenite::stream::MaybeTlsStream::Plain(tcp) = socket.get_ref() {
        tcp.set_read_timeout(Some(JOB_DEADLINE))?;
    }
    Ok(socket)
}

/// The longest any test here waits for a job's next event or its end.
const JOB_DEADLINE: std::time::Duration = std::time::Duration::from_secs(300);

/// Polls a job until it leaves `running`; fails the test past [`JOB_DEADLINE`].
fn wait_for_job(addr: SocketAddr, id: &str) -> Value {
    let started = std::time::Instant::now();
    loop {
        let (_, info) = get_json(addr, &format!("/api/jobs/{id}"));
        if info["status"] != "running" {
            return info;
        }
        assert!(started.elapsed() < JOB_DEADLINE, "job {id} still running: {info}");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

fn next_event(socket: &mut Socket) -> Value {
    loop {
        match socket.read().unwrap() {
            tungstenite::Message::Text(t) => return serde_json::from_str(&t).unwrap(),
            _ => continue,
        }
    }
}

#[test]
fn a_training_job_streams_metrics_is_cancelled_and_is_listed_after_a_restart() {
    let runs = std::env::temp_dir().join(format!("tr2-job-life-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&runs);
    let addr = start_with(runs.clone());
    let mut socket = ws(addr, Some(&format!("http://{addr}"))).expect("same-origin websocket");
    // Many short epochs, so the job is still running when it is cancelled.
    let spec = json!({"kind": "train", "preset": "box-pusher-gpt2", "seed": 3,
        "overrides": ["ppo.epochs=1000", "ppo.n_envs=2", "ppo.steps_per_epoch=400", "ppo.minibatch=200"]});
    let (status, job) = post(addr, "/api/jobs", &spec.to_string());
    assert_eq!(status, 201, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    assert_eq!(job["status"], "running");
    socket.send(tungstenite::Message::text(json!({"subscribe": id}).to_string())).unwrap();
    let metrics = loop {
        let ev = next_event(&mut socket);
        if ev["type"] == "metrics" {
            break ev;
        }
    };
    assert_eq!(metrics["job"], id.as_str());
    assert_eq!(metrics["metrics"]["epoch"], 1);
    assert!(metrics["metrics"]["return_mean"].as_f64().unwrap().is_finite());
    let (status, listed) = get_json(addr, &format!("/api/jobs/{id}"));
    assert_eq!((status, listed["status"].as_str()), (200, Some("running")));
    let (status, m) = get_json(addr, &format!("/api/jobs/{id}/metrics"));
    assert_eq!(status, 200);
    assert!(!m.as_array().unwrap().is_empty());
    let (status, v) = delete(addr, &format!("/api/jobs/{id}"));
    assert_eq!(status, 200, "{v}");
    let done = loop {
        let ev = next_event(&mut socket);
        if ev["type"] == "status" && ev["info"]["status"] != "running" {
            break ev;
        }
    };
    assert_eq!(done["info"]["status"], "cancelled");
    let (status, _) = delete(addr, &format!("/api/jobs/{id}"));
    assert_eq!(status, 409, "a finished job cannot be cancelled again");

    // A new server over the same runs folder lists the run, and its checkpoint is served.
    let addr = start_with(runs.clone());
    let (_, jobs) = get_json(addr, "/api/jobs");
    let row = jobs.as_array().unwrap().iter().find(|j| j["id"] == id.as_str()).expect("the run is listed");
    assert_eq!(row["status"], "cancelled");
    assert!(row["epoch"].as_u64().unwrap() >= 1);
    let (_, cks) = get_json(addr, "/api/checkpoints");
    let name = format!("runs/{id}/latest.safetensors");
    assert!(cks.as_array().unwrap().iter().any(|c| c["name"] == name.as_str()), "{cks}");
    let mut res = agent().get(format!("http://{addr}/api/checkpoints/{name}")).call().unwrap();
    assert_eq!(res.status().as_u16(), 200);
    let bytes = res.body_mut().with_config().limit(64 << 20).read_to_vec().unwrap();
    let device = tr2_core::burn::tensor::Device::flex();
    let ck = tr2_core::model::checkpoint::Checkpoint::from_bytes(&bytes, &device).expect("a loadable checkpoint");
    assert_eq!(ck.header.task, "box-pusher");

    // A server that died while the job ran (its job.json still says running) shows it interrupted,
    // and one call resumes it from its last committed epoch.
    let job_file = runs.join(&id).join("job.json");
    let mut stored: Value = serde_json::from_slice(&std::fs::read(&job_file).unwrap()).unwrap();
    stored["status"] = json!("running");
    std::fs::write(&job_file, stored.to_string()).unwrap();
    let addr = start_with(runs.clone());
    let (_, row) = get_json(addr, &format!("/api/jobs/{id}"));
    assert_eq!(row["status"], "interrupted", "{row}");
    let committed = row["epoch"].as_u64().unwrap();
    let (status, resumed) = post(addr, &format!("/api/jobs/{id}/resume"), "");
    assert_eq!((status, resumed["status"].as_str()), (200, Some("running")), "{resumed}");
    let started = std::time::Instant::now();
    while get_json(addr, &format!("/api/jobs/{id}")).1["epoch"].as_u64().unwrap() <= committed {
        assert!(started.elapsed() < JOB_DEADLINE, "the resumed job made no epoch");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    assert_eq!(post(addr, &format!("/api/jobs/{id}/resume"), "").0, 409, "a running job is not resumed twice");
    assert_eq!(delete(addr, &format!("/api/jobs/{id}")).0, 200);
    assert_eq!(wait_for_job(addr, &id)["status"], "cancelled");
    let (_, m) = get_json(addr, &format!("/api/jobs/{id}/metrics"));
    let epochs: Vec<u64> = m.as_array().unwrap().iter().map(|r| r["epoch"].as_u64().unwrap()).collect();
    assert!(epochs.windows(2).all(|w| w[1] == w[0] + 1), "one metrics row per epoch, in order: {epochs:?}");
    assert_eq!(post(addr, "/api/jobs/nope-1/resume", "").0, 404);
    std::fs::remove_dir_all(&runs).ok();
}

#[test]
fn an_eval_job_reports_the_oracle_success_rate() {
    let addr = start();
    let spec = json!({"kind": "eval", "checkpoint": "oracle", "task": "box-pusher", "episodes": 4, "seed": 0});
    let (status, job) = post(addr, "/api/jobs", &spec.to_string());
    assert_eq!(status, 201, "{job}");
    let id = job["id"].as_str().unwrap();
    let info = wait_for_job(addr, id);
    assert_eq!(info["status"], "done", "{info}");
    assert_eq!(info["result"]["episodes"], 4);
    assert_eq!(info["result"]["successes"], 4);

    // Two long evals run at once; a third is refused with 429 until one stops.
    let spec = json!({"kind": "eval", "checkpoint": "oracle", "task": "stack-tower-6", "episodes": 1024, "seed": 0});
    let (status, job) = post(addr, "/api/jobs", &spec.to_string());
    assert_eq!(status, 201, "{job}");
    let (status, other) = post(addr, "/api/jobs", &spec.to_string());
    assert_eq!(status, 201, "{other}");
    let (status, refused) = post(addr, "/api/jobs", &spec.to_string());
    assert_eq!(status, 429, "{refused}");
    let other = other["id"].as_str().unwrap();
    assert_eq!(delete(addr, &format!("/api/jobs/{other}")).0, 200);
    // A cancelled eval stops within a chunk of episodes and reports no partial figure.
    let id = job["id"].as_str().unwrap();
    let (status, _) = delete(addr, &format!("/api/jobs/{id}"));
    assert_eq!(status, 200);
    // Well inside the deadline: 1,024 stacking episodes would take minutes.
    let started = std::time::Instant::now();
    let info = wait_for_job(addr, id);
    assert!(started.elapsed().as_secs() < 60, "the cancel took {:?}", started.elapsed());
    assert_eq!(info["status"], "cancelled", "{info}");
    assert!(info["result"].is_null(), "{info}");

    // A custom layout's eval job gets a safe id that GET, metrics and DELETE accept, and the
    // last seed of u64 wraps instead of overflowing.
    let custom = "stack-custom:[[0.07,0.0,0.02],[0.07,0.0,0.06]]";
    let spec = json!({"kind": "eval", "checkpoint": "oracle", "task": custom, "episodes": 2, "seed": u64::MAX});
    let (status, job) = post(addr, "/api/jobs", &spec.to_string());
    assert_eq!(status, 201, "{job}");
    let id = job["id"].as_str().unwrap();
    assert!(id.starts_with("eval-stack-custom-"), "{id}");
    let info = wait_for_job(addr, id);
    assert_eq!(info["status"], "done", "{info}");
    assert_eq!(get_json(addr, &format!("/api/jobs/{id}/metrics")).0, 200);
    // A finished job has nothing to cancel (409), but its id is accepted (not 400).
    assert_eq!(delete(addr, &format!("/api/jobs/{id}")).0, 409);
}

#[test]
fn bad_jobs_and_cross_origin_sockets_are_refused() {
    let addr = start();
    for (body, code, needle) in [
        (json!({"kind": "train", "preset": "nope"}), 422, "unknown preset"),
        (json!({"kind": "train", "preset": "box-pusher-gpt2", "overrides": ["ppo.n_envs=7"]}), 422, "divisible"),
        (json!({"kind": "train", "preset": "box-pusher-gpt2", "overrides": ["ppo.nope=1"]}), 422, "unknown key"),
        (json!({"kind": "train", "preset": "../../etc/passwd"}), 422, "unknown preset"),
        (
            json!({"kind": "eval", "checkpoint": "../x.safetensors", "task": "box-pusher", "episodes": 4}),
            422,
            "no checkpoint",
        ),
        (json!({"kind": "eval", "checkpoint": "oracle", "task": "box-pusher", "episodes": 0}), 422, "episodes"),
        (json!({"kind": "eval", "checkpoint": "oracle", "task": "nope", "episodes": 4}), 422, "unknown task"),
        (json!({"kind": "dance"}), 422, "kind"),
    ] {
        let (status, v) = post(addr, "/api/jobs", &body.to_string());
        assert_eq!(status, code, "{body}: {v}");
        assert!(v["error"].as_str().unwrap().contains(needle), "{body}: {v}");
    }
    let (status, v) = post(addr, "/api/jobs", "{oops");
    assert_eq!(status, 400, "{v}");
    let (status, _) = get_json(addr, "/api/jobs/..%2F..%2Fetc");
    assert_eq!(status, 400);
    let (status, _) = get_json(addr, "/api/jobs/no-such-job");
    assert_eq!(status, 404);
    let (status, _) = delete(addr, "/api/jobs/no-such-job");
    assert_eq!(status, 404);
    let (status, presets) = get_json(addr, "/api/presets");
    assert_eq!(status, 200);
    assert!(presets.as_array().unwrap().iter().any(|p| p == "box-pusher-gpt2"));

    match ws(addr, Some("http://evil.example")) {
        Err(tungstenite::Error::Http(res)) => assert_eq!(res.status().as_u16(), 403),
        other => panic!("a cross-origin websocket must get 403, got {:?}", other.map(|_| ())),
    }
    // Subscriptions per connection are capped; the cap is named, and the socket stays usable.
    let mut socket = ws(addr, None).unwrap();
    for i in 0..tr2_server::ws::MAX_SUBSCRIPTIONS {
        socket.send(tungstenite::Message::text(json!({"subscribe": format!("job-{i}")}).to_string())).unwrap();
        assert_eq!(next_event(&mut socket)["type"], "subscribed");
    }
    socket.send(tungstenite::Message::text(json!({"subscribe": "one-more"}).to_string())).unwrap();
    let refused = next_event(&mut socket);
    assert!(refused["type"] == "error" && refused["message"].as_str().unwrap().contains("at most 64"), "{refused}");
    socket.send(tungstenite::Message::text(json!({"unsubscribe": "job-0"}).to_string())).unwrap();
    assert_eq!(next_event(&mut socket)["type"], "unsubscribed");
    socket.send(tungstenite::Message::text(json!({"subscribe": "one-more"}).to_string())).unwrap();
    assert_eq!(next_event(&mut socket)["type"], "subscribed");
    // A bad message gets an error reply; an oversized one closes the socket.
    let mut socket = ws(addr, None).unwrap();
    socket.send(tungstenite::Message::text("{\"dance\": 1}")).unwrap();
    assert_eq!(next_event(&mut socket)["type"], "error");
    // The server may close while the frame is still being written (a broken pipe): closed either way.
    if let tungstenite::stream::MaybeTlsStream::Plain(tcp) = socket.get_ref() {
        tcp.set_read_timeout(Some(std::time::Duration::from_secs(10))).unwrap();
    }
    if socket.send(tungstenite::Message::text("x".repeat(MAX_BODY + 1))).is_ok() {
        loop {
            match socket.read() {
                Ok(tungstenite::Message::Close(_)) => break,
                Err(tungstenite::Error::Io(e)) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    panic!("the server kept the socket open after an oversized message")
                }
                Err(_) => break,
                Ok(_) => continue,
            }
        }
    }
}

#[test]
fn an_oversized_checkpoint_is_refused_before_it_is_read() {
    let runs = std::env::temp_dir().join(format!("tr2-http-big-{}", std::process::id()));
    std::fs::create_dir_all(runs.join("big")).unwrap();
    // A sparse 64 GiB file: reading it whole would exhaust memory before any size check.
    let f = std::fs::File::create(runs.join("big/huge.safetensors")).unwrap();
    f.set_len(64 << 30).unwrap();
    let addr = start_with(runs.clone());
    let (status, body) = get(addr, "/api/checkpoints/runs/big/huge.safetensors");
    assert_eq!(status, 400, "{body}");
    assert!(body.contains("too large"), "{body}");
    let _ = std::fs::remove_dir_all(&runs);
}

#[test]
fn the_checkpoint_listing_does_not_follow_link_loops() {
    let runs = std::env::temp_dir().join(format!("tr2-http-loops-{}", std::process::id()));
    std::fs::create_dir_all(runs.join("job")).unwrap();
    std::fs::write(runs.join("job/latest.safetensors"), b"not a checkpoint").unwrap();
    // Two loops: each level would double the walk if links were followed.
    std::os::unix::fs::symlink(runs.join("job"), runs.join("job/again")).unwrap();
    std::os::unix::fs::symlink(&runs, runs.join("job/up")).unwrap();
    let addr = start_with(runs.clone());
    let (status, rows) = get_json(addr, "/api/checkpoints");
    assert_eq!(status, 200, "{rows}");
    let ours: Vec<_> = rows.as_array().unwrap().iter().filter(|r| r["trained"] == true).collect();
    assert_eq!(ours.len(), 1, "{ours:?}");
    assert_eq!(ours[0]["name"], "runs/job/latest.safetensors");
    assert!(ours[0]["error"].is_string(), "a broken file is listed with its error");
    let _ = std::fs::remove_dir_all(&runs);
}
