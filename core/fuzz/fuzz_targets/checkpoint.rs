//! Any bytes given as a checkpoint load or are refused with an error: never a panic, an abort
//! or an allocation the header asks for before it is checked.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tr2_core::burn::tensor::Device;
use tr2_core::model::checkpoint::Checkpoint;

fuzz_target!(|data: &[u8]| {
    let _ = Checkpoint::from_bytes(data, &Device::flex());
});
