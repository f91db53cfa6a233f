//! Writes `fmus/<modelIdentifier>.fmu` (FMI 2.0) and `fmus/fmi3/<modelIdentifier>.fmu`
//! (FMI 3.0): model description, the shared library, documentation. The one library exports
//! the fmi2 and the fmi3 functions, so both FMUs of a model carry the same binaries.
//! The archive is byte-for-byte reproducible: fixed order, fixed timestamps and permissions.

use quick_xml::events::Event;
use quick_xml::Reader;
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// One FMU to package: its model descriptions and hand-written documentation.
pub struct FmuSource {
    pub identifier: &'static str,
    /// FMI 2.0, `modelDescription/<identifier>.xml`.
    pub model_description: &'static str,
    /// FMI 3.0, derived from the FMI 2.0 one.
    pub model_description_fmi3: &'static str,
    pub documentation: &'static str,
}

/// The FMI version of an FMU to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi {
    V2,
    V3,
}

impl Fmi {
    pub const ALL: [Fmi; 2] = [Fmi::V2, Fmi::V3];

    pub fn model_description(self, src: &FmuSource) -> &'static str {
        match self {
            Fmi::V2 => src.model_description,
            Fmi::V3 => src.model_description_fmi3,
        }
    }

    /// Where the FMUs of this version go: `out` itself (FMI 2.0) or `out/fmi3`.
    pub fn dir(self, out: &Path) -> PathBuf {
        match self {
            Fmi::V2 => out.to_path_buf(),
            Fmi::V3 => out.join("fmi3"),
        }
    }

    /// The folder under `binaries/` (FMI 2.0 §2.3; FMI 3.0 §2.5.1.4.1, platform tuples).
    pub fn platform_dir(self, platform: &Platform) -> &'static str {
        match self {
            Fmi::V2 => platform.name,
            Fmi::V3 => platform.fmi3_name,
        }
    }
}

/// The FMUs to package: each FMI 2.0 description as written, its FMI 3.0 one as
/// `dropjump-modeldesc` derives it (cli/build.rs).
pub fn sources() -> Vec<FmuSource> {
    vec![
        FmuSource {
            identifier: "MusculotendonUnit",
            model_description: include_str!("../../../modelDescription/MusculotendonUnit.xml"),
            model_description_fmi3: include_str!(concat!(
                env!("OUT_DIR"),
                "/MusculotendonUnit.fmi3.xml"
            )),
            documentation: include_str!("../../../docs/fmu/MusculotendonUnit.html"),
        },
        FmuSource {
            identifier: "FootShank",
            model_description: include_str!("../../../modelDescription/FootShank.xml"),
            model_description_fmi3: include_str!(concat!(env!("OUT_DIR"), "/FootShank.fmi3.xml")),
            documentation: include_str!("../../../docs/fmu/FootShank.html"),
        },
    ]
}

/// The build id a library of the sources this packager was built from carries
/// (`dropjump_fmu::BUILD_ID`), computed by cli/build.rs without the library.
pub const BUILD_ID: &str = env!("DROPJUMP_BUILD_ID");

/// A platform an FMU carries a binary for (FMI 2.0 §2.3: `binaries/<platform>/<id>.<ext>`).
/// The packager runs on Linux x86-64: linux64 is the host's build, the others cross builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform {
    /// The folder under `binaries/` of an FMI 2.0 FMU.
    pub name: &'static str,
    /// The folder under `binaries/` of an FMI 3.0 FMU (its platform tuple).
    pub fmi3_name: &'static str,
    /// What cargo calls the built library.
    pub library: &'static str,
    /// The extension of `<modelIdentifier>.<ext>` inside the FMU.
    pub extension: &'static str,
    /// How to build it from the host; `None` for the host itself.
    pub cross: Option<Cross>,
}

/// A cross build: the Rust target, its linker, and how to install both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cross {
    pub target: &'static str,
    pub linker: &'static str,
    pub install: &'static str,
}

pub const LINUX64: Platform = Platform {
    name: "linux64",
    fmi3_name: "x86_64-linux",
    library: "libdropjump_fmu.so",
    extension: "so",
    cross: None,
};

pub const WIN64: Platform = Platform {
    name: "win64",
    fmi3_name: "x86_64-windows",
    library: "dropjump_fmu.dll",
    extension: "dll",
    cross: Some(Cross {
        target: "x86_64-pc-windows-gnu",
        // rustc's default linker for this target on a non-Windows host.
        linker: "x86_64-w64-mingw32-gcc",
        install: "`rustup target add x86_64-pc-windows-gnu` and `apt-get install gcc-mingw-w64-x86-64`, or `bash scripts/setup.sh`",
    }),
};

/// Every platform the packager knows, host first.
pub const PLATFORMS: [Platform; 2] = [LINUX64, WIN64];

/// The libraries to pack, and why any platform is left out.
pub struct Libraries {
    pub found: Vec<(Platform, PathBuf)>,
    pub skipped: Vec<(Platform, String)>,
}

/// The repository this binary was built from, if it is still there (not for an installed
/// binary, whose build directory is gone).
fn source_checkout() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()?
        .to_path_buf();
    (root.join("Cargo.toml").is_file() && root.join("src/lib.rs").is_file()).then_some(root)
}

/// Why a cross build cannot be made here, if it cannot: a missing Rust target or linker.
fn missing_toolchain(cross: &Cross) -> Option<String> {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let libdir = std::process::Command::new(&rustc)
        .args(["--print", "target-libdir", "--target", cross.target])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
    let has_std = libdir.is_some_and(|d| {
        std::fs::read_dir(d).is_ok_and(|mut entries| {
            entries.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().starts_with("libstd-")))
        })
    });
    if !has_std {
        return Some(format!("the Rust target {} is not installed", cross.target));
    }
    let runs = std::process::Command::new(cross.linker)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    (!runs).then(|| format!("its linker {} is not installed", cross.linker))
}

/// Builds the library for every platform whose toolchain is present, from the checkout this
/// binary was built from, into the target directory this binary runs from and with its
/// profile; `cargo` holds the build lock only while it builds, so this works under `cargo run`
/// and `cargo test`. An installed binary without its sources packs the libraries beside it.
pub fn libraries() -> Result<Libraries, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let exe_dir = exe.parent().ok_or("no directory for the executable")?;
    let mut libraries = Libraries {
        found: Vec::new(),
        skipped: Vec::new(),
    };
    let checkout = source_checkout();
    for platform in PLATFORMS {
        let Some(root) = &checkout else {
            let beside = exe_dir.join(platform.library);
            if beside.is_file() {
                libraries.found.push((platform, beside));
            } else {
                libraries.skipped.push((
                    platform,
                    format!(
                        "no source checkout to build it from, and no {} beside {}",
                        platform.library,
                        exe.display()
                    ),
                ));
            }
            continue;
        };
        if let Some(cross) = &platform.cross {
            if let Some(why) = missing_toolchain(cross) {
                let why = format!("{why} (install: {})", cross.install);
                libraries.skipped.push((platform, why));
                continue;
            }
        }
        // target/<profile>/ holds this binary (a benchmark, test or example of the library
        // target/<profile>/deps/ or examples/); a cross build goes to target/<triple>/<profile>/.
        let profile_dir = match exe_dir.file_name().and_then(|n| n.to_str()) {
            Some("deps" | "examples") => exe_dir.parent().ok_or("no profile directory")?,
            _ => exe_dir,
        };
        let profile = profile_dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("");
        let target_dir = profile_dir.parent().ok_or("no target directory")?;
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut build = std::process::Command::new(cargo);
        build
            .args([
                "build",
                "--quiet",
                "-p",
                "dropjump-fmu",
                "--lib",
                "--manifest-path",
            ])
            .arg(root.join("Cargo.toml"))
            .arg("--target-dir")
            .arg(target_dir);
        if profile == "release" {
            build.arg("--release");
        }
        let mut out_dir = target_dir.to_path_buf();
        if let Some(cross) = platform.cross {
            build.args(["--target", cross.target]);
            out_dir.push(cross.target);
        }
        out_dir.push(if profile == "release" {
            "release"
        } else {
            "debug"
        });
        let status = build
            .status()
            .map_err(|e| format!("cargo build for {}: {e}", platform.name))?;
        if !status.success() {
            return Err(format!(
                "cargo build of the library for {} failed",
                platform.name
            ));
        }
        libraries
            .found
            .push((platform, out_dir.join(platform.library)));
    }
    if !libraries.found.iter().any(|(p, _)| *p == LINUX64) {
        let why = libraries
            .skipped
            .iter()
            .map(|(p, why)| format!("{}: {why}", p.name));
        return Err(format!(
            "no linux64 library to pack ({})",
            why.collect::<Vec<_>>().join("; ")
        ));
    }
    Ok(libraries)
}

/// Refuses a library that was not built from the sources this packager was built from (its
/// model descriptions would not be the library's): both carry [`BUILD_ID`].
pub fn check_build(library: &Path, binary: &[u8]) -> Result<(), String> {
    let ours = BUILD_ID.as_bytes();
    let prefix = &ours[..ours.len() - 16];
    let theirs = binary
        .windows(ours.len())
        .find(|w| w.starts_with(prefix))
        .map(|w| String::from_utf8_lossy(&w[prefix.len()..]).into_owned());
    match theirs {
        Some(id) if id.as_bytes() == &ours[prefix.len()..] => Ok(()),
        found => Err(format!(
            "{} was built from other sources ({}) than this packager ({}): rebuild both with `cargo build --release` (and `--target x86_64-pc-windows-gnu` for win64), or run `cargo run --release -- package`",
            library.display(),
            found.unwrap_or_else(|| "no build id".into()),
            &BUILD_ID[prefix.len()..]
        )),
    }
}

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The variable table of index.html, read from the model description itself (FMI 2.0: a
/// `<ScalarVariable>` and its type element; FMI 3.0: one element per variable).
fn variable_table(xml: &str) -> Result<String, String> {
    let mut reader = Reader::from_str(xml);
    let mut rows = String::new();
    let mut row: Vec<String> = Vec::new();
    let mut in_variables = false;
    let mut fmi3 = false;
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Start(e) | Event::Empty(e) => {
                let get = |k: &str| {
                    e.attributes()
                        .flatten()
                        .find(|a| a.key.as_ref() == k)
                        .and_then(|a| {
                            a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                                .ok()
                                .map(|v| v.into_owned())
                        })
                        .unwrap_or_default()
                };
                let variable_element = fmi3 && in_variables;
                match e.name().as_ref() {
                    "fmiModelDescription" => fmi3 = get("fmiVersion").starts_with('3'),
                    "ModelVariables" => in_variables = true,
                    _ if variable_element => {
                        rows += &format!(
                            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                            escape(&get("name")), get("valueReference"), get("causality"), get("variability"), escape(&get("unit")), escape(&get("start")), escape(&get("description"))
                        );
                    }
                    "ScalarVariable" => {
                        row = vec![
                            get("name"),
                            get("valueReference"),
                            get("causality"),
                            get("variability"),
                            get("description"),
                        ];
                    }
                    "Real" | "Integer" | "Enumeration" | "Boolean" if !row.is_empty() => {
                        let unit = get("unit");
                        let start = get("start");
                        let [name, vr, causality, variability, description] =
                            std::mem::take(&mut row).try_into().unwrap();
                        rows += &format!(
                            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                            escape(&name), vr, causality, variability, escape(&unit), escape(&start), escape(&description)
                        );
                    }
                    _ => {}
                }
            }
            Event::End(e) if e.name().as_ref() == "ModelVariables" => in_variables = false,
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(format!(
        "<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>description</th></tr>\n{rows}</table>\n"
    ))
}

/// What the FMI 3.0 FMU's documentation says before the hand-written one (which speaks of
/// the FMI 2.0 functions).
const FMI3_NOTE: &str = "<p><strong>FMI 3.0.</strong> This FMU is the FMI 3.0 (co-simulation and model exchange) version of the FMI 2.0 FMU of the same name: the same model, the same library, the same variables and value references. Where the text below names an fmi2 function, the fmi3 one of the same role applies. FMI 3.0 has no fmi2SetRealInputDerivatives: the first derivative of each input a step extrapolates is an input variable of its own, <code>der(&lt;input&gt;)</code> (below, after the FMI 2.0 variables), set with fmi3SetFloat64. Enumerations are read and set with fmi3GetInt64/fmi3SetInt64, Integers with fmi3GetInt32/fmi3SetInt32.</p>\n";

fn index_html(src: &FmuSource, fmi: Fmi) -> Result<String, String> {
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{id}</title>\n<style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:2px 6px;vertical-align:top}}</style></head><body>\n<h1>{id}</h1>\n{note}{doc}\n{table}</body></html>\n",
        id = src.identifier,
        note = if fmi == Fmi::V3 { FMI3_NOTE } else { "" },
        doc = src.documentation,
        table = variable_table(fmi.model_description(src))?
    ))
}

/// One file of a reproducible zip archive.
pub struct ZipEntry {
    pub name: String,
    pub data: Vec<u8>,
    pub method: CompressionMethod,
}

impl ZipEntry {
    pub fn deflated(name: String, data: Vec<u8>) -> Self {
        ZipEntry {
            name,
            data,
            method: CompressionMethod::Deflated,
        }
    }
    pub fn stored(name: String, data: Vec<u8>) -> Self {
        ZipEntry {
            name,
            data,
            method: CompressionMethod::Stored,
        }
    }
}

/// Writes `entries` in their order, with fixed timestamps and permissions, so the same
/// entries always give the same bytes. The archive is written beside `path` and renamed onto
/// it, so a master reading the old one meanwhile never sees half a file.
pub fn write_zip(path: &Path, entries: &[ZipEntry]) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("archive");
    let partial = path.with_file_name(format!(".{name}.{}.partial", std::process::id()));
    let written = (|| {
        let file = std::fs::File::create(&partial).map_err(|e| e.to_string())?;
        let mut zip = ZipWriter::new(file);
        for entry in entries {
            let options = SimpleFileOptions::default()
                .compression_method(entry.method)
                .last_modified_time(DateTime::default())
                .unix_permissions(0o644);
            zip.start_file(entry.name.as_str(), options)
                .map_err(|e| e.to_string())?;
            zip.write_all(&entry.data).map_err(|e| e.to_string())?;
        }
        zip.finish().map_err(|e| e.to_string())?;
        std::fs::rename(&partial, path).map_err(|e| e.to_string())
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written.map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes the FMU of FMI version `fmi` into `fmi.dir(out_dir)` with one binary per platform
/// (`binaries` as (platform, library bytes), each already checked) and returns its path.
pub fn write_fmu(
    src: &FmuSource,
    fmi: Fmi,
    binaries: &[(Platform, Vec<u8>)],
    out_dir: &Path,
) -> Result<PathBuf, String> {
    let path = fmi.dir(out_dir).join(format!("{}.fmu", src.identifier));
    let mut entries = vec![ZipEntry::deflated(
        "modelDescription.xml".into(),
        fmi.model_description(src).as_bytes().to_vec(),
    )];
    for (platform, binary) in binaries {
        entries.push(ZipEntry::deflated(
            format!(
                "binaries/{}/{}.{}",
                fmi.platform_dir(platform),
                src.identifier,
                platform.extension
            ),
            binary.clone(),
        ));
    }
    entries.push(ZipEntry::deflated(
        "documentation/index.html".into(),
        index_html(src, fmi)?.into_bytes(),
    ));
    write_zip(&path, &entries)?;
    Ok(path)
}

/// What `package_all` wrote, and which platforms it left out and why.
pub struct Packaged {
    pub written: Vec<PathBuf>,
    pub skipped: Vec<(Platform, String)>,
}

/// Builds the libraries (see [`libraries`]), packages every FMU into `out_dir` (FMI 2.0) and
/// `out_dir/fmi3` (FMI 3.0), then the drop jump's SSP (`DropJump.ssp`) holding the FMI 2.0 ones.
pub fn package_all(out_dir: &Path) -> Result<Packaged, String> {
    let libraries = libraries()?;
    let mut binaries = Vec::new();
    for (platform, library) in &libraries.found {
        let binary = std::fs::read(library).map_err(|e| format!("{}: {e}", library.display()))?;
        check_build(library, &binary)?;
        binaries.push((*platform, binary));
    }
    let sources = sources();
    let mut written = Vec::new();
    let mut fmus = std::collections::BTreeMap::new();
    for s in &sources {
        for fmi in Fmi::ALL {
            let path = write_fmu(s, fmi, &binaries, out_dir)?;
            if fmi == Fmi::V2 {
                fmus.insert(s.identifier.to_string(), path.clone());
            }
            written.push(path);
        }
    }
    let descriptions: Vec<(&str, &str)> = sources
        .iter()
        .map(|s| (s.identifier, s.model_description))
        .collect();
    written.push(super::ssp::write_ssp(&descriptions, &fmus, out_dir)?);
    Ok(Packaged {
        written,
        skipped: libraries.skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn library_with(id: &str) -> Vec<u8> {
        let mut bytes = b"\x7fELF some code ".to_vec();
        bytes.extend_from_slice(id.as_bytes());
        bytes.extend_from_slice(b"\0more data");
        bytes
    }

    #[test]
    fn a_library_of_these_sources_is_packed() {
        let lib = library_with(BUILD_ID);
        assert_eq!(check_build(Path::new("lib.so"), &lib), Ok(()));
    }

    #[test]
    fn a_library_of_other_sources_or_without_an_id_is_refused_with_both_ids() {
        let ours = BUILD_ID;
        let other = format!("{}{}", &ours[..ours.len() - 16], "0123456789abcdef");
        assert_ne!(other, ours);
        let refused = check_build(Path::new("old.dll"), &library_with(&other)).unwrap_err();
        assert!(refused.contains("old.dll") && refused.contains("0123456789abcdef"));
        assert!(refused.contains(&ours[ours.len() - 16..]), "{refused}");
        let refused = check_build(Path::new("x.so"), b"no id at all").unwrap_err();
        assert!(refused.contains("no build id"), "{refused}");
    }

    #[test]
    fn the_build_id_is_a_hash_of_the_sources() {
        let (prefix, hash) = BUILD_ID.split_at(BUILD_ID.len() - 16);
        assert_eq!(prefix, "dropjump-fmu source ");
        assert!(hash.bytes().all(|b| b.is_ascii_hexdigit()), "{hash}");
    }
}
