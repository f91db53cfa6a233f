//! `dropjump-fmu package` writes the FMUs; `dropjump-fmu dropjump` runs the thesis' drop jump
//! through them.

mod app;

use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: dropjump-fmu package [--out DIR]
       dropjump-fmu dropjump [--step H] [--duration T] [--out DIR] [--set NAME=VALUE ...]";

fn value_of(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .cloned()
}

fn fmu_dir(args: &[String]) -> PathBuf {
    value_of(args, "--fmus")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fmus"))
}

fn run(args: &[String]) -> Result<(), String> {
    match args.first().map(String::as_str) {
        Some("package") => {
            let out = value_of(args, "--out")
                .map(PathBuf::from)
                .unwrap_or_else(|| fmu_dir(args));
            for path in app::package::package_all(&out)? {
                println!("wrote {}", path.display());
            }
            Ok(())
        }
        _ => Err(USAGE.to_string()),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}
