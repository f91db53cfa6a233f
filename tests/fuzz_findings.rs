//! What the cargo-fuzz targets found (fuzz/README.md), each as the property it broke, stated
//! directly; the inputs themselves are in fuzz/regressions/<target>/ (tests/fuzz_corpus.rs).

use dropjump_testkit::*;

/// fmu_state, crash-172eea58…: a MusculotendonUnit state from before initialization with 8
/// bytes of its payload zeroed and the checksum redone was accepted, its configuration fields
/// (λ_SE, SE exponential: NaN before initialization) silently dropped, so the state read back
/// was not the one given. Such a state is refused; the state as written is still accepted.
#[test]
fn a_state_whose_configuration_fields_no_instance_writes_is_refused() {
    let f = Fmu::new(Which::Mtu);
    let (s, st) = f.get_state();
    assert_eq!(s, OK);
    let blob = f.serialize(st).unwrap();
    f.free_state(st);
    // The two NaNs of the configuration, before the checksum (the last 8 bytes).
    let nan = f64::NAN.to_le_bytes();
    let end = blob.len() - 8;
    let at = (payload_offset(Which::Mtu)..end - 8)
        .rev()
        .find(|&i| blob[i..i + 8] == nan && blob[i - 8..i] == nan)
        .expect("the configuration's NaNs")
        - 8;
    let (s, ok) = f.deserialize(&blob);
    assert_eq!(s, OK, "the state as written");
    f.free_state(ok);
    for edit in [
        [0.0, f64::NAN],
        [f64::NAN, 1.0],
        [0.5, 2.0],
        [-f64::NAN, -f64::NAN],
    ] {
        let mut bad = blob.clone();
        bad[at..at + 8].copy_from_slice(&edit[0].to_le_bytes());
        bad[at + 8..at + 16].copy_from_slice(&edit[1].to_le_bytes());
        reseal(&mut bad);
        f.clear_log();
        let (s, st) = f.deserialize(&bad);
        assert_eq!(s, ERROR, "{edit:?} before initialization");
        assert!(st.is_null());
        f.assert_logged(&["configuration"]);
    }
}

/// Where a model's `initialized` flag is in its serialized state: among the flags that end
/// the payload, before the 8-byte checksum (the models' `fields`).
fn initialized_flag(which: Which, blob: &[u8]) -> usize {
    let flags_after = match which {
        Which::Mtu => 7, // initialized, then 6 more flags
        Which::Leg => 4, // virtual work, initialized, then 3 more
    };
    blob.len() - 8 - flags_after
}

/// fmu_state, crash-69499ac5…: a FootShank state from step mode whose model flag
/// `initialized` was cleared (checksum redone) was accepted, and the state read back was not
/// the one given (θ1 and ω1 followed the start values). A state whose model is not
/// initialized in a phase after initialization, or initialized before it, is refused, for
/// both models and both standards' calls.
#[test]
fn a_state_whose_model_disagrees_with_its_phase_is_refused() {
    for which in BOTH {
        let mut f = Fmu::new(which);
        let (_, st) = f.get_state();
        let before = f.serialize(st).unwrap();
        f.free_state(st);
        f.init();
        f.run_sine(3, 1e-3);
        let (_, st) = f.get_state();
        let after = f.serialize(st).unwrap();
        f.free_state(st);
        for (blob, from, to) in [(&before, 0, 1), (&after, 1, 0)] {
            let at = initialized_flag(which, blob);
            assert_eq!(
                blob[at], from,
                "{which:?}: the flag is where the layout puts it"
            );
            let (s, ok) = f.deserialize(blob);
            assert_eq!(s, OK);
            f.free_state(ok);
            let mut bad = blob.clone();
            bad[at] = to;
            reseal(&mut bad);
            f.clear_log();
            let (s, st) = f.deserialize(&bad);
            assert_eq!(s, ERROR, "{which:?}: initialized = {to}");
            assert!(st.is_null());
            f.assert_logged(&["the serialized FMU state holds"]);
            let g = dropjump_testkit::fmi3::Fmu3::new(which, dropjump_testkit::fmi3::Iface::Cs);
            assert_eq!(g.deserialize(&bad).0, ERROR, "{which:?}: FMI 3.0");
        }
    }
}

/// fmu_state, crash-66c311a3…: a FootShank state from before initialization with θ̇1 edited
/// (checksum redone) was accepted, and the state read back was not the one given: before
/// initialization θ1, θ̇1 and θ̈1 follow the parameters on every read. Such a state is refused,
/// by both standards' calls; the state as taken is still accepted.
#[test]
fn a_state_from_before_initialization_with_another_start_motion_is_refused() {
    let mut f = Fmu::new(Which::Leg);
    let (_, st) = f.get_state();
    let blob = f.serialize(st).unwrap();
    f.free_state(st);
    // θ1, θ̇1, θ̈1 are the 20th to 22nd of 24 f64, before two u32, five flags and the checksum.
    let omega1 = blob.len() - 8 - 5 - 8 - 4 * 8;
    let theta1 = f64::from_le_bytes(blob[omega1 - 8..omega1].try_into().unwrap());
    let start = Which::Leg
        .info()
        .by_name("theta1_start")
        .unwrap()
        .start
        .unwrap();
    assert_eq!(theta1, start, "θ1, before θ̇1, is where the layout puts it");
    let (s, ok) = f.deserialize(&blob);
    assert_eq!(s, OK);
    f.free_state(ok);
    let mut bad = blob.clone();
    bad[omega1 + 2] ^= 0xd0;
    reseal(&mut bad);
    f.clear_log();
    let (s, st) = f.deserialize(&bad);
    assert_eq!(s, ERROR);
    assert!(st.is_null());
    f.assert_logged(&["the serialized FMU state holds", "omega1"]);
    let g = dropjump_testkit::fmi3::Fmu3::new(Which::Leg, dropjump_testkit::fmi3::Iface::Cs);
    assert_eq!(g.deserialize(&bad).0, ERROR, "FMI 3.0");
    f.reset();
}

/// The complement of the finding above (found in review of its fix): a state taken before
/// initialization after setters changed the start is the start those values give, and is
/// accepted back, by both standards.
#[test]
fn a_state_from_before_initialization_after_sets_round_trips() {
    let w = Which::Leg;
    let f = Fmu::new(w);
    assert_eq!(
        f.set_real(
            &[w.vr("F_MT"), w.vr("theta1_start"), w.vr("m_foot")],
            &[5000.0, 1.0, 2.5]
        ),
        OK
    );
    let (_, st) = f.get_state();
    let blob = f.serialize(st).unwrap();
    f.free_state(st);
    let (s, back) = f.deserialize(&blob);
    assert_eq!(s, OK, "{:?}", f.log());
    assert_eq!(f.serialize(back).unwrap(), blob);
    f.free_state(back);
    let g = dropjump_testkit::fmi3::Fmu3::new(w, dropjump_testkit::fmi3::Iface::Cs);
    assert_eq!(g.set_f64(&[w.vr("F_MT")], &[5000.0]), OK);
    let (_, st) = g.get_state();
    let blob = g.serialize(st).unwrap();
    g.free_state(st);
    let (s, back) = g.deserialize(&blob);
    assert_eq!(s, OK, "{:?}", g.log());
    g.free_state(back);
}
