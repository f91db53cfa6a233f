//! Unusual but legal call sequences through the C ABI: a state taken while parameters are
//! being set, an input derivative before the first length, an overflowing output derivative,
//! a stale FMU-state handle, a logger that calls state functions from within a state call.

use dropjump_testkit::*;

/// A state serialized before initialization, with parameters that are inconsistent for the
/// moment (as they may be while a master sets them one by one), deserializes again.
#[test]
fn a_leg_state_taken_while_parameters_are_being_set_round_trips() {
    let f = Fmu::new(Which::Leg);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.set_real(&[f.which.vr("l_shank")], &[0.1]), OK);
    let (s, st) = f.get_state();
    assert_eq!(s, OK);
    let blob = f.serialize(st).expect("serializes");
    let (s, back) = f.deserialize(&blob);
    assert_eq!(s, OK, "{:?}", f.log());
    assert_eq!(f.set_state(back), OK);
    assert_eq!(f.free_state(back), OK);
    assert_eq!(f.free_state(st), OK);
}

/// A master that sets inputs only in step mode may give the length's derivative first: the
/// start equilibrium solved at the first length keeps it.
#[test]
fn the_muscle_keeps_an_input_derivative_set_before_its_first_length() {
    let run = |derivative_first: bool| {
        let mut f = Fmu::new(Which::Mtu);
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
        assert_eq!(f.exit(), OK);
        let l = f.which.vr("l_MT");
        if derivative_first {
            assert_eq!(f.set_derivative(l, 0.05), OK);
            assert_eq!(f.set_real(&[l], &[0.30]), OK);
        } else {
            assert_eq!(f.set_real(&[l], &[0.30]), OK);
            assert_eq!(f.set_derivative(l, 0.05), OK);
        }
        assert_eq!(f.do_step(1e-3), OK);
        f.get_real(&[l]).1[0]
    };
    let (a, b) = (run(true), run(false));
    assert!(
        (a - (0.30 + 0.05e-3)).abs() < 1e-15,
        "derivative first: l_MT = {a}"
    );
    assert_eq!(a, b);
}

/// An input derivative so large that an output derivative would overflow is refused when
/// it is set (beyond the 10 m/s a musculotendon unit can move), so the output derivatives
/// stay those of the rate before it, finite.
#[test]
fn an_input_derivative_that_would_overflow_an_output_derivative_is_refused() {
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    let l = f.which.vr("l_MT");
    assert_eq!(f.set_derivative(l, 0.5), OK);
    assert_eq!(f.set_derivative(l, 1e308), ERROR);
    f.assert_logged(&["fmi2SetRealInputDerivatives", "dl_MT/dt = 1e308 m/s"]);
    let (s, d) = f.output_derivative(f.which.vr("lambda_MT"));
    assert_eq!((s, d), (OK, 0.5 / 0.08), "the rate before the refused one");
    let (s, d) = f.output_derivative(f.which.vr("F_MT"));
    assert!(s == OK && d.is_finite(), "F_MT: status {s}, {d}");
}

/// A state freed and then freed again through a stale copy of its handle is refused even
/// when a new state took its place (an allocator hands freed memory straight back).
#[test]
fn a_stale_state_handle_never_reaches_a_newer_state() {
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    for _ in 0..100 {
        let (s, a) = f.get_state();
        assert_eq!(s, OK);
        assert_eq!(f.free_state(a), OK);
        let (s, b) = f.get_state();
        assert_eq!(s, OK);
        assert_eq!(
            f.free_state(a),
            ERROR,
            "the stale handle freed the new state"
        );
        assert_eq!(f.set_state(a), ERROR);
        assert_eq!(f.set_state(b), OK, "the new state is still there");
        assert_eq!(f.free_state(b), OK);
    }
}

/// A master's logger that calls back into the library while an FMU-state function reports a
/// refusal (here: a state of the other model) is answered, not deadlocked on the registry of
/// live states.
#[test]
fn a_logger_may_call_state_functions_from_within_a_state_call() {
    use dropjump_fmu::ffi::fmi2::*;
    use std::ffi::{c_char, c_int, c_void};
    use std::sync::atomic::{AtomicI32, Ordering};

    struct Reentry {
        other: Fmi2Component,
        state: Fmi2FmuState,
        answered: AtomicI32,
    }
    // The sink of the tests' variadic logger (crates/testkit/src/logger.rs).
    unsafe extern "C" fn reenter(
        env: *mut c_void,
        _: *const c_char,
        _: c_int,
        _: *const c_char,
        _: *const c_char,
        _: *const c_char,
    ) {
        let r = unsafe { Routed::<Reentry>::inner_of(env) };
        let mut size = 0usize;
        let s = unsafe { fmi2SerializedFMUstateSize(r.other, r.state, &mut size) };
        r.answered.store(s, Ordering::SeqCst);
    }

    let mut muscle = Fmu::new(Which::Mtu);
    muscle.init();
    let (s, foreign) = muscle.get_state();
    assert_eq!(s, OK);
    let (s, own) = muscle.get_state();
    assert_eq!(s, OK);
    let reentry = Box::new(Routed::new(
        reenter,
        Reentry {
            other: muscle.c,
            state: own,
            answered: AtomicI32::new(-1),
        },
    ));
    let mut cb = callbacks(std::ptr::null());
    cb.component_environment = reentry.env();
    let leg = instantiate_raw(Some("leg"), 1, Some(Which::Leg.info().guid), Some(&cb));
    assert!(!leg.is_null());
    // The leg refuses the muscle's state and logs why; its logger asks the muscle about one of
    // its own states. Run where a deadlock fails the test instead of hanging it.
    let (leg_addr, foreign_addr) = (leg as usize, foreign as usize);
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut size = 0usize;
        let s = unsafe {
            fmi2SerializedFMUstateSize(
                leg_addr as Fmi2Component,
                foreign_addr as Fmi2FmuState,
                &mut size,
            )
        };
        let _ = done.send(s);
    });
    let Ok(status) = finished.recv_timeout(std::time::Duration::from_secs(20)) else {
        // Freeing the muscle would wait on the same lock: leave it to the process's end.
        std::mem::forget(muscle);
        panic!("the state call deadlocked in its own logger");
    };
    assert_eq!(status, ERROR, "a state of the other model is refused");
    assert_eq!(
        reentry.inner.answered.load(Ordering::SeqCst),
        OK,
        "the logger's call into the library was answered"
    );
    unsafe { fmi2FreeInstance(leg) };
    assert_eq!(muscle.free_state(foreign), OK);
    assert_eq!(muscle.free_state(own), OK);
}
