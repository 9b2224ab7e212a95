//! tr2-core: the environments, abstract plans, trajectory-following reward and
//! controllers of TR² (Tao et al., ICML 2023), built for native and wasm32.
//!
//! The data flow is: a [`task`] builds a low-level [`env::Env`]; its paired
//! abstract side ([`plan`]) dreams an abstract trajectory; [`traj_env`] wraps
//! both with the matcher and the [`reward`]; a [`controller`] acts on what the
//! wrapper shows it; [`rollout`] runs whole episodes and measures them.

/// burn, re-exported so that the shells pick devices from the same version.
pub use burn;

pub mod controller;
pub mod env;
pub mod model;
pub mod plan;
pub mod player;
pub mod ppo;
pub mod reward;
pub mod rollout;
pub mod task;
pub mod traj_env;
pub mod vec_env;

/// Seeded, portable random numbers (identical on native and wasm).
pub type Rng = rand_chacha::ChaCha8Rng;

/// Builds the crate's RNG from a seed.
pub fn rng(seed: u64) -> Rng {
    use rand::SeedableRng;
    Rng::seed_from_u64(seed)
}
