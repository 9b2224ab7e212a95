//! `tr2 report`: the registry's models measured on the report seeds, written as the paper's
//! Table 1 beside ours (`docs/results.md`) and as each task family's learning curves
//! (`docs/img/<family>-{success,return}.svg`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use plotters::prelude::*;
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::ppo::EpochMetrics;
use tr2_core::rollout::{self, EpisodeOptions, PoolSpec};

use crate::registry::{Measured, Model, Registry, family};

/// First env seed of the report: far above the seeds 0..128 that earlier checkpoints were chosen on
/// and below validation's 2³¹, so no selection ever touches it.
pub const REPORT_SEED: u64 = 1_000_000;

/// The tasks each family is reported on, in Table 1's order.
pub const FAMILY_TASKS: [(&str, &[&str]); 4] = [
    ("box-pusher", &["box-pusher", "box-pusher-obstacles"]),
    ("couch", &["couch-short-3", "couch-long-3", "couch-long-4", "couch-long-5"]),
    (
        "stack",
        &["stack-train", "stack-tower-4", "stack-tower-5", "stack-tower-6", "stack-pyramid-3", "stack-pyramid-4"],
    ),
    ("drawer", &["drawer-train", "drawer-unseen", "drawer-two"]),
];

/// The paper's Table 1 (mean ± s.e. in %, 5 training seeds × 128 episodes): TR²-GPT2, TR²-LSTM,
/// SGC, GC per task.
const PAPER: [(&str, [(f64, f64); 4]); 15] = [
    ("box-pusher", [(77.5, 1.6), (39.2, 1.9), (45.7, 2.0), (82.0, 1.5)]),
    ("box-pusher-obstacles", [(63.9, 1.9), (22.0, 1.6), (19.8, 1.6), (48.3, 2.0)]),
    ("couch-short-3", [(86.7, 1.3), (59.5, 1.9), (21.3, 1.6), (7.0, 1.0)]),
    ("couch-long-3", [(81.3, 1.5), (58.8, 1.9), (39.2, 1.9), (0.6, 0.3)]),
    ("couch-long-4", [(73.4, 1.7), (44.4, 2.0), (20.9, 1.6), (0.5, 0.3)]),
    ("couch-long-5", [(58.3, 1.9), (31.6, 1.8), (12.5, 1.3), (0.0, 0.0)]),
    ("stack-train", [(98.3, 0.5), (0.0, 0.0), (57.0, 2.0), (0.0, 0.0)]),
    ("stack-tower-4", [(92.5, 1.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]),
    ("stack-tower-5", [(68.1, 3.7), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]),
    ("stack-tower-6", [(33.8, 3.7), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]),
    ("stack-pyramid-3", [(93.8, 1.9), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]),
    ("stack-pyramid-4", [(80.0, 3.2), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]),
    ("drawer-train", [(90.0, 2.4), (37.3, 3.8), (61.3, 3.9), (0.0, 0.0)]),
    ("drawer-unseen", [(87.0, 2.7), (40.9, 3.9), (57.7, 3.9), (0.0, 0.0)]),
    ("drawer-two", [(18.1, 3.0), (15.6, 6.9), (7.5, 2.1), (0.0, 0.0)]),
];

/// One of the paper's comparisons beyond Table 1: the task, TR²-GPT2's mean ± s.e. (%), and the
/// method the paper sets it against with that method's figure.
type Comparison = (&'static str, (f64, f64), (&'static str, f64));

/// The paper's comparisons beyond Table 1 (3 training seeds × 128 episodes).
pub const BEYOND_TABLE_1: [Comparison; 6] = [
    ("silo-obstacle-push", (95.3, 1.1), ("SILO", 70.0)),
    ("silo-pick-place", (100.0, 0.0), ("SILO", 95.0)),
    ("xmagical-shortstick", (79.0, 3.6), ("XIRL", 81.4)),
    ("xmagical-mediumstick", (96.9, 1.5), ("XIRL", 88.1)),
    ("xmagical-longstick", (100.0, 0.0), ("XIRL", 100.0)),
    ("xmagical-gripper", (63.3, 4.3), ("XIRL", 72.3)),
];

/// The tasks a model is reported on: its family's (Table 1), else its own.
fn report_tasks(m: &Model) -> Vec<&str> {
    FAMILY_TASKS.iter().find(|(f, _)| *f == family(&m.task)).map_or_else(|| vec![m.task.as_str()], |(_, t)| t.to_vec())
}

/// What `tr2 report` does.
pub struct ReportArgs {
    /// Use the results recorded in the registry instead of evaluating.
    pub cached: bool,
    /// Episodes per (model, task).
    pub episodes: usize,
    /// First env seed.
    pub seed: u64,
    /// The models folder (holding `index.json`).
    pub models_dir: PathBuf,
    /// Where `results.md` and `img/` go.
    pub out_dir: PathBuf,
}

/// Evaluates (unless cached) and writes the table and the curves; returns the files written.
pub fn run(args: &ReportArgs, log: &mut dyn std::io::Write) -> Result<Vec<PathBuf>> {
    let mut reg = Registry::load(&args.models_dir)?;
    if !args.cached {
        for m in &mut reg.models {
            m.results = measure(m, &args.models_dir, args.episodes, args.seed, log)?;
        }
        let text = serde_json::to_string_pretty(&reg)? + "\n";
        crate::train::write_atomic(&args.models_dir.join(crate::registry::FILE), text.as_bytes())?;
    }
    let img = args.out_dir.join("img");
    std::fs::create_dir_all(&img).with_context(|| format!("creating {}", img.display()))?;
    let mut written = vec![args.out_dir.join("results.md")];
    std::fs::write(&written[0], table(&reg))?;
    for (fam, _) in FAMILY_TASKS {
        let runs: Vec<(&Model, Vec<EpochMetrics>)> = reg
            .models
            .iter()
            .filter(|m| family(&m.task) == fam)
            .filter_map(|m| curve(&args.models_dir, m).map(|c| (m, c)))
            .collect();
        for (what, pick) in [("success", success as fn(&EpochMetrics) -> f64), ("return", mean_return)] {
            let path = img.join(format!("{fam}-{what}.svg"));
            plot(&path, &format!("{fam}: training {what} (stochastic policy, {SMOOTH}-epoch mean)"), &runs, pick)?;
            written.push(path);
        }
    }
    Ok(written)
}

fn success(m: &EpochMetrics) -> f64 {
    100.0 * m.success_rate
}

fn mean_return(m: &EpochMetrics) -> f64 {
    m.return_mean
}

/// Evaluates `m` on its family's tasks, and on its training pool where it trained on one.
fn measure(
    m: &Model,
    models_dir: &Path,
    episodes: usize,
    seed: u64,
    log: &mut dyn std::io::Write,
) -> Result<Vec<Measured>> {
    let device = crate::device();
    let file = models_dir.join(&m.path);
    let ck = Checkpoint::load(&file, &device).with_context(|| format!("loading {}", file.display()))?;
    let physics = ck.header.physics();
    let run = run_config(&file);
    let env = run.map(|c| c.env).unwrap_or_default();
    let mut out = Vec::new();
    let mut runs: Vec<(&str, Option<PoolSpec>, Option<usize>)> =
        report_tasks(m).into_iter().map(|t| (t, None, None)).collect();
    if env.train_pool > 0 {
        let pool = PoolSpec { layouts: env.train_pool, variants: env.pool_variants };
        runs.insert(1, (m.task.as_str(), Some(pool), None));
    }
    if let Some(n) = env.max_steps {
        runs.insert(1, (m.task.as_str(), None, Some(n)));
    }
    for (task, pool, max_steps) in runs {
        let opts = EpisodeOptions { physics: Some(physics), pool, max_steps, ..EpisodeOptions::default() };
        let (r, _) = rollout::evaluate_policy(task, &ck.net, &ck.header.model, episodes, seed, &opts, &device)?;
        writeln!(
            log,
            "{}: {task}{}{} {:.1}% ± {:.1}%",
            m.path,
            if pool.is_some() { " (pool)" } else { "" },
            max_steps.map_or(String::new(), |n| format!(" ({n} steps)")),
            100.0 * r.success_rate,
            100.0 * r.stderr
        )?;
        out.push(Measured {
            task: task.to_string(),
            success_rate: r.success_rate,
            stderr: r.stderr,
            episodes,
            seed,
            pool: pool.is_some(),
            max_steps,
        });
    }
    Ok(out)
}

/// The config of the run that made `checkpoint`, from the run folder's `config.toml`: its
/// training pool and episode length are measured too.
fn run_config(checkpoint: &Path) -> Option<tr2_core::ppo::TrainConfig> {
    let text = std::fs::read_to_string(checkpoint.parent()?.join("config.toml")).ok()?;
    toml::from_str(&text).ok()
}

/// The run's per-epoch metrics, if its folder keeps them.
fn curve(models_dir: &Path, m: &Model) -> Option<Vec<EpochMetrics>> {
    let dir = models_dir.join(&m.path).parent()?.to_path_buf();
    let text = std::fs::read_to_string(dir.join("metrics.jsonl")).ok()?;
    let rows: Vec<EpochMetrics> = text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    (!rows.is_empty()).then_some(rows)
}

fn cell(r: Option<&Measured>) -> String {
    r.map_or("—".into(), |r| format!("{:.1} ± {:.1}", 100.0 * r.success_rate, 100.0 * r.stderr))
}

/// How many training seeds measured `m` on `task` (unseen layouts) and their mean ± s.e., where
/// more than one did.
fn over_seeds(m: &Model, task: &str) -> Option<(usize, String)> {
    let (n, mean, se) = m.over_seeds(task, false)?;
    Some((n, format!("{:.1} ± {:.1}", 100.0 * mean, 100.0 * se)))
}

/// `docs/results.md`: per family, the paper's four columns, then one column per registered model.
fn table(reg: &Registry) -> String {
    let mut md = String::from(
        "# Results\n\nWritten by `tr2 report` from `static/models/index.json`; do not edit by hand. Ours: deterministic mean\naction, stop at first success, success % ± s.e. over the episodes of the shipped training seed\n(and, where a recipe was trained from more seeds, their mean ± s.e. over seeds); seeds each cell's model records (all from `tr2 eval --checkpoint static/models/<path> --task\n<task> --episodes <n> --seed <s>`). Paper: mean ± s.e. over 5 training seeds × 128 episodes.\n",
    );
    for (fam, tasks) in FAMILY_TASKS {
        let models: Vec<&Model> = reg.models.iter().filter(|m| family(&m.task) == fam).collect();
        let _ = write!(md, "\n## {fam}\n\n| task | paper TR²-GPT2 | paper TR²-LSTM | paper SGC | paper GC |");
        for m in &models {
            let _ = write!(md, " {} (`{}`, {}; chosen by {}) |", m.name, m.path, trained_by(m), m.chosen_by);
        }
        md.push_str("\n|---|---|---|---|---|");
        md.push_str(&"---|".repeat(models.len()));
        md.push('\n');
        for task in tasks.iter() {
            let paper = PAPER.iter().find(|(t, _)| t == task).map(|(_, v)| *v);
            let _ = write!(md, "| {task} |");
            for (mean, se) in paper.into_iter().flatten() {
                let _ = write!(md, " {mean:.1} ± {se:.1} |");
            }
            for m in &models {
                let fresh = m.results.iter().find(|r| r.is(task, false));
                let pool = m.results.iter().find(|r| r.is(task, true));
                let mut c = cell(fresh);
                if let Some(p) = pool {
                    c += &format!(" (pool {})", cell(Some(p)));
                }
                if let Some((n, s)) = over_seeds(m, task) {
                    c += &format!("; {n} training seeds: {s}");
                }
                let _ = write!(md, " {c} |");
            }
            md.push('\n');
        }
        let seeds: std::collections::BTreeSet<String> = models
            .iter()
            .flat_map(|m| m.results.iter().map(|r| format!("{} episodes from seed {}", r.episodes, r.seed)))
            .collect();
        let _ = writeln!(
            md,
            "\nSeeds: {}. Curves: `img/{fam}-success.svg`, `img/{fam}-return.svg`.",
            seeds.into_iter().collect::<Vec<_>>().join("; ")
        );
    }
    let beyond: Vec<&Model> =
        reg.models.iter().filter(|m| BEYOND_TABLE_1.iter().any(|(t, _, _)| *t == m.task)).collect();
    if !beyond.is_empty() {
        md.push_str("\n## SILO and X-Magical (the paper's Table 2 and appendix table)\n\n");
        md.push_str("Paper: mean ± s.e. over 3 training seeds × 128 episodes.\n\n");
        md.push_str("| task | paper TR²-GPT2 | the paper's comparison | ours |\n|---|---|---|---|\n");
        for (task, (mean, se), (other, figure)) in BEYOND_TABLE_1 {
            let ours: Vec<String> = beyond
                .iter()
                .filter(|m| m.task == task)
                .filter_map(|m| {
                    let r = m.results.iter().find(|r| r.is(task, false))?;
                    // The paper's figures are over training seeds: ours too, where recorded.
                    let seeds = over_seeds(m, task)
                        .map_or(String::new(), |(n, s)| format!("{n} training seeds: **{s}**; this seed "));
                    let longer = m.results.iter().find(|r| r.task == task && r.max_steps.is_some());
                    let longer = longer.map_or(String::new(), |l| {
                        format!(", {} at {} steps", cell(Some(l)), l.max_steps.unwrap_or_default())
                    });
                    Some(format!(
                        "{seeds}{}{longer} (`{}`, {}; {} episodes from seed {})",
                        cell(Some(r)),
                        m.path,
                        trained_by(m),
                        r.episodes,
                        r.seed
                    ))
                })
                .collect();
            let ours = if ours.is_empty() { "—".to_string() } else { ours.join("; ") };
            let _ = writeln!(md, "| {task} | {mean:.1} ± {se:.1} | {other} {figure:.1} | {ours} |");
        }
    }
    md
}

fn trained_by(m: &Model) -> &'static str {
    match m.trained_by {
        crate::registry::TrainedBy::Ppo => "PPO alone",
        crate::registry::TrainedBy::PpoWarmStart => "PPO + oracle warm start",
        crate::registry::TrainedBy::Dagger => "DAgger only",
    }
}

/// Epochs each curve point averages (trailing): single epochs are noisy, 100 episodes each.
const SMOOTH: usize = 20;

/// `(env steps in millions, trailing mean of the last SMOOTH epochs)` per epoch.
fn smoothed(c: &[EpochMetrics], pick: fn(&EpochMetrics) -> f64) -> Vec<(f64, f64)> {
    (0..c.len())
        .map(|i| {
            let window = &c[i.saturating_sub(SMOOTH - 1)..=i];
            (c[i].env_steps as f64 / 1e6, window.iter().map(pick).sum::<f64>() / window.len() as f64)
        })
        .collect()
}

/// One line per run against env steps.
fn plot(path: &Path, title: &str, runs: &[(&Model, Vec<EpochMetrics>)], pick: fn(&EpochMetrics) -> f64) -> Result<()> {
    let area = SVGBackend::new(path, (720, 400)).into_drawing_area();
    let draw = || -> Result<(), Box<dyn std::error::Error + '_>> {
        area.fill(&WHITE)?;
        let x_max = runs.iter().flat_map(|(_, c)| c.iter().map(|m| m.env_steps as f64 / 1e6)).fold(1.0, f64::max);
        let ys = runs.iter().flat_map(|(_, c)| c.iter().map(pick));
        let (y_min, y_max) = ys.fold((0.0f64, 1.0f64), |(lo, hi), y| (lo.min(y), hi.max(y)));
        let mut chart = ChartBuilder::on(&area)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..x_max, y_min..y_max * 1.05)?;
        chart.configure_mesh().x_desc("env steps (millions)").draw()?;
        for (i, (m, c)) in runs.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(smoothed(c, pick), color.stroke_width(2)))?
                .label(format!("{} ({})", m.name, trained_by(m)))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw()?;
        area.present()?;
        Ok(())
    };
    draw().map_err(|e| anyhow::anyhow!("drawing {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cached_report_writes_the_table_and_every_curve() {
        let out = std::env::temp_dir().join(format!("tr2-report-{}", std::process::id()));
        let args = ReportArgs {
            cached: true,
            episodes: 128,
            seed: REPORT_SEED,
            models_dir: crate::registry::shipped_models_dir(),
            out_dir: out.clone(),
        };
        let files = run(&args, &mut std::io::sink()).unwrap();
        assert_eq!(files.len(), 1 + 2 * FAMILY_TASKS.len());
        let md = std::fs::read_to_string(out.join("results.md")).unwrap();
        for (fam, tasks) in FAMILY_TASKS {
            assert!(md.contains(&format!("## {fam}")), "{md}");
            for task in tasks {
                let row = md
                    .lines()
                    .find(|l| l.starts_with(&format!("| {task} |")))
                    .unwrap_or_else(|| panic!("no {task} row"));
                // The paper's four columns and at least one of ours, each measured.
                assert!(row.matches(" ± ").count() >= 5, "{row}");
            }
            if fam == "box-pusher" {
                // GC on the trajectory reward ships seed 1332 (57.8%) and records seeds 2586 (18.8%) and 5844 (12.5%).
                assert!(md.contains("3 training seeds: 29.7 ± 14.2"), "{md}");
                // GC on the task reward ships seed 1332 and records the reference's other four.
                assert!(md.contains("5 training seeds: 95.5 ± 1.0"), "{md}");
            }
            let svg = std::fs::read_to_string(out.join("img").join(format!("{fam}-success.svg"))).unwrap();
            assert!(svg.contains("<polyline"), "{fam}: no curve drawn");
        }
        // A run trained at another episode length is measured at it too (the medium stick at 200).
        assert!(md.contains("7.8 ± 2.4, 13.3 ± 3.0 at 200 steps"), "{md}");
        std::fs::remove_dir_all(&out).ok();
    }
}
