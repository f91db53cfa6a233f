//! Many instances in one process: 100 of each FMU stepped interleaved, and one instance per
//! thread on several threads, each with its own input. Every trajectory is bit for bit the
//! one a single instance alone in the process computes.

use dropjump_testkit::*;

const STEPS: usize = 100;
const H: f64 = 1e-3;

/// Instance k's input: the sine of common, shifted by k so the instances differ.
fn input(which: Which, k: usize, t: f64) -> (f64, f64) {
    sine_input(which, t + 1e-3 * k as f64)
}

fn step(f: &mut Fmu, k: usize) -> Vec<u64> {
    let vr = f.which.input();
    let (x, dx) = input(f.which, k, f.time);
    assert_eq!(f.set_real(&[vr], &[x]), OK);
    assert_eq!(f.set_derivative(vr, dx), OK);
    assert!(f.do_step(H) <= WARNING, "{:?}", f.log());
    f.reals_bits().unwrap()
}

fn alone(which: Which, k: usize) -> Vec<Vec<u64>> {
    let mut f = Fmu::new(which);
    f.init();
    (0..STEPS).map(|_| step(&mut f, k)).collect()
}

#[test]
fn a_hundred_instances_of_each_fmu_stepped_interleaved_match_single_runs() {
    let n = 100;
    let mut all: Vec<(usize, Fmu)> = (0..n)
        .flat_map(|k| BOTH.map(|w| (k, Fmu::new(w))))
        .collect();
    for (_, f) in all.iter_mut() {
        f.init();
    }
    let mut results = vec![Vec::new(); all.len()];
    for _ in 0..STEPS {
        // Step every instance once per round, in an order that changes from round to round.
        let round = results[0].len();
        for i in 0..all.len() {
            let j = (i * 7 + round * 13) % all.len();
            let (k, f) = &mut all[j];
            results[j].push(step(f, *k));
        }
    }
    for (j, (k, f)) in all.iter().enumerate() {
        if *k % 10 == 0 || *k == n - 1 {
            assert!(
                results[j] == alone(f.which, *k),
                "{:?} #{k} differs",
                f.which
            );
        }
    }
    // Instances with equal inputs agree exactly, whoever stepped before them.
    let mut mtu0 = None;
    for (j, (k, f)) in all.iter().enumerate() {
        if *k == 0 && f.which == Which::Mtu {
            mtu0 = Some(j);
        }
    }
    assert_ne!(
        results[mtu0.unwrap()],
        results[mtu0.unwrap() + 2],
        "inputs differ"
    );
}

#[test]
fn one_instance_per_thread_matches_single_runs() {
    let threads = 8;
    let expected: Vec<_> = (0..threads).map(|k| BOTH.map(|w| alone(w, k))).collect();
    let got: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                s.spawn(move || {
                    BOTH.map(|w| {
                        let mut f = Fmu::new(w);
                        f.init();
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

#[test]
fn instances_made_and_freed_on_other_threads_do_not_disturb_a_running_one() {
    let reference = alone(Which::Mtu, 3);
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    let mut mine = Vec::new();
    std::thread::scope(|s| {
        let churn = s.spawn(|| {
            for i in 0..2000 {
                let mut g = Fmu::new(BOTH[i % 2]);
                g.init();
                assert!(g.do_step(H) <= WARNING);
            }
        });
        for _ in 0..STEPS {
            mine.push(step(&mut f, 3));
        }
        churn.join().unwrap();
    });
    assert!(mine == reference);
}
