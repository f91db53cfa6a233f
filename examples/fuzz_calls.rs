//! The fuzzer of crates/testkit/src/fuzz.rs: random sequences of FMI 2.0 calls into both FMUs.
//!
//!     cargo run --release --example fuzz_calls -- --seconds 60          # what CI runs
//!     cargo run --release --example fuzz_calls -- --seconds 3600 --save # longer; keeps new inputs
//!     cargo run --release --example fuzz_calls -- fuzz/crashes/FILE      # replays inputs
//!
//! It starts from the corpus in fuzz/corpus, mutates its inputs (bit flips, byte changes,
//! insertions, deletions, splices, repeats) and keeps, in memory, each input that reaches a
//! new (model, call, status, phase, detail) combination; `--save` writes those to
//! fuzz/corpus. An input that breaks a property is written to fuzz/crashes/ and the run
//! fails. Each input is written to target/fuzz-current-input before it runs, so an abort
//! leaves it behind.

use dropjump_testkit::fuzz::{install_panic_hook, run, Coverage};
use dropjump_testkit::Rng;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn hash(data: &[u8]) -> String {
    format!("{:016x}", dropjump_testkit::fnv1a(data))
}

fn mutate(rng: &mut Rng, corpus: &[Vec<u8>]) -> Vec<u8> {
    let mut d = corpus[rng.below(corpus.len())].clone();
    for _ in 0..1 + rng.below(6) {
        let n = d.len().max(1);
        match rng.below(7) {
            0 if !d.is_empty() => {
                let i = rng.below(n);
                d[i] ^= 1 << rng.below(8);
            }
            1 if !d.is_empty() => {
                let i = rng.below(n);
                d[i] = rng.next() as u8;
            }
            2 => {
                let i = rng.below(d.len() + 1);
                let k = 1 + rng.below(16);
                let bytes: Vec<u8> = (0..k).map(|_| rng.next() as u8).collect();
                d.splice(i..i, bytes);
            }
            3 if d.len() > 2 => {
                let i = rng.below(d.len());
                let k = (1 + rng.below(16)).min(d.len() - i);
                d.drain(i..i + k);
            }
            4 => {
                let other = &corpus[rng.below(corpus.len())];
                if !other.is_empty() {
                    let a = rng.below(other.len());
                    let b = a + rng.below(other.len() - a) + 1;
                    let i = rng.below(d.len() + 1);
                    d.splice(i..i, other[a..b].iter().copied());
                }
            }
            5 => d.extend((0..1 + rng.below(32)).map(|_| rng.next() as u8)),
            _ => {
                // Repeat a chunk: many steps in a row.
                if d.len() > 4 {
                    let a = rng.below(d.len() - 4);
                    let chunk = d[a..a + 4 + rng.below((d.len() - a - 4).min(12) + 1)].to_vec();
                    for _ in 0..rng.below(20) {
                        d.extend_from_slice(&chunk);
                    }
                }
            }
        }
    }
    d.truncate(4096);
    d
}

fn read_dir(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
        .into_iter()
        .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
        .collect()
}

fn main() {
    install_panic_hook();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].clone())
    };
    let seconds: f64 = value("--seconds").map_or(60.0, |s| s.parse().unwrap());
    let seed: u64 = value("--seed").map_or_else(
        || {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
                | 1
        },
        |s| s.parse().unwrap(),
    );
    let corpus_dir = PathBuf::from(value("--corpus").unwrap_or("fuzz/corpus".into()));
    let save = args.iter().any(|a| a == "--save");
    let files: Vec<&String> = args
        .iter()
        .enumerate()
        .filter(|(i, a)| {
            !a.starts_with("--")
                && (*i == 0 || !matches!(args[i - 1].as_str(), "--seconds" | "--seed" | "--corpus"))
        })
        .map(|(_, a)| a)
        .collect();
    let mut coverage = Coverage::new();
    if !files.is_empty() {
        let mut failed = false;
        for f in files {
            let data = std::fs::read(f).unwrap();
            match run(&data, &mut coverage) {
                Ok(()) => println!("{f}: ok"),
                Err(e) => {
                    println!("{f}: FAILED: {e}");
                    failed = true;
                }
            }
        }
        if args.iter().any(|a| a == "--coverage") {
            println!("(model, call, status, past initialization): {coverage:?}");
        }
        std::process::exit(failed as i32);
    }

    let current = PathBuf::from("target/fuzz-current-input");
    let mut corpus: Vec<Vec<u8>> = read_dir(&corpus_dir).into_iter().map(|(_, d)| d).collect();
    for d in &corpus {
        if let Err(e) = run(d, &mut coverage) {
            fail(d, &e);
        }
    }
    if corpus.is_empty() {
        corpus.push(Vec::new());
    }
    let initial = corpus.len();
    let mut rng = Rng(seed);
    let start = Instant::now();
    let mut executions = 0u64;
    let mut calls_bytes = 0u64;
    while start.elapsed() < Duration::from_secs_f64(seconds) {
        let d = mutate(&mut rng, &corpus);
        let _ = std::fs::write(&current, &d);
        let before = coverage.len();
        if let Err(e) = run(&d, &mut coverage) {
            fail(&d, &e);
        }
        executions += 1;
        calls_bytes += d.len() as u64;
        if coverage.len() > before {
            if save {
                std::fs::create_dir_all(&corpus_dir).unwrap();
                std::fs::write(corpus_dir.join(hash(&d)), &d).unwrap();
            }
            corpus.push(d);
        }
    }
    let _ = std::fs::remove_file(&current);
    println!(
        "fuzz_calls (seed {seed}): {executions} inputs ({:.0}/s, {:.0} bytes on average) in {:.0} s, \
         no property broken; corpus {initial} -> {} inputs, {} (model, call, status, phase, detail) combinations reached",
        executions as f64 / start.elapsed().as_secs_f64(),
        calls_bytes as f64 / executions.max(1) as f64,
        start.elapsed().as_secs_f64(),
        corpus.len(),
        coverage.len()
    );
}

fn fail(data: &[u8], why: &str) -> ! {
    let dir = PathBuf::from("fuzz/crashes");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("crash-{}", hash(data)));
    std::fs::write(&path, data).unwrap();
    eprintln!("fuzz_calls: {why}\ninput written to {} (replay: cargo run --release --example fuzz_calls -- {})", path.display(), path.display());
    std::process::exit(1);
}
