use super::{Env, EnvError, EnvSpec, StepResult};

/// Ends episodes after `max_steps` by setting `truncated`; the only place that may.
///
/// It also refuses steps after the episode is over, so every wrapped env gets
/// that guard for free.
pub struct TimeLimit<E> {
    inner: E,
    max_steps: usize,
    steps: usize,
    over: bool,
}

impl<E: Env> TimeLimit<E> {
    /// Wraps `inner`, cutting episodes at `max_steps`.
    pub fn new(inner: E, max_steps: usize) -> Self {
        Self { inner, max_steps, steps: 0, over: true }
    }

    /// The wrapped env.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The wrapped env, mutably (for interventions such as moving a body).
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.inner
    }

    /// Steps taken in the current episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The episode length limit.
    pub fn max_steps(&self) -> usize {
        self.max_steps
    }

    /// Changes the limit (evaluation uses longer episodes than training for some tasks).
    pub fn set_max_steps(&mut self, max_steps: usize) {
        self.max_steps = max_steps;
    }

    /// Whether the episode has ended.
    pub fn is_over(&self) -> bool {
        self.over
    }
}

impl<E: Env> Env for TimeLimit<E> {
    fn spec(&self) -> &EnvSpec {
        self.inner.spec()
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.steps = 0;
        self.over = false;
        self.inner.reset(seed)
    }

    fn step(&mut self, action: &[f32]) -> Result<StepResult, EnvError> {
        if self.over {
            return Err(EnvError::EpisodeOver);
        }
        let mut result = self.inner.step(action)?;
        self.steps += 1;
        result.truncated = self.steps >= self.max_steps && !result.terminated;
        self.over = result.terminated || result.truncated;
        Ok(result)
    }
}
