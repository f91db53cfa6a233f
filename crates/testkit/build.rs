//! Compiles the tests' C-variadic FMI 2.0 logger (c/variadic_logger.c). Under Miri, which
//! runs no C, src/logger.rs defines the same logger in Rust (nightly's `c_variadic`).
fn main() {
    println!("cargo:rerun-if-changed=c/variadic_logger.c");
    cc::Build::new()
        .file("c/variadic_logger.c")
        .warnings(true)
        .compile("dropjump_testkit_logger");
}
