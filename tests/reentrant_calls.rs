//! A master's logger that calls back into the instance that is logging (reads a value, takes
//! a step, frees it), through FMI 2.0 and FMI 3.0: the C master tests/c/reentrant_logger.c,
//! built with `cc` against this library's shared object and run under valgrind where it is
//! installed (any invalid read or write, or memory a deferred free lost, fails the test).
//! The calls from the logger are refused with fmiXError and one message naming them and the
//! running call; the running call keeps its status; a free is deferred to its end.

mod c_master;

use c_master::{build_c_master, run_c_master};
use dropjump_fmu::fmu::MusculotendonUnit;
use dropjump_fmu::layer::model::Model;

fn run(mode: &str) -> String {
    let exe = build_c_master("reentrant_logger");
    let out = run_c_master(&exe, &[mode, MusculotendonUnit::info().guid]);
    assert!(
        out.ends_with("ok\n"),
        "{mode}: the master did not finish its checks:\n{out}"
    );
    out
}

#[test]
fn fmi2_a_read_from_the_logger_is_refused_and_named() {
    let out = run("fmi2-get");
    assert!(out.contains("fmi2GetReal: refused: fmi2DoStep is running on this instance"));
    assert!(out.contains("fmi2GetReal: refused: fmi2ExitInitializationMode is running"));
}

#[test]
fn fmi2_a_step_from_the_logger_is_refused_and_named() {
    let out = run("fmi2-step");
    assert!(out.contains("fmi2DoStep: refused: fmi2DoStep is running on this instance"));
    assert!(out.contains("fmi2DoStep: refused: fmi2ExitInitializationMode is running"));
}

#[test]
fn fmi2_a_free_from_the_logger_waits_for_the_running_call() {
    let out = run("fmi2-free");
    assert!(out.contains("fmi2DoStep: not allowed in state Instantiated"));
    assert!(!out.contains("refused"));
}

#[test]
fn fmi3_a_read_from_the_logger_is_refused_and_named() {
    let out = run("fmi3-get");
    assert!(out.contains("fmi3GetFloat64: refused: fmi3DoStep is running on this instance"));
    assert!(out.contains("fmi3GetFloat64: refused: fmi3ExitInitializationMode is running"));
}

#[test]
fn fmi3_a_step_from_the_logger_is_refused_and_named() {
    let out = run("fmi3-step");
    assert!(out.contains("fmi3DoStep: refused: fmi3DoStep is running on this instance"));
    assert!(out.contains("fmi3DoStep: refused: fmi3ExitInitializationMode is running"));
}

#[test]
fn fmi3_a_free_from_the_logger_waits_for_the_running_call() {
    let out = run("fmi3-free");
    assert!(out.contains("fmi3DoStep: not allowed in state Instantiated"));
    assert!(!out.contains("refused"));
}
