//! Two threads calling one instance at once, which the standards forbid: a call that finds
//! the instance in use is refused with fmi3Error and one message naming it, and changes
//! nothing; the calls that get through see a consistent instance; a free from one thread
//! while the other calls leaves the other's calls refused, never reading freed memory.

use dropjump_fmu::ffi::fmi3::*;
use dropjump_fmu::fmu::MusculotendonUnit;
use dropjump_fmu::layer::model::Model;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

const OK: i32 = 0;
const ERROR: i32 = 3;
const TIME: u32 = 0;
const F_MT: u32 = 3;
const H: f64 = 1e-4;

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

unsafe extern "C" fn record(
    _env: *mut c_void,
    _status: i32,
    _category: *const c_char,
    message: *const c_char,
) {
    let text = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    MESSAGES.lock().unwrap().push(text);
}

/// An instance in step mode, logging on; its handle as a number a thread can take.
fn started() -> usize {
    let name = CString::new("concurrent").unwrap();
    let token = CString::new(MusculotendonUnit::info().guid).unwrap();
    unsafe {
        let c = fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            1,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(record),
            None,
        );
        assert!(!c.is_null());
        assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi3ExitInitializationMode(c), OK);
        c as usize
    }
}

fn step(c: usize, t: f64) -> i32 {
    let (mut event, mut terminate, mut early, mut last) = (0, 0, 0, 0.0);
    unsafe {
        fmi3DoStep(
            c as Fmi3Instance,
            t,
            H,
            1,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
    }
}

fn get(c: usize, vr: u32) -> (i32, f64) {
    let mut x = f64::NAN;
    let s = unsafe { fmi3GetFloat64(c as Fmi3Instance, &vr, 1, &mut x, 1) };
    (s, x)
}

fn refusals() -> usize {
    MESSAGES
        .lock()
        .unwrap()
        .iter()
        .filter(|m| m.contains("refused: ") && m.contains("is running on this instance"))
        .count()
}

// One test function: the message log is shared, so the two parts run one after the other.
#[test]
fn calls_from_two_threads_at_once_are_refused_one_at_a_time_and_a_free_waits() {
    // Steps on one thread, reads on another.
    let c = started();
    let steps = 20_000;
    let stepper = std::thread::spawn(move || {
        let (mut done, mut refused) = (0u32, 0u32);
        while done < steps {
            match step(c, done as f64 * H) {
                OK => done += 1,
                ERROR => refused += 1,
                other => panic!("fmi3DoStep returned {other}"),
            }
        }
        refused
    });
    let mut reads = (0u32, 0u32);
    while !stepper.is_finished() {
        match get(c, F_MT) {
            (OK, x) => {
                assert!(x.is_finite() && x > 0.0, "F_MT = {x}");
                reads.0 += 1;
            }
            (ERROR, _) => reads.1 += 1,
            (other, _) => panic!("fmi3GetFloat64 returned {other}"),
        }
    }
    let steps_refused = stepper.join().unwrap();
    // A refused step did not run: the time is that of the steps that returned fmi3OK (a step
    // that ran anyway would have moved it, and the next step's time would be refused).
    let (s, t) = get(c, TIME);
    assert_eq!(s, OK);
    assert!((t - steps as f64 * H).abs() < 1e-9, "t = {t}");
    let refused = steps_refused + reads.1;
    assert_eq!(refusals(), refused as usize, "one message per refused call");
    assert!(
        MESSAGES
            .lock()
            .unwrap()
            .iter()
            .all(|m| m.contains("refused: ")
                || m.starts_with("fmi3Instantiate")
                || m.starts_with("initialized")),
        "only refusals were logged: {:?}",
        MESSAGES.lock().unwrap().iter().take(5).collect::<Vec<_>>()
    );
    eprintln!(
        "{} reads, {} refused; {} steps refused",
        reads.0, reads.1, steps_refused
    );
    unsafe { fmi3FreeInstance(c as Fmi3Instance) };

    // A free from this thread while the other steps: the other's calls end refused.
    static FREED: AtomicBool = AtomicBool::new(false);
    let c = started();
    let stepper = std::thread::spawn(move || {
        let mut done = 0u32;
        loop {
            let freed = FREED.load(Ordering::Acquire);
            match step(c, done as f64 * H) {
                OK => done += 1,
                ERROR if freed => return done,
                ERROR => {}
                other => panic!("fmi3DoStep returned {other}"),
            }
        }
    });
    loop {
        let (s, t) = get(c, TIME);
        if s == OK && t >= 10.0 * H {
            break;
        }
    }
    unsafe { fmi3FreeInstance(c as Fmi3Instance) };
    FREED.store(true, Ordering::Release);
    let done = stepper.join().unwrap();
    assert!(done >= 10);
    assert_eq!(get(c, TIME).0, ERROR, "the handle is stale after the free");
    // Freeing it again is nothing.
    unsafe { fmi3FreeInstance(c as Fmi3Instance) };
}
