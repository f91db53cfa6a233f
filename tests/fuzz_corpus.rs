//! The fuzz corpora and every input that once broke a property replay without breaking one:
//! fuzz/corpus and fuzz/regressions themselves (examples/fuzz_calls.rs, FMI 2.0 with both
//! interface types), and fuzz/corpus/<target>, fuzz/regressions/<target> for each cargo-fuzz
//! target of fuzz/fuzz_targets, through the same decoder as the target (crates/testkit).

use dropjump_testkit::fmi3::Iface;
use dropjump_testkit::fuzz::{install_panic_hook, run, run_mode, Coverage, Mode};
use dropjump_testkit::fuzz3::run3;
use dropjump_testkit::fuzz_state::run_state;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

/// The files (not folders) of fuzz/corpus/<sub> and fuzz/regressions/<sub>.
fn inputs(sub: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root().join(dir).join(sub)) else {
            continue;
        };
        files.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_file()));
    }
    files.sort();
    files
}

/// Replays every input of `sub` through `run`; the number of inputs.
fn replay(sub: &str, mut run: impl FnMut(&[u8]) -> Result<(), String>) -> usize {
    install_panic_hook();
    let files = inputs(sub);
    for path in &files {
        let data = std::fs::read(path).unwrap();
        if let Err(why) = run(&data) {
            panic!("{}: {why}", path.display());
        }
    }
    files.len()
}

/// A completed step (op `step`) of each model past initialization.
fn assert_steps(coverage: &Coverage, steps: &[u8], what: &str) {
    for model in [0, 1] {
        assert!(
            coverage.iter().any(|&(m, op, s, running, _)| m == model
                && steps.contains(&op)
                && s == 0
                && running),
            "no completed step of model {model} in {what}"
        );
    }
}

#[test]
fn every_corpus_and_regression_input_replays_cleanly() {
    let mut coverage = Coverage::new();
    let n = replay("", |d| run(d, &mut coverage));
    assert!(
        n >= 5,
        "only {n} inputs in fuzz/corpus and fuzz/regressions"
    );
    // The corpus drives both FMUs past initialization and through steps.
    assert_steps(&coverage, &[11, 12], "fuzz/corpus");
}

#[test]
fn fmi2_cs_corpus_replays_cleanly() {
    let mut coverage = Coverage::new();
    let n = replay("fmi2_cs", |d| run_mode(d, &mut coverage, Mode::Cs));
    assert!(n >= 5, "only {n} inputs for fmi2_cs");
    assert_steps(&coverage, &[11, 12], "fmi2_cs");
}

#[test]
fn fmi2_me_corpus_replays_cleanly() {
    let mut coverage = Coverage::new();
    let n = replay("fmi2_me", |d| run_mode(d, &mut coverage, Mode::Me));
    assert!(n >= 5, "only {n} inputs for fmi2_me");
    // Integrator steps completed (op 23) past initialization.
    assert_steps(&coverage, &[23], "fmi2_me");
}

#[test]
fn fmi3_cs_corpus_replays_cleanly() {
    let mut coverage = Coverage::new();
    let n = replay("fmi3_cs", |d| run3(d, &mut coverage, Iface::Cs));
    assert!(n >= 5, "only {n} inputs for fmi3_cs");
    assert_steps(&coverage, &[10, 11, 12], "fmi3_cs");
}

#[test]
fn fmi3_me_corpus_replays_cleanly() {
    let mut coverage = Coverage::new();
    let n = replay("fmi3_me", |d| run3(d, &mut coverage, Iface::Me));
    assert!(n >= 5, "only {n} inputs for fmi3_me");
    assert_steps(&coverage, &[23], "fmi3_me");
}

#[test]
fn fmu_state_corpus_replays_cleanly() {
    let (mut accepted, mut refused) = (0, 0);
    let n = replay("fmu_state", |d| {
        if run_state(d)? {
            accepted += 1;
        } else {
            refused += 1;
        }
        Ok(())
    });
    assert!(n >= 5, "only {n} inputs for fmu_state");
    // Both outcomes: states that restore and run, blobs refused for what they hold.
    assert!(
        accepted > 0 && refused > 0,
        "{accepted} accepted, {refused} refused"
    );
}
