//! FMI 3.0 FMU states through the C ABI, for both FMUs, co-simulation and model exchange (as
//! tests/fmu_state.rs does for FMI 2.0): a state taken with fmi3GetFMUState, or serialized and
//! deserialized (in the same or another instance), replays the rest of a run bit for bit; so
//! does the coupled drop jump with both states restored. The FMI 3.0 co-simulation run is the
//! FMI 2.0 one bit for bit.

use dropjump_testkit::fmi3;

use dropjump_testkit::*;
use fmi3::*;

const H: f64 = 1e-3;

#[test]
fn a_restored_state_replays_the_rest_of_the_run_bit_for_bit() {
    state_checks::a_restored_state_replays_the_rest_of_the_run_bit_for_bit::<Fmu3>();
}

#[test]
fn a_deserialized_state_replays_in_the_same_and_in_a_new_instance() {
    state_checks::a_deserialized_state_replays_in_the_same_and_in_a_new_instance::<Fmu3>();
}

#[test]
fn a_state_taken_from_one_instance_replays_in_another() {
    state_checks::a_state_taken_from_one_instance_replays_in_another::<Fmu3>();
}

#[test]
fn a_state_can_be_updated_in_place_and_freed_once() {
    // fmi3GetFMUState with a state already there overwrites it (FMI 3.0, 2.2.6.4).
    state_checks::a_state_can_be_updated_in_place_and_freed_once::<Fmu3>("FMI 3.0, 2.2.6.4");
}

#[test]
fn states_from_before_initialization_restore_the_phase() {
    for which in BOTH {
        let mut f = Fmu3::new(which, Iface::Cs);
        let (_, instantiated) = f.get_state();
        assert_eq!(f.enter(0.0), OK);
        let (_, initializing) = f.get_state();
        if which == Which::Leg {
            assert_eq!(f.set_f64(&[which.input()], &[3000.0]), OK);
        }
        assert_eq!(f.exit(), OK);
        let reference = f.run_sine(20, H);
        assert_eq!(f.set_state(initializing), OK);
        f.time = 0.0;
        if which == Which::Leg {
            assert_eq!(f.set_f64(&[which.input()], &[3000.0]), OK);
        }
        assert_eq!(f.exit(), OK);
        assert!(
            f.run_sine(20, H) == reference,
            "{which:?}: from initialization mode"
        );
        assert_eq!(f.set_state(instantiated), OK);
        f.time = 0.0;
        assert_eq!(
            f.step(H),
            ERROR,
            "a restored instantiated state cannot step"
        );
        f.init();
        assert!(
            f.run_sine(20, H) == reference,
            "{which:?}: from instantiated"
        );
        f.free_state(instantiated);
        f.free_state(initializing);
    }
}

/// Model exchange: a state taken in continuous-time mode, restored directly or through its
/// bytes in a new model-exchange instance, replays the importer's Euler run bit for bit.
#[test]
fn a_model_exchange_state_replays_the_integration_bit_for_bit() {
    for which in BOTH {
        let mut f = Fmu3::new(which, Iface::Me);
        f.init();
        assert_eq!(f.enter_ct(), OK);
        f.me_steps(30, H);
        let (s, st) = f.get_state();
        assert_eq!(s, OK);
        let blob = f.serialize(st).unwrap();
        let t = f.time;
        let original = f.me_steps(60, H);
        assert_eq!(f.set_state(st), OK);
        f.time = t;
        assert!(
            f.me_steps(60, H) == original,
            "{which:?}: ME replay differs"
        );
        let mut g = Fmu3::new(which, Iface::Me);
        let (s, st2) = g.deserialize(&blob);
        assert_eq!(s, OK, "{:?}", g.log());
        assert_eq!(g.set_state(st2), OK, "{:?}", g.log());
        g.free_state(st2);
        g.time = t;
        assert!(
            g.me_steps(60, H) == original,
            "{which:?}: ME replay in a new instance differs"
        );
        f.free_state(st);
    }
}

/// The same inputs through FMI 2.0 and FMI 3.0 co-simulation give the same run, bit for bit
/// (FMI 2.0 without input derivatives, which FMI 3.0 has not).
#[test]
fn fmi3_co_simulation_is_fmi2_co_simulation_bit_for_bit() {
    for which in BOTH {
        let mut f3 = Fmu3::new(which, Iface::Cs);
        f3.init();
        let mut f2 = Fmu::new(which);
        f2.init();
        let input = which.input();
        assert!(
            f2.reals_bits() == f3.reals_bits(),
            "{which:?} after initialization"
        );
        for k in 0..120 {
            let (x, _) = sine_input(which, f2.time);
            assert_eq!(f2.set_real(&[input], &[x]), OK);
            assert_eq!(f3.set_f64(&[input], &[x]), OK);
            let (s2, s3) = (f2.do_step(H), f3.step(H));
            assert_eq!(s2, s3, "{which:?}: step {k}: {:?} {:?}", f2.log(), f3.log());
            assert!(s2 <= WARNING, "{which:?}: step {k}: {s2} {:?}", f2.log());
            assert!(
                f2.reals_bits() == f3.reals_bits(),
                "{which:?}: step {k} differs between FMI 2.0 and FMI 3.0"
            );
        }
    }
}

/// The coupled drop jump through FMI 3.0 co-simulation (values only: Gauss-Seidel, the leg
/// first), recording both FMUs' Float64s after every step.
fn drop_jump(leg: &mut Fmu3, mus: &mut Fmu3, steps: usize) -> Vec<(Vec<u64>, Vec<u64>)> {
    let (l_leg, v_leg, f_leg) = (
        leg.which.vr("l_MT"),
        leg.which.vr("v_MT"),
        leg.which.input(),
    );
    let (l_mus, f_mus) = (mus.which.input(), mus.which.vr("F_MT"));
    let _ = v_leg;
    let mut out = Vec::new();
    for _ in 0..steps {
        let (_, f) = mus.get_f64(&[f_mus]);
        assert_eq!(leg.set_f64(&[f_leg], &[f[0]]), OK);
        assert!(leg.step(1e-4) <= WARNING, "{:?}", leg.log());
        let (_, l) = leg.get_f64(&[l_leg]);
        assert_eq!(mus.set_f64(&[l_mus], &[l[0]]), OK);
        assert!(mus.step(1e-4) <= WARNING, "{:?}", mus.log());
        out.push((leg.reals_bits().unwrap(), mus.reals_bits().unwrap()));
    }
    out
}

#[test]
fn the_coupled_drop_jump_replays_bit_for_bit_from_both_states() {
    let mut leg = Fmu3::new(Which::Leg, Iface::Cs);
    let mut mus = Fmu3::new(Which::Mtu, Iface::Cs);
    for f in [&leg, &mus] {
        assert_eq!(f.enter(0.0), OK);
    }
    let (_, l) = leg.get_f64(&[leg.which.vr("l_MT")]);
    assert_eq!(mus.set_f64(&[mus.which.input()], &[l[0]]), OK);
    assert_eq!(mus.exit(), OK, "{:?}", mus.log());
    let (_, f) = mus.get_f64(&[mus.which.vr("F_MT")]);
    assert_eq!(leg.set_f64(&[leg.which.input()], &[f[0]]), OK);
    assert_eq!(leg.exit(), OK, "{:?}", leg.log());
    drop_jump(&mut leg, &mut mus, 500);
    let (leg_blob, mus_blob) = (leg.snapshot_bytes().unwrap(), mus.snapshot_bytes().unwrap());
    let t = leg.time;
    let original = drop_jump(&mut leg, &mut mus, 1500);
    let (mut leg2, mut mus2) = (
        Fmu3::new(Which::Leg, Iface::Cs),
        Fmu3::new(Which::Mtu, Iface::Cs),
    );
    for (f, blob) in [(&mut leg2, &leg_blob), (&mut mus2, &mus_blob)] {
        let (s, st) = f.deserialize(blob);
        assert_eq!(s, OK);
        assert_eq!(f.set_state(st), OK);
        f.free_state(st);
        f.time = t;
    }
    let replay = drop_jump(&mut leg2, &mut mus2, 1500);
    let first = replay.iter().zip(&original).position(|(a, b)| a != b);
    assert_eq!(first, None, "the replay differs from step {first:?} on");
}
