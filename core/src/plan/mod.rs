//! Abstract trajectories ("plans"): high-level states, their validation and
//! their preprocessing for matching and for the model.

pub mod box_pusher;
pub mod couch;
mod process;
pub mod stack;

pub use process::{PlanConfig, PlanTokens, ProcessedPlan, resample, subsample};

use serde::Serialize;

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
