//! Any task id builds a task or is refused; a task that builds resets and steps in bounded time
//! (custom layouts such as `stack-custom:[…]` included).
#![no_main]

use libfuzzer_sys::fuzz_target;
use tr2_core::task;

fuzz_target!(|data: &[u8]| {
    let Ok(id) = std::str::from_utf8(data) else { return };
    let Ok(mut t) = task::make(id) else { return };
    let obs = t.reset(0);
    assert_eq!(obs.len(), t.spec().observation_names.len());
    let zero = vec![0.0; t.spec().action.low.len()];
    for _ in 0..3 {
        t.step(&zero).expect("a zero action of the task's own dimension");
    }
});
