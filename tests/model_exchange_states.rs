//! Model exchange: what a master integrates is the master's: an input set after
//! initialization never moves the states, an FMU state holding what the FMU accepted is
//! restorable, FMI 3.0's last event time goes with an FMU state, and in initialization mode
//! the states read are the start the outputs show.

use dropjump_fmu::ffi::fmi2::*;
use dropjump_fmu::ffi::fmi3::*;
use dropjump_fmu::fmu::foot_shank::interface::{vr as leg_vr, GUID as LEG};
use dropjump_fmu::fmu::musculotendon_unit::interface::{vr, GUID as MUSCLE};
use dropjump_physics::musculotendon::MIN_ACTIVATION;
use std::ffi::CString;
use std::ptr::{null, null_mut};

/// A model-exchange instance of `guid`, in initialization mode.
fn me(guid: &str) -> Fmi2Component {
    let callbacks = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    };
    let (name, guid) = (CString::new("me").unwrap(), CString::new(guid).unwrap());
    let c = unsafe { fmi2Instantiate(name.as_ptr(), 0, guid.as_ptr(), null(), &callbacks, 0, 0) };
    assert!(!c.is_null());
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
    }
    c
}

fn real(c: Fmi2Component, r: u32) -> f64 {
    let mut x = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(c, &r, 1, &mut x) }, 0);
    x
}

fn states<const N: usize>(c: Fmi2Component) -> [f64; N] {
    let mut x = [f64::NAN; N];
    assert_eq!(unsafe { fmi2GetContinuousStates(c, x.as_mut_ptr(), N) }, 0);
    x
}

/// Exits initialization (the length set first if `length`) into continuous-time mode.
fn to_continuous_time(c: Fmi2Component, length: Option<f64>) {
    unsafe {
        if let Some(l) = length {
            assert_eq!(fmi2SetReal(c, &vr::L_MT, 1, &l), 0);
        }
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        let mut info = EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), 0);
        assert_eq!(fmi2EnterContinuousTimeMode(c), 0);
    }
}

#[test]
fn a_length_set_after_initialization_never_moves_the_states() {
    // No length in initialization mode: the start is the equilibrium at the start value; the
    // first length the master sets then is an input like any other.
    let c = me(MUSCLE);
    to_continuous_time(c, None);
    let x0: [f64; 3] = states(c);
    let moved = [x0[0] * 0.97, x0[1], 1.5];
    unsafe {
        assert_eq!(fmi2SetTime(c, 0.01), 0);
        assert_eq!(fmi2SetContinuousStates(c, moved.as_ptr(), 3), 0);
        assert_eq!(fmi2SetReal(c, &vr::L_MT, 1, &0.3028), 0);
    }
    assert_eq!(states::<3>(c), moved);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn the_work_done_is_the_same_whether_the_start_length_was_set_or_its_start_value_used() {
    // W_MT = ΔE − W_CE: with the same states and input it may not depend on the history.
    let work = |set_in_initialization: bool| {
        let c = me(MUSCLE);
        to_continuous_time(c, set_in_initialization.then_some(0.3028));
        let x0: [f64; 3] = states(c);
        unsafe {
            assert_eq!(fmi2SetTime(c, 1e-3), 0);
            assert_eq!(fmi2SetReal(c, &vr::L_MT, 1, &0.300), 0);
            assert_eq!(fmi2SetContinuousStates(c, x0.as_ptr(), 3), 0);
        }
        let w = real(c, vr::W_MT);
        unsafe { fmi2FreeInstance(c) };
        w
    };
    let (set, default) = (work(true), work(false));
    assert!(set < -1.0, "the shortening did work on the unit: {set} J");
    assert_eq!(set, default);
}

#[test]
fn an_activation_state_below_the_floor_is_held_at_it_and_restorable() {
    let c = me(MUSCLE);
    unsafe {
        assert_eq!(fmi2SetBoolean(c, &vr::ACTIVATIONDYNAMICS, 1, &1), 0);
        assert_eq!(fmi2SetReal(c, &vr::EXCITATION, 1, &0.0), 0);
    }
    to_continuous_time(c, Some(0.3028));
    let x0: [f64; 3] = states(c);
    // An integrator's iterate just under a_min, as the rate's kink there produces.
    let under = [x0[0], 0.005, x0[2]];
    unsafe { assert_eq!(fmi2SetContinuousStates(c, under.as_ptr(), 3), 0) };
    assert_eq!(states::<3>(c)[1], MIN_ACTIVATION);
    assert_eq!(real(c, vr::ALPHA), MIN_ACTIVATION);
    let mut dx = [0.0; 3];
    unsafe { assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 3), 0) };
    assert!(
        dx[0].abs() < 0.1,
        "no rupture at the floor: dλ_CE/dt = {}",
        dx[0]
    );
    unsafe {
        let mut st = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut st), 0);
        let mut n = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, st, &mut n), 0);
        let mut bytes = vec![0 as std::ffi::c_char; n];
        assert_eq!(fmi2SerializeFMUstate(c, st, bytes.as_mut_ptr(), n), 0);
        let mut back = null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(c, bytes.as_ptr(), n, &mut back), 0);
        assert_eq!(fmi2SetFMUstate(c, back), 0);
        fmi2FreeInstance(c);
    }
}

#[test]
fn an_fmi3_state_restores_the_time_of_the_last_event() {
    let (name, token) = (CString::new("me3").unwrap(), CString::new(LEG).unwrap());
    unsafe {
        let c = fmi3InstantiateModelExchange(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            0,
            null_mut(),
            None,
        );
        assert!(!c.is_null());
        assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi3ExitInitializationMode(c), 0);
        assert_eq!(fmi3EnterContinuousTimeMode(c), 0);
        assert_eq!(fmi3SetTime(c, 0.01), 0);
        let mut st = null_mut();
        assert_eq!(fmi3GetFMUState(c, &mut st), 0);
        assert_eq!(fmi3SetTime(c, 0.02), 0);
        assert_eq!(fmi3EnterEventMode(c), 0);
        let (mut a, mut b, mut d, mut e, mut f, mut t) = (0, 0, 0, 0, 0, 0.0);
        assert_eq!(
            fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut t),
            0
        );
        assert_eq!(fmi3EnterContinuousTimeMode(c), 0);
        // Back before the event: time may go on from the saved state's own history...
        assert_eq!(fmi3SetFMUState(c, st), 0);
        assert_eq!(fmi3SetTime(c, 0.015), 0);
        // ... and not before its own start.
        assert_eq!(fmi3SetTime(c, -0.01), 3);
        fmi3FreeInstance(c);
    }
}

#[test]
fn in_initialization_mode_the_states_are_the_start_the_outputs_show() {
    let muscle = me(MUSCLE);
    let x: [f64; 3] = states(muscle);
    assert_eq!(x[0], real(muscle, vr::LAMBDA_CE));
    assert_eq!(x[1], real(muscle, vr::ACTIVATIONSTATE));
    let leg = me(LEG);
    unsafe { assert_eq!(fmi2SetReal(leg, &leg_vr::THETA1_START, 1, &0.9), 0) };
    let y: [f64; 2] = states(leg);
    assert_eq!(y[0], 0.9);
    assert_eq!(
        [y[0], y[1]],
        [real(leg, leg_vr::THETA1), real(leg, leg_vr::OMEGA1)]
    );
    unsafe {
        fmi2FreeInstance(muscle);
        fmi2FreeInstance(leg);
    }
}
