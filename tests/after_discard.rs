//! After a discarded co-simulation step the messages say what leads on, and each way they
//! name works. FMI 2.0 (§4.2.3): after fmi2Discard from fmi2DoStep the instance is in
//! "step failed"; inputs and steps are refused, and fmi2SetFMUstate or fmi2Reset go on.
//! FMI 3.0 (§4.2.1): after fmi3Discard the instance is in Step Mode as before the step.

use dropjump_testkit::fmi3::{Fmu3, Iface};
use dropjump_testkit::{Fmu, Which, DISCARD, ERROR, OK, WARNING};

/// l_MT extrapolated at −10 m/s over 50 ms from 0.3028 m: below zero, the step discarded.
const RATE: f64 = -10.0;
const H: f64 = 0.05;
const DER_L_MT: u32 = 36;

fn l_mt() -> u32 {
    Which::Mtu.vr("l_MT")
}

/// An FMI 2.0 muscle just after a discarded step, and an FMU state got before it.
fn discarded_fmi2() -> (Fmu, dropjump_fmu::ffi::fmi2::Fmi2FmuState) {
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    assert_eq!(f.do_step(1e-3), OK);
    let (s, saved) = f.get_state();
    assert_eq!(s, OK);
    assert_eq!(f.set_derivative(l_mt(), RATE), OK);
    f.clear_log();
    assert_eq!(f.do_step(H), DISCARD);
    (f, saved)
}

fn error_message(log: &[(i32, String, String)]) -> String {
    let errors: Vec<_> = log.iter().filter(|e| e.0 == ERROR).collect();
    assert_eq!(errors.len(), 1, "{log:?}");
    errors[0].2.clone()
}

#[test]
fn fmi2_the_discard_and_every_refusal_after_it_name_fmi2_set_fmu_state_and_fmi2_reset() {
    let (mut f, saved) = discarded_fmi2();
    let discard = f.log().into_iter().find(|e| e.0 == DISCARD).unwrap().2;
    assert!(
        discard.contains("fmi2SetFMUstate") && discard.contains("fmi2Reset"),
        "{discard}"
    );
    type Refused = Box<dyn Fn(&mut Fmu) -> i32>;
    let calls: [(&str, Refused); 3] = [
        (
            "fmi2SetRealInputDerivatives",
            Box::new(|f| f.set_derivative(l_mt(), 0.0)),
        ),
        ("fmi2SetReal", Box::new(|f| f.set_real(&[l_mt()], &[0.3]))),
        ("fmi2DoStep", Box::new(|f| f.do_step(1e-3))),
    ];
    for (name, call) in calls {
        f.clear_log();
        assert_eq!(call(&mut f), ERROR, "{name}");
        let said = error_message(&f.log());
        for words in [
            name,
            "not allowed in state StepDiscarded",
            "fmi2SetFMUstate",
            "fmi2Reset",
        ] {
            assert!(said.contains(words), "{words} not in {said}");
        }
    }
    f.free_state(saved);
}

#[test]
fn fmi2_set_fmu_state_to_a_state_before_the_step_goes_on() {
    let (mut f, saved) = discarded_fmi2();
    assert_eq!(f.set_state(saved), OK, "{:?}", f.log());
    f.free_state(saved);
    f.time = 1e-3;
    assert_eq!(f.set_derivative(l_mt(), 0.0), OK, "{:?}", f.log());
    assert!(f.do_step(1e-3) <= WARNING, "{:?}", f.log());
    assert_eq!(f.time, 2e-3);
}

#[test]
fn fmi2_reset_goes_on_from_instantiated() {
    let (mut f, saved) = discarded_fmi2();
    f.free_state(saved);
    assert_eq!(f.reset(), OK, "{:?}", f.log());
    f.init();
    assert_eq!(f.do_step(1e-3), OK, "{:?}", f.log());
}

/// An FMI 3.0 muscle just after a discarded step, and an FMU state got before it.
fn discarded_fmi3() -> (Fmu3, dropjump_fmu::ffi::fmi3::Fmi3FmuState) {
    let mut f = Fmu3::new(Which::Mtu, Iface::Cs);
    f.init();
    assert_eq!(f.step(1e-3), OK);
    let (s, saved) = f.get_state();
    assert_eq!(s, OK);
    assert_eq!(f.set_f64(&[DER_L_MT], &[RATE]), OK);
    f.clear_log();
    let (s, _, last) = f.do_step(H);
    assert_eq!((s, last), (DISCARD, 1e-3), "{:?}", f.log());
    (f, saved)
}

#[test]
fn fmi3_the_discard_says_step_mode_goes_on_and_a_shorter_step_with_other_inputs_is_taken() {
    let (mut f, saved) = discarded_fmi3();
    let discard = f.log().into_iter().find(|e| e.0 == DISCARD).unwrap().2;
    assert!(
        [
            "stays in Step Mode",
            "shorter step",
            "fmi3SetFMUState",
            "fmi3Reset"
        ]
        .iter()
        .all(|w| discard.contains(w)),
        "{discard}"
    );
    // Step Mode: inputs are set and a shorter step is taken (−10 m/s over 10 ms stays positive).
    assert_eq!(f.set_f64(&[l_mt()], &[0.3028]), OK, "{:?}", f.log());
    assert!(f.step(0.01) <= WARNING, "{:?}", f.log());
    f.free_state(saved);
}

#[test]
fn fmi3_set_fmu_state_and_reset_go_on_after_a_discard() {
    let (mut f, saved) = discarded_fmi3();
    assert_eq!(f.set_state(saved), OK, "{:?}", f.log());
    f.free_state(saved);
    assert_eq!(f.set_f64(&[DER_L_MT], &[0.0]), OK);
    assert_eq!(f.step(1e-3), OK, "{:?}", f.log());
    let (mut g, saved) = discarded_fmi3();
    g.free_state(saved);
    assert_eq!(g.reset(), OK, "{:?}", g.log());
    g.init();
    assert_eq!(g.step(1e-3), OK, "{:?}", g.log());
}
