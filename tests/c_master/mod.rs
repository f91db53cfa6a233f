//! Building and running the C programs of tests/c against this library's shared object.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

/// The directory of the shared object `cargo test` built beside this test's executable.
pub fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's own path");
    let dir = exe.parent().expect("target/<profile>/deps").to_path_buf();
    assert!(
        dir.join("libdropjump_fmu.so").is_file(),
        "no libdropjump_fmu.so in {}",
        dir.display()
    );
    dir
}

pub fn c_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("c")
}

/// Compiles tests/c/`name`.c with the vendored FMI headers, `-Wall -Werror`, and links it
/// against the library; the executable's path. Once per test process: the tests of one
/// file run in parallel and share the executable.
pub fn build_c_master(name: &str) -> PathBuf {
    static BUILT: Mutex<Vec<(String, PathBuf)>> = Mutex::new(Vec::new());
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, exe)) = built.iter().find(|(n, _)| n == name) {
        return exe.clone();
    }
    let exe = compile(name);
    built.push((name.to_owned(), exe.clone()));
    exe
}

fn compile(name: &str) -> PathBuf {
    let lib = library_dir();
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let status = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-g", "-O1"])
        .arg("-I")
        .arg(c_dir().join("headers"))
        .arg(c_dir().join(format!("{name}.c")))
        .arg("-o")
        .arg(&out)
        .arg(format!("-L{}", lib.display()))
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .arg("-ldropjump_fmu")
        .status()
        .expect("cc runs");
    assert!(status.success(), "cc failed on tests/c/{name}.c");
    out
}

fn valgrind() -> Option<&'static str> {
    ["/usr/bin/valgrind", "/usr/local/bin/valgrind"]
        .into_iter()
        .find(|p| Path::new(p).is_file())
}

/// Runs a C master (under valgrind where it is installed: an invalid access or memory lost
/// for good is an error) and returns its standard output; panics if it fails.
pub fn run_c_master(exe: &Path, args: &[&str]) -> String {
    let output = match valgrind() {
        Some(v) => Command::new(v)
            .args([
                "-q",
                "--error-exitcode=99",
                "--leak-check=full",
                "--errors-for-leak-kinds=definite",
            ])
            .arg(exe)
            .args(args)
            .output(),
        None => Command::new(exe).args(args).output(),
    }
    .expect("the master runs");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "{} {args:?} failed ({}):\n{stdout}\n{}",
        exe.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}
