//! The driver of the hostile-caller suites with one process per case (harness = false): the
//! binary lists its cases, re-executes itself with `--case NAME` for each, on a few worker
//! threads, and reports every failure. A crash, abort or hang-up of one case is that case's
//! failure only.
//!
//! `known` lists cases that fail for a reported reason not yet fixed in src/ (a finding, not a
//! weakened test): they still run, their failure is printed and does not fail the suite, and
//! one that passes fails it until it is removed from the list.

use std::process::Command;

pub fn main(
    title: &str,
    case_names: fn() -> Vec<String>,
    run_case: fn(&str),
    known: &[(&str, &str)],
) {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--case") {
        run_case(&args[i + 1]);
        return;
    }
    // Filters as libtest takes them; flags (and the values of those that take one) skipped.
    let takes_value = [
        "--test-threads",
        "--skip",
        "--color",
        "--format",
        "-Z",
        "--logfile",
    ];
    let filter: Vec<&String> = args[1..]
        .iter()
        .enumerate()
        .filter(|&(i, a)| {
            !a.starts_with('-') && (i == 0 || !takes_value.contains(&args[i].as_str()))
        })
        .map(|(_, a)| a)
        .collect();
    let all = case_names();
    {
        let mut seen = std::collections::HashSet::new();
        for n in &all {
            assert!(seen.insert(n), "case {n} is listed twice");
        }
        for (k, _) in known {
            assert!(
                all.iter().any(|n| n == k),
                "known failure {k} is not a case"
            );
        }
    }
    let names: Vec<String> = all
        .into_iter()
        .filter(|n| filter.is_empty() || filter.iter().any(|f| n.contains(f.as_str())))
        .collect();
    if args.iter().any(|a| a == "--list") {
        for n in &names {
            println!("{n}: test");
        }
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let workers = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .min(4);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    let known_seen = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(name) = names.get(k) else { break };
                let out = Command::new(&exe)
                    .args(["--case", name])
                    .env("RUST_BACKTRACE", "0")
                    .output()
                    .unwrap();
                let finding = known.iter().find(|k| k.0 == name.as_str());
                let why = format!(
                    "{name}: {}\n{}",
                    out.status,
                    String::from_utf8_lossy(&out.stderr).trim_end()
                );
                match (out.status.success(), finding) {
                    (true, None) => {}
                    (false, None) => failures.lock().unwrap().push(why),
                    (false, Some((_, finding))) => known_seen
                        .lock()
                        .unwrap()
                        .push(format!("{name}: {finding}")),
                    (true, Some(_)) => failures.lock().unwrap().push(format!(
                        "{name} passes now: remove it from the known failures"
                    )),
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let mut known_seen = known_seen.into_inner().unwrap();
    known_seen.sort();
    for f in &failures {
        eprintln!("FAILED {f}\n");
    }
    for k in &known_seen {
        println!("known failure {k}");
    }
    println!(
        "{title}: {} cases, each in its own process: {} passed, {} failed, {} known failures",
        names.len(),
        names.len() - failures.len() - known_seen.len(),
        failures.len(),
        known_seen.len()
    );
    if !failures.is_empty() {
        std::process::exit(1);
    }
}
