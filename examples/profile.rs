//! The benchmarks' workloads once each, for instruction counts:
//! `valgrind --tool=callgrind target/release/examples/profile mt|jump4|jump3`, or
//! `perf record target/release/examples/profile jump4 500` for where the cycles go.

use dropjump_testkit::workloads;

use dropjump_fmu::ffi::fmi2::*;
use std::hint::black_box;
use workloads::{drop_jump, started_muscle};

/// 10 000 MT steps at h = 1e-4 with a constant input rate, as the benchmark does.
#[inline(never)]
fn muscle_steps(n: usize) {
    let m = started_muscle();
    let mut t = 0.0;
    for _ in 0..n {
        assert_eq!(unsafe { fmi2DoStep(m, t, 1e-4, 1) }, 0);
        t += 1e-4;
    }
    unsafe { fmi2FreeInstance(m) };
}

fn main() {
    // A second argument repeats the workload, for sampling profilers.
    let repeat: usize = std::env::args()
        .nth(2)
        .map_or(1, |n| n.parse().expect("repeat count"));
    for _ in 0..repeat {
        match std::env::args().nth(1).as_deref() {
            Some("mt") => muscle_steps(10_000),
            Some("jump4") => println!("{}", black_box(drop_jump(2200, 1e-4)).to_degrees()),
            Some("jump3") => println!("{}", black_box(drop_jump(220, 1e-3)).to_degrees()),
            _ => eprintln!("usage: profile mt|jump4|jump3 [repeat]"),
        }
    }
}
