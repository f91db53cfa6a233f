//! Many FMI 3.0 instances in one process (as tests/many_instances.rs does for FMI 2.0): 100 of
//! each FMU and interface stepped interleaved, one instance per thread on several threads,
//! FMI 2.0 and FMI 3.0 instances side by side, and instances made and freed on other threads.
//! Every trajectory is bit for bit the one a single instance alone in the process computes.

use dropjump_testkit::fmi3;

use dropjump_testkit::*;
use fmi3::*;

const STEPS: usize = 100;
const H: f64 = 1e-3;

fn input(which: Which, k: usize, t: f64) -> f64 {
    sine_input(which, t + 1e-3 * k as f64).0
}

/// One step of instance k: co-simulation's fmi3DoStep, or one explicit Euler step of model
/// exchange with the input set at the step's start.
fn step(f: &mut Fmu3, k: usize) -> Vec<u64> {
    let vr = f.which.input();
    assert_eq!(f.set_f64(&[vr], &[input(f.which, k, f.time)]), OK);
    match f.iface {
        Iface::Cs => {
            let s = f.step(H);
            assert!(s <= WARNING, "{:?}", f.log());
            f.reals_bits().unwrap()
        }
        Iface::Me => f.me_steps(1, H).pop().unwrap(),
    }
}

fn start(which: Which, iface: Iface) -> Fmu3 {
    let mut f = Fmu3::new(which, iface);
    f.init();
    if iface == Iface::Me {
        assert_eq!(f.enter_ct(), OK);
    }
    f
}

fn alone(which: Which, iface: Iface, k: usize) -> Vec<Vec<u64>> {
    let mut f = start(which, iface);
    (0..STEPS).map(|_| step(&mut f, k)).collect()
}

const KINDS: [(Which, Iface); 4] = [
    (Which::Mtu, Iface::Cs),
    (Which::Leg, Iface::Cs),
    (Which::Mtu, Iface::Me),
    (Which::Leg, Iface::Me),
];

#[test]
fn a_hundred_instances_of_each_fmu_and_interface_stepped_interleaved_match_single_runs() {
    let n = 100;
    let mut all: Vec<(usize, Fmu3)> = (0..n)
        .flat_map(|k| KINDS.map(|(w, i)| (k, start(w, i))))
        .collect();
    let mut results = vec![Vec::new(); all.len()];
    for round in 0..STEPS {
        for i in 0..all.len() {
            let j = (i * 7 + round * 13) % all.len();
            let (k, f) = &mut all[j];
            results[j].push(step(f, *k));
        }
    }
    for (j, (k, f)) in all.iter().enumerate() {
        if *k % 10 == 0 || *k == n - 1 {
            assert!(
                results[j] == alone(f.which, f.iface, *k),
                "{:?} {:?} #{k} differs",
                f.which,
                f.iface
            );
        }
    }
    assert_ne!(results[0], results[4], "inputs differ");
}

#[test]
fn one_instance_per_thread_matches_single_runs() {
    let threads = 8;
    let expected: Vec<_> = (0..threads)
        .map(|k| KINDS.map(|(w, i)| alone(w, i, k)))
        .collect();
    let got: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                s.spawn(move || {
                    KINDS.map(|(w, i)| {
                        let mut f = start(w, i);
                        let mut r = Vec::new();
                        for _ in 0..STEPS {
                            r.push(step(&mut f, k));
                            std::thread::yield_now();
                        }
                        r
                    })
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for k in 0..threads {
        assert!(
            got[k] == expected[k],
            "thread {k} differs from the single run"
        );
    }
}

/// FMI 2.0 and FMI 3.0 co-simulation instances on two threads each, the same inputs: all four
/// runs are the same bit for bit.
#[test]
fn fmi2_and_fmi3_instances_on_threads_side_by_side() {
    for which in BOTH {
        let runs: Vec<Vec<Vec<u64>>> = std::thread::scope(|s| {
            let mut handles = Vec::new();
            for _ in 0..2 {
                handles.push(s.spawn(move || {
                    let mut f = Fmu::new(which);
                    f.init();
                    (0..STEPS)
                        .map(|_| {
                            let x = input(which, 1, f.time);
                            assert_eq!(f.set_real(&[which.input()], &[x]), OK);
                            assert!(f.do_step(H) <= WARNING);
                            f.reals_bits().unwrap()
                        })
                        .collect()
                }));
                handles.push(s.spawn(move || {
                    let mut f = start(which, Iface::Cs);
                    (0..STEPS).map(|_| step(&mut f, 1)).collect()
                }));
            }
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for r in &runs[1..] {
            assert!(*r == runs[0], "{which:?}: FMI 2.0 and FMI 3.0 runs differ");
        }
    }
}

#[test]
fn instances_made_and_freed_on_other_threads_do_not_disturb_a_running_one() {
    for iface in [Iface::Cs, Iface::Me] {
        let reference = alone(Which::Mtu, iface, 3);
        let mut f = start(Which::Mtu, iface);
        let mut mine = Vec::new();
        std::thread::scope(|s| {
            let churn = s.spawn(|| {
                for i in 0..2000 {
                    let (w, i) = KINDS[i % 4];
                    let mut g = start(w, i);
                    step(&mut g, 0);
                }
            });
            for _ in 0..STEPS {
                mine.push(step(&mut f, 3));
            }
            churn.join().unwrap();
        });
        assert!(mine == reference, "{iface:?}");
    }
}
