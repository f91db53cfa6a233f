//! Hostile callers of the FMI 3.0 C ABI, co-simulation and model exchange, for both FMUs:
//! every fmi3 function in every state of the FMI 3.0 state machines (FMI 3.0.2, sections 2.3,
//! 3.2 and 4.2, "Allowed Function Calls" of each state, written out below independently of
//! src/layer/calls.rs), NULL pointers, nValues ≠ nValueReferences, wrong lengths, wrong
//! instantiation tokens, scheduled execution, Booleans other than 0/1, FMI 2.0 handles given
//! to fmi3 functions and the reverse, non-finite and out-of-geometry states, freed instances.
//!
//! Each case runs in its own process (this binary re-executes itself with `--case NAME`), so
//! a crash or abort in one case is that case's failure and the others still run.
//!
//! A refused call must return fmi3Error, log an fmi3Error message naming the function (or the
//! value), leave everything an importer can observe unchanged (the serialized FMU state and
//! every Float64, bit for bit) and leave the instance usable: after fmi3Reset it runs exactly
//! like a new instance. A call the standard allows must not be refused.
//!
//!     cargo test --release --test hostile_fmi3              # every case
//!     cargo test --release --test hostile_fmi3 -- state/me/ # the cases whose name contains state/me/
//!     cargo test --release --test hostile_fmi3 -- --list

use dropjump_testkit::cases;
use dropjump_testkit::fmi3;

use dropjump_fmu::ffi::fmi3::*;
use dropjump_fmu::layer::variables::Kind;
use dropjump_testkit::{
    bad_states, nx, nz, state_name, CoSimFmu, Which, BOTH, DISCARD, ERROR, OK, WARNING,
};
use fmi3::*;
use std::ffi::{c_char, c_void};
use std::ptr::{null, null_mut};

// --- where an instance is -------------------------------------------------------------------

const ME_PHASES: [&str; 5] = ["instantiated", "init", "event", "cont", "terminated"];
const CS_PHASES: [&str; 4] = ["instantiated", "init", "step", "terminated"];

fn phases(iface: Iface) -> &'static [&'static str] {
    match iface {
        Iface::Me => &ME_PHASES,
        Iface::Cs => &CS_PHASES,
    }
}

fn reach(which: Which, iface: Iface, phase: &str) -> Fmu3 {
    let mut f = Fmu3::new(which, iface);
    match (iface, phase) {
        (_, "instantiated") => {}
        (_, "init") => assert_eq!(f.enter(0.0), OK),
        (Iface::Me, "event") => f.init(),
        (Iface::Me, "cont") => {
            f.init();
            assert_eq!(f.enter_ct(), OK, "{:?}", f.log());
        }
        (Iface::Me, "terminated") => {
            f.init();
            assert_eq!(f.enter_ct(), OK);
            f.me_steps(2, 1e-3);
            assert_eq!(f.terminate(), OK, "{:?}", f.log());
        }
        (Iface::Cs, "step") => {
            f.init();
            assert_eq!(f.step(1e-3), OK, "{:?}", f.log());
        }
        (Iface::Cs, "terminated") => {
            f.init();
            assert_eq!(f.step(1e-3), OK);
            assert_eq!(f.terminate(), OK);
        }
        _ => panic!("unknown phase {phase} of {iface:?}"),
    }
    f.clear_log();
    f
}

// --- the functions and the standard's state machines -------------------------------------------

/// Every fmi3 function that takes an instance, but fmi3FreeInstance and fmi3Reset (allowed in
/// every state) .
const FUNCTIONS: [&str; 70] = [
    "fmi3SetDebugLogging",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
    "fmi3GetVersion_unused",
];

fn functions() -> impl Iterator<Item = &'static str> {
    FUNCTIONS
        .iter()
        .copied()
        .filter(|f| !f.ends_with("_unused"))
}

/// What these FMUs do not provide, so an importer must not call it and the FMU refuses it in
/// every state: configuration mode (no structural parameters, FMI 3.0 2.3.2), dependencies
/// (providesPerElementDependencies false), clocks (no Clock
/// variables: any value reference is unknown), fmi3EvaluateDiscreteStates
/// (providesEvaluateDiscreteStates false), scheduled execution's fmi3ActivateModelPartition.
fn not_provided(function: &str) -> bool {
    matches!(
        function,
        "fmi3EnterConfigurationMode"
            | "fmi3ExitConfigurationMode"
            | "fmi3GetNumberOfVariableDependencies"
            | "fmi3GetVariableDependencies"
            | "fmi3GetClock"
            | "fmi3SetClock"
            | "fmi3GetIntervalDecimal"
            | "fmi3GetIntervalFraction"
            | "fmi3GetShiftDecimal"
            | "fmi3GetShiftFraction"
            | "fmi3SetIntervalDecimal"
            | "fmi3SetIntervalFraction"
            | "fmi3SetShiftDecimal"
            | "fmi3SetShiftFraction"
            | "fmi3EvaluateDiscreteStates"
            | "fmi3ActivateModelPartition"
    )
}

fn is_get(function: &str) -> bool {
    function.starts_with("fmi3Get")
        && ["Float", "Int", "UInt", "Boolean", "String", "Binary"]
            .iter()
            .any(|t| function[7..].starts_with(t))
}

fn is_set(function: &str) -> bool {
    function.starts_with("fmi3Set")
        && ["Float", "Int", "UInt", "Boolean", "String", "Binary"]
            .iter()
            .any(|t| function[7..].starts_with(t))
}

const FMU_STATE: [&str; 7] = [
    "fmi3SetDebugLogging",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
];

/// The states of the FMI 3.0.2 state machine a function is allowed in, for an instance of
/// `iface` that does not use event mode in co-simulation (hasEventMode is false). `None`: the
/// reading of the standard is ambiguous there, no case is made (fmi3Get{VariableType} in
/// Instantiated: the table of 2.3.3 lists "get start values", its "Allowed Function Calls" do
/// not).
fn allowed(function: &str, iface: Iface, phase: &str) -> Option<bool> {
    use Iface::*;
    if not_provided(function) {
        return Some(false);
    }
    // Super state FMU State Settable (2.3.1): every state of these state machines.
    if FMU_STATE.contains(&function) {
        return Some(true);
    }
    if is_get(function) {
        if phase == "instantiated" {
            return None;
        }
        // Initialization Mode, Event Mode, Continuous-Time Mode, Step Mode, Terminated.
        return Some(true);
    }
    if is_set(function) {
        return Some(phase != "terminated");
    }
    let states: &[&str] = match (function, iface) {
        ("fmi3EnterInitializationMode", _) => &["instantiated"],
        ("fmi3ExitInitializationMode", _) => &["init"],
        // Super state Initialized (2.3.5).
        ("fmi3Terminate", Me) => &["event", "cont"],
        ("fmi3Terminate", Cs) => &["step"],
        // Continuous-Time Mode (3.2.1) only; in co-simulation not with eventModeUsed false.
        ("fmi3EnterEventMode", Me) => &["cont"],
        ("fmi3EnterEventMode", Cs) => &[],
        // Event Mode (2.3.6), model exchange only.
        ("fmi3UpdateDiscreteStates" | "fmi3EnterContinuousTimeMode", Me) => &["event"],
        ("fmi3UpdateDiscreteStates" | "fmi3EnterContinuousTimeMode", Cs) => &[],
        // Co-simulation's way out of Event Mode: never reached here.
        ("fmi3EnterStepMode", _) => &[],
        ("fmi3CompletedIntegratorStep" | "fmi3SetTime" | "fmi3SetContinuousStates", Me) => {
            &["cont"]
        }
        (
            "fmi3GetContinuousStateDerivatives"
            | "fmi3GetEventIndicators"
            | "fmi3GetContinuousStates"
            | "fmi3GetNominalsOfContinuousStates",
            Me,
        ) => &["init", "event", "cont", "terminated"],
        // Instantiated (2.3.3) and Event Mode (2.3.6) list them; "only in Model Exchange".
        ("fmi3GetNumberOfEventIndicators" | "fmi3GetNumberOfContinuousStates", Me) => {
            &["instantiated", "event"]
        }
        (
            "fmi3CompletedIntegratorStep"
            | "fmi3SetTime"
            | "fmi3SetContinuousStates"
            | "fmi3GetContinuousStateDerivatives"
            | "fmi3GetEventIndicators"
            | "fmi3GetContinuousStates"
            | "fmi3GetNominalsOfContinuousStates"
            | "fmi3GetNumberOfEventIndicators"
            | "fmi3GetNumberOfContinuousStates",
            Cs,
        ) => &[],
        // Wherever the unknowns have values (2.2.11; 2.3.4–2.3.9).
        ("fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative", Me) => {
            &["init", "event", "cont", "terminated"]
        }
        ("fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative", Cs) => {
            &["init", "step", "terminated"]
        }
        // Step Mode (4.2.1) and Terminated (2.3.9).
        ("fmi3GetOutputDerivatives", Cs) => &["step", "terminated"],
        ("fmi3DoStep", Cs) => &["step"],
        ("fmi3GetOutputDerivatives" | "fmi3DoStep", Me) => &[],
        _ => panic!("{function} {iface:?}"),
    };
    Some(states.contains(&phase))
}

/// Value references of a kind, for the getters.
fn vrs_of(w: Which, kind: Kind) -> Vec<u32> {
    w.info()
        .variables
        .iter()
        .filter(|v| v.kind == kind)
        .map(|v| v.vr)
        .collect()
}

/// Another instance of the same model and interface, initialized, for the FMU-state calls: a
/// live state of it, and that state serialized.
struct Donor {
    g: Fmu3,
    st: Fmi3FmuState,
    blob: Vec<u8>,
}

fn donor(w: Which, iface: Iface) -> Donor {
    let phase = match iface {
        Iface::Cs => "step",
        Iface::Me => "event",
    };
    let g = reach(w, iface, phase);
    let (s, st) = g.get_state();
    assert_eq!(s, OK);
    let blob = g.serialize(st).unwrap();
    Donor { g, st, blob }
}

fn start_states(w: Which) -> Vec<f64> {
    let f = reach(w, Iface::Me, "event");
    let (s, x) = f.states();
    assert_eq!(s, OK);
    x
}

fn output_of(w: Which) -> u32 {
    match w {
        Which::Mtu => w.vr("F_MT"),
        Which::Leg => w.vr("l_MT"),
    }
}

/// Calls `function` on instance `c` (of model `w`, at time `t`) with arguments that are valid
/// where the function is allowed.
fn call(c: Fmi3Instance, w: Which, t: f64, function: &str, d: &Donor) -> i32 {
    let input = w.input();
    let good_input = match w {
        Which::Mtu => 0.30,
        Which::Leg => 1000.0,
    };
    let output = output_of(w);
    let reals = w.real_vrs();
    let ints = vrs_of(w, Kind::Integer);
    let enums = vrs_of(w, Kind::Enumeration);
    let bools = vrs_of(w, Kind::Boolean);
    let x0 = start_states(w);
    let mut r = [0.0f64; 64];
    let mut i32s = [0i32; 8];
    let mut i64s = [0i64; 8];
    let mut u64s = [0u64; 8];
    let mut b = [0u8; 8];
    let mut sizes = [0usize; 8];
    let mut n = 0usize;
    let mut ptrs = [null::<c_char>(); 8];
    let mut bins = [null::<u8>(); 8];
    let mut buf = [0u8; 64];
    let vr0 = 0u32;
    unsafe {
        match function {
            "fmi3SetDebugLogging" => fmi3SetDebugLogging(c, 1, 0, null()),
            "fmi3EnterInitializationMode" => fmi3EnterInitializationMode(c, 0, 0.0, t, 0, 0.0),
            "fmi3ExitInitializationMode" => fmi3ExitInitializationMode(c),
            "fmi3EnterEventMode" => fmi3EnterEventMode(c),
            "fmi3Terminate" => fmi3Terminate(c),
            "fmi3GetFloat64" => {
                fmi3GetFloat64(c, reals.as_ptr(), reals.len(), r.as_mut_ptr(), reals.len())
            }
            "fmi3GetInt32" => {
                fmi3GetInt32(c, ints.as_ptr(), ints.len(), i32s.as_mut_ptr(), ints.len())
            }
            "fmi3GetInt64" => fmi3GetInt64(
                c,
                enums.as_ptr(),
                enums.len(),
                i64s.as_mut_ptr(),
                enums.len(),
            ),
            "fmi3GetBoolean" => {
                fmi3GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr(), bools.len())
            }
            "fmi3SetFloat64" => fmi3SetFloat64(c, &input, 1, &good_input, 1),
            // No values: only the state decides.
            "fmi3SetInt32" => fmi3SetInt32(c, null(), 0, i32s.as_ptr(), 0),
            "fmi3SetInt64" => fmi3SetInt64(c, null(), 0, i64s.as_ptr(), 0),
            "fmi3SetBoolean" => fmi3SetBoolean(c, null(), 0, b.as_ptr(), 0),
            "fmi3GetFloat32" => fmi3GetFloat32(c, null(), 0, r.as_mut_ptr() as *mut f32, 0),
            "fmi3SetFloat32" => fmi3SetFloat32(c, null(), 0, r.as_ptr() as *const f32, 0),
            "fmi3GetInt8" => fmi3GetInt8(c, null(), 0, b.as_mut_ptr() as *mut i8, 0),
            "fmi3SetInt8" => fmi3SetInt8(c, null(), 0, b.as_ptr() as *const i8, 0),
            "fmi3GetUInt8" => fmi3GetUInt8(c, null(), 0, b.as_mut_ptr(), 0),
            "fmi3SetUInt8" => fmi3SetUInt8(c, null(), 0, b.as_ptr(), 0),
            "fmi3GetInt16" => fmi3GetInt16(c, null(), 0, i32s.as_mut_ptr() as *mut i16, 0),
            "fmi3SetInt16" => fmi3SetInt16(c, null(), 0, i32s.as_ptr() as *const i16, 0),
            "fmi3GetUInt16" => fmi3GetUInt16(c, null(), 0, i32s.as_mut_ptr() as *mut u16, 0),
            "fmi3SetUInt16" => fmi3SetUInt16(c, null(), 0, i32s.as_ptr() as *const u16, 0),
            "fmi3GetUInt32" => fmi3GetUInt32(c, null(), 0, i32s.as_mut_ptr() as *mut u32, 0),
            "fmi3SetUInt32" => fmi3SetUInt32(c, null(), 0, i32s.as_ptr() as *const u32, 0),
            "fmi3GetUInt64" => fmi3GetUInt64(c, null(), 0, u64s.as_mut_ptr(), 0),
            "fmi3SetUInt64" => fmi3SetUInt64(c, null(), 0, u64s.as_ptr(), 0),
            "fmi3GetString" => fmi3GetString(c, null(), 0, ptrs.as_mut_ptr(), 0),
            "fmi3SetString" => fmi3SetString(c, null(), 0, ptrs.as_ptr(), 0),
            "fmi3GetBinary" => {
                fmi3GetBinary(c, null(), 0, sizes.as_mut_ptr(), bins.as_mut_ptr(), 0)
            }
            "fmi3SetBinary" => fmi3SetBinary(c, null(), 0, sizes.as_ptr(), bins.as_ptr(), 0),
            // No Clock variables: value reference 0 is the independent variable.
            "fmi3GetClock" => fmi3GetClock(c, &vr0, 1, b.as_mut_ptr()),
            "fmi3SetClock" => fmi3SetClock(c, &vr0, 1, b.as_ptr()),
            "fmi3GetNumberOfVariableDependencies" => {
                fmi3GetNumberOfVariableDependencies(c, output, &mut n)
            }
            "fmi3GetVariableDependencies" => fmi3GetVariableDependencies(
                c,
                output,
                sizes.as_mut_ptr(),
                [0u32; 8].as_mut_ptr(),
                sizes.as_mut_ptr(),
                i32s.as_mut_ptr(),
                0,
            ),
            "fmi3GetFMUState" => {
                let mut st = null_mut();
                let s = fmi3GetFMUState(c, &mut st);
                if !st.is_null() {
                    fmi3FreeFMUState(c, &mut st);
                }
                s
            }
            "fmi3SetFMUState" => fmi3SetFMUState(c, d.st),
            "fmi3FreeFMUState" => {
                let (_, mut st) = d.g.get_state();
                fmi3FreeFMUState(c, &mut st)
            }
            "fmi3SerializedFMUStateSize" => fmi3SerializedFMUStateSize(c, d.st, &mut n),
            "fmi3SerializeFMUState" => {
                let mut out = vec![0u8; d.blob.len()];
                fmi3SerializeFMUState(c, d.st, out.as_mut_ptr(), out.len())
            }
            "fmi3DeserializeFMUState" => {
                let mut st = null_mut();
                let s = fmi3DeserializeFMUState(c, d.blob.as_ptr(), d.blob.len(), &mut st);
                if !st.is_null() {
                    d.g.free_state(st);
                }
                s
            }
            "fmi3GetDirectionalDerivative" => {
                fmi3GetDirectionalDerivative(c, &output, 1, &input, 1, &1.0, 1, r.as_mut_ptr(), 1)
            }
            "fmi3GetAdjointDerivative" => {
                fmi3GetAdjointDerivative(c, &output, 1, &input, 1, &1.0, 1, r.as_mut_ptr(), 1)
            }
            "fmi3EnterConfigurationMode" => fmi3EnterConfigurationMode(c),
            "fmi3ExitConfigurationMode" => fmi3ExitConfigurationMode(c),
            "fmi3GetIntervalDecimal" => {
                fmi3GetIntervalDecimal(c, &vr0, 1, r.as_mut_ptr(), i32s.as_mut_ptr())
            }
            "fmi3GetIntervalFraction" => fmi3GetIntervalFraction(
                c,
                &vr0,
                1,
                u64s.as_mut_ptr(),
                u64s.as_mut_ptr().add(1),
                i32s.as_mut_ptr(),
            ),
            "fmi3GetShiftDecimal" => fmi3GetShiftDecimal(c, &vr0, 1, r.as_mut_ptr()),
            "fmi3GetShiftFraction" => {
                fmi3GetShiftFraction(c, &vr0, 1, u64s.as_mut_ptr(), u64s.as_mut_ptr().add(1))
            }
            "fmi3SetIntervalDecimal" => fmi3SetIntervalDecimal(c, &vr0, 1, &1.0),
            "fmi3SetIntervalFraction" => fmi3SetIntervalFraction(c, &vr0, 1, &1, &10),
            "fmi3SetShiftDecimal" => fmi3SetShiftDecimal(c, &vr0, 1, &0.0),
            "fmi3SetShiftFraction" => fmi3SetShiftFraction(c, &vr0, 1, &0, &10),
            "fmi3EvaluateDiscreteStates" => fmi3EvaluateDiscreteStates(c),
            "fmi3UpdateDiscreteStates" => {
                let mut o = [0u8; 5];
                let [a, bb, cc, dd, e] = &mut o;
                fmi3UpdateDiscreteStates(c, a, bb, cc, dd, e, r.as_mut_ptr())
            }
            "fmi3EnterContinuousTimeMode" => fmi3EnterContinuousTimeMode(c),
            "fmi3CompletedIntegratorStep" => {
                fmi3CompletedIntegratorStep(c, 1, b.as_mut_ptr(), b.as_mut_ptr().add(1))
            }
            "fmi3SetTime" => fmi3SetTime(c, t),
            "fmi3SetContinuousStates" => fmi3SetContinuousStates(c, x0.as_ptr(), x0.len()),
            "fmi3GetContinuousStateDerivatives" => {
                fmi3GetContinuousStateDerivatives(c, r.as_mut_ptr(), nx(w))
            }
            "fmi3GetEventIndicators" => fmi3GetEventIndicators(c, r.as_mut_ptr(), nz(w)),
            "fmi3GetContinuousStates" => fmi3GetContinuousStates(c, r.as_mut_ptr(), nx(w)),
            "fmi3GetNominalsOfContinuousStates" => {
                fmi3GetNominalsOfContinuousStates(c, r.as_mut_ptr(), nx(w))
            }
            "fmi3GetNumberOfEventIndicators" => fmi3GetNumberOfEventIndicators(c, &mut n),
            "fmi3GetNumberOfContinuousStates" => fmi3GetNumberOfContinuousStates(c, &mut n),
            "fmi3EnterStepMode" => fmi3EnterStepMode(c),
            "fmi3GetOutputDerivatives" => {
                fmi3GetOutputDerivatives(c, &output, 1, &1, r.as_mut_ptr(), 1)
            }
            "fmi3DoStep" => {
                let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
                fmi3DoStep(c, t, 1e-3, 1, &mut e, &mut term, &mut early, &mut last)
            }
            "fmi3ActivateModelPartition" => fmi3ActivateModelPartition(c, vr0, t),
            _ => {
                let _ = &mut buf;
                panic!("{function}")
            }
        }
    }
}

/// The core assertion: `refused` returns fmi3Error, logs an Error naming every word, changes
/// nothing observable, and the instance runs like a new one after fmi3Reset.
fn assert_refused(f: &mut Fmu3, words: &[&str], refused: impl FnOnce(&mut Fmu3) -> i32) {
    let before = f.observe();
    f.clear_log();
    let s = refused(f);
    assert_eq!(s, ERROR, "status {s}, log {:?}", f.log());
    f.assert_logged(words);
    let after = f.observe();
    assert!(
        before == after,
        "the refused call changed the instance:\nbefore {before:?}\nafter  {after:?}"
    );
    f.assert_usable_after_reset();
}

// --- the cases --------------------------------------------------------------------------------

const NULLS_VALUES: [&str; 8] = [
    "GetFloat64_vr",
    "GetFloat64_values",
    "SetFloat64_vr",
    "SetFloat64_values",
    "GetBoolean_values",
    "SetBoolean_values",
    "GetInt64_values",
    "SetInt64_values",
];

const NULLS_CS: [&str; 6] = [
    "DoStep_eventHandlingNeeded",
    "DoStep_terminateSimulation",
    "DoStep_earlyReturn",
    "DoStep_lastSuccessfulTime",
    "GetOutputDerivatives_orders",
    "GetOutputDerivatives_values",
];

const NULLS_ME: [&str; 13] = [
    "SetContinuousStates",
    "GetContinuousStates",
    "GetContinuousStateDerivatives",
    "GetNominalsOfContinuousStates",
    "GetEventIndicators",
    "GetNumberOfContinuousStates",
    "GetNumberOfEventIndicators",
    "CompletedIntegratorStep_enterEventMode",
    "CompletedIntegratorStep_terminateSimulation",
    "UpdateDiscreteStates_0",
    "UpdateDiscreteStates_3",
    "UpdateDiscreteStates_5",
    "UpdateDiscreteStates_nextEventTime",
];

const NULLS_COMMON: [&str; 7] = [
    "SetDebugLogging_categories",
    "GetFMUState_state",
    "SetFMUState_state",
    "SerializedFMUStateSize_size",
    "SerializeFMUState_bytes",
    "DeserializeFMUState_bytes",
    "DeserializeFMUState_state",
];

const COUNTS: [&str; 9] = [
    "GetFloat64",
    "SetFloat64",
    "GetInt32",
    "SetInt32",
    "GetInt64",
    "SetInt64",
    "GetBoolean",
    "SetBoolean",
    "GetOutputDerivatives",
];

const VECTORS: [&str; 5] = [
    "SetContinuousStates",
    "GetContinuousStates",
    "GetContinuousStateDerivatives",
    "GetNominalsOfContinuousStates",
    "GetEventIndicators",
];

const BOOLEANS: [u8; 5] = [2, 3, 127, 128, 255];

const INSTANTIATE: [&str; 8] = [
    "name_empty",
    "name_blank",
    "token_wrong",
    "token_null",
    "token_empty",
    "token_of_other_model_prefix",
    "name_null",
    "logger_null",
];

fn case_names() -> Vec<String> {
    let mut v = Vec::new();
    for w in BOTH {
        let m = w.name();
        for iface in [Iface::Cs, Iface::Me] {
            let i = iface.name();
            for &phase in phases(iface) {
                for function in functions() {
                    match allowed(function, iface, phase) {
                        Some(false) => v.push(format!("state/{i}/{m}/{phase}/{function}")),
                        Some(true) => v.push(format!("allowed/{i}/{m}/{phase}/{function}")),
                        None => {}
                    }
                }
            }
            let nulls: Vec<&str> = NULLS_VALUES
                .iter()
                .chain(&NULLS_COMMON)
                .chain(match iface {
                    Iface::Cs => &NULLS_CS[..],
                    Iface::Me => &NULLS_ME[..],
                })
                .copied()
                .collect();
            for what in nulls {
                if what == "GetEventIndicators" && nz(w) == 0 {
                    continue;
                }
                v.push(format!("null/{i}/{m}/{what}"));
            }
            for function in COUNTS {
                if iface == Iface::Me && function == "GetOutputDerivatives" {
                    continue;
                }
                for (nvr, nvalues) in [(1, 0), (1, 2), (2, 1), (0, 1)] {
                    v.push(format!("counts/{i}/{m}/{function}/{nvr}/{nvalues}"));
                }
            }
            for x in BOOLEANS {
                v.push(format!("boolean/{i}/{m}/{x}"));
            }
            if w == Which::Leg {
                v.push(format!("boolean/{i}/{m}/pair_1_2"));
            }
            for what in INSTANTIATE {
                v.push(format!("instantiate/{i}/{m}/{what}"));
            }
            for what in UNKNOWN_VR {
                v.push(format!("unknown_vr/{i}/{m}/{what}"));
            }
            for var in inputs(w) {
                for x in ["nan", "inf", "-inf"] {
                    v.push(format!("value/{i}/{m}/{var}/{x}"));
                }
            }
            if iface == Iface::Cs {
                v.push(format!("instantiate/{i}/{m}/event_mode_used"));
            }
            for what in ["instantiated_with_logging_off", "set_debug_logging_off"] {
                v.push(format!("logging_off/{i}/{m}/{what}"));
            }
            if iface == Iface::Cs {
                for o in ["0", "2", "-1"] {
                    v.push(format!("order/{i}/{m}/{o}"));
                }
                for what in ["h_nan", "h_inf", "h_zero", "h_negative", "t_nan", "t_ahead"] {
                    v.push(format!("step/{i}/{m}/{what}"));
                }
            }
            v.push(format!("debug_logging/{i}/{m}/unknown_category"));
            if w == Which::Leg {
                v.push(format!("int64/{i}/{m}/beyond_32_bits"));
            }
            v.push(format!("freed/{i}/{m}/every_function"));
            v.push(format!("fmi2_handle/{i}/{m}/every_fmi3_function"));
            v.push(format!("fmi3_handle/{i}/{m}/fmi2_functions"));
        }
        for vector in VECTORS {
            let n = if vector == "GetEventIndicators" {
                nz(w)
            } else {
                nx(w)
            };
            for k in (0..=n + 2).filter(|&k| k != n) {
                v.push(format!("length/me/{m}/{vector}/{k}"));
            }
        }
        for what in bad_states(w) {
            v.push(format!("set_states/me/{m}/{what}"));
        }
        v.push(format!("counts/me/{m}/GetNumberOfContinuousStates/value"));
        // 3.2.1: in Continuous-Time Mode fmi3Set{VariableType} also for continuous-time states.
        for k in 0..nx(w) {
            v.push(format!(
                "allowed/me/{m}/cont/fmi3SetFloat64_state/{}",
                state_name(w, k)
            ));
        }
        for what in ["nan", "inf", "-inf", "before_start", "before_last_event"] {
            v.push(format!("set_time/me/{m}/{what}"));
        }
        v.push(format!("cross_state/{m}/me_to_cs"));
        v.push(format!("cross_state/{m}/cs_to_me"));
    }
    v.push("instantiate/scheduled_execution".into());
    v.push("instantiate/scheduled_execution_logger_null".into());
    for what in ["retry_smaller_step", "set_input", "terminate"] {
        v.push(format!("discard/cs/leg/{what}"));
    }
    v.push("null_instance/every_function".into());
    v.push("ended/cs/leg/lift_off".into());
    v
}

fn run_case(name: &str) {
    let parts: Vec<&str> = name.split('/').collect();
    match parts[..] {
        ["state", i, m, phase, function] => {
            let (w, iface) = (Which::parse(m), Iface::parse(i));
            let d = donor(w, iface);
            let mut f = reach(w, iface, phase);
            let t = f.time;
            assert_refused(&mut f, &[function], |f| call(f.c, w, t, function, &d));
        }
        ["allowed", i, m, phase, function] => {
            let (w, iface) = (Which::parse(m), Iface::parse(i));
            let d = donor(w, iface);
            let f = reach(w, iface, phase);
            let s = call(f.c, w, f.time, function, &d);
            assert!(
                s == OK || s == WARNING,
                "{function} in {phase} ({iface:?}): the standard allows it, the FMU returned {s}: {:?}",
                f.log()
            );
        }
        ["allowed", "me", m, "cont", "fmi3SetFloat64_state", state] => {
            let w = Which::parse(m);
            let f = reach(w, Iface::Me, "cont");
            let x = f.value(state);
            let s = f.set_f64(&[w.vr(state)], &[x]);
            assert!(
                s == OK || s == WARNING,
                "fmi3SetFloat64 of the state {state} in Continuous-Time Mode (FMI 3.0.2 3.2.1): {s} {:?}",
                f.log()
            );
        }
        ["null", i, m, what] => null_pointer(Which::parse(m), Iface::parse(i), what),
        ["counts", "me", m, "GetNumberOfContinuousStates", "value"] => {
            let w = Which::parse(m);
            for phase in ["instantiated", "event"] {
                let f = reach(w, Iface::Me, phase);
                let (mut a, mut b) = (99usize, 99usize);
                unsafe {
                    assert_eq!(fmi3GetNumberOfContinuousStates(f.c, &mut a), OK);
                    assert_eq!(fmi3GetNumberOfEventIndicators(f.c, &mut b), OK);
                }
                assert_eq!((a, b), (nx(w), nz(w)), "{phase}");
            }
        }
        ["counts", i, m, function, nvr, nvalues] => counts(
            Which::parse(m),
            Iface::parse(i),
            function,
            nvr.parse().unwrap(),
            nvalues.parse().unwrap(),
        ),
        ["boolean", i, m, x] => bad_boolean(Which::parse(m), Iface::parse(i), x),
        ["instantiate", "scheduled_execution"] => scheduled(true),
        ["instantiate", "scheduled_execution_logger_null"] => scheduled(false),
        ["instantiate", i, m, what] => instantiate(Which::parse(m), Iface::parse(i), what),
        ["unknown_vr", i, m, what] => unknown_vr(Which::parse(m), Iface::parse(i), what),
        ["value", i, m, var, x] => bad_value(Which::parse(m), Iface::parse(i), var, x),
        ["logging_off", i, m, what] => logging_off(Which::parse(m), Iface::parse(i), what),
        ["set_time", "me", m, what] => set_time(Which::parse(m), what),
        ["order", "cs", m, o] => {
            let w = Which::parse(m);
            let mut f = reach(w, Iface::Cs, "step");
            let order: i32 = o.parse().unwrap();
            let out = output_of(w);
            assert_refused(&mut f, &["fmi3GetOutputDerivatives", "order"], |f| unsafe {
                let mut d = 0.0;
                fmi3GetOutputDerivatives(f.c, &out, 1, &order, &mut d, 1)
            });
        }
        ["step", "cs", m, what] => {
            let w = Which::parse(m);
            let mut f = reach(w, Iface::Cs, "step");
            let t = f.time;
            let (t, h, word) = match what {
                "h_nan" => (t, f64::NAN, "communicationStepSize = NaN"),
                "h_inf" => (t, f64::INFINITY, "communicationStepSize = inf"),
                "h_zero" => (t, 0.0, "communicationStepSize = 0"),
                "h_negative" => (t, -1e-3, "communicationStepSize = -0.001"),
                "t_nan" => (f64::NAN, 1e-3, "currentCommunicationPoint = NaN"),
                "t_ahead" => (t + 1e-3, 1e-3, "currentCommunicationPoint = 0.002"),
                _ => panic!("{what}"),
            };
            assert_refused(&mut f, &["fmi3DoStep", word], |f| unsafe {
                let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
                fmi3DoStep(f.c, t, h, 1, &mut e, &mut term, &mut early, &mut last)
            });
        }
        ["debug_logging", i, m, _] => {
            let (w, iface) = (Which::parse(m), Iface::parse(i));
            let mut f = reach(w, iface, "init");
            let cats = [c"logEvents".as_ptr(), c"logEverythingPlease".as_ptr()];
            assert_refused(
                &mut f,
                &["fmi3SetDebugLogging", "logEverythingPlease"],
                |f| unsafe { fmi3SetDebugLogging(f.c, 1, 2, cats.as_ptr()) },
            );
        }
        ["int64", i, m, _] => {
            let (w, iface) = (Which::parse(m), Iface::parse(i));
            let mut f = reach(w, iface, "instantiated");
            let vr = w.vr("torqueModel");
            assert_refused(&mut f, &["fmi3SetInt64"], |f| unsafe {
                fmi3SetInt64(f.c, &vr, 1, &((1i64 << 32) + 1), 1)
            });
        }
        ["freed", i, m, _] => freed(Which::parse(m), Iface::parse(i)),
        ["fmi2_handle", i, m, _] => fmi2_handle(Which::parse(m), Iface::parse(i)),
        ["fmi3_handle", i, m, _] => fmi3_handle(Which::parse(m), Iface::parse(i)),
        ["length", "me", m, vector, k] => wrong_length(Which::parse(m), vector, k.parse().unwrap()),
        ["set_states", "me", m, what] => set_bad_states(Which::parse(m), what),
        ["cross_state", m, dir] => cross_state(Which::parse(m), dir),
        ["discard", "cs", "leg", what] => discard(what),
        ["null_instance", _] => null_instance(),
        ["ended", "cs", "leg", _] => ended(),
        _ => panic!("unknown case {name}"),
    }
}

const UNKNOWN_VR: [&str; 10] = [
    "GetFloat64_9999",
    "GetFloat64_max",
    "SetFloat64_9999",
    "SetFloat64_valid_then_unknown",
    "GetInt32_real_vr",
    "GetInt64_real_vr",
    "SetInt32_9999",
    "GetBoolean_9999",
    "SetBoolean_real_vr",
    "GetFloat32_0",
];

fn inputs(w: Which) -> Vec<&'static str> {
    w.reals()
        .into_iter()
        .filter(|v| v.causality == dropjump_fmu::layer::variables::Causality::Input)
        .map(|v| v.name)
        .collect()
}

fn unknown_vr(w: Which, iface: Iface, what: &str) {
    let phase = match iface {
        Iface::Cs => "step",
        Iface::Me => "event",
    };
    let mut f = reach(w, iface, phase);
    let real = w.vr("time");
    let input = w.input();
    let word = match what {
        "GetFloat64_max" => u32::MAX.to_string(),
        "GetInt32_real_vr" | "GetInt64_real_vr" | "SetBoolean_real_vr" => {
            format!("value reference {real}")
        }
        "GetFloat32_0" => "value reference 0".into(),
        _ => "9999".into(),
    };
    let function = format!("fmi3{}", what.split('_').next().unwrap());
    assert_refused(&mut f, &[&function, &word], |f| unsafe {
        let c = f.c;
        let mut y = [0.0f64; 2];
        let mut i = [0i32; 2];
        let mut l = [0i64; 2];
        let mut b = [0u8; 2];
        match what {
            "GetFloat64_9999" => fmi3GetFloat64(c, &9999, 1, y.as_mut_ptr(), 1),
            "GetFloat64_max" => fmi3GetFloat64(c, &u32::MAX, 1, y.as_mut_ptr(), 1),
            "SetFloat64_9999" => fmi3SetFloat64(c, &9999, 1, &0.3, 1),
            "SetFloat64_valid_then_unknown" => {
                let x = f.value(
                    w.info()
                        .variables
                        .iter()
                        .find(|v| v.vr == input)
                        .unwrap()
                        .name,
                );
                fmi3SetFloat64(c, [input, 9999].as_ptr(), 2, [x * 1.01, x].as_ptr(), 2)
            }
            "GetInt32_real_vr" => fmi3GetInt32(c, &real, 1, i.as_mut_ptr(), 1),
            "GetInt64_real_vr" => fmi3GetInt64(c, &real, 1, l.as_mut_ptr(), 1),
            "SetInt32_9999" => fmi3SetInt32(c, &9999, 1, &1, 1),
            "GetBoolean_9999" => fmi3GetBoolean(c, &9999, 1, b.as_mut_ptr(), 1),
            "SetBoolean_real_vr" => fmi3SetBoolean(c, &real, 1, &1, 1),
            "GetFloat32_0" => fmi3GetFloat32(c, &0, 1, y.as_mut_ptr() as *mut f32, 1),
            _ => panic!("{what}"),
        }
    });
}

/// A non-finite input value: refused, naming variable and value.
fn bad_value(w: Which, iface: Iface, var: &str, x: &str) {
    let value: f64 = match x {
        "nan" => f64::NAN,
        "inf" => f64::INFINITY,
        _ => f64::NEG_INFINITY,
    };
    let phase = match iface {
        Iface::Cs => "step",
        Iface::Me => "cont",
    };
    let mut f = reach(w, iface, phase);
    let shown = format!("{var} = {value}");
    assert_refused(&mut f, &["fmi3SetFloat64", &shown], |f| {
        f.set_f64(&[w.vr(var)], &[value])
    });
}

/// FMI 3.0.2 2.3.1: with loggingOn = fmi3False "any logging is disabled and the logMessage
/// callback function must not be called by the FMU"; fmi3SetDebugLogging(fmi3False, 0, NULL)
/// turns every category off ("logMessage must only be called for log categories that were
/// enabled"). A refused call is still refused, silently.
fn logging_off(w: Which, iface: Iface, what: &str) {
    let book = new_book3();
    let env = &*book as *const Book3 as *mut c_void;
    let token = std::ffi::CString::new(w.info().guid).unwrap();
    let on = (what != "instantiated_with_logging_off") as u8;
    let c = unsafe {
        match iface {
            Iface::Cs => fmi3InstantiateCoSimulation(
                c"x".as_ptr(),
                token.as_ptr(),
                null(),
                0,
                on,
                0,
                0,
                null(),
                0,
                env,
                Some(record3),
                None,
            ),
            Iface::Me => fmi3InstantiateModelExchange(
                c"x".as_ptr(),
                token.as_ptr(),
                null(),
                0,
                on,
                env,
                Some(record3),
            ),
        }
    };
    assert!(!c.is_null());
    unsafe {
        if on == 1 {
            assert_eq!(fmi3SetDebugLogging(c, 0, 0, null()), OK);
        }
        book.entries.lock().unwrap().clear();
        assert_eq!(fmi3ExitInitializationMode(c), ERROR);
        assert_eq!(fmi3SetFloat64(c, &9999, 1, &1.0, 1), ERROR);
        let log = book.entries.lock().unwrap().clone();
        fmi3FreeInstance(c);
        assert!(log.is_empty(), "logging is off, the FMU logged {log:?}");
    }
}

/// fmi3SetTime (FMI 3.0.2 3.2.1): time "must be larger or equal to startTime, ... the time at
/// the last call to fmi3EnterEventMode"; and finite.
fn set_time(w: Which, what: &str) {
    let mut f = reach(w, Iface::Me, "cont");
    if what == "before_last_event" {
        f.me_steps(5, 1e-3);
        assert_eq!(f.enter_event_mode(), OK);
        let mut o = [0u8; 5];
        let mut t = 0.0;
        let [a, b, c, d, e] = &mut o;
        assert_eq!(
            unsafe { fmi3UpdateDiscreteStates(f.c, a, b, c, d, e, &mut t) },
            OK
        );
        assert_eq!(f.enter_ct(), OK);
        f.clear_log();
    }
    let t = match what {
        "nan" => f64::NAN,
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        "before_start" => -1.0,
        "before_last_event" => 0.002,
        _ => panic!("{what}"),
    };
    assert_refused(&mut f, &["fmi3SetTime"], |f| f.set_time(t));
}

fn null_pointer(w: Which, iface: Iface, what: &str) {
    let phase = match (iface, what) {
        (Iface::Cs, _) => "step",
        (Iface::Me, w) if w.starts_with("UpdateDiscreteStates") => "event",
        (Iface::Me, w) if w.starts_with("GetNumberOf") => "instantiated",
        (Iface::Me, _) => "cont",
    };
    let mut f = reach(w, iface, phase);
    let function = format!("fmi3{}", what.split('_').next().unwrap());
    let input = w.input();
    let output = output_of(w);
    let bools = vrs_of(w, Kind::Boolean);
    let enums = vrs_of(w, Kind::Enumeration);
    let enums = if enums.is_empty() { vec![9999] } else { enums };
    let d = donor(w, iface);
    assert_refused(&mut f, &[&function, "NULL"], |f| unsafe {
        let c = f.c;
        let mut y = [0.0f64; 4];
        let mut b = [0u8; 8];
        let mut i = [0i64; 4];
        let mut n = 0usize;
        let t = f.time;
        let (mut e1, mut e2, mut e3, mut last) = (0u8, 0u8, 0u8, 0.0);
        match what {
            "GetFloat64_vr" => fmi3GetFloat64(c, null(), 1, y.as_mut_ptr(), 1),
            "GetFloat64_values" => fmi3GetFloat64(c, &output, 1, null_mut(), 1),
            "SetFloat64_vr" => fmi3SetFloat64(c, null(), 1, &0.3, 1),
            "SetFloat64_values" => fmi3SetFloat64(c, &input, 1, null(), 1),
            "GetBoolean_values" => fmi3GetBoolean(c, bools.as_ptr(), 1, null_mut(), 1),
            "SetBoolean_values" => fmi3SetBoolean(c, bools.as_ptr(), 1, null(), 1),
            "GetInt64_values" => fmi3GetInt64(c, enums.as_ptr(), 1, null_mut(), 1),
            "SetInt64_values" => fmi3SetInt64(c, enums.as_ptr(), 1, null(), 1),
            "SetDebugLogging_categories" => fmi3SetDebugLogging(c, 1, 2, null()),
            "GetFMUState_state" => fmi3GetFMUState(c, null_mut()),
            "SetFMUState_state" => fmi3SetFMUState(c, null_mut()),
            "SerializedFMUStateSize_size" => fmi3SerializedFMUStateSize(c, d.st, null_mut()),
            "SerializeFMUState_bytes" => fmi3SerializeFMUState(c, d.st, null_mut(), 1000),
            "DeserializeFMUState_bytes" => {
                let mut st = null_mut();
                fmi3DeserializeFMUState(c, null(), 200, &mut st)
            }
            "DeserializeFMUState_state" => {
                fmi3DeserializeFMUState(c, d.blob.as_ptr(), d.blob.len(), null_mut())
            }
            "DoStep_eventHandlingNeeded" => {
                fmi3DoStep(c, t, 1e-3, 1, null_mut(), &mut e2, &mut e3, &mut last)
            }
            "DoStep_terminateSimulation" => {
                fmi3DoStep(c, t, 1e-3, 1, &mut e1, null_mut(), &mut e3, &mut last)
            }
            "DoStep_earlyReturn" => {
                fmi3DoStep(c, t, 1e-3, 1, &mut e1, &mut e2, null_mut(), &mut last)
            }
            "DoStep_lastSuccessfulTime" => {
                fmi3DoStep(c, t, 1e-3, 1, &mut e1, &mut e2, &mut e3, null_mut())
            }
            "GetOutputDerivatives_orders" => {
                fmi3GetOutputDerivatives(c, &output, 1, null(), y.as_mut_ptr(), 1)
            }
            "GetOutputDerivatives_values" => {
                fmi3GetOutputDerivatives(c, &output, 1, &1, null_mut(), 1)
            }
            "SetContinuousStates" => fmi3SetContinuousStates(c, null(), nx(w)),
            "GetContinuousStates" => fmi3GetContinuousStates(c, null_mut(), nx(w)),
            "GetContinuousStateDerivatives" => {
                fmi3GetContinuousStateDerivatives(c, null_mut(), nx(w))
            }
            "GetNominalsOfContinuousStates" => {
                fmi3GetNominalsOfContinuousStates(c, null_mut(), nx(w))
            }
            "GetEventIndicators" => fmi3GetEventIndicators(c, null_mut(), nz(w)),
            "GetNumberOfContinuousStates" => fmi3GetNumberOfContinuousStates(c, null_mut()),
            "GetNumberOfEventIndicators" => fmi3GetNumberOfEventIndicators(c, null_mut()),
            "CompletedIntegratorStep_enterEventMode" => {
                fmi3CompletedIntegratorStep(c, 1, null_mut(), &mut e1)
            }
            "CompletedIntegratorStep_terminateSimulation" => {
                fmi3CompletedIntegratorStep(c, 1, &mut e1, null_mut())
            }
            w if w.starts_with("UpdateDiscreteStates") => {
                let which: usize = match w.rsplit('_').next().unwrap() {
                    "nextEventTime" => 5,
                    k => k.parse().unwrap(),
                };
                let mut outs: Vec<*mut u8> = (0..5).map(|k| b.as_mut_ptr().add(k)).collect();
                let mut time_p: *mut f64 = y.as_mut_ptr();
                if which == 5 {
                    time_p = null_mut();
                } else {
                    outs[which] = null_mut();
                }
                let _ = (&mut i, &mut n);
                fmi3UpdateDiscreteStates(c, outs[0], outs[1], outs[2], outs[3], outs[4], time_p)
            }
            _ => panic!("{what}"),
        }
    });
}

fn counts(w: Which, iface: Iface, function: &str, nvr: usize, nvalues: usize) {
    let phase = match iface {
        Iface::Cs => "step",
        Iface::Me => "event",
    };
    let mut f = reach(w, iface, phase);
    let name = format!("fmi3{function}");
    let pick = |kind: Kind, fallback: u32| -> Vec<u32> {
        let mut v = vrs_of(w, kind);
        if v.is_empty() {
            v.push(fallback);
        }
        v.resize(2, v[0]);
        v
    };
    let reals = [w.input(), w.input()];
    let outs = [output_of(w), output_of(w)];
    let ints = pick(Kind::Integer, 9999);
    let enums = pick(Kind::Enumeration, 9999);
    let bools = pick(Kind::Boolean, 9999);
    let mut y = [0.3f64; 4];
    let mut i32s = [0i32; 4];
    let mut i64s = [0i64; 4];
    let mut b = [0u8; 4];
    let written = std::cell::Cell::new(false);
    assert_refused(&mut f, &[&name, "nValues"], |f| unsafe {
        let c = f.c;
        let s = match function {
            "GetFloat64" => fmi3GetFloat64(c, outs.as_ptr(), nvr, y.as_mut_ptr(), nvalues),
            "SetFloat64" => fmi3SetFloat64(c, reals.as_ptr(), nvr, y.as_ptr(), nvalues),
            "GetInt32" => fmi3GetInt32(c, ints.as_ptr(), nvr, i32s.as_mut_ptr(), nvalues),
            "SetInt32" => fmi3SetInt32(c, ints.as_ptr(), nvr, i32s.as_ptr(), nvalues),
            "GetInt64" => fmi3GetInt64(c, enums.as_ptr(), nvr, i64s.as_mut_ptr(), nvalues),
            "SetInt64" => fmi3SetInt64(c, enums.as_ptr(), nvr, i64s.as_ptr(), nvalues),
            "GetBoolean" => fmi3GetBoolean(c, bools.as_ptr(), nvr, b.as_mut_ptr(), nvalues),
            "SetBoolean" => fmi3SetBoolean(c, bools.as_ptr(), nvr, b.as_ptr(), nvalues),
            "GetOutputDerivatives" => fmi3GetOutputDerivatives(
                c,
                outs.as_ptr(),
                nvr,
                [1, 1].as_ptr(),
                y.as_mut_ptr(),
                nvalues,
            ),
            _ => panic!("{function}"),
        };
        written.set(
            y.iter().any(|&x| x != 0.3)
                || i32s.iter().any(|&x| x != 0)
                || i64s.iter().any(|&x| x != 0)
                || b.iter().any(|&x| x != 0),
        );
        s
    });
    assert!(!written.get(), "a refused {name} wrote into the values");
}

/// fmi3SetBoolean with a value other than fmi3False (0) or fmi3True (1): refused, naming it.
fn bad_boolean(w: Which, iface: Iface, x: &str) {
    let mut f = reach(w, iface, "instantiated");
    let vr = match w {
        Which::Mtu => w.vr("activationDynamics"),
        Which::Leg => w.vr("contactEvents"),
    };
    if x == "pair_1_2" {
        // All or nothing: the valid first value is not set either.
        assert_refused(&mut f, &["fmi3SetBoolean", "= 2"], |f| unsafe {
            fmi3SetBoolean(f.c, [vr, vr].as_ptr(), 2, [1u8, 2].as_ptr(), 2)
        });
        return;
    }
    let x: u8 = x.parse().unwrap();
    assert_refused(&mut f, &["fmi3SetBoolean", &format!("= {x}")], |f| unsafe {
        fmi3SetBoolean(f.c, &vr, 1, &x, 1)
    });
}

fn instantiate(w: Which, iface: Iface, what: &str) {
    let function = match iface {
        Iface::Cs => "fmi3InstantiateCoSimulation",
        Iface::Me => "fmi3InstantiateModelExchange",
    };
    let book = new_book3();
    let guid = w.info().guid;
    let prefix = &guid[..guid.len() - 1];
    let (c, expect) = match what {
        "token_wrong" => (
            instantiate3(
                iface,
                Some("x"),
                Some("{00000000-0000-0000-0000-000000000000}"),
                Some(&book),
            ),
            "{00000000-0000-0000-0000-000000000000}",
        ),
        "token_null" => (
            instantiate3(iface, Some("x"), None, Some(&book)),
            "instantiationToken is NULL",
        ),
        "token_empty" => (
            instantiate3(iface, Some("x"), Some(""), Some(&book)),
            "matches no model",
        ),
        "token_of_other_model_prefix" => (
            instantiate3(iface, Some("x"), Some(prefix), Some(&book)),
            prefix,
        ),
        "name_null" => (
            instantiate3(iface, None, Some(guid), Some(&book)),
            "instanceName",
        ),
        // FMI 3.0.2 2.3.1: "instanceName must be a non empty string (in other words, must have
        // at least one character that is not a white space)".
        "name_empty" => (
            instantiate3(iface, Some(""), Some(guid), Some(&book)),
            "instanceName",
        ),
        "name_blank" => (
            instantiate3(iface, Some(" \t "), Some(guid), Some(&book)),
            "instanceName",
        ),
        // 2.3.1: eventModeUsed "may only be fmi3True, if hasEventMode = true, otherwise the FMU
        // must raise an error" (both model descriptions say hasEventMode="false").
        "event_mode_used" => {
            let token = std::ffi::CString::new(guid).unwrap();
            let c = unsafe {
                fmi3InstantiateCoSimulation(
                    c"x".as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    1,
                    1,
                    0,
                    null(),
                    0,
                    &*book as *const Book3 as *mut c_void,
                    Some(record3),
                    None,
                )
            };
            (c, "eventModeUsed")
        }
        "logger_null" => {
            // No logger: the instance works, refuses what it refuses, and crashes on nothing.
            let c = instantiate3(iface, Some("x"), Some(guid), None);
            assert!(!c.is_null());
            unsafe {
                let (mut e, mut t, mut r, mut l) = (0u8, 0u8, 0u8, 0.0);
                assert_eq!(
                    fmi3DoStep(c, 0.0, 1e-3, 1, &mut e, &mut t, &mut r, &mut l),
                    ERROR
                );
                assert_eq!(fmi3SetFloat64(c, &9999, 1, &f64::NAN, 1), ERROR);
                let mut st = null_mut();
                assert_eq!(
                    fmi3DeserializeFMUState(c, b"garbage".as_ptr(), 7, &mut st),
                    ERROR
                );
                assert_eq!(fmi3SetBoolean(c, &0, 1, &2, 1), ERROR);
                fmi3FreeInstance(c);
            }
            let c = instantiate3(iface, Some("x"), Some("wrong"), None);
            assert!(c.is_null());
            return;
        }
        _ => panic!("{what}"),
    };
    assert!(c.is_null(), "{function} accepted {what}");
    let log = book.entries.lock().unwrap().clone();
    assert!(
        log.iter()
            .any(|(s, _, m)| *s == ERROR && m.contains(expect) && m.contains(function)),
        "no Error naming {function} and {expect:?} in {log:?}"
    );
}

fn scheduled(with_logger: bool) {
    let book = new_book3();
    let env = &*book as *const Book3 as *mut c_void;
    let logger = with_logger.then_some(record3 as unsafe extern "C" fn(_, _, _, _));
    let guid = std::ffi::CString::new(Which::Mtu.info().guid).unwrap();
    let c = unsafe {
        fmi3InstantiateScheduledExecution(
            c"x".as_ptr(),
            guid.as_ptr(),
            null(),
            0,
            1,
            env,
            logger,
            None,
            None,
            None,
        )
    };
    assert!(
        c.is_null(),
        "fmi3InstantiateScheduledExecution returned an instance"
    );
    let log = book.entries.lock().unwrap().clone();
    if with_logger {
        assert!(
            log.iter()
                .any(|(s, _, m)| *s == ERROR && m.contains("fmi3InstantiateScheduledExecution")),
            "{log:?}"
        );
    } else {
        assert!(log.is_empty());
    }
}

/// Every function with a freed instance returns fmi3Error, and a second free is harmless; the
/// instance made next in the same slot is not reached through the old handle.
fn freed(w: Which, iface: Iface) {
    let d = donor(w, iface);
    let f = reach(w, iface, "init");
    let old = f.c;
    drop(f);
    let g = reach(w, iface, "init");
    let before = g.observe();
    for function in functions() {
        assert_eq!(
            call(old, w, 0.0, function, &d),
            ERROR,
            "{function} with a freed instance"
        );
    }
    unsafe {
        assert_eq!(fmi3Reset(old), ERROR);
        fmi3FreeInstance(old);
    }
    assert!(
        before == g.observe(),
        "a freed handle changed a live instance"
    );
    assert!(g.log().is_empty(), "{:?}", g.log());
}

/// NULL as the instance: fmi3Error from every function, fmi3FreeInstance(NULL) ignored.
fn null_instance() {
    let d = donor(Which::Mtu, Iface::Cs);
    for function in functions() {
        assert_eq!(
            call(null_mut(), Which::Mtu, 0.0, function, &d),
            ERROR,
            "{function}(NULL)"
        );
    }
    unsafe {
        assert_eq!(fmi3Reset(null_mut()), ERROR);
        fmi3FreeInstance(null_mut());
    }
}

/// An FMI 2.0 instance handle given to every fmi3 function: fmi3Error, a message naming the
/// fmi3 function, nothing changed.
fn fmi2_handle(w: Which, iface: Iface) {
    use dropjump_testkit::Fmu;
    let d = donor(w, iface);
    let mut f = match iface {
        Iface::Cs => Fmu::new(w),
        Iface::Me => {
            let book = dropjump_testkit::new_book();
            let cb = dropjump_testkit::callbacks(&*book);
            let c =
                dropjump_testkit::instantiate_raw(Some("me"), 0, Some(w.info().guid), Some(&cb));
            Fmu {
                c,
                which: w,
                book,
                time: 0.0,
            }
        }
    };
    f.init();
    let before = f.observe();
    let mut unnamed = Vec::new();
    for function in functions() {
        f.clear_log();
        let s = call(f.c, w, 0.0, function, &d);
        assert_eq!(s, ERROR, "{function} with an FMI 2.0 instance");
        if !f
            .log()
            .iter()
            .any(|(s, _, m)| *s == ERROR && m.contains(function))
        {
            unnamed.push(format!("{function}: {:?}", f.log()));
        }
    }
    assert!(
        before == f.observe(),
        "fmi3 calls changed an FMI 2.0 instance"
    );
    assert!(
        unnamed.is_empty(),
        "refused without naming the fmi3 function:\n{}",
        unnamed.join("\n")
    );
}

/// A call by its function's name.
type NamedCall = (&'static str, Box<dyn Fn() -> i32>);

/// An FMI 3.0 instance handle given to FMI 2.0 functions: fmi2Error, a message naming the
/// fmi2 function, nothing changed.
fn fmi3_handle(w: Which, iface: Iface) {
    let mut f = reach(w, iface, "init");
    let before = f.observe();
    let c = f.c;
    let input = w.input();
    let vr = w.real_vrs();
    let mut unnamed = Vec::new();
    use dropjump_fmu::ffi::fmi2 as f2;
    let calls: Vec<NamedCall> = unsafe {
        vec![
            (
                "fmi2SetupExperiment",
                Box::new(move || f2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)),
            ),
            (
                "fmi2EnterInitializationMode",
                Box::new(move || f2::fmi2EnterInitializationMode(c)),
            ),
            (
                "fmi2ExitInitializationMode",
                Box::new(move || f2::fmi2ExitInitializationMode(c)),
            ),
            ("fmi2Terminate", Box::new(move || f2::fmi2Terminate(c))),
            ("fmi2Reset", Box::new(move || f2::fmi2Reset(c))),
            (
                "fmi2SetDebugLogging",
                Box::new(move || f2::fmi2SetDebugLogging(c, 1, 0, null())),
            ),
            (
                "fmi2GetReal",
                Box::new({
                    let vr = vr.clone();
                    move || {
                        let mut r = [0.0; 64];
                        f2::fmi2GetReal(c, vr.as_ptr(), vr.len(), r.as_mut_ptr())
                    }
                }),
            ),
            (
                "fmi2SetReal",
                Box::new(move || f2::fmi2SetReal(c, &input, 1, &0.3)),
            ),
            (
                "fmi2DoStep",
                Box::new(move || f2::fmi2DoStep(c, 0.0, 1e-3, 1)),
            ),
            ("fmi2SetTime", Box::new(move || f2::fmi2SetTime(c, 0.0))),
            (
                "fmi2EnterEventMode",
                Box::new(move || f2::fmi2EnterEventMode(c)),
            ),
            (
                "fmi2GetFMUstate",
                Box::new(move || {
                    let mut s = null_mut();
                    f2::fmi2GetFMUstate(c, &mut s)
                }),
            ),
            (
                "fmi2GetContinuousStates",
                Box::new(move || {
                    let mut x = [0.0; 8];
                    f2::fmi2GetContinuousStates(c, x.as_mut_ptr(), nx(w))
                }),
            ),
            (
                "fmi2GetDerivatives",
                Box::new(move || {
                    let mut x = [0.0; 8];
                    f2::fmi2GetDerivatives(c, x.as_mut_ptr(), nx(w))
                }),
            ),
        ]
    };
    for (name, f2call) in &calls {
        f.clear_log();
        assert_eq!(f2call(), ERROR, "{name} with an FMI 3.0 instance");
        if !f
            .log()
            .iter()
            .any(|(s, _, m)| *s == ERROR && m.contains(name))
        {
            unnamed.push(format!("{name}: {:?}", f.log()));
        }
    }
    assert!(
        before == f.observe(),
        "fmi2 calls changed an FMI 3.0 instance"
    );
    assert!(
        unnamed.is_empty(),
        "refused without naming the fmi2 function:\n{}",
        unnamed.join("\n")
    );
    f.assert_usable_after_reset();
}

const SENTINEL: f64 = -12345.678;

fn wrong_length(w: Which, vector: &str, n: usize) {
    let mut f = reach(w, Iface::Me, "cont");
    let function = format!("fmi3{vector}");
    let mut buf = vec![SENTINEL; n + 4];
    let x0 = start_states(w);
    let mut given = x0.clone();
    given.resize(n, x0[0]);
    let written = std::cell::Cell::new(false);
    assert_refused(&mut f, &[&function, &n.to_string()], |f| unsafe {
        let c = f.c;
        let s = match vector {
            "SetContinuousStates" => fmi3SetContinuousStates(c, given.as_ptr(), n),
            "GetContinuousStates" => fmi3GetContinuousStates(c, buf.as_mut_ptr(), n),
            "GetContinuousStateDerivatives" => {
                fmi3GetContinuousStateDerivatives(c, buf.as_mut_ptr(), n)
            }
            "GetNominalsOfContinuousStates" => {
                fmi3GetNominalsOfContinuousStates(c, buf.as_mut_ptr(), n)
            }
            "GetEventIndicators" => fmi3GetEventIndicators(c, buf.as_mut_ptr(), n),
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
    let mut f = reach(w, Iface::Me, "cont");
    f.me_steps(3, 1e-3);
    f.clear_log();
    let (_, kept) = f.states();
    let i = (0..nx(w)).find(|&i| state_name(w, i) == name).unwrap();
    let mut bad = kept.clone();
    bad[i] = x;
    let set_and_keep = |f: &mut Fmu3| {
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
    let words = ["fmi3SetContinuousStates", name];
    if !x.is_finite() {
        assert_refused(&mut f, &words, set_and_keep);
        return;
    }
    // Finite but outside the model's domain: fmi3Discard, nothing changed, and the
    // integration goes on from the kept state.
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
    f.assert_usable_after_reset();
}

/// An FMU state of an initialized instance of one interface set into an instance of the other.
fn cross_state(w: Which, dir: &str) {
    let (from, mut to) = match dir {
        "me_to_cs" => (reach(w, Iface::Me, "cont"), reach(w, Iface::Cs, "step")),
        "cs_to_me" => (reach(w, Iface::Cs, "step"), reach(w, Iface::Me, "cont")),
        _ => panic!("{dir}"),
    };
    let (s, st) = from.get_state();
    assert_eq!(s, OK);
    assert_refused(&mut to, &["fmi3SetFMUState"], |f| f.set_state(st));
    from.free_state(st);
}

/// fmi3DoStep returning fmi3Discard leaves the FMU "in the same state as before the call ...
/// the computation may continue" (FMI 3.0 4.2.1, fmi3DoStep; 2.2.3 fmi3Discard): still Step
/// Mode, so a shorter step, new inputs and fmi3Terminate are allowed.
fn discard(what: &str) {
    let w = Which::Leg;
    let mut f = reach(w, Iface::Cs, "step");
    let before = f.observe();
    assert_eq!(f.set_f64(&[w.input()], &[0.0]), OK);
    let before_input = f.observe();
    let (s, _, _) = f.do_step(0.5);
    assert_eq!(s, DISCARD, "{:?}", f.log());
    assert!(
        before_input.1 == f.observe().1,
        "a discarded step changed the outputs"
    );
    let _ = before;
    f.clear_log();
    let s = match what {
        "retry_smaller_step" => f.step(1e-3),
        "set_input" => f.set_f64(&[w.input()], &[3000.0]),
        "terminate" => f.terminate(),
        _ => panic!("{what}"),
    };
    assert!(
        s == OK || s == WARNING,
        "after fmi3Discard from fmi3DoStep, {what}: {s} {:?}",
        f.log()
    );
}

/// The leg ending the contact phase itself (contactEvents, lift-off inside a step). FMI 3.0 has
/// no "stepFailed": fmi3Discard means "the FMU is in the same state as before the call"
/// (2.2.3; 4.2.1: "the function can return with fmi3Discard, if the FMU is in the same state
/// as before the call"), and a step that ends early to stop the simulation says so with
/// terminateSimulation (and earlyReturn when allowed), lastSuccessfulTime giving the time
/// reached. So either fmi3OK/fmi3Warning with terminateSimulation = fmi3True, or fmi3Discard
/// with nothing changed.
fn ended() {
    let w = Which::Leg;
    let mut f = Fmu3::new(w, Iface::Cs);
    assert_eq!(f.enter(0.0), OK);
    unsafe {
        assert_eq!(
            fmi3SetInt64(f.c, &w.vr("torqueModel"), 1, &2, 1),
            OK,
            "{:?}",
            f.log()
        );
        assert_eq!(
            fmi3SetBoolean(f.c, &w.vr("contactEvents"), 1, &1, 1),
            OK,
            "{:?}",
            f.log()
        );
    }
    assert_eq!(f.set_f64(&[w.input()], &[9000.0]), OK);
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    for k in 0..2000 {
        let before = f.observe();
        let t = f.time;
        let (s, term, last) = f.do_step(1e-3);
        match s {
            OK | WARNING if term == 0 => continue,
            OK | WARNING => {
                assert!(
                    last > t && last <= t + 1e-3,
                    "lastSuccessfulTime {last} in ({t}, {}]",
                    t + 1e-3
                );
                return;
            }
            DISCARD => {
                assert!(
                    before == f.observe(),
                    "step {k}: fmi3Discard (terminateSimulation = {term}, lastSuccessfulTime = {last}) but the FMU is not in the state before the call: {:?}",
                    f.log()
                );
                return;
            }
            _ => panic!("step {k}: {s} {:?}", f.log()),
        }
    }
    panic!("no lift-off in 2 s of 9000 N");
}

// --- the driver ----------------------------------------------------------------------------------

/// Cases that fail for a reason reported and not yet fixed in src/ (findings against the
/// standard); empty: every case passes.
const KNOWN_FAILURES: &[(&str, &str)] = &[];

fn main() {
    cases::main(
        "hostile FMI 3.0 callers",
        case_names,
        run_case,
        KNOWN_FAILURES,
    );
}
