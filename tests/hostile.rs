//! Hostile callers through the C ABI: every function in every wrong state, NULL arguments,
//! unknown value references, non-finite, negative, zero and huge values, a wrong GUID and
//! damaged serialized states, for both FMUs.
//!
//! Each case runs in its own process (this binary re-executes itself with `--case NAME`), so
//! a crash or abort in one case is that case's failure and the others still run.
//!
//! A refused call must return fmi2Error (NULL from fmi2Instantiate), log an fmi2Error message
//! that names the function or the value, leave everything a master can observe unchanged (the
//! serialized FMU state and every Real, bit for bit) and leave the instance usable: after
//! fmi2Reset it runs exactly like a new instance.
//!
//!     cargo test --release --test hostile              # every case
//!     cargo test --release --test hostile -- state/    # the cases whose name contains state/
//!     cargo test --release --test hostile -- --list

use dropjump_testkit::cases;

use dropjump_fmu::ffi::fmi2::*;
use dropjump_fmu::layer::variables::{Causality, Variability, Variable};
use dropjump_testkit::*;
use std::ffi::{c_char, c_int, c_uint, CString};
use std::ptr::{null, null_mut};

// --- where an instance is -----------------------------------------------------------------------

const PHASES: [&str; 6] = [
    "instantiated",
    "init",
    "step",
    "failed",
    "terminated",
    "error",
];

// --- every function, with valid arguments ---------------------------------------------------

const FUNCTIONS: [&str; 22] = [
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
    "fmi2GetDirectionalDerivative",
];

/// The phases FMI 2.0 allows a function in (section 4.2.4, co-simulation state machine).
fn allowed(function: &str) -> &'static [&'static str] {
    match function {
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &["instantiated"],
        "fmi2ExitInitializationMode" => &["init"],
        "fmi2Terminate" => &["step", "failed"],
        "fmi2GetReal"
        | "fmi2GetInteger"
        | "fmi2GetBoolean"
        | "fmi2GetString"
        | "fmi2GetDirectionalDerivative" => &["init", "step", "failed", "terminated", "error"],
        "fmi2SetReal"
        | "fmi2SetInteger"
        | "fmi2SetBoolean"
        | "fmi2SetString"
        | "fmi2SetRealInputDerivatives" => &["instantiated", "init", "step"],
        "fmi2GetRealOutputDerivatives" => &["step", "failed", "terminated", "error"],
        "fmi2DoStep" => &["step"],
        // Only while a step is pending, which never happens here (fmi2DoStep is synchronous).
        "fmi2CancelStep" => &[],
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => &["step", "failed", "terminated"],
        _ => panic!("{function}"),
    }
}

/// Calls `function` with arguments that would be valid in an allowed phase.
fn call(f: &mut Fmu, function: &str) -> i32 {
    let c = f.c;
    let w = f.which;
    let input = w.input();
    let good_input = match w {
        Which::Mtu => 0.30,
        Which::Leg => 1000.0,
    };
    let ints: Vec<u32> = match w {
        Which::Mtu => vec![],
        Which::Leg => vec![w.vr("n_legs")],
    };
    let output = match w {
        Which::Mtu => w.vr("F_MT"),
        Which::Leg => w.vr("l_MT"),
    };
    let mut r = [0.0f64; 64];
    let mut i = [0i32; 8];
    let mut strings = [null::<c_char>(); 8];
    unsafe {
        match function {
            "fmi2SetupExperiment" => fmi2SetupExperiment(c, 0, 0.0, f.time, 0, 0.0),
            "fmi2EnterInitializationMode" => fmi2EnterInitializationMode(c),
            "fmi2ExitInitializationMode" => fmi2ExitInitializationMode(c),
            "fmi2Terminate" => fmi2Terminate(c),
            "fmi2GetReal" => {
                let vr = w.real_vrs();
                fmi2GetReal(c, vr.as_ptr(), vr.len(), r.as_mut_ptr())
            }
            "fmi2GetInteger" => fmi2GetInteger(c, ints.as_ptr(), ints.len(), i.as_mut_ptr()),
            "fmi2GetBoolean" => fmi2GetBoolean(c, null(), 0, i.as_mut_ptr()),
            "fmi2GetString" => fmi2GetString(c, null(), 0, strings.as_mut_ptr()),
            "fmi2SetReal" => fmi2SetReal(c, &input, 1, &good_input),
            "fmi2SetInteger" => fmi2SetInteger(c, ints.as_ptr(), ints.len(), [2].as_ptr()),
            "fmi2SetBoolean" => fmi2SetBoolean(c, null(), 0, i.as_ptr()),
            "fmi2SetString" => fmi2SetString(c, null(), 0, strings.as_ptr()),
            "fmi2SetRealInputDerivatives" => fmi2SetRealInputDerivatives(c, &input, 1, &1, &0.0),
            "fmi2GetRealOutputDerivatives" => {
                fmi2GetRealOutputDerivatives(c, &output, 1, &1, r.as_mut_ptr())
            }
            "fmi2DoStep" => fmi2DoStep(c, f.time, 1e-3, 1),
            "fmi2CancelStep" => fmi2CancelStep(c),
            "fmi2GetStatus" => fmi2GetStatus(c, 0, i.as_mut_ptr()),
            "fmi2GetRealStatus" => fmi2GetRealStatus(c, 2, r.as_mut_ptr()),
            "fmi2GetIntegerStatus" => fmi2GetIntegerStatus(c, 0, i.as_mut_ptr()),
            "fmi2GetBooleanStatus" => fmi2GetBooleanStatus(c, 3, i.as_mut_ptr()),
            "fmi2GetStringStatus" => fmi2GetStringStatus(c, 1, strings.as_mut_ptr()),
            "fmi2GetDirectionalDerivative" => {
                fmi2GetDirectionalDerivative(c, &output, 1, &input, 1, &1.0, r.as_mut_ptr())
            }
            _ => panic!("{function}"),
        }
    }
}

/// The core assertion: `refused` returns fmi2Error, logs an Error naming every word, changes
/// nothing observable, and the instance runs like a new one after fmi2Reset.
fn assert_refused(f: &mut Fmu, words: &[&str], refused: impl FnOnce(&mut Fmu) -> i32) {
    assert_refused_unchanged(f, words, refused);
    f.assert_usable_after_reset();
}

// --- the cases --------------------------------------------------------------------------------

fn case_names() -> Vec<String> {
    let mut v = Vec::new();
    for w in BOTH {
        let m = w.name();
        for phase in PHASES {
            for function in FUNCTIONS {
                if !allowed(function).contains(&phase) {
                    v.push(format!("state/{m}/{phase}/{function}"));
                }
            }
        }
        for what in NULL_ARGUMENTS {
            v.push(format!("null/{m}/{what}"));
        }
        for what in UNKNOWN_VR {
            v.push(format!("unknown_vr/{m}/{what}"));
        }
        for phase in ["instantiated", "init", "step"] {
            for var in settable(w, phase) {
                for value in VALUES {
                    v.push(format!("value/{m}/{phase}/{}/{}", var.name, value.0));
                }
            }
        }
        for value in VALUES {
            v.push(format!("derivative/{m}/{}", value.0));
        }
        for what in SETUP {
            v.push(format!("setup/{m}/{what}"));
        }
        for what in STEP {
            v.push(format!("step/{m}/{what}"));
        }
        v.push(format!("step/{m}/below_time_resolution"));
        for what in BLOB {
            v.push(format!("blob/{m}/{what}"));
        }
        v.push(format!("debug_logging/{m}/unknown_category"));
        v.push(format!("debug_logging/{m}/off_still_logs_errors"));
        v.push(format!("discard/{m}/state_kept"));
        if w == Which::Leg {
            for phase in ["instantiated", "init"] {
                for var in ["n_legs", "torqueModel"] {
                    for x in INTEGERS {
                        v.push(format!("integer/{m}/{phase}/{var}/{x}"));
                    }
                }
            }
            for phase in ["instantiated", "init", "step"] {
                for x in INTEGERS {
                    v.push(format!("boolean/{m}/{phase}/contactEvents/{x}"));
                }
            }
            v.push(format!("boolean/{m}/init/liftOff/1"));
        }
        v.push(format!("instantiate/{m}/fmu_type_unknown"));
        v.push(format!("instantiate/{m}/name_null"));
        v.push(format!("instantiate/{m}/logger_null"));
    }
    for what in ["guid_wrong", "guid_null", "guid_empty", "callbacks_null"] {
        v.push(format!("instantiate/{what}"));
    }
    for w in BOTH {
        for phase in ["init", "step", "terminated"] {
            v.push(format!("reading/{}/{phase}/state_unchanged", w.name()));
        }
    }
    v.push("null_component/every_function".into());
    v.push("foreign_component/every_function".into());
    v
}

fn run_case(name: &str) {
    let parts: Vec<&str> = name.split('/').collect();
    match parts[..] {
        ["state", m, phase, function] => {
            let mut f = reach_cs(Which::parse(m), phase);
            // The reason may be the state or that the function is never available here.
            assert_refused(&mut f, &[function], |f| call(f, function));
        }
        ["null", m, what] => null_argument(Which::parse(m), what),
        ["unknown_vr", m, what] => unknown_vr(Which::parse(m), what),
        ["value", m, phase, var, value] => bad_value(Which::parse(m), phase, var, value),
        ["derivative", m, value] => bad_derivative(Which::parse(m), value),
        ["setup", m, what] => setup(Which::parse(m), what),
        ["step", m, "below_time_resolution"] => step_below_time_resolution(Which::parse(m)),
        ["step", m, what] => step(Which::parse(m), what),
        ["blob", m, what] => blob(Which::parse(m), what),
        ["debug_logging", m, "off_still_logs_errors"] => {
            let mut f = reach_cs(Which::parse(m), "step");
            assert_eq!(unsafe { fmi2SetDebugLogging(f.c, 0, 0, null()) }, OK);
            assert_refused(&mut f, &["fmi2DoStep"], |f| unsafe {
                fmi2DoStep(f.c, f.time, -1.0, 1)
            });
        }
        ["discard", m, _] => discard_keeps_state(Which::parse(m)),
        ["integer", m, phase, var, x] => {
            bad_integer(Which::parse(m), phase, var, x.parse().unwrap())
        }
        ["boolean", m, phase, var, x] => {
            bad_boolean(Which::parse(m), phase, var, x.parse().unwrap())
        }
        ["debug_logging", m, _] => {
            let mut f = reach_cs(Which::parse(m), "step");
            let cat = CString::new("logEverythingPlease").unwrap();
            assert_refused(&mut f, &["logEverythingPlease"], |f| unsafe {
                fmi2SetDebugLogging(f.c, 1, 1, &cat.as_ptr())
            });
        }
        ["instantiate", what] => instantiate(None, what),
        ["instantiate", m, what] => instantiate(Some(&m), what),
        ["reading", m, phase, _] => {
            // Reading every Real leaves the serialized state bit for bit as it was.
            let f = reach_cs(Which::parse(m), phase);
            let before = f.snapshot_bytes();
            f.reals_bits();
            assert!(
                before == f.snapshot_bytes(),
                "fmi2GetReal changed the FMU state"
            );
        }
        ["null_component", _] => null_component(),
        ["foreign_component", _] => foreign_component(),
        _ => panic!("unknown case {name}"),
    }
}

// --- NULL arguments ---------------------------------------------------------------------------

const NULL_ARGUMENTS: [&str; 27] = [
    "GetReal_vr",
    "GetReal_value",
    "SetReal_vr",
    "SetReal_value",
    "GetInteger_vr",
    "GetInteger_value",
    "SetInteger_vr",
    "SetInteger_value",
    "GetBoolean_vr",
    "GetBoolean_value",
    "SetBoolean_vr",
    "SetBoolean_value",
    "GetString_vr",
    "SetString_vr",
    "SetRealInputDerivatives_vr",
    "SetRealInputDerivatives_order",
    "SetRealInputDerivatives_value",
    "GetRealOutputDerivatives_value",
    "SetDebugLogging_categories",
    "SetDebugLogging_category_name",
    "GetFMUstate_state",
    "SetFMUstate_state",
    "SerializedFMUstateSize_size",
    "SerializeFMUstate_bytes",
    "DeSerializeFMUstate_bytes",
    "DeSerializeFMUstate_state",
    "GetRealStatus_value",
];

fn null_argument(w: Which, what: &str) {
    let mut f = reach_cs(w, "step");
    let vr = [w.input()];
    let out = match w {
        Which::Mtu => w.vr("F_MT"),
        Which::Leg => w.vr("l_MT"),
    };
    let x = [0.3f64];
    let mut y = [0.0f64];
    let mut i = [0i32];
    let n: usize = 1;
    let (nf, nr) = (null::<f64>(), null::<c_uint>());
    let ni = null::<c_int>();
    assert_refused(&mut f, &["NULL"], |f| unsafe {
        let c = f.c;
        match what {
            "GetReal_vr" => fmi2GetReal(c, nr, n, y.as_mut_ptr()),
            "GetReal_value" => fmi2GetReal(c, vr.as_ptr(), n, null_mut()),
            "SetReal_vr" => fmi2SetReal(c, nr, n, x.as_ptr()),
            "SetReal_value" => fmi2SetReal(c, vr.as_ptr(), n, nf),
            "GetInteger_vr" => fmi2GetInteger(c, nr, n, i.as_mut_ptr()),
            "GetInteger_value" => fmi2GetInteger(c, vr.as_ptr(), n, null_mut()),
            "SetInteger_vr" => fmi2SetInteger(c, nr, n, i.as_ptr()),
            "SetInteger_value" => fmi2SetInteger(c, vr.as_ptr(), n, ni),
            "GetBoolean_vr" => fmi2GetBoolean(c, nr, n, i.as_mut_ptr()),
            "GetBoolean_value" => fmi2GetBoolean(c, vr.as_ptr(), n, null_mut()),
            "SetBoolean_vr" => fmi2SetBoolean(c, nr, n, i.as_ptr()),
            "SetBoolean_value" => fmi2SetBoolean(c, vr.as_ptr(), n, ni),
            "GetString_vr" => fmi2GetString(c, nr, n, null_mut()),
            "SetString_vr" => fmi2SetString(c, nr, n, null()),
            "SetRealInputDerivatives_vr" => fmi2SetRealInputDerivatives(c, nr, n, &1, x.as_ptr()),
            "SetRealInputDerivatives_order" => {
                fmi2SetRealInputDerivatives(c, vr.as_ptr(), n, ni, x.as_ptr())
            }
            "SetRealInputDerivatives_value" => {
                fmi2SetRealInputDerivatives(c, vr.as_ptr(), n, &1, nf)
            }
            "GetRealOutputDerivatives_value" => {
                fmi2GetRealOutputDerivatives(c, &out, n, &1, null_mut())
            }
            "SetDebugLogging_categories" => fmi2SetDebugLogging(c, 1, 2, null()),
            "SetDebugLogging_category_name" => {
                let cats = [c"logAll".as_ptr(), null()];
                fmi2SetDebugLogging(c, 1, 2, cats.as_ptr())
            }
            "GetFMUstate_state" => fmi2GetFMUstate(c, null_mut()),
            "SetFMUstate_state" => fmi2SetFMUstate(c, null_mut()),
            "SerializedFMUstateSize_size" => {
                let (_, st) = f.get_state();
                let s = fmi2SerializedFMUstateSize(c, st, null_mut());
                f.free_state(st);
                s
            }
            "SerializeFMUstate_bytes" => {
                let (_, st) = f.get_state();
                let s = fmi2SerializeFMUstate(c, st, null_mut(), 1000);
                f.free_state(st);
                s
            }
            "DeSerializeFMUstate_bytes" => {
                let mut st = null_mut();
                fmi2DeSerializeFMUstate(c, null(), 200, &mut st)
            }
            "DeSerializeFMUstate_state" => {
                let blob = f.snapshot_bytes().unwrap();
                fmi2DeSerializeFMUstate(c, blob.as_ptr() as *const c_char, blob.len(), null_mut())
            }
            "GetRealStatus_value" => fmi2GetRealStatus(c, 2, null_mut()),
            _ => panic!("{what}"),
        }
    });
}

/// Every function with a NULL component returns fmi2Error (and fmi2FreeInstance ignores it).
fn null_component() {
    let c = null_mut();
    assert_all_functions_refuse(c);
    unsafe { fmi2FreeInstance(c) };
}

/// A pointer that is not an instance of this library (a zeroed buffer) is refused too.
fn foreign_component() {
    let mut buffer = vec![0u64; 64];
    let c = buffer.as_mut_ptr() as Fmi2Component;
    assert_all_functions_refuse(c);
    unsafe { fmi2FreeInstance(c) };
    assert!(
        buffer.iter().all(|&x| x == 0),
        "the foreign memory was written"
    );
}

fn assert_all_functions_refuse(c: Fmi2Component) {
    let mut f = Fmu {
        c,
        which: Which::Mtu,
        book: new_book(),
        time: 0.0,
    };
    for function in FUNCTIONS {
        assert_eq!(
            call(&mut f, function),
            ERROR,
            "{function} with component {c:?}"
        );
    }
    unsafe {
        let mut st = null_mut();
        let mut n = 0usize;
        assert_eq!(fmi2SetDebugLogging(c, 1, 0, null()), ERROR);
        assert_eq!(fmi2Reset(c), ERROR);
        assert_eq!(fmi2GetFMUstate(c, &mut st), ERROR);
        assert!(st.is_null());
        assert_eq!(fmi2SetFMUstate(c, null_mut()), ERROR);
        assert_eq!(fmi2FreeFMUstate(c, &mut st), ERROR);
        assert_eq!(fmi2SerializedFMUstateSize(c, null_mut(), &mut n), ERROR);
        assert_eq!(fmi2SerializeFMUstate(c, null_mut(), null_mut(), 0), ERROR);
        assert_eq!(fmi2DeSerializeFMUstate(c, null(), 0, &mut st), ERROR);
    }
    f.c = null_mut(); // nothing to free
    std::mem::forget(f);
}

// --- fmi2Instantiate ---------------------------------------------------------------------------

fn instantiate(model: Option<&&str>, what: &str) {
    let book = new_book();
    let cb = callbacks(&*book);
    let which = model.map(|m| Which::parse(m)).unwrap_or(Which::Mtu);
    let guid = which.info().guid;
    let messages = || book_messages(&book);
    let c = match what {
        "guid_wrong" => instantiate_raw(
            Some("x"),
            1,
            Some("{00000000-0000-0000-0000-000000000000}"),
            Some(&cb),
        ),
        "guid_null" => instantiate_raw(Some("x"), 1, None, Some(&cb)),
        "guid_empty" => instantiate_raw(Some("x"), 1, Some(""), Some(&cb)),
        "callbacks_null" => instantiate_raw(Some("x"), 1, Some(guid), None),
        "fmu_type_unknown" => instantiate_raw(Some("x"), 2, Some(guid), Some(&cb)),
        "name_null" => instantiate_raw(None, 1, Some(guid), Some(&cb)),
        "logger_null" => {
            // Allowed by this library (benches and many masters pass none): it must log
            // nothing, crash on nothing, and still refuse what it refuses.
            let mut quiet = cb;
            quiet.logger = None;
            let c = instantiate_raw(Some("x"), 1, Some(guid), Some(&quiet));
            assert!(!c.is_null());
            unsafe {
                assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), ERROR);
                assert_eq!(fmi2SetReal(c, &9999, 1, &f64::NAN), ERROR);
                let mut st = null_mut();
                assert_eq!(
                    fmi2DeSerializeFMUstate(c, c"garbage".as_ptr(), 7, &mut st),
                    ERROR
                );
                fmi2FreeInstance(c);
            }
            assert!(messages().is_empty());
            return;
        }
        _ => panic!("{what}"),
    };
    assert!(c.is_null(), "fmi2Instantiate accepted {what}");
    let log = messages();
    let expect = match what {
        "guid_wrong" => "{00000000-0000-0000-0000-000000000000}",
        "guid_null" => "fmuGUID is NULL",
        "guid_empty" => "matches no model",
        "fmu_type_unknown" => "fmuType = 2",
        "name_null" => "instanceName",
        "callbacks_null" => return, // no logger to tell
        _ => unreachable!(),
    };
    assert!(
        log.iter()
            .any(|(s, _, m)| *s == ERROR && m.contains(expect) && m.contains("fmi2Instantiate")),
        "no Error naming {expect:?} in {log:?}"
    );
}

fn book_messages(book: &LogBook) -> Vec<Entry> {
    book.entries()
}

// --- unknown value references ------------------------------------------------------------------

const UNKNOWN_VR: [&str; 12] = [
    "GetReal_9999",
    "GetReal_max",
    "SetReal_9999",
    "SetReal_valid_then_unknown",
    "GetInteger_real_vr",
    "SetInteger_9999",
    "GetBoolean_9999",
    "SetBoolean_9999",
    "GetString_9999",
    "SetString_9999",
    "SetRealInputDerivatives_output",
    "GetRealOutputDerivatives_9999",
];

fn unknown_vr(w: Which, what: &str) {
    let mut f = reach_cs(w, "step");
    let real_vr = w.vr("time");
    let input = w.input();
    let good = match w {
        Which::Mtu => 0.30,
        Which::Leg => 1000.0,
    };
    let output = w.outputs()[0];
    let words: Vec<String> = match what {
        "GetReal_max" => vec![u32::MAX.to_string()],
        "GetInteger_real_vr" => vec![format!("value reference {real_vr}")],
        "SetRealInputDerivatives_output" => vec![output.name.to_string(), "not an input".into()],
        _ => vec!["9999".into()],
    };
    let words: Vec<&str> = words.iter().map(|s| s.as_str()).collect();
    let mut y = [0.0f64; 2];
    let mut i = [0i32; 2];
    assert_refused(&mut f, &words, |f| unsafe {
        let c = f.c;
        match what {
            "GetReal_9999" => fmi2GetReal(c, &9999, 1, y.as_mut_ptr()),
            "GetReal_max" => fmi2GetReal(c, &u32::MAX, 1, y.as_mut_ptr()),
            "SetReal_9999" => fmi2SetReal(c, &9999, 1, &good),
            "SetReal_valid_then_unknown" => {
                fmi2SetReal(c, [input, 9999].as_ptr(), 2, [good, good].as_ptr())
            }
            "GetInteger_real_vr" => fmi2GetInteger(c, &real_vr, 1, i.as_mut_ptr()),
            "SetInteger_9999" => fmi2SetInteger(c, &9999, 1, &1),
            "GetBoolean_9999" => fmi2GetBoolean(c, &9999, 1, i.as_mut_ptr()),
            "SetBoolean_9999" => fmi2SetBoolean(c, &9999, 1, &1),
            "GetString_9999" => {
                let mut s = [null::<c_char>()];
                fmi2GetString(c, &9999, 1, s.as_mut_ptr())
            }
            "SetString_9999" => fmi2SetString(c, &9999, 1, [c"x".as_ptr()].as_ptr()),
            "SetRealInputDerivatives_output" => {
                fmi2SetRealInputDerivatives(c, &output.vr, 1, &1, &0.0)
            }
            "GetRealOutputDerivatives_9999" => {
                fmi2GetRealOutputDerivatives(c, &9999, 1, &1, y.as_mut_ptr())
            }
            _ => panic!("{what}"),
        }
    });
}

// --- values --------------------------------------------------------------------------------------

const VALUES: [(&str, f64); 7] = [
    ("nan", f64::NAN),
    ("inf", f64::INFINITY),
    ("-inf", f64::NEG_INFINITY),
    ("negative", -1.0),
    ("zero", 0.0),
    ("huge", 1e300),
    ("tiny", 1e-300),
];

fn value(name: &str) -> f64 {
    VALUES.iter().find(|v| v.0 == name).unwrap().1
}

/// The Real variables fmi2SetReal may change in a phase.
fn settable(w: Which, phase: &str) -> Vec<&'static Variable> {
    w.reals()
        .into_iter()
        .filter(|v| match phase {
            "instantiated" | "init" => {
                matches!(v.causality, Causality::Input | Causality::Parameter)
                    && v.variability != Variability::Constant
            }
            _ => v.causality == Causality::Input,
        })
        .collect()
}

/// Non-finite values and values below the model description's `min` must be refused with a
/// message naming variable and value; anything else may be accepted, and then the instance
/// must initialize and step to finite outputs or refuse (fmi2Error / fmi2Discard) and say why.
fn bad_value(w: Which, phase: &str, var: &str, value_name: &str) {
    let x = value(value_name);
    let vr = w.vr(var);
    let must_refuse = !x.is_finite() || w.min(var).is_some_and(|m| x < m);
    let mut f = reach_cs(w, phase);
    let shown = format!("{var} = {x}");
    if must_refuse {
        assert_refused(&mut f, &[&shown], |f| f.set_real(&[vr], &[x]));
        return;
    }
    // The layer's own refusals print the value in Rust's Debug form (1e300, not 1000…0).
    let debug = format!("{var} = {x:?}");
    let named = |f: &Fmu| {
        let log = f.log();
        assert!(
            log.iter()
                .any(|(s, _, m)| *s == ERROR && (m.contains(&shown) || m.contains(&debug))),
            "no Error naming {debug} in {log:?}"
        );
    };
    let before = f.observe();
    f.clear_log();
    let s = f.set_real(&[vr], &[x]);
    if s == ERROR {
        named(&f);
        assert!(
            before == f.observe(),
            "refused {shown} changed the instance"
        );
        f.assert_usable_after_reset();
        return;
    }
    assert_eq!(s, OK, "{:?}", f.log());
    // Accepted: run on from here and check that whatever follows is finite or refused.
    if phase == "instantiated" {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    if phase != "step" {
        f.clear_log();
        match f.exit() {
            OK => {}
            ERROR => {
                assert!(!f.log().is_empty(), "exit refused silently");
                return;
            }
            s => panic!("fmi2ExitInitializationMode returned {s} after {shown}"),
        }
    }
    assert_finite_outputs(&f, &shown);
    for h in [1e-4, 1e-3, 1e-2] {
        f.clear_log();
        match f.do_step(h) {
            OK | WARNING => assert_finite_outputs(&f, &shown),
            DISCARD | ERROR => {
                assert!(!f.log().is_empty(), "step refused silently");
                break;
            }
            s => panic!("fmi2DoStep returned {s}"),
        }
    }
    f.assert_usable_after_reset();
}

fn assert_finite_outputs(f: &Fmu, after: &str) {
    let vars = f.which.reals();
    let (s, v) = f.get_real(&f.which.real_vrs());
    assert_eq!(s, OK);
    let bad: Vec<_> = vars
        .iter()
        .zip(&v)
        .filter(|(_, x)| !x.is_finite())
        .map(|(var, x)| format!("{} = {x}", var.name))
        .collect();
    assert!(bad.is_empty(), "after {after} at t = {}: {bad:?}", f.time);
}

/// A step the model cannot take returns fmi2Discard, logs why with that status, keeps every
/// output and the model state (only the phase byte of the serialized state changes), and
/// fmi2GetRealStatus(fmi2LastSuccessfulTime) is the time before the step. The master may
/// then restore a state, terminate, or reset; a new step is refused.
fn discard_keeps_state(w: Which) {
    let mut f = reach_cs(w, "step");
    let (l, h) = match w {
        Which::Mtu => {
            assert_eq!(f.set_derivative(w.input(), -10.0), OK);
            ("l_MT", 0.05)
        }
        Which::Leg => {
            assert_eq!(f.set_real(&[w.input()], &[0.0]), OK);
            ("reach", 0.5)
        }
    };
    let (_, saved) = f.get_state();
    let (reals, mut blob) = (f.reals_bits(), f.snapshot_bytes().unwrap());
    f.clear_log();
    let t = f.time;
    assert_eq!(f.do_step(h), DISCARD);
    assert!(
        f.log()
            .iter()
            .any(|(s, _, m)| *s == DISCARD && m.contains("fmi2DoStep") && m.contains(l)),
        "{:?}",
        f.log()
    );
    assert_eq!(f.reals_bits(), reals, "a discarded step changed outputs");
    let mut after = f.snapshot_bytes().unwrap();
    let at = payload_offset(w);
    assert_eq!(
        (blob[at], after[at]),
        (4, 5),
        "phase step mode -> step discarded"
    );
    blob[at] = 0;
    after[at] = 0;
    let n = blob.len() - 8;
    assert!(
        blob[..n] == after[..n],
        "a discarded step changed the model state"
    );
    let mut last = f64::NAN;
    assert_eq!(unsafe { fmi2GetRealStatus(f.c, 2, &mut last) }, OK);
    assert_eq!(last.to_bits(), t.to_bits());
    assert_eq!(f.do_step(1e-4), ERROR, "no step after a discard");
    // Back to the saved state, and smaller steps go on.
    assert_eq!(f.set_state(saved), OK);
    f.free_state(saved);
    assert_eq!(f.set_derivative(w.input(), 0.0), OK);
    assert!(f.do_step(1e-4) <= WARNING, "{:?}", f.log());
    f.assert_usable_after_reset();
}

const INTEGERS: [i32; 7] = [i32::MIN, -1, 0, 1, 2, 3, i32::MAX];

/// Integer and enumeration parameters: below `min` or outside the enumeration refused with
/// the value named; anything else initializes and steps to finite outputs, or is refused.
fn bad_integer(w: Which, phase: &str, var: &str, x: i32) {
    let vr = w.vr(var);
    let must_refuse = match var {
        "torqueModel" => !(1..=2).contains(&x),
        _ => x < w.min(var).unwrap() as i32,
    };
    let mut f = reach_cs(w, phase);
    let shown = format!("{var} = {x}");
    if must_refuse {
        assert_refused(&mut f, &[&shown], |f| f.set_integer(&[vr], &[x]));
        return;
    }
    let s = f.set_integer(&[vr], &[x]);
    if s == ERROR {
        f.assert_logged(&[&shown]);
        f.assert_usable_after_reset();
        return;
    }
    assert_eq!(s, OK);
    if phase == "instantiated" {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    assert_eq!(f.get_integer(&[vr]), (OK, vec![x]));
    f.clear_log();
    if f.exit() != OK {
        assert!(!f.log().is_empty(), "exit refused silently");
        return;
    }
    assert_finite_outputs(&f, &shown);
    for _ in 0..3 {
        match f.do_step(1e-3) {
            OK | WARNING => assert_finite_outputs(&f, &shown),
            _ => {
                assert!(!f.log().is_empty(), "step refused silently");
                break;
            }
        }
    }
    f.assert_usable_after_reset();
}

/// Boolean parameters take fmi2False (0) and fmi2True (1) only, and only before
/// initialization ends (variability fixed); outputs never. Accepted values initialize and
/// step to finite outputs, or are refused with a message.
fn bad_boolean(w: Which, phase: &str, var: &str, x: i32) {
    let vr = w.vr(var);
    let mut f = reach_cs(w, phase);
    let shown = format!("{var} = {x}");
    let set = |f: &mut Fmu| unsafe { fmi2SetBoolean(f.c, &vr, 1, &x) };
    if var != "contactEvents" || phase == "step" || !(0..=1).contains(&x) {
        // Not settable here: the layer names the variable; settable: the value too.
        let settable = var == "contactEvents" && phase != "step";
        let words: &[&str] = if settable { &[&shown] } else { &[var] };
        assert_refused(&mut f, words, set);
        return;
    }
    assert_eq!(set(&mut f), OK, "{:?}", f.log());
    if phase == "instantiated" {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    let mut back = -1;
    assert_eq!(unsafe { fmi2GetBoolean(f.c, &vr, 1, &mut back) }, OK);
    assert_eq!(back, x);
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    for _ in 0..3 {
        match f.do_step(1e-2) {
            OK | WARNING => assert_finite_outputs(&f, &shown),
            _ => {
                assert!(!f.log().is_empty(), "step refused silently");
                break;
            }
        }
    }
    f.assert_usable_after_reset();
}

fn bad_derivative(w: Which, value_name: &str) {
    let x = value(value_name);
    let mut f = reach_cs(w, "step");
    if !x.is_finite() {
        assert_refused(&mut f, &[&x.to_string()], |f| {
            f.set_derivative(w.input(), x)
        });
        return;
    }
    // The muscle's description bounds |dl_MT/dt| by 10 m/s, faster than any muscle moves.
    if w == Which::Mtu && x.abs() > 10.0 {
        let shown = format!("dl_MT/dt = {x:e} m/s");
        assert_refused(&mut f, &[&shown, "10 m/s"], |f| {
            f.set_derivative(w.input(), x)
        });
        return;
    }
    assert_eq!(f.set_derivative(w.input(), x), OK);
    f.clear_log();
    match f.do_step(1e-3) {
        OK | WARNING => assert_finite_outputs(&f, &format!("derivative {x}")),
        DISCARD | ERROR => assert!(!f.log().is_empty()),
        s => panic!("{s}"),
    }
    f.assert_usable_after_reset();
}

// --- fmi2SetupExperiment and fmi2DoStep arguments ------------------------------------------------

const SETUP: [&str; 8] = [
    "tolerance_nan",
    "tolerance_inf",
    "tolerance_negative",
    "tolerance_zero",
    "tolerance_one",
    "start_nan",
    "start_inf",
    "stop_before_start",
];

fn setup(w: Which, what: &str) {
    let mut f = reach_cs(w, "instantiated");
    let (tol_defined, tol, start, stop_defined, stop, word) = match what {
        "tolerance_nan" => (1, f64::NAN, 0.0, 0, 0.0, "tolerance = NaN"),
        "tolerance_inf" => (1, f64::INFINITY, 0.0, 0, 0.0, "tolerance = inf"),
        "tolerance_negative" => (1, -1e-6, 0.0, 0, 0.0, "tolerance = -1e-6"),
        "tolerance_zero" => (1, 0.0, 0.0, 0, 0.0, "tolerance = 0"),
        "tolerance_one" => (1, 1.0, 0.0, 0, 0.0, "tolerance = 1"),
        "start_nan" => (0, 0.0, f64::NAN, 0, 0.0, "startTime = NaN"),
        "start_inf" => (0, 0.0, f64::INFINITY, 0, 0.0, "startTime = inf"),
        "stop_before_start" => (0, 0.0, 1.0, 1, 0.5, "stopTime = 0.5"),
        _ => panic!("{what}"),
    };
    assert_refused(&mut f, &["fmi2SetupExperiment", word], |f| unsafe {
        fmi2SetupExperiment(f.c, tol_defined, tol, start, stop_defined, stop)
    });
}

/// A step too small to change the time (t + h == t in floating point) would return fmi2OK
/// without the time moving; it is refused.
fn step_below_time_resolution(w: Which) {
    let start = |f: &mut Fmu| {
        assert_eq!(f.setup(1e12), OK);
        assert_eq!(f.enter(), OK);
        if w == Which::Leg {
            assert_eq!(f.set_real(&[w.input()], &[3000.0]), OK);
        }
        assert_eq!(f.exit(), OK);
        f.time = 1e12;
    };
    let mut f = Fmu::new(w);
    start(&mut f);
    let (t, h) = (std::hint::black_box(1e12), 1e-5);
    assert_eq!(
        t + h,
        t,
        "a step of {h} s is below the time's resolution at {t} s"
    );
    assert_refused(&mut f, &["fmi2DoStep", "resolution"], |f| f.do_step(1e-5));
    // A step the time can resolve is fine there.
    let mut g = Fmu::new(w);
    start(&mut g);
    assert_eq!(g.do_step(1e-3), OK, "{:?}", g.log());
    // And a subnormal step from t = 0 is still a step.
    let mut z = Fmu::new(w);
    z.init();
    assert_eq!(z.do_step(5e-324), OK, "{:?}", z.log());
}

const STEP: [&str; 9] = [
    "h_nan",
    "h_inf",
    "h_negative",
    "h_zero",
    "h_negative_zero",
    "t_nan",
    "t_inf",
    "t_ahead",
    "t_behind",
];

fn step(w: Which, what: &str) {
    let mut f = reach_cs(w, "step");
    let t = f.time;
    let (t, h, word) = match what {
        "h_nan" => (t, f64::NAN, "communicationStepSize = NaN"),
        "h_inf" => (t, f64::INFINITY, "communicationStepSize = inf"),
        "h_negative" => (t, -1e-3, "communicationStepSize = -0.001"),
        "h_zero" => (t, 0.0, "communicationStepSize = 0"),
        "h_negative_zero" => (t, -0.0, "communicationStepSize = -0"),
        "t_nan" => (f64::NAN, 1e-3, "currentCommunicationPoint = NaN"),
        "t_inf" => (f64::INFINITY, 1e-3, "currentCommunicationPoint = inf"),
        "t_ahead" => (t + 1e-3, 1e-3, "currentCommunicationPoint = 0.002"),
        "t_behind" => (0.0, 1e-3, "currentCommunicationPoint = 0 "),
        _ => panic!("{what}"),
    };
    assert_refused(&mut f, &["fmi2DoStep", word], |f| unsafe {
        fmi2DoStep(f.c, t, h, 1)
    });
}

// --- serialized states -----------------------------------------------------------------------

const BLOB: [&str; 17] = [
    "free_twice_through_a_copy",
    "set_a_freed_state",
    "set_a_foreign_pointer",
    "free_a_foreign_pointer",
    "states_of_a_freed_instance",
    "truncated_at_every_length",
    "every_bit_flipped",
    "random_corruptions",
    "other_model",
    "other_model_state_pointer",
    "format_version",
    "trailing_byte",
    "phase_code",
    "resealed_field_values",
    "empty",
    "serialize_buffer_too_small",
    "update_state_of_other_model",
];

fn blob(w: Which, what: &str) {
    let mut f = reach_cs(w, "step");
    let good = f.snapshot_bytes().unwrap();
    let n = good.len();
    // Refused blobs: fmi2DeSerializeFMUstate must return fmi2Error and no state.
    let refuse = |f: &Fmu, bytes: &[u8], label: &str| {
        f.clear_log();
        let (s, st) = f.deserialize(bytes);
        assert_eq!(s, ERROR, "{label}: accepted");
        assert!(st.is_null(), "{label}: a state came back");
        let log = f.log();
        assert!(
            log.iter()
                .any(|(s, _, m)| *s == ERROR && m.contains("fmi2DeSerializeFMUstate")),
            "{label}: not logged: {log:?}"
        );
    };
    let before = f.observe();
    match what {
        "free_twice_through_a_copy" => {
            let (_, st) = f.get_state();
            let copy = st;
            assert_eq!(f.free_state(st), OK);
            assert_refused(&mut f, &["fmi2FreeFMUstate", "not a live FMU state"], |f| {
                f.free_state(copy)
            });
            return;
        }
        "set_a_freed_state" => {
            let (_, st) = f.get_state();
            f.free_state(st);
            for function in ["fmi2SetFMUstate", "fmi2SerializedFMUstateSize"] {
                assert_refused(
                    &mut f,
                    &[function, "not a live FMU state"],
                    |f| match function {
                        "fmi2SetFMUstate" => f.set_state(st),
                        _ => f.serialize(st).err().unwrap_or(OK),
                    },
                );
            }
            return;
        }
        "set_a_foreign_pointer" | "free_a_foreign_pointer" => {
            let mut buffer = vec![0u64; 32];
            let st = buffer.as_mut_ptr() as Fmi2FmuState;
            let function = if what == "set_a_foreign_pointer" {
                "fmi2SetFMUstate"
            } else {
                "fmi2FreeFMUstate"
            };
            assert_refused(
                &mut f,
                &[function, "not a live FMU state"],
                |f| match what {
                    "set_a_foreign_pointer" => f.set_state(st),
                    _ => f.free_state(st),
                },
            );
            assert!(buffer.iter().all(|&x| x == 0));
            return;
        }
        "states_of_a_freed_instance" => {
            // fmi2FreeInstance frees every state the instance made (FMI 2.0: "frees all the
            // allocated memory"); a state of a freed instance is refused, not used after free.
            let g = reach_cs(w, "step");
            let (_, st) = g.get_state();
            drop(g);
            assert_refused(&mut f, &["fmi2SetFMUstate", "not a live FMU state"], |f| {
                f.set_state(st)
            });
            return;
        }
        "truncated_at_every_length" => {
            for k in 0..n {
                refuse(&f, &good[..k], &format!("first {k} of {n} bytes"));
            }
        }
        "every_bit_flipped" => {
            for k in 0..n {
                for bit in 0..8 {
                    let mut b = good.clone();
                    b[k] ^= 1 << bit;
                    refuse(&f, &b, &format!("byte {k} bit {bit}"));
                }
                let mut b = good.clone();
                b[k] ^= 0xff;
                refuse(&f, &b, &format!("byte {k} inverted"));
            }
        }
        "random_corruptions" => {
            let mut rng = Rng(0x5eed_0000 + n as u64);
            for trial in 0..20_000 {
                let mut b = good.clone();
                for _ in 0..1 + rng.below(8) {
                    let k = rng.below(n);
                    b[k] ^= 1 + rng.below(255) as u8;
                }
                if rng.below(4) == 0 {
                    b.truncate(rng.below(n));
                }
                if b != good {
                    refuse(&f, &b, &format!("random corruption {trial}"));
                }
            }
        }
        "other_model" => {
            let g = reach_cs(w.other(), "step");
            let theirs = g.snapshot_bytes().unwrap();
            refuse(&f, &theirs, "the other model's state");
            f.assert_logged(&[w.other().info().identifier]);
        }
        "other_model_state_pointer" => {
            let g = reach_cs(w.other(), "step");
            let (_, st) = g.get_state();
            assert_refused(&mut f, &["fmi2SetFMUstate", "not made by"], |f| {
                f.set_state(st)
            });
            assert_refused(&mut f, &["not made by"], |f| {
                f.serialize(st).err().unwrap_or(OK)
            });
            g.free_state(st);
            return; // assert_refused checked and reset
        }
        "update_state_of_other_model" => {
            let g = reach_cs(w.other(), "step");
            let (_, mut st) = g.get_state();
            let theirs = g.serialize(st).unwrap();
            assert_refused(&mut f, &["another model"], |f| unsafe {
                fmi2GetFMUstate(f.c, &mut st)
            });
            assert_eq!(
                g.serialize(st).unwrap(),
                theirs,
                "the other model's state was changed"
            );
            g.free_state(st);
            return; // assert_refused checked and reset
        }
        "format_version" => {
            // The version after this one: a blob from a newer FMU is refused, not misread.
            let newer = dropjump_fmu::layer::state::FORMAT_VERSION + 1;
            let mut b = good.clone();
            b[6..8].copy_from_slice(&newer.to_le_bytes());
            reseal(&mut b);
            refuse(&f, &b, &format!("format version {newer}"));
            f.assert_logged(&[&format!("format {newer}")]);
        }
        "trailing_byte" => {
            let mut b = good[..n - 8].to_vec();
            b.push(0);
            b.extend_from_slice(&[0; 8]);
            reseal(&mut b);
            refuse(&f, &b, "a trailing byte");
        }
        "phase_code" => {
            let mut b = good.clone();
            b[payload_offset(w)] = 8;
            reseal(&mut b);
            refuse(&f, &b, "phase code 8");
        }
        "resealed_field_values" => resealed_field_values(&mut f, &good),
        "empty" => refuse(&f, &[], "empty"),
        "serialize_buffer_too_small" => {
            let (_, st) = f.get_state();
            let mut out = vec![0u8; n - 1];
            assert_refused(&mut f, &["less than"], |f| unsafe {
                fmi2SerializeFMUstate(f.c, st, out.as_mut_ptr() as *mut c_char, n - 1)
            });
            assert!(out.iter().all(|&b| b == 0), "wrote into a buffer too small");
            f.free_state(st);
            return; // assert_refused checked and reset
        }
        _ => panic!("{what}"),
    }
    assert!(before == f.observe(), "refusing blobs changed the instance");
    f.assert_usable_after_reset();
}

/// Blobs with a valid checksum but a field replaced by NaN, infinity, a negative, zero or a
/// huge value: either fmi2DeSerializeFMUstate refuses them, or the state they make must keep
/// every output finite, when read and over a few steps (or those steps are refused).
fn resealed_field_values(f: &mut Fmu, good: &[u8]) {
    let start = payload_offset(f.which) + 1 + 8; // after phase and time
    let end = good.len() - 8 - 1; // before the checksum and the model's flag byte
    let mut findings = Vec::new();
    for at in (start..end).step_by(8) {
        let field = (at - start) / 8;
        for (label, x) in VALUES {
            let mut b = good.to_vec();
            b[at..at + 8].copy_from_slice(&x.to_le_bytes());
            reseal(&mut b);
            let (s, st) = f.deserialize(&b);
            if s != OK {
                assert_eq!(s, ERROR);
                continue;
            }
            assert_eq!(f.set_state(st), OK);
            f.free_state(st);
            let mut problem = non_finite(f);
            for _ in 0..3 {
                if problem.is_some() {
                    break;
                }
                match f.do_step(1e-3) {
                    OK | WARNING => problem = non_finite(f),
                    _ => break,
                }
            }
            if let Some(p) = problem {
                findings.push(format!("model field {field} = {label}: {p}"));
            }
            let (s, st) = f.deserialize(good);
            assert_eq!(s, OK);
            f.set_state(st);
            f.free_state(st);
        }
    }
    assert!(
        findings.is_empty(),
        "{} accepted checksum-valid states that give non-finite outputs:\n{}",
        f.which.info().identifier,
        findings.join("\n")
    );
}

fn non_finite(f: &Fmu) -> Option<String> {
    let (s, v) = f.get_real(&f.which.real_vrs());
    if s != OK {
        return None;
    }
    let bad: Vec<String> = f
        .which
        .reals()
        .iter()
        .zip(&v)
        .filter(|(_, x)| !x.is_finite())
        .map(|(var, x)| format!("{} = {x}", var.name))
        .collect();
    (!bad.is_empty()).then(|| bad.join(", "))
}

// --- the driver (crates/testkit/src/cases.rs, shared with the FMI 2.0 ME and FMI 3.0 suites) ----------

/// Cases that fail for a reason reported and not yet fixed (a finding, not a weakened test).
/// They still run; their failure is printed but does not fail the suite, and one that passes
/// fails it until it is removed from this list.
const KNOWN_FAILURES: &[(&str, &str)] = &[];

fn main() {
    cases::main("hostile callers", case_names, run_case, KNOWN_FAILURES);
}
