//! Hostile callers of FMI 2.0 model exchange through the C ABI, for both FMUs: every function
//! in every phase of the model-exchange state machine, checked against the table of FMI 2.0
//! section 3.2.3 (FMI 2.0.5 text, written out below independently of src/layer/calls.rs);
//! co-simulation calls in a model-exchange instance and model-exchange calls in a
//! co-simulation instance; NULL arrays and wrong lengths; non-finite and out-of-geometry
//! states; a freed component; FMU states carried across interfaces.
//!
//! Each case runs in its own process (this binary re-executes itself with `--case NAME`), so
//! a crash or abort in one case is that case's failure and the others still run.
//!
//! A refused call must return fmi2Error, log an fmi2Error message naming the function (or the
//! value), leave everything a master can observe unchanged (the serialized FMU state and
//! every Real, bit for bit) and leave the instance usable: after fmi2Reset it runs exactly like
//! a new instance. A call the standard allows must not be refused.
//!
//!     cargo test --release --test hostile_me              # every case
//!     cargo test --release --test hostile_me -- allowed/  # the cases whose name contains allowed/
//!     cargo test --release --test hostile_me -- --list

use dropjump_testkit::cases;
use dropjump_testkit::me;

use dropjump_fmu::ffi::fmi2::*;
use dropjump_testkit::*;
use me::*;
use std::ffi::c_char;
use std::ptr::{null, null_mut};

// --- where an instance is -------------------------------------------------------------------

const PHASES: [&str; 6] = [
    "instantiated",
    "init",
    "event",
    "cont",
    "terminated",
    "error",
];

/// Brings a new model-exchange instance into a phase of the FMI 2.0 model-exchange state
/// machine.
fn reach(which: Which, phase: &str) -> Fmu {
    let mut f = Fmu::new_me(which);
    match phase {
        "instantiated" => {}
        "init" => {
            assert_eq!(f.setup(0.0), OK);
            assert_eq!(f.enter(), OK);
        }
        "event" => f.init_me(),
        "cont" => {
            f.init_me();
            assert_eq!(f.enter_ct(), OK, "{:?}", f.log());
        }
        "terminated" => {
            f.init_me();
            assert_eq!(f.enter_ct(), OK);
            f.me_steps(2, 1e-3);
            assert_eq!(f.terminate(), OK, "{:?}", f.log());
        }
        "error" => {
            // As in hostile.rs: only a caught panic leads there from inside; from outside a
            // state whose phase byte says "error", with a valid checksum.
            f.init_me();
            let mut blob = f.snapshot_bytes().unwrap();
            blob[payload_offset(which)] = 7;
            reseal(&mut blob);
            let (s, st) = f.deserialize(&blob);
            assert_eq!(s, OK, "{:?}", f.log());
            assert_eq!(f.set_state(st), OK, "{:?}", f.log());
            f.free_state(st);
            assert!(
                f.reals_bits().is_some(),
                "fmi2GetReal answers in the error state"
            );
            assert_eq!(f.enter_ct(), ERROR);
        }
        _ => panic!("unknown phase {phase}"),
    }
    f.clear_log();
    f
}

// --- the functions and the standard's table -----------------------------------------------

const COMMON: [&str; 20] = [
    "fmi2SetDebugLogging",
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
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
];

const ME_ONLY: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetNominalsOfContinuousStates",
];

const CS_ONLY: [&str; 9] = [
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

const ALL: [&str; 6] = PHASES;
const EVALUATE: [&str; 5] = ["init", "event", "cont", "terminated", "error"];

/// The phases FMI 2.0 allows a function in, in a model-exchange instance: the table of FMI 2.0
/// section 3.2.3 "State Machine of Calling Sequence" (2.0.5 text; "x" and the numbered
/// conditions 1-5, 7 count as allowed, condition 8, "only for a Pure Discrete-Time FMU", not:
/// both FMUs have continuous states). fmi2Reset and fmi2FreeInstance are allowed in every
/// phase and have no case here.
fn allowed(function: &str) -> &'static [&'static str] {
    match function {
        "fmi2SetDebugLogging" => &ALL,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &["instantiated"],
        "fmi2ExitInitializationMode" => &["init"],
        "fmi2Terminate" => &["event", "cont"],
        // 2 in Initialization Mode, 7 in error.
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => &EVALUATE,
        // 1, 3, 4, 5.
        "fmi2SetReal" => &["instantiated", "init", "event", "cont"],
        // 1, 3, 4: not in Continuous-Time Mode.
        "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => &["instantiated", "init", "event"],
        "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => &ALL,
        "fmi2GetDirectionalDerivative" => &EVALUATE,
        "fmi2EnterEventMode" => &["event", "cont"],
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => &["event"],
        // fmi2SetTime in Event Mode is condition 8: only for a pure discrete-time FMU.
        "fmi2CompletedIntegratorStep" | "fmi2SetTime" | "fmi2SetContinuousStates" => &["cont"],
        "fmi2GetEventIndicators" | "fmi2GetContinuousStates" | "fmi2GetDerivatives" => &EVALUATE,
        "fmi2GetNominalsOfContinuousStates" => &ALL,
        f if CS_ONLY.contains(&f) => &[],
        _ => panic!("{function}"),
    }
}

/// The continuous states of a fresh instance in event mode at the start values.
fn start_states(w: Which) -> Vec<f64> {
    let f = reach(w, "event");
    let (s, x) = f.states();
    assert_eq!(s, OK);
    x
}

/// Another instance of the same model in event mode, for the FMU-state calls: a live state of
/// it, and that state serialized.
struct Donor {
    g: Fmu,
    st: Fmi2FmuState,
    blob: Vec<u8>,
}

fn donor(w: Which) -> Donor {
    let g = reach(w, "event");
    let (s, st) = g.get_state();
    assert_eq!(s, OK);
    let blob = g.serialize(st).unwrap();
    Donor { g, st, blob }
}

/// Calls `function` on `f` with arguments that are valid where the function is allowed.
fn call(f: &mut Fmu, function: &str, d: &Donor) -> i32 {
    let c = f.c;
    let w = f.which;
    let input = w.input();
    let good_input = match w {
        Which::Mtu => 0.30,
        Which::Leg => 1000.0,
    };
    let output = match w {
        Which::Mtu => w.vr("F_MT"),
        Which::Leg => w.vr("l_MT"),
    };
    let (ints, bools): (Vec<u32>, Vec<u32>) = match w {
        Which::Mtu => (vec![], vec![w.vr("activationDynamics")]),
        Which::Leg => (vec![w.vr("n_legs")], vec![w.vr("contactEvents")]),
    };
    let x0 = start_states(w);
    let mut r = [0.0f64; 64];
    let mut i = [0i32; 8];
    let mut strings = [null::<c_char>(); 8];
    unsafe {
        match function {
            "fmi2SetDebugLogging" => fmi2SetDebugLogging(c, 1, 0, null()),
            "fmi2SetupExperiment" => fmi2SetupExperiment(c, 0, 0.0, f.time, 0, 0.0),
            "fmi2EnterInitializationMode" => fmi2EnterInitializationMode(c),
            "fmi2ExitInitializationMode" => fmi2ExitInitializationMode(c),
            "fmi2Terminate" => fmi2Terminate(c),
            "fmi2GetReal" => {
                let vr = w.real_vrs();
                fmi2GetReal(c, vr.as_ptr(), vr.len(), r.as_mut_ptr())
            }
            "fmi2GetInteger" => fmi2GetInteger(c, ints.as_ptr(), ints.len(), i.as_mut_ptr()),
            "fmi2GetBoolean" => fmi2GetBoolean(c, bools.as_ptr(), bools.len(), i.as_mut_ptr()),
            "fmi2GetString" => fmi2GetString(c, null(), 0, strings.as_mut_ptr()),
            "fmi2SetReal" => fmi2SetReal(c, &input, 1, &good_input),
            // No values: only the phase decides.
            "fmi2SetInteger" => fmi2SetInteger(c, null(), 0, i.as_ptr()),
            "fmi2SetBoolean" => fmi2SetBoolean(c, null(), 0, i.as_ptr()),
            "fmi2SetString" => fmi2SetString(c, null(), 0, strings.as_ptr()),
            "fmi2GetFMUstate" => {
                let mut st = null_mut();
                let s = fmi2GetFMUstate(c, &mut st);
                if !st.is_null() {
                    fmi2FreeFMUstate(c, &mut st);
                }
                s
            }
            "fmi2SetFMUstate" => fmi2SetFMUstate(c, d.st),
            "fmi2FreeFMUstate" => {
                let (_, mut st) = d.g.get_state();
                fmi2FreeFMUstate(c, &mut st)
            }
            "fmi2SerializedFMUstateSize" => {
                let mut n = 0usize;
                fmi2SerializedFMUstateSize(c, d.st, &mut n)
            }
            "fmi2SerializeFMUstate" => {
                let mut out = vec![0u8; d.blob.len()];
                fmi2SerializeFMUstate(c, d.st, out.as_mut_ptr() as *mut c_char, out.len())
            }
            "fmi2DeSerializeFMUstate" => {
                let mut st = null_mut();
                let s = fmi2DeSerializeFMUstate(
                    c,
                    d.blob.as_ptr() as *const c_char,
                    d.blob.len(),
                    &mut st,
                );
                if !st.is_null() {
                    d.g.free_state(st);
                }
                s
            }
            "fmi2GetDirectionalDerivative" => {
                fmi2GetDirectionalDerivative(c, &output, 1, &input, 1, &1.0, r.as_mut_ptr())
            }
            "fmi2EnterEventMode" => fmi2EnterEventMode(c),
            "fmi2NewDiscreteStates" => {
                let mut info = EventInfo::default();
                fmi2NewDiscreteStates(c, &mut info)
            }
            "fmi2EnterContinuousTimeMode" => fmi2EnterContinuousTimeMode(c),
            "fmi2CompletedIntegratorStep" => {
                let (mut a, mut b) = (0, 0);
                fmi2CompletedIntegratorStep(c, 1, &mut a, &mut b)
            }
            "fmi2SetTime" => fmi2SetTime(c, f.time),
            "fmi2SetContinuousStates" => fmi2SetContinuousStates(c, x0.as_ptr(), x0.len()),
            "fmi2GetEventIndicators" => fmi2GetEventIndicators(c, r.as_mut_ptr(), nz(w)),
            "fmi2GetContinuousStates" => fmi2GetContinuousStates(c, r.as_mut_ptr(), nx(w)),
            "fmi2GetDerivatives" => fmi2GetDerivatives(c, r.as_mut_ptr(), nx(w)),
            "fmi2GetNominalsOfContinuousStates" => {
                fmi2GetNominalsOfContinuousStates(c, r.as_mut_ptr(), nx(w))
            }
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
            _ => panic!("{function}"),
        }
    }
}

/// The core assertion: `refused` returns fmi2Error, logs an Error naming every word, changes
/// nothing observable, and the instance runs like a new one after fmi2Reset (a model-exchange
/// run for a model-exchange instance `me`, a co-simulation run otherwise).
fn assert_refused(f: &mut Fmu, me: bool, words: &[&str], refused: impl FnOnce(&mut Fmu) -> i32) {
    assert_refused_unchanged(f, words, refused);
    if me {
        f.assert_me_usable_after_reset();
    } else {
        f.assert_usable_after_reset();
    }
}

// --- the cases --------------------------------------------------------------------------------

const NULLS: [&str; 8] = [
    "SetContinuousStates",
    "GetContinuousStates",
    "GetDerivatives",
    "GetNominalsOfContinuousStates",
    "GetEventIndicators",
    "NewDiscreteStates",
    "CompletedIntegratorStep_enterEventMode",
    "CompletedIntegratorStep_terminateSimulation",
];

const VECTORS: [&str; 5] = [
    "SetContinuousStates",
    "GetContinuousStates",
    "GetDerivatives",
    "GetNominalsOfContinuousStates",
    "GetEventIndicators",
];

/// Wrong lengths of a vector call: every length from 0 to the right one + 2 but the right one.
fn wrong_lengths(w: Which, vector: &str) -> Vec<usize> {
    let n = if vector == "GetEventIndicators" {
        nz(w)
    } else {
        nx(w)
    };
    (0..=n + 2).filter(|&k| k != n).collect()
}

fn case_names() -> Vec<String> {
    let mut v = Vec::new();
    for w in BOTH {
        let m = w.name();
        for phase in PHASES {
            for function in COMMON.iter().chain(&ME_ONLY).chain(&CS_ONLY) {
                if !allowed(function).contains(&phase) {
                    v.push(format!("state/{m}/{phase}/{function}"));
                } else {
                    v.push(format!("allowed/{m}/{phase}/{function}"));
                }
            }
        }
        // fmi2SetReal of a continuous-time state in Continuous-Time Mode (condition 5).
        for i in 0..nx(w) {
            v.push(format!(
                "allowed/{m}/cont/fmi2SetReal_state/{}",
                state_name(w, i)
            ));
        }
        for phase in [
            "instantiated",
            "init",
            "step",
            "failed",
            "terminated",
            "error",
        ] {
            for function in ME_ONLY {
                v.push(format!("me_in_cs/{m}/{phase}/{function}"));
            }
        }
        for what in NULLS {
            if what == "GetEventIndicators" && nz(w) == 0 {
                continue; // no event indicators: NULL with 0 is a valid call
            }
            v.push(format!("null/{m}/{what}"));
        }
        for vector in VECTORS {
            for n in wrong_lengths(w, vector) {
                v.push(format!("length/{m}/{vector}/{n}"));
            }
        }
        for what in bad_states(w) {
            v.push(format!("set_states/{m}/{what}"));
        }
        // Co-simulation's table (FMI 2.0 4.2.4) allows the FMU-state calls in state error too.
        for function in ["fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2SetDebugLogging"] {
            v.push(format!("cs_allowed/{m}/error/{function}"));
        }
        for what in ["nan", "inf", "-inf"] {
            v.push(format!("set_time/{m}/{what}"));
        }
        v.push(format!("event_indicators/{m}/match_variables"));
        v.push(format!("freed/{m}/every_function"));
        v.push(format!("freed/{m}/slot_reused"));
        for phase in ["event", "cont", "terminated"] {
            v.push(format!("cross_state/{m}/me_to_cs/{phase}"));
            v.push(format!("cross_blob/{m}/me_to_cs/{phase}"));
        }
        for phase in ["step", "terminated"] {
            v.push(format!("cross_state/{m}/cs_to_me/{phase}"));
            v.push(format!("cross_blob/{m}/cs_to_me/{phase}"));
        }
        v.push(format!("instantiate/{m}/me_guid_wrong"));
    }
    v
}

fn run_case(name: &str) {
    let parts: Vec<&str> = name.split('/').collect();
    match parts[..] {
        ["state", m, phase, function] => {
            let w = Which::parse(m);
            let d = donor(w);
            let mut f = reach(w, phase);
            assert_refused(&mut f, true, &[function], |f| call(f, function, &d));
        }
        ["allowed", m, phase, function] => {
            let w = Which::parse(m);
            let d = donor(w);
            let mut f = reach(w, phase);
            let s = call(&mut f, function, &d);
            assert!(
                s == OK || s == WARNING,
                "{function} in {phase}: the standard allows it, the FMU returned {s}: {:?}",
                f.log()
            );
        }
        ["allowed", m, "cont", "fmi2SetReal_state", state] => {
            let w = Which::parse(m);
            let f = reach(w, "cont");
            let vr = w.vr(state);
            let x = f.value(state);
            let s = f.set_real(&[vr], &[x]);
            assert!(
                s == OK || s == WARNING,
                "fmi2SetReal of the state {state} in Continuous-Time Mode (FMI 2.0 3.2.3, condition 5): {s} {:?}",
                f.log()
            );
        }
        ["me_in_cs", m, phase, function] => {
            let w = Which::parse(m);
            let d = donor(w);
            let mut f = reach_cs(w, phase);
            assert_refused(&mut f, false, &[function], |f| call(f, function, &d));
        }
        ["null", m, what] => null_array(Which::parse(m), what),
        ["length", m, vector, n] => wrong_length(Which::parse(m), vector, n.parse().unwrap()),
        ["set_states", m, what] => set_bad_states(Which::parse(m), what),
        ["cs_allowed", m, "error", function] => {
            let w = Which::parse(m);
            let g = reach_cs(w, "step");
            let (s, st) = g.get_state();
            assert_eq!(s, OK);
            let blob = g.serialize(st).unwrap();
            let d = Donor { g, st, blob };
            let mut f = reach_cs(w, "error");
            let s = call(&mut f, function, &d);
            assert!(
                s == OK || s == WARNING,
                "{function} in a co-simulation instance in state error: the standard allows it, the FMU returned {s}: {:?}",
                f.log()
            );
        }
        ["set_time", m, what] => {
            let t = match what {
                "nan" => f64::NAN,
                "inf" => f64::INFINITY,
                _ => f64::NEG_INFINITY,
            };
            let mut f = reach(Which::parse(m), "cont");
            assert_refused(&mut f, true, &["fmi2SetTime"], |f| f.set_time(t));
        }
        ["event_indicators", m, _] => event_indicators_match(Which::parse(m)),
        ["freed", m, "every_function"] => freed_every_function(Which::parse(m)),
        ["freed", m, "slot_reused"] => freed_slot_reused(Which::parse(m)),
        ["cross_state", m, dir, phase] => cross(Which::parse(m), dir, phase, false),
        ["cross_blob", m, dir, phase] => cross(Which::parse(m), dir, phase, true),
        ["instantiate", m, "me_guid_wrong"] => {
            let w = Which::parse(m);
            let book = new_book();
            let cb = callbacks(&*book);
            let mut guid = w.info().guid.to_string();
            guid.pop();
            let c = instantiate_raw(Some("x"), ME, Some(&guid), Some(&cb));
            assert!(c.is_null());
            let log = book.entries();
            assert!(
                log.iter().any(|(s, _, msg)| *s == ERROR
                    && msg.contains("fmi2Instantiate")
                    && msg.contains(&guid)),
                "{log:?}"
            );
        }
        _ => panic!("unknown case {name}"),
    }
}

fn null_array(w: Which, what: &str) {
    let phase = if what == "NewDiscreteStates" {
        "event"
    } else {
        "cont"
    };
    let mut f = reach(w, phase);
    let function = format!("fmi2{}", what.split('_').next().unwrap());
    assert_refused(&mut f, true, &[&function, "NULL"], |f| unsafe {
        let c = f.c;
        let mut b = 0;
        match what {
            "SetContinuousStates" => fmi2SetContinuousStates(c, null(), nx(w)),
            "GetContinuousStates" => fmi2GetContinuousStates(c, null_mut(), nx(w)),
            "GetDerivatives" => fmi2GetDerivatives(c, null_mut(), nx(w)),
            "GetNominalsOfContinuousStates" => {
                fmi2GetNominalsOfContinuousStates(c, null_mut(), nx(w))
            }
            "GetEventIndicators" => fmi2GetEventIndicators(c, null_mut(), nz(w)),
            "NewDiscreteStates" => fmi2NewDiscreteStates(c, null_mut()),
            "CompletedIntegratorStep_enterEventMode" => {
                fmi2CompletedIntegratorStep(c, 1, null_mut(), &mut b)
            }
            "CompletedIntegratorStep_terminateSimulation" => {
                fmi2CompletedIntegratorStep(c, 1, &mut b, null_mut())
            }
            _ => panic!("{what}"),
        }
    });
}

const SENTINEL: f64 = -12345.678;

fn wrong_length(w: Which, vector: &str, n: usize) {
    let mut f = reach(w, "cont");
    let function = format!("fmi2{vector}");
    // A buffer long enough for n, filled with a sentinel: a refused getter writes nothing.
    let mut buf = vec![SENTINEL; n + 4];
    let x0 = start_states(w);
    let mut given = x0.clone();
    given.resize(n, x0[0]);
    let written = std::cell::Cell::new(false);
    assert_refused(&mut f, true, &[&function, &n.to_string()], |f| unsafe {
        let c = f.c;
        let s = match vector {
            "SetContinuousStates" => fmi2SetContinuousStates(c, given.as_ptr(), n),
            "GetContinuousStates" => fmi2GetContinuousStates(c, buf.as_mut_ptr(), n),
            "GetDerivatives" => fmi2GetDerivatives(c, buf.as_mut_ptr(), n),
            "GetNominalsOfContinuousStates" => {
                fmi2GetNominalsOfContinuousStates(c, buf.as_mut_ptr(), n)
            }
            "GetEventIndicators" => fmi2GetEventIndicators(c, buf.as_mut_ptr(), n),
            _ => panic!("{vector}"),
        };
        written.set(buf.iter().any(|&x| x != SENTINEL));
        s
    });
    assert!(!written.get(), "a refused {function} wrote into the array");
}

fn set_bad_states(w: Which, what: &str) {
    let (name, value) = what.split_once('=').unwrap();
    let x: f64 = value.parse().unwrap();
    let mut f = reach(w, "cont");
    // A few steps in, so the state kept is not the start state.
    f.me_steps(3, 1e-3);
    f.clear_log();
    let (_, kept) = f.states();
    let i = (0..nx(w)).find(|&i| state_name(w, i) == name).unwrap();
    let mut bad = kept.clone();
    bad[i] = x;
    let set_and_keep = |f: &mut Fmu| {
        let s = f.set_states(&bad);
        let (g, now) = f.states();
        assert_eq!(g, OK);
        assert!(
            now.iter()
                .map(|x| x.to_bits())
                .eq(kept.iter().map(|x| x.to_bits())),
            "the state was not kept: {kept:?} became {now:?}"
        );
        s
    };
    let words = ["fmi2SetContinuousStates", name];
    if !x.is_finite() {
        // A master's mistake: refused.
        assert_refused(&mut f, true, &words, set_and_keep);
        return;
    }
    // Finite but outside the model's domain, as an integrator's trial may be: fmi2Discard
    // (FMI 2.0 §2.1.3), nothing changed, and the integration goes on from the kept state.
    let before = f.observe();
    let s = set_and_keep(&mut f);
    assert_eq!(s, DISCARD, "status {s}, log {:?}", f.log());
    f.assert_logged_with(DISCARD, &words);
    assert!(
        before == f.observe(),
        "the discarded call changed the instance"
    );
    assert_eq!(f.set_states(&kept), OK, "{:?}", f.log());
    f.me_steps(3, 1e-3);
    f.assert_me_usable_after_reset();
}

fn event_indicators_match(w: Which) {
    let mut f = reach(w, "cont");
    f.me_steps(3, 1e-3);
    let (s, z) = f.event_indicators();
    assert_eq!(s, OK);
    let vrs = w.info().event_indicators.to_vec();
    assert_eq!(z.len(), vrs.len());
    let (s, v) = f.get_real(&vrs);
    assert_eq!(s, OK);
    assert!(z
        .iter()
        .map(|x| x.to_bits())
        .eq(v.iter().map(|x| x.to_bits())));
    if w == Which::Leg {
        assert_eq!(vrs, vec![w.vr("GRF"), w.vr("footAngle")]);
    }
}

/// Every function with a freed component returns fmi2Error and touches nothing.
fn freed_every_function(w: Which) {
    let d = donor(w);
    let f = reach(w, "cont");
    let c = f.c;
    drop(f); // fmi2FreeInstance
    let mut ghost = Fmu {
        c,
        which: w,
        book: new_book(),
        time: 0.0,
    };
    for function in COMMON.iter().chain(&ME_ONLY).chain(&CS_ONLY) {
        assert_eq!(
            call(&mut ghost, function, &d),
            ERROR,
            "{function} with a freed component"
        );
    }
    unsafe {
        assert_eq!(fmi2Reset(c), ERROR);
        fmi2FreeInstance(c); // a second free is ignored
    }
    ghost.c = null_mut();
    std::mem::forget(ghost);
}

/// A freed handle does not reach the instance made after it in the same slot.
fn freed_slot_reused(w: Which) {
    let f = reach(w, "cont");
    let old = f.c;
    drop(f);
    let mut g = reach(w, "cont");
    let before = g.observe();
    unsafe {
        assert_eq!(fmi2SetTime(old, 5.0), ERROR);
        let x = start_states(w);
        assert_eq!(fmi2SetContinuousStates(old, x.as_ptr(), x.len()), ERROR);
        assert_eq!(fmi2EnterEventMode(old), ERROR);
        assert_eq!(fmi2Terminate(old), ERROR);
        assert_eq!(fmi2Reset(old), ERROR);
        fmi2FreeInstance(old);
    }
    assert!(
        before == g.observe(),
        "a freed handle changed a live instance"
    );
    assert!(g.log().is_empty(), "{:?}", g.log());
    g.me_steps(3, 1e-3);
}

/// An FMU state of one interface set into an instance of the other interface of the same
/// model (directly, or serialized and deserialized there) is refused.
fn cross(w: Which, dir: &str, phase: &str, through_bytes: bool) {
    let (from, mut to, to_me) = match dir {
        "me_to_cs" => (reach(w, phase), reach_cs(w, "step"), false),
        "cs_to_me" => (reach_cs(w, phase), reach(w, "cont"), true),
        _ => panic!("{dir}"),
    };
    let (s, st) = from.get_state();
    assert_eq!(s, OK);
    let blob = from.serialize(st).unwrap();
    if through_bytes {
        let (s, theirs) = to.deserialize(&blob);
        // Refused here or, at the latest, by fmi2SetFMUstate below.
        if s == ERROR {
            return;
        }
        assert_eq!(s, OK);
        assert_refused(&mut to, to_me, &["fmi2SetFMUstate"], |f| {
            f.set_state(theirs)
        });
        to.free_state(theirs);
    } else {
        assert_refused(&mut to, to_me, &["fmi2SetFMUstate"], |f| f.set_state(st));
    }
    from.free_state(st);
}

// --- the driver ----------------------------------------------------------------------------------

/// Cases that fail for a reason reported and not yet fixed in src/ (findings against the
/// standard); empty: every case passes.
const KNOWN_FAILURES: &[(&str, &str)] = &[];

fn main() {
    cases::main(
        "hostile FMI 2.0 model-exchange callers",
        case_names,
        run_case,
        KNOWN_FAILURES,
    );
}
