//! FMU states through the C ABI, for both FMUs: a state taken with fmi2GetFMUstate, or
//! serialized and deserialized (in the same or another instance), replays the rest of a run
//! bit for bit; so does the coupled drop jump with both states restored.

use dropjump_coupling::Coupling;
use dropjump_testkit::*;

const H: f64 = 1e-3;

#[test]
fn a_restored_state_replays_the_rest_of_the_run_bit_for_bit() {
    state_checks::a_restored_state_replays_the_rest_of_the_run_bit_for_bit::<Fmu>();
}

#[test]
fn a_deserialized_state_replays_in_the_same_and_in_a_new_instance() {
    state_checks::a_deserialized_state_replays_in_the_same_and_in_a_new_instance::<Fmu>();
}

#[test]
fn a_state_taken_from_one_instance_replays_in_another() {
    state_checks::a_state_taken_from_one_instance_replays_in_another::<Fmu>();
}

#[test]
fn a_state_can_be_updated_in_place_and_freed_once() {
    // fmi2GetFMUstate with a state already there overwrites it (FMI 2.0, 2.1.8).
    state_checks::a_state_can_be_updated_in_place_and_freed_once::<Fmu>("FMI 2.0, 2.1.8");
}

#[test]
fn states_from_before_initialization_restore_the_phase() {
    for which in BOTH {
        let mut f = Fmu::new(which);
        let (_, instantiated) = f.get_state();
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
        let (_, initializing) = f.get_state();
        f.init_from_initialization_mode();
        let reference = f.run_sine(20, H);
        // Back to initialization mode: exit and run again.
        assert_eq!(f.set_state(initializing), OK);
        f.init_from_initialization_mode();
        assert!(
            f.run_sine(20, H) == reference,
            "{which:?}: from initialization mode"
        );
        // Back to instantiated: the whole life cycle again.
        assert_eq!(f.set_state(instantiated), OK);
        assert_eq!(
            f.do_step(H),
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

/// `steps` steps of the coupled drop jump (`dropjump_coupling`, the Rust master's loop),
/// recording both FMUs' Reals at every communication point.
fn drop_jump(
    coupling: &mut Coupling,
    leg: &mut Fmu,
    mus: &mut Fmu,
    steps: usize,
) -> Vec<(Vec<u64>, Vec<u64>)> {
    let mut out = Vec::new();
    let end = coupling.run(
        &mut Driven(leg),
        &mut Driven(mus),
        steps,
        |_| (0.0, 0.0),
        |_, leg, mus| {
            out.push((leg.0.reals_bits().unwrap(), mus.0.reals_bits().unwrap()));
            Ok(())
        },
    );
    assert!(end.is_ok(), "{end:?}");
    out
}

/// Both FMUs initialized and coupled, steps of 1e-4 s.
fn coupled_start() -> (Coupling, Fmu, Fmu) {
    let mut leg = Fmu::new(Which::Leg);
    let mut mus = Fmu::new(Which::Mtu);
    for f in [&mut leg, &mut mus] {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    let coupling = Coupling::start(
        &mut Driven(&mut leg),
        &mut Driven(&mut mus),
        &dropjump_testkit::wiring(),
        1e-4,
        |_| (0.0, 0.0),
    )
    .unwrap();
    (coupling, leg, mus)
}

#[test]
fn the_coupled_drop_jump_replays_bit_for_bit_from_both_states() {
    let (mut coupling, mut leg, mut mus) = coupled_start();
    drop_jump(&mut coupling, &mut leg, &mut mus, 500);
    let (leg_blob, mus_blob) = (leg.snapshot_bytes().unwrap(), mus.snapshot_bytes().unwrap());
    // The master's own state goes with the FMUs' (it is a value).
    let resumed = coupling;
    let original = drop_jump(&mut coupling, &mut leg, &mut mus, 1700);
    // Restore both into new instances from the serialized states.
    let (mut leg2, mut mus2) = (Fmu::new(Which::Leg), Fmu::new(Which::Mtu));
    for (f, blob) in [(&mut leg2, &leg_blob), (&mut mus2, &mus_blob)] {
        let (s, st) = f.deserialize(blob);
        assert_eq!(s, OK);
        assert_eq!(f.set_state(st), OK);
        f.free_state(st);
    }
    let mut coupling2 = resumed;
    let replay = drop_jump(&mut coupling2, &mut leg2, &mut mus2, 1700);
    assert_eq!(replay.len(), 1701);
    let first = replay.iter().zip(&original).position(|(a, b)| a != b);
    assert_eq!(first, None, "the replay differs from step {first:?} on");
}
