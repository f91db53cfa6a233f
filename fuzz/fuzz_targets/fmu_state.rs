//! Serialized FMU states of both standards: the input deserialized as it is or as edits of a
//! real state (crates/testkit/src/fuzz_state.rs).
#![no_main]
use dropjump_testkit::fuzz::install_panic_hook;
use dropjump_testkit::fuzz_state::run_state;
use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: install_panic_hook(),
    |data: &[u8]| {
        if let Err(why) = run_state(data) {
            panic!("{why}");
        }
    }
);
