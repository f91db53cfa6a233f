//! FMI 2.0 model exchange: the input decoded into a call sequence (crates/testkit/src/fuzz.rs).
#![no_main]
use dropjump_testkit::fuzz::{install_panic_hook, run_mode, Coverage, Mode};
use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: install_panic_hook(),
    |data: &[u8]| {
        if let Err(why) = run_mode(data, &mut Coverage::new(), Mode::Me) {
            panic!("{why}");
        }
    }
);
