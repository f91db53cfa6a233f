//! The C ABI's unsafe code on the paths a master's mistakes reach, small enough for Miri
//! (`cargo +nightly miri test --test miri_abi`, scripts/nightly_checks.sh), and run on stable
//! like every test: the component registry (instantiate, calls, free, stale and made-up
//! handles), the FMU-state registry (get, set, serialize, deserialize, free, stale states),
//! both loggers called back into from inside a logging call on their own instance, and
//! instances of one model on several threads.
//!
//! Each test asserts what the library answers, so that under Miri the same lines both check
//! the statuses and let Miri check every pointer the library follows.

use dropjump_fmu::ffi::fmi2::*;
use dropjump_fmu::ffi::fmi3::*;
use dropjump_testkit::fmi3::{Fmu3, Iface};
use dropjump_testkit::*;
use std::ffi::{c_char, c_int, c_void};
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};

const H: f64 = 1e-3;

#[test]
fn fmi2_life_cycle_states_and_stale_handles() {
    for which in BOTH {
        let mut f = Fmu::new(which);
        f.init();
        for _ in 0..3 {
            assert_eq!(f.do_step(H), OK, "{:?}", f.log());
        }
        let (s, st) = f.get_state();
        assert_eq!(s, OK);
        let blob = f.serialize(st).expect("serialize");
        assert_eq!(f.do_step(H), OK);
        assert_eq!(f.set_state(st), OK);
        let (s, copy) = f.deserialize(&blob);
        assert_eq!(s, OK);
        assert_eq!(f.serialize(copy).unwrap(), blob, "the copy is the state");
        assert_eq!(f.free_state(copy), OK);
        // A freed state is refused, by every state function.
        assert_eq!(f.set_state(copy), ERROR);
        assert_eq!(f.free_state(copy), ERROR);
        // A corrupt blob is refused.
        let mut bad = blob.clone();
        bad[blob.len() / 2] ^= 0x5a;
        assert_eq!(f.deserialize(&bad).0, ERROR);
        assert_eq!(f.deserialize(&blob[..10]).0, ERROR);
        assert_eq!(f.free_state(st), OK);
        let stale = f.c;
        drop(f);
        let mut x = 0.0;
        let vr = [0u32];
        assert_eq!(unsafe { fmi2GetReal(stale, vr.as_ptr(), 1, &mut x) }, ERROR);
        assert_eq!(unsafe { fmi2DoStep(stale, 0.0, H, 1) }, ERROR);
        unsafe { fmi2FreeInstance(stale) }; // a second free: nothing happens
        let made_up = 0x0000_0007_0000_0003usize as Fmi2Component;
        assert_eq!(unsafe { fmi2Reset(made_up) }, ERROR);
    }
}

#[test]
fn fmi3_life_cycle_states_and_foreign_handles() {
    for which in BOTH {
        let mut f = Fmu3::new(which, Iface::Cs);
        f.init();
        for _ in 0..3 {
            assert_eq!(f.step(H), OK, "{:?}", f.log());
        }
        let (s, st) = f.get_state();
        assert_eq!(s, OK);
        let blob = f.serialize(st).expect("serialize");
        let (s, copy) = f.deserialize(&blob);
        assert_eq!(s, OK);
        assert_eq!(f.set_state(copy), OK);
        assert_eq!(f.free_state(copy), OK);
        assert_eq!(f.free_state(st), OK);
        assert_eq!(f.set_state(st), ERROR, "a freed state");
        // An FMI 2.0 instance is no FMI 3.0 instance, and the other way round.
        let two = Fmu::new(which);
        assert_eq!(unsafe { fmi3Reset(two.c) }, ERROR);
        assert_eq!(unsafe { fmi2Reset(f.c) }, ERROR);
        drop(two);
        let stale = f.c;
        drop(f);
        assert_eq!(unsafe { fmi3Terminate(stale) }, ERROR);
    }
}

#[test]
fn fmi3_model_exchange_steps() {
    let mut f = Fmu3::new(Which::Leg, Iface::Me);
    f.init();
    assert_eq!(f.enter_ct(), OK, "{:?}", f.log());
    let (s, x) = f.states();
    assert_eq!(s, OK);
    let (s, dx) = f.derivatives();
    assert_eq!(s, OK);
    let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + H * d).collect();
    assert_eq!(f.set_time(H), OK);
    assert_eq!(f.set_states(&next), OK);
    assert_eq!(f.completed_integrator_step().0, OK);
    assert_eq!(f.states(), (OK, next));
}

/// The environment of a logger that reads a value of its own instance from inside a log call.
struct Reader {
    instance: AtomicUsize,
    answered: AtomicI32,
}

unsafe extern "C" fn read_back2(
    env: *mut c_void,
    _: *const c_char,
    _: c_int,
    _: *const c_char,
    _: *const c_char,
    _: *const c_char,
) {
    let r = unsafe { Routed::<Reader>::inner_of(env) };
    let c = r.instance.load(Ordering::SeqCst) as Fmi2Component;
    let vr = [0u32];
    let mut x = 0.0;
    let s = unsafe { fmi2GetReal(c, vr.as_ptr(), 1, &mut x) };
    r.answered.store(s, Ordering::SeqCst);
}

#[test]
fn fmi2_a_logger_reading_its_own_instance_is_refused_not_undefined() {
    let reader = Box::new(Routed::new(
        read_back2,
        Reader {
            instance: AtomicUsize::new(0),
            answered: AtomicI32::new(-1),
        },
    ));
    let mut cb = callbacks(std::ptr::null());
    cb.component_environment = reader.env();
    let c = instantiate_raw(Some("mtu"), 1, Some(Which::Mtu.info().guid), Some(&cb));
    assert!(!c.is_null());
    reader.inner.instance.store(c as usize, Ordering::SeqCst);
    // A refused call logs; its logger calls back into the busy instance.
    let vr = [u32::MAX];
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(c, vr.as_ptr(), 1, &mut x) }, ERROR);
    assert_eq!(
        reader.inner.answered.load(Ordering::SeqCst),
        ERROR,
        "the call from inside the logger is refused"
    );
    // And the instance is whole after it.
    assert_eq!(unsafe { fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) }, OK);
    assert_eq!(unsafe { fmi2EnterInitializationMode(c) }, OK);
    let vr = [Which::Mtu.vr("l_MT")];
    assert_eq!(unsafe { fmi2GetReal(c, vr.as_ptr(), 1, &mut x) }, OK);
    assert!(x.is_finite());
    unsafe { fmi2FreeInstance(c) };
}

unsafe extern "C" fn read_back3(env: *mut c_void, _: c_int, _: *const c_char, _: *const c_char) {
    let r = unsafe { &*(env as *const Reader) };
    let c = r.instance.load(Ordering::SeqCst) as Fmi3Instance;
    let vr = [0u32];
    let mut x = 0.0;
    let s = unsafe { fmi3GetFloat64(c, vr.as_ptr(), 1, &mut x, 1) };
    r.answered.store(s, Ordering::SeqCst);
}

#[test]
fn fmi3_a_logger_reading_its_own_instance_is_refused_not_undefined() {
    let reader = Box::new(Reader {
        instance: AtomicUsize::new(0),
        answered: AtomicI32::new(-1),
    });
    let name = c"leg";
    let token = std::ffi::CString::new(Which::Leg.info().guid).unwrap();
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            1,
            0,
            0,
            std::ptr::null(),
            0,
            &*reader as *const Reader as *mut c_void,
            Some(read_back3),
            None,
        )
    };
    assert!(!c.is_null());
    reader.instance.store(c as usize, Ordering::SeqCst);
    let vr = [u32::MAX];
    let mut x = 0.0;
    assert_eq!(
        unsafe { fmi3GetFloat64(c, vr.as_ptr(), 1, &mut x, 1) },
        ERROR
    );
    assert_eq!(reader.answered.load(Ordering::SeqCst), ERROR);
    assert_eq!(
        unsafe { fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0) },
        OK
    );
    let vr = [Which::Leg.vr("F_MT")];
    assert_eq!(unsafe { fmi3GetFloat64(c, vr.as_ptr(), 1, &mut x, 1) }, OK);
    assert!(x.is_finite());
    unsafe { fmi3FreeInstance(c) };
}

#[test]
fn instances_on_four_threads_with_states_and_frees() {
    let threads: Vec<_> = (0..4)
        .map(|i| {
            std::thread::spawn(move || {
                let which = BOTH[i % 2];
                for _ in 0..2 {
                    let mut f = Fmu::new(which);
                    f.init();
                    assert_eq!(f.do_step(H), OK);
                    let (s, st) = f.get_state();
                    assert_eq!(s, OK);
                    assert_eq!(f.do_step(H), OK);
                    assert_eq!(f.set_state(st), OK);
                    assert_eq!(f.free_state(st), OK);
                    let c = f.c;
                    drop(f);
                    assert_eq!(unsafe { fmi2Terminate(c) }, ERROR);
                }
            })
        })
        .collect();
    for t in threads {
        t.join().unwrap();
    }
}
