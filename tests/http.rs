//! The workbench server over real HTTP on a loopback port: tasks, plans,
//! checkpoints, static files, and the errors a bad request gets.

use std::net::SocketAddr;

use serde_json::{Value, json};
use tr2_server::http::{AppState, MAX_BODY, app, resolve_inside};

fn start() -> SocketAddr {
    let static_dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../static"));
    let state = AppState { static_dir, runs_dir: std::env::temp_dir().join("tr2-http-runs") };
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
    let (status, html) = get(addr, "/");
    assert_eq!(status, 200);
    assert!(html.contains("tr2 workbench"));
    let (status, _) = get(addr, "/api/checkpoints");
    assert_eq!(status, 200);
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

#[test]
fn checkpoint_names_never_escape_their_folder() {
    let root = std::env::temp_dir().join(format!("tr2-resolve-{}", std::process::id()));
    std::fs::create_dir_all(root.join("a")).unwrap();
    std::fs::write(root.join("a/p.safetensors"), b"x").unwrap();
    assert!(resolve_inside(&root, "a/p.safetensors").is_some());
    for bad in [
        "../p.safetensors",
        "a/../../p.safetensors",
        "/etc/passwd",
        "a/p.txt",
        "",
        "a//p.safetensors",
        "a/./p.safetensors",
    ] {
        assert!(resolve_inside(&root, bad).is_none(), "{bad}");
    }
    std::fs::remove_dir_all(&root).ok();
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
