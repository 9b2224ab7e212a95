//! Plan preprocessing (reference §3, decisions.md): ε-resampling, stride
//! sub-sampling, fitting to `max_len`, and the model's padded token layout.

use serde::{Deserialize, Serialize};

use super::{PlanError, StateLayout, validate};

/// How a raw abstract trajectory becomes model input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanConfig {
    /// Resampling spacing ε, over the whole high-level vector.
    pub epsilon: f32,
    /// Step between kept states after resampling (the code's `s + 1`).
    pub stride: usize,
    /// Most plan tokens the model takes; longer plans are coarsened (ε × 1.25 per try).
    pub max_len: usize,
}

/// Most states a resampled plan may hold: an ε so small that a plan would exceed it is refused
/// before resampling allocates them.
pub const MAX_RESAMPLED_POINTS: usize = 100_000;

fn norm(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>().sqrt()
}

/// Resamples to ε spacing: walk from the last emitted point in steps of ε; keep first and last.
pub fn resample(points: &[Vec<f32>], epsilon: f32) -> Vec<Vec<f32>> {
    let Some(first) = points.first() else { return Vec::new() };
    let mut out = vec![first.clone()];
    let mut prev = first.clone();
    for p in &points[1..] {
        let mut d = norm(p, &prev);
        while d >= epsilon {
            for (q, x) in prev.iter_mut().zip(p) {
                *q += epsilon * (x - *q) / d;
            }
            out.push(prev.clone());
            d = norm(p, &prev);
        }
    }
    if points.len() > 1 {
        out.push(points[points.len() - 1].clone());
    }
    out
}

/// Keeps every `stride`-th state from the first, then always the last: `τ[0 : n-1 : stride] ++ [τ[n-1]]`.
pub fn subsample(points: &[Vec<f32>], stride: usize) -> Vec<Vec<f32>> {
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    let stride = stride.max(1);
    let mut out: Vec<Vec<f32>> = points[..n - 1].iter().step_by(stride).cloned().collect();
    out.push(points[n - 1].clone());
    out
}

/// A plan ready for matching (full resolution) and for the model (sub-sampled).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProcessedPlan {
    /// The ε-resampled plan; matching and reward use it.
    pub full: Vec<Vec<f32>>,
    /// The sub-sampled plan the model reads; `len() <= max_len`.
    pub tokens: Vec<Vec<f32>>,
    /// The ε that made the plan fit (≥ the configured one).
    pub epsilon: f32,
}

impl ProcessedPlan {
    /// Validates raw states, then resamples and sub-samples them, coarsening ε until they fit.
    pub fn new(raw: &[Vec<f32>], layout: &StateLayout, cfg: &PlanConfig) -> Result<Self, PlanError> {
        validate(raw, layout)?;
        if cfg.max_len < 2 || !(cfg.epsilon.is_finite() && cfg.epsilon > 0.0) || cfg.stride == 0 {
            return Err(PlanError::Settings(format!(
                "need max_len >= 2, epsilon > 0 and stride >= 1 (got {}, {}, {})",
                cfg.max_len, cfg.epsilon, cfg.stride
            )));
        }
        // Resampling emits about one state per ε of path, plus the corners.
        let length: f64 = raw.windows(2).map(|w| norm(&w[0], &w[1]) as f64).sum();
        let states = length / cfg.epsilon as f64 + raw.len() as f64;
        if states > MAX_RESAMPLED_POINTS as f64 {
            return Err(PlanError::Settings(format!(
                "epsilon {} would resample this plan into about {states:.0} states (at most {MAX_RESAMPLED_POINTS}); use a larger epsilon",
                cfg.epsilon
            )));
        }
        let mut epsilon = cfg.epsilon;
        // Each try grows ε by 1.25; resampling then ends at two points, which always fit.
        for _ in 0..256 {
            let full = resample(raw, epsilon);
            let tokens = subsample(&full, cfg.stride);
            if tokens.len() <= cfg.max_len {
                return Ok(Self { full, tokens, epsilon });
            }
            epsilon *= 1.25;
        }
        Err(PlanError::Settings("the plan could not be coarsened to max_len".into()))
    }

    /// The last (goal) state of the plan.
    pub fn last(&self) -> &[f32] {
        self.full.last().expect("a processed plan is never empty")
    }
}

/// Plan tokens laid out for the model.
///
/// Layout: the `len` valid tokens come first (timestep ids `0..len`), then
/// zero padding up to `max_len` (mask false, id 0). Right padding keeps the
/// valid prefix at fixed positions, so a prefix cache holds exactly `len`
/// keys and values per layer and no query row is ever fully masked.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanTokens {
    /// `[max_len, dim]` row-major token values.
    pub values: Vec<f32>,
    /// `[max_len]`, true on valid tokens.
    pub mask: Vec<bool>,
    /// `[max_len]`, the timestep id of each token.
    pub timesteps: Vec<u32>,
    /// Number of valid tokens.
    pub len: usize,
    /// Dimension of one token.
    pub dim: usize,
}

impl PlanTokens {
    /// Pads `tokens` (at most `max_len` of them) to `max_len`.
    pub fn new(tokens: &[Vec<f32>], max_len: usize) -> Self {
        let len = tokens.len().min(max_len);
        let dim = tokens.first().map_or(0, Vec::len);
        let mut values = vec![0.0; max_len * dim];
        for (i, t) in tokens.iter().take(len).enumerate() {
            values[i * dim..(i + 1) * dim].copy_from_slice(t);
        }
        let mask = (0..max_len).map(|i| i < len).collect();
        let timesteps = (0..max_len).map(|i| if i < len { i as u32 } else { 0 }).collect();
        Self { values, mask, timesteps, len, dim }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn layout2() -> StateLayout {
        StateLayout { names: vec!["x", "y"], agent_dims: 2, low: vec![-10.0; 2], high: vec![10.0; 2] }
    }

    fn random_walk(rng: &mut rand_chacha::ChaCha8Rng, n: usize) -> Vec<Vec<f32>> {
        let mut p = vec![0.0f32, 0.0];
        (0..n)
            .map(|_| {
                p[0] = (p[0] + rng.random_range(-0.3..0.3f32)).clamp(-9.0, 9.0);
                p[1] = (p[1] + rng.random_range(-0.3..0.3f32)).clamp(-9.0, 9.0);
                p.clone()
            })
            .collect()
    }

    #[test]
    fn resample_by_hand() {
        let pts = vec![vec![0.0, 0.0], vec![0.25, 0.0]];
        let out = resample(&pts, 0.1);
        let xs: Vec<f32> = out.iter().map(|p| p[0]).collect();
        assert_eq!(xs.len(), 4);
        for (x, want) in xs.iter().zip([0.0, 0.1, 0.2, 0.25]) {
            assert!((x - want).abs() < 1e-6, "{xs:?}");
        }
        // Points closer than ε to the last emitted one are skipped.
        let out = resample(&[vec![0.0, 0.0], vec![0.05, 0.0], vec![0.06, 0.0]], 0.1);
        assert_eq!(out, vec![vec![0.0, 0.0], vec![0.06, 0.0]]);
    }

    #[test]
    fn subsample_keeps_first_and_last() {
        let pts: Vec<Vec<f32>> = (0..8).map(|i| vec![i as f32]).collect();
        let got: Vec<f32> = subsample(&pts, 3).iter().map(|p| p[0]).collect();
        assert_eq!(got, vec![0.0, 3.0, 6.0, 7.0]);
        let got: Vec<f32> = subsample(&pts[..7], 3).iter().map(|p| p[0]).collect();
        assert_eq!(got, vec![0.0, 3.0, 6.0]);
        assert_eq!(subsample(&pts[..1], 3).len(), 1);
    }

    #[test]
    fn preprocessing_properties_hold_on_random_plans() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for case in 0..200 {
            let n = rng.random_range(1..400usize);
            let raw = random_walk(&mut rng, n);
            let cfg = PlanConfig {
                epsilon: rng.random_range(0.02..0.3f32),
                stride: rng.random_range(1..5),
                max_len: rng.random_range(2..40),
            };
            let p = ProcessedPlan::new(&raw, &layout2(), &cfg).unwrap();
            assert_eq!(p.full[0], raw[0], "case {case}: first state kept");
            assert_eq!(p.full.last(), raw.last(), "case {case}: last state kept");
            assert_eq!(p.tokens[0], raw[0]);
            assert_eq!(p.tokens.last(), raw.last());
            assert!(p.tokens.len() <= cfg.max_len, "case {case}: fits max_len");
            assert!(p.epsilon >= cfg.epsilon);
            for w in p.full.windows(2) {
                assert!(norm(&w[0], &w[1]) <= p.epsilon * (1.0 + 1e-4), "case {case}: spacing <= eps");
            }
        }
    }

    #[test]
    fn long_plans_are_coarsened_not_cut() {
        let raw: Vec<Vec<f32>> = (0..=800).map(|i| vec![i as f32 * 0.01, 0.0]).collect();
        let cfg = PlanConfig { epsilon: 0.1, stride: 3, max_len: 8 };
        let p = ProcessedPlan::new(&raw, &layout2(), &cfg).unwrap();
        assert!(p.tokens.len() <= 8 && p.epsilon > 0.1);
        assert_eq!(p.last(), &[8.0, 0.0]);
    }

    #[test]
    fn a_tiny_epsilon_is_refused_before_resampling() {
        // 1 m at ε = 1e-9 would be 10⁹ states (tens of GB).
        let raw = vec![vec![0.0, 0.0], vec![1.0, 0.0]];
        let cfg = PlanConfig { epsilon: 1e-9, stride: 3, max_len: 32 };
        let err = ProcessedPlan::new(&raw, &layout2(), &cfg).unwrap_err();
        assert!(matches!(&err, PlanError::Settings(m) if m.contains("at most 100000")), "{err}");
        // The smallest ε the bound accepts for this plan still resamples.
        let ok = PlanConfig { epsilon: 1.0 / (MAX_RESAMPLED_POINTS as f32 - 10.0), ..cfg };
        assert!(ProcessedPlan::new(&raw, &layout2(), &ok).is_ok());
    }

    #[test]
    fn padding_layout() {
        let t = PlanTokens::new(&[vec![1.0, 2.0], vec![3.0, 4.0]], 4);
        assert_eq!(t.values, vec![1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(t.mask, vec![true, true, false, false]);
        assert_eq!(t.timesteps, vec![0, 1, 0, 0]);
    }

    #[test]
    fn bad_plans_get_typed_errors() {
        let l = layout2();
        let cfg = PlanConfig { epsilon: 0.1, stride: 3, max_len: 32 };
        let p = |pts: Vec<Vec<f32>>| ProcessedPlan::new(&pts, &l, &cfg).unwrap_err();
        assert_eq!(p(vec![]), PlanError::Empty);
        assert_eq!(p(vec![vec![0.0, 0.0], vec![1.0]]), PlanError::WrongDim { index: 1, expected: 2, got: 1 });
        assert_eq!(p(vec![vec![f32::NAN, 0.0]]), PlanError::NonFinite { index: 0 });
        assert_eq!(p(vec![vec![0.0, f32::INFINITY]]), PlanError::NonFinite { index: 0 });
        assert_eq!(p(vec![vec![0.0, 0.0], vec![11.0, 0.0]]), PlanError::OutsideWorld { index: 1 });
        assert_eq!(p(vec![vec![0.0, 0.0]; 4097]), PlanError::TooLong { len: 4097 });
        let bad = PlanConfig { max_len: 1, ..cfg.clone() };
        assert!(matches!(ProcessedPlan::new(&[vec![0.0, 0.0]], &l, &bad), Err(PlanError::Settings(_))));
    }
}
