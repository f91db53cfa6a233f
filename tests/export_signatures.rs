//! Every exported function against the FMI 2.0.4 and FMI 3.0 headers, both ways:
//!
//! - its Rust signature, read from src/ffi/fmi2.rs and src/ffi/fmi3.rs and written as a C
//!   declaration (tests/rust_exports), is assigned to a pointer of the header's function
//!   type, which the C compiler refuses unless the two agree in return type, parameter
//!   count and each parameter's type, const-ness of what a pointer points to included;
//! - tests/c/export_signatures.c declares each one with its header type and must compile
//!   with `-Wall -Werror` and link against this library.
//!
//! The names either checks, the library's dynamic symbols (`nm -D --defined-only`) and the
//! function types the headers define must be one set.

mod c_master;
mod rust_exports;

use c_master::{build_c_master, c_dir, library_dir, run_c_master};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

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

fn ffi_sources() -> Vec<(&'static str, String)> {
    ["src/ffi/fmi2.rs", "src/ffi/fmi3.rs"]
        .into_iter()
        .map(|file| {
            let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
            (
                file,
                std::fs::read_to_string(&path).expect("the FFI source"),
            )
        })
        .collect()
}

/// Runs the C compiler on `source`, written to `name`.c in the test's temporary directory,
/// with the vendored headers and as strict a C99 as it has; `link` builds an executable
/// against this library, else only an object.
fn cc(name: &str, source: &str, link: bool) -> (PathBuf, Output) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let c = dir.join(format!("{name}.c"));
    std::fs::write(&c, source).expect("the generated C file is written");
    let out = dir.join(if link {
        name.to_owned()
    } else {
        format!("{name}.o")
    });
    let mut command = Command::new("cc");
    command
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .arg("-I")
        .arg(c_dir().join("headers"))
        .arg(&c)
        .arg("-o")
        .arg(&out);
    if link {
        let lib = library_dir();
        command
            .arg(format!("-L{}", lib.display()))
            .arg(format!("-Wl,-rpath,{}", lib.display()))
            .arg("-ldropjump_fmu");
    } else {
        command.arg("-c");
    }
    (out, command.output().expect("cc runs"))
}

#[test]
fn every_rust_signature_compiles_as_its_header_type_and_links() {
    let sources = ffi_sources();
    let files: Vec<(&str, &str)> = sources.iter().map(|(f, t)| (*f, t.as_str())).collect();
    let (c, names) = rust_exports::checker_source(&files).unwrap_or_else(|e| panic!("{e}"));
    let (exe, output) = cc("export_signatures_from_rust", &c, true);
    assert!(
        output.status.success(),
        "a Rust signature differs from its FMI header's:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let checked: BTreeSet<String> = run_c_master(&exe, &[]).lines().map(str::to_owned).collect();
    assert_eq!(checked.len(), names.len(), "an export is declared twice");
    assert_eq!(
        checked,
        exported(),
        "the exports read from the Rust source are the library's"
    );
}

/// Just the aliases the cases below use, as src/ffi defines them.
const ALIASES: &str = "
    pub type Fmi2Component = *mut c_void;
    pub type Fmi2Status = c_int;
    pub type Fmi2Boolean = c_int;
    pub type Fmi3Instance = *mut c_void;
    pub type Fmi3Status = i32;
    pub type Fmi3Boolean = u8;
";

/// Compiles the checker of one made-up export; the compiler's messages if it refuses it.
fn refusal(export: &str) -> Option<String> {
    let text = format!("{ALIASES}\n{export}");
    let (c, _) = rust_exports::checker_source(&[("case.rs", &text)]).expect("translated");
    let name = format!("export_signature_case_{:016x}", {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        export.hash(&mut h);
        h.finish()
    });
    let (_, output) = cc(&name, &c, false);
    (!output.status.success()).then(|| String::from_utf8_lossy(&output.stderr).into_owned())
}

/// fmi2EventInfo with its Rust fields replaced by `fields`, and an export that takes it.
fn event_info(fields: &str) -> String {
    format!(
        "#[repr(C)] pub struct EventInfo {{ {fields} }}
        #[no_mangle] pub unsafe extern \"C\" fn fmi2NewDiscreteStates(c: Fmi2Component, info: *mut EventInfo) -> Fmi2Status {{ 0 }}"
    )
}

const EVENT_INFO: &str = "pub new_discrete_states_needed: Fmi2Boolean,
    pub terminate_simulation: Fmi2Boolean,
    pub nominals_of_continuous_states_changed: Fmi2Boolean,
    pub values_of_continuous_states_changed: Fmi2Boolean,
    pub next_event_time_defined: Fmi2Boolean,
    pub next_event_time: f64,";

#[test]
fn the_header_types_of_correct_signatures_compile() {
    for export in [
        r#"#[no_mangle] pub unsafe extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, h: f64, n: Fmi2Boolean) -> Fmi2Status { 0 }"#.to_owned(),
        r#"#[no_mangle] pub unsafe extern "C" fn fmi2SetReal(c: Fmi2Component, vr: *const c_uint, n: usize, value: *const f64) -> Fmi2Status { 0 }"#.to_owned(),
        r#"#[no_mangle] pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char { p() }"#.to_owned(),
        r#"#[no_mangle] pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {}"#.to_owned(),
        event_info(EVENT_INFO),
    ] {
        assert_eq!(refusal(&export), None, "{export}");
    }
}

#[test]
fn a_signature_that_differs_from_the_header_in_a_type_count_or_const_does_not_compile() {
    for (what, named, export) in [
        (
            "a float step size",
            "check_fmi2DoStep",
            r#"#[no_mangle] pub unsafe extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, h: f32, n: Fmi2Boolean) -> Fmi2Status { 0 }"#.to_owned(),
        ),
        (
            "an argument missing",
            "check_fmi2DoStep",
            r#"#[no_mangle] pub unsafe extern "C" fn fmi2DoStep(c: Fmi2Component, t: f64, h: f64) -> Fmi2Status { 0 }"#.to_owned(),
        ),
        (
            "a mutable pointer where the header has const",
            "check_fmi2SetReal",
            r#"#[no_mangle] pub unsafe extern "C" fn fmi2SetReal(c: Fmi2Component, vr: *const c_uint, n: usize, value: *mut f64) -> Fmi2Status { 0 }"#.to_owned(),
        ),
        (
            "an int where the header has the fmi2Status enum",
            "check_fmi2Terminate",
            r#"#[no_mangle] pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> c_int { 0 }"#.to_owned(),
        ),
        (
            "a u32 where the header has bool",
            "check_fmi3SetDebugLogging",
            r#"#[no_mangle] pub unsafe extern "C" fn fmi3SetDebugLogging(c: Fmi3Instance, on: u32, n: usize, categories: *const *const c_char) -> Fmi3Status { 0 }"#.to_owned(),
        ),
        (
            "a wrong parameter in a macro's expansion",
            "check_fmi3Reset",
            r#"macro_rules! simple { ($name:ident $(, $arg:ident : $ty:ty)*) => {
                #[no_mangle] pub unsafe extern "C" fn $name(c: Fmi3Instance $(, $arg: $ty)*) -> Fmi3Status { 0 }
            }; }
            simple!(fmi3Reset, extra: f64);"#.to_owned(),
        ),
        (
            "a callback with a Boolean too many",
            "check_fmi3InstantiateModelExchange",
            r#"#[no_mangle] pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                name: *const c_char, token: *const c_char, path: *const c_char, visible: Fmi3Boolean,
                logging_on: Fmi3Boolean, environment: *mut c_void,
                log: Option<unsafe extern "C" fn(*mut c_void, Fmi3Status, Fmi3Boolean, *const c_char, *const c_char)>,
            ) -> Fmi3Instance { p() }"#.to_owned(),
        ),
        (
            "a struct field of another type",
            "nextEventTime",
            event_info(&EVENT_INFO.replace("next_event_time: f64", "next_event_time: f32")),
        ),
        (
            "a struct field missing",
            "check_size_fmi2EventInfo",
            event_info(&EVENT_INFO.replace("pub terminate_simulation: Fmi2Boolean,", "")),
        ),
    ] {
        let refused = refusal(&export).unwrap_or_else(|| panic!("{what} compiles: {export}"));
        assert!(
            refused.contains(named),
            "{what}: the compiler does not name {named}:\n{refused}"
        );
    }
}

#[test]
fn a_rust_type_without_a_c_type_in_the_table_is_an_error_naming_it() {
    let text = format!(
        "{ALIASES}\n{}",
        r#"#[no_mangle] pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, t: u128) -> Fmi2Status { 0 }"#
    );
    let error = rust_exports::checker_source(&[("case.rs", &text)]).unwrap_err();
    assert!(
        error.contains("fmi2SetTime") && error.contains("`u128`"),
        "{error}"
    );
}
