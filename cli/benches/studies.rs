//! The studies' speed targets, in-process through the same master, FMUs and
//! thread pools as the `dropjump-fmu` commands: the physical drop jump to lift-off at
//! h = 1e-4 s (target ≤ 2 ms), the sensitivity study of every parameter in both directions on
//! 2 threads (≤ 0.5 s on 2 cores), and an optimization of ≤ 2000 evaluations (≤ 5 s).

use criterion::{criterion_group, criterion_main, Criterion};
use dropjump_cli::app::master::Fmu;
use dropjump_cli::app::{dropjump, optimize, package, scenario, sensitivity};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

/// FMUs packaged from this build into a folder of the benchmark's own.
fn fmus() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dropjump-bench-{}", std::process::id()));
    package::package_all(&dir).expect("FMUs packaged");
    dir
}

fn physical() -> dropjump::Options {
    scenario::Choices {
        scenario: scenario::Scenario::Physical,
        step: 1e-4,
        ..scenario::Choices::default()
    }
    .options()
}

fn studies(c: &mut Criterion) {
    let dir = fmus();
    let opts = physical();

    // One drop jump on a loaded pair, reset between runs (as the studies run them).
    let (mut leg, mut muscle) = dropjump::load(&dir).unwrap();
    let check = dropjump::run_on(&mut leg, &mut muscle, &opts).unwrap();
    let contact = *check.table.column("time").unwrap().last().unwrap();
    assert!(
        check.stopped.is_none() && contact < 0.35,
        "the physical run lifts off"
    );
    c.bench_function("physical drop jump to lift-off, h=1e-4", |b| {
        b.iter(|| {
            leg.reset().unwrap();
            muscle.reset().unwrap();
            black_box(dropjump::run_on(&mut leg, &mut muscle, &opts).unwrap())
        })
    });
    // The same run recording only what its summary needs, as the studies run it.
    let studies = dropjump::Options {
        record: dropjump::Record::Summary,
        ..opts.clone()
    };
    c.bench_function(
        "physical drop jump to lift-off, h=1e-4, the studies' record",
        |b| {
            b.iter(|| {
                leg.reset().unwrap();
                muscle.reset().unwrap();
                black_box(dropjump::run_on(&mut leg, &mut muscle, &studies).unwrap())
            })
        },
    );
    drop((leg, muscle));

    let parameters = sensitivity::varied().unwrap();
    let (mut leg, mut muscle) = dropjump::load(&dir).unwrap();
    let base = dropjump::values_after_settings(&mut leg, &mut muscle, &opts, &parameters).unwrap();
    drop((leg, muscle));
    let cases = sensitivity::cases(&parameters, &base, 0.1);
    let mut group = c.benchmark_group("studies");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function(
        format!("sensitivity, physical, {} runs on 2 threads", cases.len()),
        |b| b.iter(|| black_box(sensitivity::run(&dir, &opts, &cases, 2, &|| {}).unwrap())),
    );
    let budget = 2000;
    group.measurement_time(Duration::from_secs(40));
    group.bench_function(
        format!(
            "optimize, physical, {} evaluations",
            optimize::evaluations(budget)
        ),
        |b| {
            b.iter(|| {
                black_box(
                    optimize::optimize(&dir, &opts, Some(scenario::RANGES), budget, 1, &|| {})
                        .unwrap(),
                )
            })
        },
    );
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, studies);
criterion_main!(benches);
