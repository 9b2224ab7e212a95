//! The `tr2` command-line tool and the workbench server: a thin shell over `tr2-core`.

pub mod bench;
pub mod cli;
pub mod http;
pub mod jobs;
pub mod registry;
pub mod report;
pub mod state;
pub mod train;
pub mod webbuild;
pub mod ws;

/// The burn device the server computes on: burn-flex unless only the ndarray backend is built.
pub fn device() -> tr2_core::burn::tensor::Device {
    #[cfg(feature = "flex")]
    {
        tr2_core::burn::tensor::Device::flex()
    }
    #[cfg(all(feature = "ndarray", not(feature = "flex")))]
    #[allow(deprecated)]
    {
        tr2_core::burn::tensor::Device::ndarray()
    }
}
