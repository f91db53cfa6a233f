//! Memory under long use, through the C ABIs: `memcheck CYCLES STEPS` makes and frees CYCLES
//! instances (alternating the two FMUs, each initialized, stepped, its state taken, serialized,
//! deserialized and freed, and some calls refused so the logger runs; every second cycle
//! also an FMI 2.0 model-exchange instance and an FMI 3.0 one, co-simulation and model
//! exchange in turn), then takes STEPS steps of each FMU (the leg returns to a saved state
//! every 1000 steps, so it never leaves the ground contact). Every seventh cycle leaves an
//! FMU state for the free of its instance to free.
//! It prints VmRSS after the first tenth of each phase and at its end.
//!
//! Run under valgrind by scripts/memcheck.sh:
//!     valgrind --leak-check=full --error-exitcode=1 target/release/examples/memcheck 10000 1000000
//! With `--max-rss-growth-kb N` it fails if VmRSS grew by more than N kB over either phase
//! after its first tenth (meaningful without valgrind). `--leak-one-instance` leaves one
//! instance unfreed, to see valgrind fail.

use dropjump_testkit::fmi3;

use dropjump_testkit::*;
use fmi3::{Fmu3, Iface};

fn vm_rss_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

fn cycle(i: usize) {
    let mut f = Fmu::new(BOTH[i % 2]);
    f.init();
    f.run_sine(3, 1e-3);
    let (s, st) = f.get_state();
    assert_eq!(s, OK);
    let blob = f.serialize(st).unwrap();
    let (s, st2) = f.deserialize(&blob);
    assert_eq!(s, OK);
    assert_eq!(f.set_state(st2), OK);
    f.free_state(st2);
    if !i.is_multiple_of(7) {
        f.free_state(st);
    } // else fmi2FreeInstance must free it (FMI 2.0: it frees all the memory allocated)
      // Refused calls: each formats and logs a message.
    assert_eq!(f.set_real(&[9999], &[1.0]), ERROR);
    assert_eq!(f.deserialize(&blob[..blob.len() / 2]).0, ERROR);
    assert_eq!(f.enter(), ERROR);
    if i.is_multiple_of(3) {
        assert_eq!(f.terminate(), OK);
    }
    if i.is_multiple_of(5) {
        assert_eq!(f.reset(), OK);
    }
}

/// An FMI 2.0 model-exchange instance and an FMI 3.0 one through their life: initialized,
/// a few evaluations or steps, a state taken, serialized and restored, a refused call.
fn other_interfaces(i: usize) {
    let which = BOTH[(i / 2) % 2];
    let f = Fmu::new_me(which);
    f.setup(0.0);
    f.enter();
    if which == Which::Leg {
        f.set_real(&[which.input()], &[3000.0]);
    }
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    let mut info = dropjump_fmu::ffi::fmi2::EventInfo::default();
    unsafe { dropjump_fmu::ffi::fmi2::fmi2NewDiscreteStates(f.c, &mut info) };
    assert_eq!(f.enter_ct(), OK);
    for k in 1..4 {
        let (_, x) = f.states();
        let (_, dx) = f.derivatives();
        let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + 1e-4 * d).collect();
        assert_eq!(f.set_time(k as f64 * 1e-4), OK);
        assert_eq!(f.set_states(&next), OK, "{:?}", f.log());
    }
    assert_eq!(f.set_states(&vec![f64::NAN; nx(which)]), ERROR);
    let (s, st) = f.get_state();
    assert_eq!(s, OK);
    let blob = f.serialize(st).unwrap();
    let (s, st2) = f.deserialize(&blob);
    assert_eq!(s, OK);
    assert_eq!(f.set_state(st2), OK);
    f.free_state(st2);
    if i % 7 != 1 {
        f.free_state(st);
    }
    drop(f);
    let iface = if (i / 2).is_multiple_of(2) {
        Iface::Cs
    } else {
        Iface::Me
    };
    let mut g = Fmu3::new(which, iface);
    g.standard_run(3);
    let (s, st) = g.get_state();
    assert_eq!(s, OK);
    let blob = g.serialize(st).unwrap();
    let (s, st2) = g.deserialize(&blob);
    assert_eq!(s, OK);
    assert_eq!(g.set_state(st2), OK);
    g.free_state(st2);
    if i % 7 != 1 {
        g.free_state(st);
    }
    assert_eq!(g.set_f64(&[9999], &[1.0]), ERROR);
}

fn steps(which: Which, n: usize, report: &mut impl FnMut(usize)) {
    let mut f = Fmu::new(which);
    f.init();
    let (_, saved) = f.get_state();
    let input = which.input();
    let h = 1e-4;
    for k in 0..n {
        if which == Which::Leg && k % 1000 == 0 {
            assert_eq!(f.set_state(saved), OK);
            f.time = 0.0;
        }
        let (x, dx) = sine_input(which, f.time);
        f.set_real(&[input], &[x]);
        f.set_derivative(input, dx);
        let s = f.do_step(h);
        assert!(s <= WARNING, "step {k}: {s} {:?}", f.log().last());
        if k % 1000 == 999 {
            let (s, v) = f.get_real(&which.real_vrs());
            assert_eq!(s, OK);
            assert!(v.iter().all(|x| x.is_finite()), "step {k}: {v:?}");
            f.clear_log();
        }
        report(k);
    }
    f.free_state(saved);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cycles: usize = args.get(1).map_or(10_000, |a| a.parse().unwrap());
    let n_steps: usize = args.get(2).map_or(1_000_000, |a| a.parse().unwrap());
    let limit: Option<u64> = args
        .iter()
        .position(|a| a == "--max-rss-growth-kb")
        .map(|i| args[i + 1].parse().unwrap());
    let mut growth = Vec::new();

    let t0 = std::time::Instant::now();
    let mut warm = 0;
    for i in 0..cycles {
        if i == cycles / 10 {
            warm = vm_rss_kb();
        }
        cycle(i);
        if i % 2 == 1 {
            other_interfaces(i);
        }
    }
    let end = vm_rss_kb();
    println!(
        "{cycles} instantiate/free cycles in {:.1} s: VmRSS {warm} kB after a tenth, {end} kB at the end",
        t0.elapsed().as_secs_f64()
    );
    growth.push(("cycles", end.saturating_sub(warm)));

    for which in BOTH {
        let t0 = std::time::Instant::now();
        let mut warm = 0;
        steps(which, n_steps, &mut |k| {
            if k + 1 == n_steps / 10 {
                warm = vm_rss_kb();
            }
        });
        let end = vm_rss_kb();
        println!(
            "{n_steps} steps of {} in {:.1} s: VmRSS {warm} kB after a tenth, {end} kB at the end",
            which.info().identifier,
            t0.elapsed().as_secs_f64()
        );
        growth.push((which.info().identifier, end.saturating_sub(warm)));
    }
    if args.iter().any(|a| a == "--leak-one-instance") {
        // To see the check fail: an instance the master never frees is a leak valgrind reports.
        std::mem::forget(Fmu::new(Which::Mtu));
    }
    if let Some(limit) = limit {
        for (what, g) in growth {
            assert!(
                g <= limit,
                "{what}: VmRSS grew by {g} kB (limit {limit} kB)"
            );
        }
        println!("VmRSS growth within {limit} kB");
    }
}
