//! Which sources the FMU library is built from, and their hash: the library carries it
//! (`dropjump_fmu::BUILD_ID`), and the packager, which computes the same value at its own
//! build, refuses a library built from other sources.

use std::path::{Path, PathBuf};

/// Every file and folder, relative to the repository, whose contents the library is built
/// from: its manifest and build script, its sources, the model descriptions, this crate (the
/// build script's reader) and the physics crate it depends on. What does not exist is skipped.
pub const SOURCES: [&str; 8] = [
    "Cargo.toml",
    "build.rs",
    "src",
    "modelDescription",
    "crates/modeldesc/Cargo.toml",
    "crates/modeldesc/src",
    "crates/physics/Cargo.toml",
    "crates/physics/src",
];

/// What the build id says before its hash.
pub const BUILD_ID_PREFIX: &str = "dropjump-fmu source ";

/// The entries of [`SOURCES`] that exist under `root` (for a build script's
/// `cargo:rerun-if-changed`: naming a missing path would rerun it on every build).
pub fn existing_sources(root: &Path) -> Vec<PathBuf> {
    SOURCES
        .iter()
        .map(|p| root.join(p))
        .filter(|p| p.exists())
        .collect()
}

/// FNV-1a (64 bit) over every file of [`SOURCES`] under `root`, each as its path relative to
/// `root` (with `/`), a 0 byte and its contents, in path order: the same sources give the same
/// value on every platform.
pub fn source_hash(root: &Path) -> std::io::Result<u64> {
    fn walk(path: &Path, files: &mut Vec<PathBuf>) -> std::io::Result<()> {
        if path.is_dir() {
            for entry in std::fs::read_dir(path)? {
                walk(&entry?.path(), files)?;
            }
        } else {
            files.push(path.to_path_buf());
        }
        Ok(())
    }
    let mut files = Vec::new();
    for path in existing_sources(root) {
        walk(&path, &mut files)?;
    }
    files.sort();
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    for path in files {
        let name = path
            .strip_prefix(root)
            .unwrap_or(&path)
            .to_string_lossy()
            .replace('\\', "/");
        for byte in name.bytes().chain([0]).chain(std::fs::read(&path)?) {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    Ok(hash)
}

/// The build id of sources with this hash, as the library carries it.
pub fn build_id(hash: u64) -> String {
    format!("{BUILD_ID_PREFIX}{hash:016x}")
}

/// For a build script: reruns it when a source of the library below `root` changes, and sets
/// `DROPJUMP_BUILD_ID`, the build id of those sources, for the crate it builds.
pub fn emit_build_id(root: &Path) {
    for watched in existing_sources(root) {
        println!("cargo:rerun-if-changed={}", watched.display());
    }
    let hash = source_hash(root).expect("the library's sources are readable");
    println!("cargo:rustc-env=DROPJUMP_BUILD_ID={}", build_id(hash));
}
