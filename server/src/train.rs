//! `tr2 train`: TOML configs with `--set` overrides, resumable run folders,
//! metrics logs and the `latest` / `best_return` / `best_success` checkpoints
//! (and `best_validation` when the config's `validation.every` is set).
//!
//! A run folder holds `config.toml` (resolved), `metrics.jsonl`, `metrics.csv`,
//! `validation.jsonl` (if validating), `latest.safetensors`, `optimizer.bin`,
//! `best_*.safetensors`, and
//! `progress.json`, written last after each epoch: it is the commit point that
//! `--resume` continues from.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::ppo::{EpochMetrics, Progress, TrainConfig, Trainer};

/// How many `base` links a config may follow; a cycle stops here too.
const MAX_BASE_DEPTH: usize = 16;

/// Reads a config file and applies `key.path=value` overrides (values in TOML syntax, else strings).
///
/// A file may start from another: `base = "other.toml"` (beside it) is read first and the file's
/// own keys replace its values, section by section, so a variant spells out only what it changes.
pub fn load_config(path: &Path, overrides: &[String], seed: Option<u64>) -> Result<TrainConfig> {
    let mut table = read_with_base(path, 0)?;
    // So that keys the file leaves to their defaults can be set too.
    if let Ok(full) = completed(&table) {
        table = full;
    }
    for o in overrides {
        let (key, raw) = o.split_once('=').with_context(|| format!("--set {o}: expected key=value"))?;
        let value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.to_string()));
        set_path(&mut table, key.trim(), value).with_context(|| format!("--set {o}"))?;
    }
    if let Some(seed) = seed {
        table.insert("seed".into(), toml::Value::Integer(seed as i64));
    }
    let cfg: TrainConfig = toml::Value::Table(table).try_into().context("config does not match the expected fields")?;
    cfg.validate().map_err(anyhow::Error::msg).context("invalid config")?;
    Ok(cfg)
}

fn read_with_base(path: &Path, depth: usize) -> Result<toml::Table> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading config {}", path.display()))?;
    let mut table: toml::Table =
        toml::from_str(&text).with_context(|| format!("config {} is not valid TOML", path.display()))?;
    let Some(base) = table.remove("base") else { return Ok(table) };
    let base = base.as_str().with_context(|| format!("config {}: `base` must be a file name", path.display()))?;
    if depth >= MAX_BASE_DEPTH {
        bail!("config {}: more than {MAX_BASE_DEPTH} `base` links (a cycle?)", path.display());
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(base);
    let base =
        read_with_base(&base_path, depth + 1).with_context(|| format!("the base of config {}", path.display()))?;
    // Completed, so that a variant may set one key of a section its base leaves to the defaults.
    let mut merged = completed(&base).with_context(|| format!("the base of config {}", path.display()))?;
    merge(&mut merged, table);
    Ok(merged)
}

/// `table` through the config type and back: every field spelled out, defaults included.
fn completed(table: &toml::Table) -> Result<toml::Table> {
    let cfg: TrainConfig =
        toml::Value::Table(table.clone()).try_into().context("config does not match the expected fields")?;
    match toml::Value::try_from(cfg)? {
        toml::Value::Table(t) => Ok(t),
        _ => bail!("a config serializes to a table"),
    }
}

/// Lays `over` onto `into`: sections merge key by key, every other value is replaced.
fn merge(into: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (into.get_mut(&key), value) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, value) => {
                into.insert(key, value);
            }
        }
    }
}

fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<()> {
    if key.split('.').any(str::is_empty) {
        bail!("empty key in `{key}`");
    }
    let mut parts = key.split('.').peekable();
    let mut t = &mut *table;
    let mut added = false;
    while let Some(part) = parts.next() {
        if parts.peek().is_none() {
            added |= t.insert(part.to_string(), value).is_none();
            break;
        }
        // Sections and fields left at their defaults are not serialized (e.g. `env.dynamics`).
        let entry = t.entry(part.to_string()).or_insert_with(|| {
            added = true;
            toml::Value::Table(toml::Table::new())
        });
        t = entry.as_table_mut().with_context(|| format!("unknown key `{key}`"))?;
    }
    // A key the file did not spell out must be one the config type knows.
    if added
        && let Err(e) = toml::Value::Table(table.clone()).try_into::<TrainConfig>()
        && e.to_string().contains("unknown field")
    {
        bail!("unknown key `{key}`");
    }
    Ok(())
}

/// The best values seen so far, for the `best_*` checkpoints.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Best {
    best_return: Option<f64>,
    best_success: Option<f64>,
    #[serde(default)]
    best_validation: Option<f64>,
}

/// Writes `bytes` to `path` atomically and durably (temp file, fsync, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let mut file = std::fs::File::create(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
    file.write_all(bytes).and_then(|()| file.sync_all()).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// What `--resume` reads besides `progress.json`: the weights and the optimiser state. Each epoch
/// writes them under these names with [`NEXT`] appended, commits `progress.json`, and only then
/// renames them into place, so that a run killed anywhere resumes from one consistent epoch.
const RESUME_STATE: [&str; 2] = ["latest.safetensors", "optimizer.bin"];
const NEXT: &str = ".next";

fn next_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}{NEXT}"))
}

/// Moves the committed epoch's resume state into place.
fn promote(dir: &Path) -> Result<()> {
    for name in RESUME_STATE {
        let next = next_path(dir, name);
        if next.exists() {
            std::fs::rename(&next, dir.join(name)).with_context(|| format!("renaming {}", next.display()))?;
        }
    }
    Ok(())
}

/// The epoch a checkpoint file's header records (`extra.epoch`).
fn checkpoint_epoch(path: &Path) -> Option<u64> {
    tr2_core::model::checkpoint::read_header_file(path).ok()?.extra.get("epoch")?.as_u64()
}

/// Before a resume: finishes a save that `progress.json` committed, or drops one it did not, and
/// refuses weights that are not the committed epoch's.
fn recover(dir: &Path, epoch: usize) -> Result<()> {
    // A save writes the weights' next file before the optimiser's, and `promote` renames them in
    // that order: a next weights file says by its epoch whether the save was committed, and a next
    // optimiser state alone is the committed epoch's, cut between the two renames.
    let next = next_path(dir, RESUME_STATE[0]);
    let committed = if next.exists() {
        checkpoint_epoch(&next) == Some(epoch as u64)
    } else {
        next_path(dir, RESUME_STATE[1]).exists()
    };
    if committed {
        promote(dir)?;
    } else {
        for name in RESUME_STATE {
            let _ = std::fs::remove_file(next_path(dir, name));
        }
    }
    let latest = dir.join(RESUME_STATE[0]);
    match checkpoint_epoch(&latest) {
        // Epoch 0 (a warm start's critic-only state) and headers without the field predate the check.
        Some(e) if e != epoch as u64 && epoch > 0 => bail!(
            "{} holds epoch {e} but progress.json commits epoch {epoch}: the run was stopped while saving, \
             before this build's save order; start it again from another run's checkpoint with --init-from",
            latest.display()
        ),
        _ => Ok(()),
    }
}

const CSV_HEADER: &str = "epoch,env_steps,sps,return_mean,success_rate,match_frac,policy_loss,value_loss,approx_kl,clipfrac,entropy,explained_variance,wall_s,bc_mse";

fn csv_line(m: &EpochMetrics) -> String {
    format!(
        "{},{},{:.1},{:.4},{:.4},{:.4},{:.6},{:.6},{:.6},{:.4},{:.4},{:.4},{:.1},{:.6}",
        m.epoch,
        m.env_steps,
        m.sps,
        m.return_mean,
        m.success_rate,
        m.match_frac,
        m.policy_loss,
        m.value_loss,
        m.approx_kl,
        m.clipfrac,
        m.entropy,
        m.explained_variance,
        m.wall_s,
        m.bc_mse
    )
}

/// What to train and where.
pub struct TrainArgs {
    /// The experiment config (ignored on `--resume`, which uses the run's own).
    pub config: Option<PathBuf>,
    /// The run folder.
    pub run_dir: PathBuf,
    /// Seed override.
    pub seed: Option<u64>,
    /// `--set` overrides.
    pub overrides: Vec<String>,
    /// Continue the run in `run_dir`.
    pub resume: bool,
    /// Start a new run from this checkpoint's weights (fresh optimiser, no warm start).
    pub init_from: Option<PathBuf>,
    /// With `init_from`: run the config's warm start on those weights before the first epoch.
    pub warm_start_after_init: bool,
    /// Stop after this many more epochs (default: until `ppo.epochs`).
    pub max_epochs: Option<usize>,
    /// Show a progress bar.
    pub progress: bool,
}

/// Called after each committed epoch with its metrics and the new `latest` checkpoint.
pub type OnEpoch<'a> = &'a mut dyn FnMut(&EpochMetrics, &Checkpoint);

/// Runs (or resumes) a training run until `ppo.epochs`, `max_epochs` more epochs, or `stop` (Ctrl-C, a cancelled job).
pub fn train(args: &TrainArgs, out: &mut dyn Write, stop: Arc<AtomicBool>, on_epoch: OnEpoch) -> Result<()> {
    let dir = &args.run_dir;
    let device = crate::device();
    let (mut trainer, mut best) = if args.resume {
        let cfg_path = dir.join("config.toml");
        let cfg = load_config(&cfg_path, &args.overrides, None)?;
        // Overrides on resume change the rest of the run, so the folder's config records them.
        if !args.overrides.is_empty() {
            write_atomic(&cfg_path, toml::to_string_pretty(&cfg)?.as_bytes())?;
        }
        let progress: Progress = serde_json::from_slice(
            &std::fs::read(dir.join("progress.json")).context("no progress.json: nothing to resume")?,
        )?;
        recover(dir, progress.epoch)?;
        let latest = std::fs::read(dir.join("latest.safetensors"))?;
        let optim = std::fs::read(dir.join("optimizer.bin"))?;
        let best: Best =
            std::fs::read(dir.join("best.json")).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default();
        truncate_metrics(dir, progress.epoch)?;
        (Trainer::resume(cfg, &device, &latest, &optim, &progress).map_err(anyhow::Error::msg)?, best)
    } else {
        let Some(config) = &args.config else { bail!("--config is required for a new run") };
        let cfg = load_config(config, &args.overrides, args.seed)?;
        if dir.join("progress.json").exists() {
            bail!("{} already holds a run; use --resume or another --run-dir", dir.display());
        }
        if args.warm_start_after_init && cfg.warm_start.is_none() {
            bail!("--warm-start needs a [warm_start] section in the config");
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(&dir.join("config.toml"), toml::to_string_pretty(&cfg)?.as_bytes())?;
        std::fs::write(dir.join("metrics.csv"), format!("{CSV_HEADER}\n"))?;
        std::fs::write(dir.join("metrics.jsonl"), "")?;
        let trainer = match &args.init_from {
            Some(ck) => {
                let bytes = std::fs::read(ck).with_context(|| format!("reading checkpoint {}", ck.display()))?;
                let mut trainer = Trainer::from_checkpoint(cfg, &device, &bytes)
                    .map_err(anyhow::Error::msg)
                    .with_context(|| format!("starting from {}", ck.display()))?;
                writeln!(out, "starting from the weights of {}", ck.display())?;
                if args.warm_start_after_init {
                    warm_start(&mut trainer, dir, out, &stop)?;
                }
                trainer
            }
            None => {
                let mut trainer = Trainer::new(cfg, &device).map_err(anyhow::Error::msg)?;
                warm_start(&mut trainer, dir, out, &stop)?;
                trainer
            }
        };
        (trainer, Best::default())
    };
    let total = trainer.config().ppo.epochs;
    let last = args.max_epochs.map_or(total, |m| (trainer.epoch() + m).min(total));
    let bar = if args.progress { indicatif::ProgressBar::new(total as u64) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} epoch {pos}/{len} eta {eta} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(trainer.epoch() as u64);
    while trainer.epoch() < last && !stop.load(Ordering::SeqCst) {
        let m = trainer.run_epoch().map_err(anyhow::Error::msg)?;
        append(&dir.join("metrics.jsonl"), &(serde_json::to_string(&m)? + "\n"))?;
        append(&dir.join("metrics.csv"), &(csv_line(&m) + "\n"))?;
        let extra = serde_json::json!({"epoch": m.epoch, "env_steps": m.env_steps, "return_mean": m.return_mean, "success_rate": m.success_rate, "seed": trainer.config().seed});
        let ck = trainer.checkpoint(extra)?;
        let bytes = ck.to_bytes()?;
        write_atomic(&next_path(dir, RESUME_STATE[0]), &bytes)?;
        write_atomic(&next_path(dir, RESUME_STATE[1]), &trainer.optimizer_bytes().map_err(anyhow::Error::msg)?)?;
        if best.best_return.is_none_or(|b| m.return_mean > b) {
            best.best_return = Some(m.return_mean);
            write_atomic(&dir.join("best_return.safetensors"), &bytes)?;
        }
        if best.best_success.is_none_or(|b| m.success_rate > b) {
            best.best_success = Some(m.success_rate);
            write_atomic(&dir.join("best_success.safetensors"), &bytes)?;
        }
        // A stop during validation commits the epoch without it rather than waiting for the rest.
        let validation =
            if trainer.validation_due() { trainer.validate_until(&|| stop.load(Ordering::SeqCst))? } else { None };
        if let Some(v) = &validation {
            let mut line = serde_json::to_value(v)?;
            line["epoch"] = m.epoch.into();
            append(&dir.join("validation.jsonl"), &(serde_json::to_string(&line)? + "\n"))?;
            if best.best_validation.is_none_or(|b| v.success_rate > b) {
                best.best_validation = Some(v.success_rate);
                write_atomic(&dir.join("best_validation.safetensors"), &bytes)?;
            }
        }
        write_atomic(&dir.join("best.json"), &serde_json::to_vec(&best)?)?;
        // The commit point: a resume continues from this epoch, and finishes the renames below.
        write_atomic(&dir.join("progress.json"), &serde_json::to_vec(&trainer.progress())?)?;
        promote(dir)?;
        on_epoch(&m, &ck);
        bar.set_position(m.epoch as u64);
        let mut msg = format!(
            "steps {} {:.0} sps return {:.1} success {:.1}%",
            m.env_steps,
            m.sps,
            m.return_mean,
            100.0 * m.success_rate
        );
        if let Some(v) = &validation {
            msg += &format!(" validation {:.1}%", 100.0 * v.success_rate);
        }
        bar.set_message(msg.clone());
        if !args.progress {
            writeln!(out, "epoch {} {msg}", m.epoch)?;
        }
    }
    bar.finish_and_clear();
    let why = if stop.load(Ordering::SeqCst) { "stopped by Ctrl-C" } else { "done" };
    writeln!(
        out,
        "{why} after epoch {} ({} env steps); resume with --resume --run-dir {}",
        trainer.epoch(),
        trainer.progress().env_steps,
        dir.display()
    )?;
    Ok(())
}

/// Runs the config's warm start (if any) before the first epoch; its rounds go to `warm_start.jsonl`.
/// Nothing is committed until epoch 1, so a run stopped here starts over.
fn warm_start(trainer: &mut Trainer, dir: &Path, out: &mut dyn Write, stop: &AtomicBool) -> Result<()> {
    if trainer.config().warm_start.is_none() {
        return Ok(());
    }
    let path = dir.join("warm_start.jsonl");
    std::fs::write(&path, "")?;
    let mut failed = None;
    let done = trainer.warm_start(
        &mut |r| {
            let line = serde_json::to_string(r).map(|l| l + "\n").map_err(anyhow::Error::from);
            let res = line.and_then(|l| append(&path, &l)).and_then(|()| {
                writeln!(
                    out,
                    "warm start round {}: {} samples, success {:.1}%, mse {:.4}, log_std {:?}, {:.0} s",
                    r.round,
                    r.samples,
                    100.0 * r.success_rate,
                    r.mse,
                    r.log_std,
                    r.wall_s
                )
                .map_err(anyhow::Error::from)
            });
            if let Err(e) = res {
                failed.get_or_insert(e);
            }
        },
        &|| stop.load(Ordering::SeqCst),
    );
    match done {
        // Stopped: the epoch loop sees the same flag and ends the run before its first epoch.
        Err(e) if e == tr2_core::ppo::clone::WARM_START_STOPPED => return Ok(()),
        Err(e) => bail!(e),
        Ok(_) => {}
    }
    failed.map_or(Ok(()), Err)
}

fn append(path: &Path, line: &str) -> Result<()> {
    let mut f = std::fs::OpenOptions::new().append(true).create(true).open(path)?;
    f.write_all(line.as_bytes())?;
    Ok(())
}

/// Epochs a run folder has committed (its `progress.json`), if it holds a run.
pub fn committed_epochs(dir: &Path) -> Option<usize> {
    let progress: Progress = serde_json::from_slice(&std::fs::read(dir.join("progress.json")).ok()?).ok()?;
    Some(progress.epoch)
}

/// Reads a run's `metrics.jsonl` (committed epochs only).
pub fn read_metrics(dir: &Path) -> Result<Vec<EpochMetrics>> {
    let text = std::fs::read_to_string(dir.join("metrics.jsonl")).context("no metrics.jsonl")?;
    text.lines().filter(|l| !l.trim().is_empty()).map(|l| Ok(serde_json::from_str(l)?)).collect()
}

/// Drops metric and validation lines past the last committed epoch (a run killed mid-epoch may have written them).
fn truncate_metrics(dir: &Path, epochs: usize) -> Result<()> {
    let text = std::fs::read_to_string(dir.join("metrics.jsonl")).unwrap_or_default();
    let kept: Vec<&str> = text.lines().take(epochs).collect();
    let mut jsonl = kept.join("\n");
    if !jsonl.is_empty() {
        jsonl.push('\n');
    }
    write_atomic(&dir.join("metrics.jsonl"), jsonl.as_bytes())?;
    let mut csv = format!("{CSV_HEADER}\n");
    for line in kept {
        let m: EpochMetrics = serde_json::from_str(line)?;
        csv.push_str(&(csv_line(&m) + "\n"));
    }
    write_atomic(&dir.join("metrics.csv"), csv.as_bytes())?;
    let path = dir.join("validation.jsonl");
    if let Ok(text) = std::fs::read_to_string(&path) {
        let committed = |l: &&str| {
            serde_json::from_str::<serde_json::Value>(l)
                .ok()
                .and_then(|v| v["epoch"].as_u64())
                .is_some_and(|e| e <= epochs as u64)
        };
        let kept: String = text.lines().filter(committed).map(|l| format!("{l}\n")).collect();
        write_atomic(&path, kept.as_bytes())?;
    }
    Ok(())
}

/// Sets up Ctrl-C to finish the current epoch and stop (a second Ctrl-C is left to the OS).
pub fn stop_on_ctrl_c() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    stop
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/box-pusher-gpt2.toml")
    }

    fn err(overrides: &[&str]) -> String {
        let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        format!("{:#}", load_config(&config(), &o, None).unwrap_err())
    }

    #[test]
    fn a_save_cut_short_resumes_from_one_consistent_epoch() {
        let cfg =
            load_config(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/box-pusher-gc.toml"), &[], None).unwrap();
        let trainer = Trainer::new(cfg, &crate::device()).unwrap();
        let bytes = |epoch: u64| trainer.checkpoint(serde_json::json!({"epoch": epoch})).unwrap().to_bytes().unwrap();
        let dir = std::env::temp_dir().join(format!("tr2-recover-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let state = |latest: u64, next: Option<u64>| {
            write_atomic(&dir.join("latest.safetensors"), &bytes(latest)).unwrap();
            write_atomic(&dir.join("optimizer.bin"), b"old").unwrap();
            if let Some(e) = next {
                write_atomic(&next_path(&dir, "latest.safetensors"), &bytes(e)).unwrap();
                write_atomic(&next_path(&dir, "optimizer.bin"), b"new").unwrap();
            }
        };
        let promote_first =
            |dir: &Path| std::fs::rename(next_path(dir, "latest.safetensors"), dir.join("latest.safetensors")).unwrap();
        // Killed before progress.json committed epoch 4: epoch 3 stands, the new files go.
        state(3, Some(4));
        recover(&dir, 3).unwrap();
        assert_eq!(checkpoint_epoch(&dir.join("latest.safetensors")), Some(3));
        assert_eq!(std::fs::read(dir.join("optimizer.bin")).unwrap(), b"old");
        assert!(!next_path(&dir, "latest.safetensors").exists());
        // Killed after the commit, before the renames: they are finished.
        state(3, Some(4));
        recover(&dir, 4).unwrap();
        assert_eq!(checkpoint_epoch(&dir.join("latest.safetensors")), Some(4));
        assert_eq!(std::fs::read(dir.join("optimizer.bin")).unwrap(), b"new");
        // Killed between the two renames: the optimiser state follows the weights.
        state(3, Some(4));
        promote_first(&dir);
        recover(&dir, 4).unwrap();
        assert_eq!(checkpoint_epoch(&dir.join("latest.safetensors")), Some(4));
        assert_eq!(std::fs::read(dir.join("optimizer.bin")).unwrap(), b"new");
        assert!(!next_path(&dir, "optimizer.bin").exists());
        // Weights ahead of the commit, as the old save order could leave them, are refused.
        state(5, None);
        assert!(format!("{:#}", recover(&dir, 4).unwrap_err()).contains("progress.json commits epoch 4"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn every_shipped_config_resolves() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            let cfg = load_config(&p, &[], None).unwrap_or_else(|e| panic!("{}: {e:#}", p.display()));
            // The reference's epochs: 20,000 steps, 10,000 for SILO's Obstacle Push (reference §8).
            let want = if cfg.task == "silo-obstacle-push" { 10_000 } else { 20_000 };
            assert_eq!(cfg.ppo.steps_per_epoch, want, "{}", p.display());
            n += 1;
        }
        assert!(n >= 13, "only {n} configs in {}", dir.display());
    }

    #[test]
    fn a_config_with_a_base_changes_only_what_it_spells_out() {
        let dir = std::env::temp_dir().join(format!("tr2-base-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The shipped config has a base of its own, so this follows two links.
        let variant = dir.join("variant.toml");
        let text = format!("base = {:?}\nseed = 7\n[ppo]\nlr = 1e-4\n", config().display().to_string());
        std::fs::write(&variant, text).unwrap();
        let (b, v) = (load_config(&config(), &[], None).unwrap(), load_config(&variant, &[], None).unwrap());
        assert_eq!((v.seed, v.ppo.lr), (7, 1e-4));
        // Everything else is the base's, the other keys of the merged `[ppo]` included.
        let mut want = b;
        (want.seed, want.ppo.lr) = (7, 1e-4);
        assert_eq!(toml::to_string(&v).unwrap(), toml::to_string(&want).unwrap());
        // A cycle and a missing base are errors that name the file.
        std::fs::write(&variant, "base = \"variant.toml\"\n").unwrap();
        assert!(format!("{:#}", load_config(&variant, &[], None).unwrap_err()).contains("`base` links"));
        std::fs::write(&variant, "base = \"nope.toml\"\n").unwrap();
        let e = format!("{:#}", load_config(&variant, &[], None).unwrap_err());
        assert!(e.contains("the base of config") && e.contains("nope.toml"), "{e}");
        std::fs::write(&variant, "base = 3\n").unwrap();
        assert!(format!("{:#}", load_config(&variant, &[], None).unwrap_err()).contains("must be a file name"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_warm_start_section_is_validated() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/box-pusher-gpt2-warm.toml");
        let e = format!("{:#}", load_config(&path, &["warm_start.rounds=0".into()], None).unwrap_err());
        assert!(e.contains("warm_start.rounds"), "{e}");
        let cfg = load_config(&path, &[], None).unwrap();
        assert!(cfg.warm_start.is_some() && cfg.ppo.critic_warmup > 0);
    }

    #[test]
    fn overrides_apply_with_toml_types() {
        let o = vec!["ppo.lr=1e-4".to_string(), "ppo.epochs=7".into(), "model.timestep_embeddings=false".into()];
        let cfg = load_config(&config(), &o, Some(9)).unwrap();
        assert_eq!((cfg.ppo.lr, cfg.ppo.epochs, cfg.model.timestep_embeddings, cfg.seed), (1e-4, 7, false, 9));
    }

    #[test]
    fn fields_and_sections_that_are_not_serialized_at_their_default_can_be_set() {
        // `env` is left out of a config at its defaults, and `env.dynamics` at `rapier`.
        let cfg = load_config(&config(), &["env.dynamics=\"physx\"".into()], None).unwrap();
        assert_eq!(cfg.env.dynamics, tr2_core::env::Dynamics::Physx);
        assert!(err(&["env.bogus=1"]).contains("unknown key `env.bogus`"));
        assert!(err(&["nosuch.section=1"]).contains("unknown key `nosuch.section`"));
        assert!(err(&["ppo..lr=1"]).contains("empty key"));
    }

    #[test]
    fn a_key_the_file_leaves_to_its_default_can_be_set() {
        assert!(!std::fs::read_to_string(config()).unwrap().contains("bc_coef"));
        let cfg = load_config(&config(), &["ppo.bc_coef=1.5".into()], None).unwrap();
        assert_eq!(cfg.ppo.bc_coef, 1.5);
        let cfg = load_config(&config(), &["ppo.critic_lr=4e-4".into()], None).unwrap();
        assert_eq!((cfg.ppo.critic_lr, cfg.ppo.adam_eps), (Some(4e-4), 1e-5));
        assert!(err(&["ppo.bc_coef=-1"]).contains("ppo.bc_coef must be"));
    }

    #[test]
    fn bad_configs_get_clear_messages() {
        assert!(err(&["ppo.steps_per_epoch=1001"]).contains("divisible by ppo.n_envs"));
        assert!(err(&["ppo.minibatch=30000"]).contains("exceeds ppo.steps_per_epoch"));
        assert!(err(&["ppo.lr=-1"]).contains("lr > 0"));
        assert!(err(&["ppo.critic_lr=0"]).contains("critic_lr > 0"));
        assert!(err(&["ppo.adam_eps=0"]).contains("ppo.adam_eps must be"));
        assert!(err(&["model.heads=3"]).contains("divisible by model.heads"));
        assert!(err(&["model.obs_dim=6"]).contains("task box-pusher needs 4"));
        assert!(err(&["ppo.learning_rate=1"]).contains("unknown key `ppo.learning_rate`"));
        assert!(err(&["ppo.lr"]).contains("expected key=value"));
        assert!(err(&["task=\"nope\""]).contains("unknown task"));
        assert!(err(&["ppo.epochs=\"many\""]).contains("expected fields"));
    }
}
