//! The model registry, `static/models/index.json`: each task family's default policy, the
//! PPO-only ones (`scratch`), and every shipped model with what it measured and how it was made.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use tr2_core::model::checkpoint::Checkpoint;
use tr2_core::task;

/// The registry file's name inside the models folder.
pub const FILE: &str = "index.json";

/// How a shipped policy was trained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrainedBy {
    /// PPO alone, from a fresh initialisation (the paper's method).
    Ppo,
    /// PPO after a DAgger clone of the task's oracle (ours, not the paper's).
    #[serde(rename = "ppo+warm-start")]
    PpoWarmStart,
    /// DAgger cloning of the oracle, no PPO update of the actor (ours).
    Dagger,
}

/// One measured success rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measured {
    /// The task id evaluated.
    pub task: String,
    /// Fraction of episodes solved.
    pub success_rate: f64,
    /// Its standard error, `sqrt(p(1 − p)/n)`.
    pub stderr: f64,
    /// Episodes run.
    pub episodes: usize,
    /// First env seed (`tr2 eval --seed`).
    pub seed: u64,
    /// Whether the episodes ran on the training pool's layouts (`tr2 eval --pool`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pool: bool,
    /// The episode length, where not the task's own (`tr2 eval --max-steps`: the length the run
    /// trained at).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<usize>,
}

impl Measured {
    /// Whether this measured `task` at the task's own episode length, on the training pool's
    /// layouts (`pool`) or on unseen ones.
    pub fn is(&self, task: &str, pool: bool) -> bool {
        self.task == task && self.pool == pool && self.max_steps.is_none()
    }
}

/// A shipped model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// A short name for people.
    pub name: String,
    /// The checkpoint, relative to the models folder.
    pub path: String,
    /// The task it was trained on.
    pub task: String,
    /// Its architecture (`gpt2`, `lstm`, `gc`, `sgc`).
    pub model: String,
    /// How it was trained.
    pub trained_by: TrainedBy,
    /// Env steps of PPO that trained it (its run's `progress.json`; DAgger rounds are not counted).
    pub env_steps: u64,
    /// Its measured success rates, one per (task, seeds, pool) evaluated.
    pub results: Vec<Measured>,
    /// The command that made it.
    pub command: String,
    /// How this checkpoint was chosen among its run's (and on which seeds), so that a reader can
    /// check the reported seeds played no part.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub chosen_by: String,
    /// The same recipe trained from other seeds (records under `docs/experiments/`, no weights
    /// shipped), for the mean ± s.e. over training seeds beside this one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub other_seeds: Vec<SeedRun>,
}

/// One more training seed of a shipped model's recipe and what its checkpoint measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedRun {
    /// The training seed.
    pub seed: u64,
    /// Its run's record (config, metrics, RESULTS.md), relative to the repository root.
    pub record: String,
    /// Its measured success rates, as [`Model::results`].
    pub results: Vec<Measured>,
}

impl Model {
    /// Mean and standard error over training seeds (this one and `other_seeds`) of the success on
    /// `task` (unseen layouts, or the pool's), where more than one seed measured it.
    pub fn over_seeds(&self, task: &str, pool: bool) -> Option<(usize, f64, f64)> {
        let pick = |rs: &[Measured]| rs.iter().find(|r| r.is(task, pool)).map(|r| r.success_rate);
        let rates: Vec<f64> =
            pick(&self.results).into_iter().chain(self.other_seeds.iter().filter_map(|s| pick(&s.results))).collect();
        let n = rates.len();
        if n < 2 {
            return None;
        }
        let mean = rates.iter().sum::<f64>() / n as f64;
        let var = rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        Some((n, mean, (var / n as f64).sqrt()))
    }
}

/// The whole registry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Registry {
    /// Task family (or task id) → the default policy's path.
    pub default: BTreeMap<String, String>,
    /// Task family → the PPO-only policy's path.
    pub scratch: BTreeMap<String, String>,
    /// Every shipped model.
    pub models: Vec<Model>,
}

/// The shipped models' folder of this checkout (`static/models/`, holding `index.json`).
pub fn shipped_models_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../static/models")
}

/// The family a task id belongs to: `box-pusher`, `couch`, `stack` or `drawer`; other ids are their own.
pub fn family(task_id: &str) -> &str {
    ["box-pusher", "couch", "stack", "drawer"].into_iter().find(|f| task_id.starts_with(f)).unwrap_or(task_id)
}

impl Registry {
    /// Reads `index.json` from `models_dir`.
    pub fn load(models_dir: &Path) -> Result<Self> {
        let path = models_dir.join(FILE);
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
    }

    /// The entry for `path`, if it is registered.
    pub fn model(&self, path: &str) -> Option<&Model> {
        self.models.iter().find(|m| m.path == path)
    }

    /// Checks that every default and scratch path is a registered model of that family, and that
    /// every model's checkpoint loads and fits its task.
    pub fn check(&self, models_dir: &Path) -> Result<()> {
        for (key, path) in self.default.iter().chain(&self.scratch) {
            let Some(m) = self.model(path) else { bail!("{key} → {path} is not listed in models") };
            if family(&m.task) != key.as_str() && m.task != *key {
                bail!("{key} → {path} was trained on {}, another family", m.task);
            }
        }
        for (key, path) in &self.scratch {
            if self.model(path).is_some_and(|m| m.trained_by != TrainedBy::Ppo) {
                bail!("scratch {key} → {path} was not trained by PPO alone");
            }
        }
        for m in &self.models {
            let file = models_dir.join(&m.path);
            let ck =
                Checkpoint::load(&file, &crate::device()).with_context(|| format!("loading {}", file.display()))?;
            ck.check_task(task::make(&m.task)?.as_ref()).with_context(|| format!("{} on {}", m.path, m.task))?;
            if ck.header.model.model.name() != m.model {
                bail!("{} is a {} checkpoint, registered as {}", m.path, ck.header.model.model.name(), m.model);
            }
            for r in &m.results {
                task::make(&r.task).with_context(|| format!("{}: result for unknown task {}", m.path, r.task))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_model_loads_and_fits_its_task() {
        let reg = Registry::load(&shipped_models_dir()).unwrap();
        reg.check(&shipped_models_dir()).unwrap();
        for family in ["box-pusher", "couch", "stack"] {
            assert!(reg.default.contains_key(family), "no default for {family}");
            assert!(reg.scratch.contains_key(family), "no PPO-only model for {family}");
        }
    }

    #[test]
    fn a_path_outside_the_models_list_is_refused() {
        let mut reg = Registry::load(&shipped_models_dir()).unwrap();
        reg.default.insert("box-pusher".into(), "nowhere/latest.safetensors".into());
        assert!(reg.check(&shipped_models_dir()).is_err());
    }
}
