//! The fuzz corpus (fuzz/corpus) and every input that once broke a property
//! (fuzz/regressions) replay without breaking one. The fuzzer itself is examples/fuzz_calls.rs.

use dropjump_testkit::fuzz::{install_panic_hook, run, Coverage};

#[test]
fn every_corpus_and_regression_input_replays_cleanly() {
    install_panic_hook();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut n = 0;
    let mut coverage = Coverage::new();
    for dir in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let data = std::fs::read(e.path()).unwrap();
            if let Err(why) = run(&data, &mut coverage) {
                panic!("{}: {why}", e.path().display());
            }
            n += 1;
        }
    }
    assert!(
        n >= 5,
        "only {n} inputs in fuzz/corpus and fuzz/regressions"
    );
    // The corpus drives both FMUs past initialization and through steps.
    for model in [0, 1] {
        assert!(
            coverage.iter().any(|&(m, op, s, running, _)| {
                m == model && (op == 11 || op == 12) && s == 0 && running
            }),
            "no completed step of model {model} in the corpus"
        );
    }
}
