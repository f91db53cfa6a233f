//! Eight threads, each with its own instances of both models and both standards, interleaving
//! instantiate, steps, FMU-state get / serialize / deserialize / set / free and free, with the
//! shared registries of components and states under all of them (run under ThreadSanitizer by
//! scripts/nightly_checks.sh). Each thread's restored states replay its run bit for bit.

use dropjump_testkit::fmi3::{Fmu3, Iface};
use dropjump_testkit::state_checks::CoSimFmu;
use dropjump_testkit::*;

const H: f64 = 1e-3;

/// One thread's life cycles of `F`: every replay from a restored state matches.
fn cycles<F: CoSimFmu>(which: Which, k: usize, rounds: usize) {
    for r in 0..rounds {
        let mut f = F::new_cs(which);
        f.init();
        f.run_sine(2 + (k + r) % 3, H);
        let (s, st) = f.get_state();
        assert_eq!(s, OK);
        let blob = f.serialize(st).expect("serialize");
        let time = f.time();
        let reference = f.run_sine(3, H);
        // Back by the state, then by its serialized copy in a second instance.
        assert_eq!(f.set_state(st), OK);
        *f.time_mut() = time;
        assert!(f.run_sine(3, H) == reference, "thread {k}, round {r}");
        let mut g = F::new_cs(which);
        let (s, copy) = g.deserialize(&blob);
        assert_eq!(s, OK);
        assert_eq!(g.set_state(copy), OK);
        *g.time_mut() = time;
        assert!(
            g.run_sine(3, H) == reference,
            "thread {k}, round {r}: the copy"
        );
        // States are the FMU's, not one instance's: either frees them.
        assert_eq!(g.free_state(st), OK);
        assert_eq!(f.free_state(copy), OK);
        assert_eq!(f.free_state(copy), ERROR, "freed once");
        drop(f);
        std::thread::yield_now();
        drop(g);
    }
}

#[test]
fn eight_threads_interleave_instances_and_fmu_states() {
    std::thread::scope(|s| {
        for k in 0..8 {
            s.spawn(move || {
                let which = BOTH[k % 2];
                if k % 4 < 2 {
                    cycles::<Fmu>(which, k, 6);
                } else {
                    cycles::<Fmu3>(which, k, 6);
                }
            });
        }
    });
}

/// The same model's states handed between threads: taken on one, set and freed on another.
#[test]
fn states_taken_on_one_thread_are_set_and_freed_on_another() {
    let mut f = Fmu3::new(Which::Leg, Iface::Cs);
    f.init();
    f.run_sine(3, H);
    let states: Vec<usize> = (0..8)
        .map(|_| {
            let (s, st) = f.get_state();
            assert_eq!(s, OK);
            st as usize
        })
        .collect();
    std::thread::scope(|s| {
        for st in states {
            s.spawn(move || {
                let mut g = Fmu3::new(Which::Leg, Iface::Cs);
                assert_eq!(g.set_state(st as _), OK);
                assert_eq!(g.free_state(st as _), OK);
                assert_eq!(g.set_state(st as _), ERROR, "freed on this thread");
                // The restored instance goes on from the state's time.
                g.time = 3.0 * H;
                assert_eq!(g.step(H), OK, "{:?}", g.log());
            });
        }
    });
}
