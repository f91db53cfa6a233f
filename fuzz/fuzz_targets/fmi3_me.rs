//! FMI 3.0 model exchange: the input decoded into a call sequence (crates/testkit/src/fuzz3.rs).
#![no_main]
use dropjump_testkit::fmi3::Iface;
use dropjump_testkit::fuzz::{install_panic_hook, Coverage};
use dropjump_testkit::fuzz3::run3;
use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: install_panic_hook(),
    |data: &[u8]| {
        if let Err(why) = run3(data, &mut Coverage::new(), Iface::Me) {
            panic!("{why}");
        }
    }
);
