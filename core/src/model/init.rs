//! Seeded weight initialisation from the crate's own RNG, so that a seed gives
//! the same weights on every platform and in every thread (burn's RNG is global).

use burn::module::{ModuleMapper, Param, ParamId};
use burn::tensor::{Device, Tensor, TensorData};
use rand::RngExt;
use rand_distr::{Distribution, Normal};

/// Re-initialises every float parameter by its path, as the reference does:
/// GPT-2 blocks get HF init (weights N(0, 0.02), zero biases); other Linear layers
/// PyTorch's default U(±1/√fan_in); embeddings N(0, 1); LayerNorms ones/zeros;
/// LSTM weights U(±1/√hidden); `log_std` its configured constant.
pub(crate) struct SeededInit {
    rng: crate::Rng,
    path: Vec<String>,
    device: Device,
    log_std: f32,
    last_fan_in: usize,
    next_id: u64,
}

impl SeededInit {
    pub(crate) fn new(seed: u64, device: &Device, log_std: f32) -> Self {
        Self { rng: crate::rng(seed), path: Vec::new(), device: device.clone(), log_std, last_fan_in: 1, next_id: 1 }
    }

    fn values(&mut self, dims: &[usize]) -> Vec<f32> {
        let n: usize = dims.iter().product();
        let leaf = self.path.last().map(String::as_str).unwrap_or("");
        let inside = |name: &str| self.path.iter().any(|p| p == name);
        let uniform = |rng: &mut crate::Rng, k: f32| (0..n).map(|_| rng.random_range(-k..=k)).collect::<Vec<f32>>();
        if leaf == "log_std" {
            return vec![self.log_std; n];
        }
        if leaf == "gamma" {
            return vec![1.0; n];
        }
        if leaf == "beta" {
            return vec![0.0; n];
        }
        if inside("lstm") {
            let hidden = *dims.last().unwrap_or(&1) as f32;
            return uniform(&mut self.rng, 1.0 / hidden.sqrt());
        }
        if inside("blocks") {
            if leaf == "bias" {
                return vec![0.0; n];
            }
            let normal = Normal::new(0.0f32, 0.02).expect("valid std");
            return (0..n).map(|_| normal.sample(&mut self.rng)).collect();
        }
        if inside("timestep") {
            let normal = Normal::new(0.0f32, 1.0).expect("valid std");
            return (0..n).map(|_| normal.sample(&mut self.rng)).collect();
        }
        // A Linear weight is [fan_in, fan_out]; its bias uses the same fan_in, which the
        // weight visited just before recorded.
        let fan_in = if dims.len() == 2 { dims[0] } else { self.last_fan_in };
        if dims.len() == 2 {
            self.last_fan_in = dims[0];
        }
        uniform(&mut self.rng, 1.0 / (fan_in.max(1) as f32).sqrt())
    }
}

impl ModuleMapper for SeededInit {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let dims = param.val().dims();
        let values = self.values(&dims);
        let device = self.device.clone();
        // Keep the parameter's training state (autodiff devices track gradients).
        let mut param = param.map(|old| {
            let fresh = Tensor::from_data(TensorData::new(values, dims), &device);
            if old.is_require_grad() { fresh.require_grad() } else { fresh }
        });
        // Ids follow the visiting order, so a rebuilt network (a resumed run) has the same ids
        // and the saved optimizer state, which is keyed by id, applies to it again.
        param.id = ParamId::from(self.next_id);
        self.next_id += 1;
        param
    }
}
