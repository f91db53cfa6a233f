//! Every exported function against the FMI 2.0.4 and FMI 3.0 headers: tests/c/export_signatures.c
//! declares each one with its header type and must compile with `-Wall -Werror` and link
//! against this library; the names it checks, the library's dynamic symbols
//! (`nm -D --defined-only`) and the function types the headers define must be one set.

mod c_master;

use c_master::{build_c_master, c_dir, library_dir, run_c_master};
use std::collections::BTreeSet;
use std::process::Command;

fn exported() -> BTreeSet<String> {
    let lib = library_dir().join("libdropjump_fmu.so");
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&lib)
        .output()
        .expect("nm runs");
    assert!(out.status.success(), "nm failed on {}", lib.display());
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .filter(|s| s.starts_with("fmi2") || s.starts_with("fmi3"))
        .map(str::to_owned)
        .collect()
}

/// The functions a header defines a `…TYPE` for (`typedef fmi2Status fmi2DoStepTYPE(…)`).
fn header_functions(path: &str) -> BTreeSet<String> {
    let text = std::fs::read_to_string(c_dir().join("headers").join(path)).expect("header");
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .filter_map(|w| w.strip_suffix("TYPE"))
        .filter(|w| w.starts_with("fmi2") || w.starts_with("fmi3"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn every_export_is_declared_with_its_header_type_and_links() {
    let exe = build_c_master("export_signatures");
    let checked: BTreeSet<String> = run_c_master(&exe, &[]).lines().map(str::to_owned).collect();
    let exported = exported();
    let missing: Vec<_> = exported.difference(&checked).collect();
    assert!(missing.is_empty(), "exports without a check: {missing:?}");
    let extra: Vec<_> = checked.difference(&exported).collect();
    assert!(extra.is_empty(), "checked but not exported: {extra:?}");

    let mut standard = header_functions("fmi2/fmi2FunctionTypes.h");
    standard.extend(header_functions("fmi3/fmi3FunctionTypes.h"));
    assert_eq!(
        checked, standard,
        "the checked names are the headers' functions"
    );
    // FMI 2.0: 34 common and co-simulation functions and 10 of model exchange; FMI 3.0: 75.
    assert_eq!(checked.iter().filter(|n| n.starts_with("fmi2")).count(), 44);
    assert_eq!(checked.iter().filter(|n| n.starts_with("fmi3")).count(), 75);
}
