//! The player benchmark: each task family's default policy (`static/models/index.json`) plays at 1×
//! in headless Chromium for a fixed wall time, and the page's own timings are printed: policy step
//! and frame time p50/p95, and how much of real time was simulated.
//!
//! `cargo bench -p tr2-tests --bench player [-- --seconds 20]`

use tr2_tests::chromium::{browser_setup, root, run_script};

/// The tasks the table measured, one per family, each with a seed its policy plays long.
const RUNS: [(&str, &str, u64); 3] =
    [("box-pusher", "box-pusher", 7), ("couch", "couch-long-4", 3), ("stack", "stack-tower-4", 0)];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds = args.iter().position(|a| a == "--seconds").and_then(|i| args.get(i + 1)).map_or("20", String::as_str);
    let Some((chromium, e2e, pkg)) = browser_setup() else { return };
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("static/models/index.json")).unwrap()).unwrap();
    let runs: Vec<_> =
        RUNS.iter().map(|(family, task, seed)| serde_json::json!([task, seed, index["default"][family]])).collect();
    let result = run_script(
        "player_bench.mjs",
        &chromium,
        &e2e,
        pkg,
        &[("SECONDS", seconds.into()), ("RUNS", serde_json::Value::from(runs).to_string())],
    );
    println!("{:<14} {:>8} {:>16} {:>16} {:>9}", "task", "steps", "step p50/p95 ms", "frame p50/p95 ms", "realtime");
    for (task, r) in result["tasks"].as_object().unwrap() {
        let ms = |k: &str| r[k].as_f64().map_or("-".into(), |v| format!("{v:.1}"));
        println!(
            "{task:<14} {:>8} {:>16} {:>16} {:>9.3}",
            r["steps"],
            format!("{} / {}", ms("step_ms_p50"), ms("step_ms_p95")),
            format!("{} / {}", ms("frame_ms_p50"), ms("frame_ms_p95")),
            r["realtime_fraction"].as_f64().unwrap_or(0.0)
        );
    }
    println!("{}", serde_json::to_string(&result).unwrap());
}
