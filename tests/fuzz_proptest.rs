//! The fuzzer's property as a proptest: random byte strings, decoded into sequences of FMI
//! calls on both FMUs by the same decoder as `examples/fuzz_calls.rs` (crates/testkit/src/fuzz.rs),
//! never panic, abort or leave a non-finite output behind an fmi2OK. proptest shrinks a
//! failing input and keeps it in `proptest-regressions/`; the time-budgeted, corpus-keeping
//! fuzzer runs in CI after the tests (scripts/test.sh).

use dropjump_testkit::fuzz::{install_panic_hook, run, Coverage};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_call_sequences_break_no_property(data in proptest::collection::vec(any::<u8>(), 0..4096)) {
        install_panic_hook();
        let mut coverage = Coverage::new();
        if let Err(why) = run(&data, &mut coverage) {
            prop_assert!(false, "{}", why);
        }
    }
}
