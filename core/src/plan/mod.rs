//! Abstract trajectories ("plans"): high-level states, their validation and
//! their preprocessing for matching and for the model.

pub mod box_pusher;
pub mod couch;
pub mod drawer;
mod process;
pub mod stack;
pub mod xmagical;

pub use process::{PlanConfig, PlanTokens, ProcessedPlan, resample, subsample};

use serde::{Deserialize, Serialize};

/// Most points a plan or sketch may hold.
pub const MAX_PLAN_POINTS: usize = 4096;

/// The named layout of a high-level state vector, split into an agent part
/// and a world (objects) part for matching.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateLayout {
    /// Name of each dimension, in order.
    pub names: Vec<&'static str>,
    /// Dimensions `[0, agent_dims)` are the agent part; the rest is the world part.
    pub agent_dims: usize,
    /// Lower corner of the world, per dimension.
    pub low: Vec<f32>,
    /// Upper corner of the world, per dimension.
    pub high: Vec<f32>,
}

impl StateLayout {
    /// Number of dimensions of a high-level state.
    pub fn dim(&self) -> usize {
        self.names.len()
    }

    /// Whether the state has a world part (else matching uses the agent part alone).
    pub fn has_world(&self) -> bool {
        self.agent_dims < self.dim()
    }
}

/// Why a plan or sketch was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// No points at all.
    #[error("the plan is empty")]
    Empty,
    /// A point with the wrong number of values.
    #[error("point {index} has {got} values, expected {expected}")]
    WrongDim {
        /// Index of the offending point.
        index: usize,
        /// Dimension of the layout.
        expected: usize,
        /// Dimension found.
        got: usize,
    },
    /// A point holding NaN or an infinity.
    #[error("point {index} holds a non-finite value")]
    NonFinite {
        /// Index of the offending point.
        index: usize,
    },
    /// A point outside the world's bounds.
    #[error("point {index} lies outside the world")]
    OutsideWorld {
        /// Index of the offending point.
        index: usize,
    },
    /// More points than [`MAX_PLAN_POINTS`].
    #[error("the plan has {len} points; at most {MAX_PLAN_POINTS} are allowed")]
    TooLong {
        /// Number of points given.
        len: usize,
    },
    /// A sketched point lies inside a wall.
    #[error("point {index} lies inside a wall")]
    InWall {
        /// Index of the offending point.
        index: usize,
    },
    /// The heuristic planner did not reach the goal within its step budget.
    #[error("the planner did not finish within {steps} steps")]
    PlannerFailed {
        /// The step budget.
        steps: usize,
    },
    /// The preprocessing settings cannot produce a plan (e.g. `max_len` below 2).
    #[error("invalid plan settings: {0}")]
    Settings(String),
    /// The task's abstract env has no generator of this family.
    #[error("task `{task}` has no `{family}` plans; it has: {known}")]
    Family {
        /// The task's id.
        task: String,
        /// The family asked for.
        family: PlanFamily,
        /// The families the task has, comma-separated.
        known: String,
    },
}

impl PlanError {
    /// The refusal of a task whose abstract env has the heuristic alone.
    pub fn heuristic_only(task: &str, family: PlanFamily) -> Self {
        PlanError::Family { task: task.into(), family, known: PlanFamily::Heuristic.name().into() }
    }
}

/// A family of abstract plans for one layout. The heuristic is the paper's planner; the others
/// dream the shapes people draw, with the same magic point mass, so that a policy can be trained
/// and measured on plans that are not axis-aligned (RT-Trajectory and RT-Sketch train on varied
/// plan shapes for the same reason).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanFamily {
    /// The task's heuristic planner and its variants (the paper's plans).
    #[default]
    Heuristic,
    /// Straight lines: to the object, then to the goal.
    Line,
    /// Polylines with one or two random bends on the way to the object and on the carry.
    Bend,
    /// Smooth arcs to the object and to the goal. Held out: no shipped config trains on it, so
    /// its figure measures plans of a shape training never showed.
    Arc,
}

impl PlanFamily {
    /// Every family, for help texts and errors.
    pub const ALL: [PlanFamily; 4] = [PlanFamily::Heuristic, PlanFamily::Line, PlanFamily::Bend, PlanFamily::Arc];

    /// The name configs and the CLI use.
    pub fn name(self) -> &'static str {
        match self {
            PlanFamily::Heuristic => "heuristic",
            PlanFamily::Line => "line",
            PlanFamily::Bend => "bend",
            PlanFamily::Arc => "arc",
        }
    }

    /// Whether this is [`PlanFamily::Heuristic`], the family a config without the field means.
    pub fn is_heuristic(&self) -> bool {
        *self == PlanFamily::Heuristic
    }
}

impl std::str::FromStr for PlanFamily {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| {
            let known: Vec<_> = Self::ALL.iter().map(|f| f.name()).collect();
            format!("unknown plan family `{s}`; known: {}", known.join(", "))
        })
    }
}

impl std::fmt::Display for PlanFamily {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Points along the polyline `path` every `spacing` of arc length, its start left out and its
/// end kept; repeated points add nothing. Sketches are walked through these, so that a fast stroke
/// (few mouse events) and a slow one (many) along the same path dream the same plan.
pub fn arc_length_points(path: &[[f32; 2]], spacing: f32) -> Vec<[f32; 2]> {
    let mut out = Vec::new();
    // Arc length already walked past the last emitted point.
    let mut carried = 0.0f32;
    for w in path.windows(2) {
        let len = dist2(w[0], w[1]);
        if len < 1e-6 {
            continue;
        }
        let mut s = spacing - carried;
        while s <= len + 1e-6 {
            let t = (s / len).min(1.0);
            out.push([w[0][0] + (w[1][0] - w[0][0]) * t, w[0][1] + (w[1][1] - w[0][1]) * t]);
            s += spacing;
        }
        carried = len - (s - spacing);
    }
    let end = *path.last().expect("a path holds its start");
    if out.last().is_none_or(|p| dist2(*p, end) > 1e-4) && dist2(path[0], end) > 1e-6 {
        out.push(end);
    }
    out
}

fn dist2(a: [f32; 2], b: [f32; 2]) -> f32 {
    libm::hypotf(a[0] - b[0], a[1] - b[1])
}

/// Checks a list of points against a layout: non-empty, right dimension, finite, inside the world, bounded count.
pub fn validate<P: AsRef<[f32]>>(points: &[P], layout: &StateLayout) -> Result<(), PlanError> {
    validate_points(points, layout.dim(), &layout.low, &layout.high)
}

/// Checks points of dimension `dim` against per-dimension bounds `low`/`high`.
pub fn validate_points<P: AsRef<[f32]>>(points: &[P], dim: usize, low: &[f32], high: &[f32]) -> Result<(), PlanError> {
    if points.is_empty() {
        return Err(PlanError::Empty);
    }
    if points.len() > MAX_PLAN_POINTS {
        return Err(PlanError::TooLong { len: points.len() });
    }
    for (index, p) in points.iter().enumerate() {
        let p = p.as_ref();
        if p.len() != dim {
            return Err(PlanError::WrongDim { index, expected: dim, got: p.len() });
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Err(PlanError::NonFinite { index });
        }
        if p.iter().zip(low).zip(high).any(|((v, lo), hi)| v < lo || v > hi) {
            return Err(PlanError::OutsideWorld { index });
        }
    }
    Ok(())
}
