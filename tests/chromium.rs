//! Headless Chromium against the real workbench, for the browser tests and the player benchmark:
//! the wasm player is built as `tr2 serve` builds it, the server runs on a loopback port, and a
//! script in `tests/e2e/` (playwright-core) drives the page.

use std::path::{Path, PathBuf};
use std::process::Command;

use tr2_server::http::{AppState, app};
use tr2_server::webbuild;

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn have(cmd: &str, arg: &str) -> bool {
    Command::new(cmd).arg(arg).output().is_ok_and(|o| o.status.success())
}

/// Chromium, node and the e2e packages, or `None` to skip (never under `CI=true`); builds the wasm player.
pub fn browser_setup() -> Option<(String, PathBuf, PathBuf)> {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    if !(have(&chromium, "--version") && have("node", "--version") && have("npm", "--version")) {
        assert!(!ci, "CI=true but {chromium}, node or npm is missing (.ci/run installs them)");
        eprintln!("skipping: needs {chromium}, node and npm");
        return None;
    }
    let e2e = root().join("tests/e2e");
    if !e2e.join("node_modules/playwright-core").is_dir() {
        let ok = Command::new("npm").args(["ci", "--no-audit", "--no-fund"]).current_dir(&e2e).status().unwrap();
        assert!(ok.success(), "npm ci in tests/e2e failed");
    }
    let pkg = webbuild::pkg_dir(&root());
    webbuild::build(&root(), &pkg).expect("building the wasm player");
    Some((chromium, e2e, pkg))
}

/// Serves the workbench on a loopback port and runs `script` (in `tests/e2e/`) against it with
/// TR2_URL, CHROMIUM, SHOTS and `env`; returns the JSON of its `RESULT` line.
pub fn run_script(script: &str, chromium: &str, e2e: &Path, pkg: PathBuf, env: &[(&str, String)]) -> serde_json::Value {
    let (addr, runs) = serve(pkg, script);
    let shots = webbuild::target_dir(&root()).join("e2e-screenshots");
    std::fs::create_dir_all(&shots).unwrap();
    let out = Command::new("node")
        .arg(script)
        .current_dir(e2e)
        .env("TR2_URL", format!("http://{addr}"))
        .env("CHROMIUM", chromium)
        .env("SHOTS", &shots)
        .envs(env.iter().map(|(k, v)| (*k, v.as_str())))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let _ = std::fs::remove_dir_all(&runs);
    assert!(out.status.success(), "{script} failed\n{stdout}\n{stderr}");
    eprintln!("screenshots: {}", shots.display());
    let line = stdout.lines().find_map(|l| l.strip_prefix("RESULT ")).expect("a RESULT line");
    serde_json::from_str(line).unwrap()
}

/// Serves the workbench on a loopback port; returns its address and the runs folder.
fn serve(pkg: PathBuf, name: &str) -> (std::net::SocketAddr, PathBuf) {
    let runs = std::env::temp_dir().join(format!("tr2-browser-{name}-{}", std::process::id()));
    // TR2_STATIC serves another copy of the page (a benchmark's baseline, say).
    let static_dir = std::env::var_os("TR2_STATIC").map_or_else(|| root().join("static"), PathBuf::from);
    let state = AppState::new(static_dir, runs.clone(), Some(pkg));
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let listener = rt.block_on(tokio::net::TcpListener::bind("127.0.0.1:0")).unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || rt.block_on(async { axum::serve(listener, app(state)).await.unwrap() }));
    (addr, runs)
}
