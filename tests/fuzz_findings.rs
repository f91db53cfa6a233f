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
