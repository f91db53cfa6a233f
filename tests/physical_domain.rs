//! The MT unit's physical domain through both C ABIs, co-simulation and model exchange: a
//! length in (0, l_MT,max] with l_MT,max = l_T0 · 1.10 + l_Mopt · 2.0 (the tendon torn past
//! 10 % strain, the fibre past twice its optimal length), a length rate of at most 10 m/s
//! (the l_MT and der(l_MT) descriptions). A length in millimetres given for metres is refused
//! in every mode with a message a person reads, and the instance is unchanged.

use dropjump_physics::musculotendon::MAX_LENGTH_RATE;
use dropjump_testkit::fmi3::{Fmu3, Iface};
use dropjump_testkit::{CoSimFmu, Entry, Fmu, Which, DISCARD, ERROR, OK, WARNING};

/// The default unit's l_T0 = 0.22 m and l_Mopt = 0.08 m (the XML's start values), by the
/// documented formula: 0.402 m.
const LONGEST: f64 = 0.22 * 1.10 + 0.08 * 2.0;
/// The default start length, 0.3028 m, in millimetres for metres.
const MM_FOR_M: f64 = 302.8;
/// der(l_MT) in the FMI 3.0 description.
const DER_L_MT: u32 = 36;

enum Master {
    Two(Fmu),
    Three(Fmu3),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Standard {
    Fmi2,
    Fmi3,
}

const PHASES_CS: [&str; 3] = ["instantiated", "init", "step"];
const PHASES_ME: [&str; 4] = ["instantiated", "init", "event", "continuous"];

fn phases(iface: Iface) -> &'static [&'static str] {
    match iface {
        Iface::Cs => &PHASES_CS,
        Iface::Me => &PHASES_ME,
    }
}

/// A muscle instance of `standard` and `iface` brought into `phase`.
fn reach(standard: Standard, iface: Iface, phase: &str) -> Master {
    let mut m = match (standard, iface) {
        (Standard::Fmi2, Iface::Cs) => Master::Two(Fmu::new(Which::Mtu)),
        (Standard::Fmi2, Iface::Me) => Master::Two(Fmu::new_me(Which::Mtu)),
        (Standard::Fmi3, _) => Master::Three(Fmu3::new(Which::Mtu, iface)),
    };
    let ok = |s: i32, m: &Master| assert_eq!(s, OK, "{:?}", m.log());
    if phase != "instantiated" {
        match &m {
            Master::Two(f) => {
                ok(f.setup(0.0), &m);
                ok(f.enter(), &m);
            }
            Master::Three(f) => ok(f.enter(0.0), &m),
        }
    }
    if matches!(phase, "step" | "event" | "continuous") {
        let s = match &m {
            Master::Two(f) => f.exit(),
            Master::Three(f) => f.exit(),
        };
        ok(s, &m);
    }
    if phase == "step" {
        let s = match &mut m {
            Master::Two(f) => f.do_step(1e-3),
            Master::Three(f) => f.step(1e-3),
        };
        ok(s, &m);
    }
    if phase == "continuous" {
        let s = match &m {
            Master::Two(f) => f.enter_ct(),
            Master::Three(f) => f.enter_ct(),
        };
        ok(s, &m);
    }
    m.clear_log();
    m
}

impl Master {
    fn log(&self) -> Vec<Entry> {
        match self {
            Master::Two(f) => f.log(),
            Master::Three(f) => f.log(),
        }
    }
    fn clear_log(&self) {
        match self {
            Master::Two(f) => f.clear_log(),
            Master::Three(f) => f.clear_log(),
        }
    }
    fn set_length(&self, l: f64) -> i32 {
        let vr = Which::Mtu.vr("l_MT");
        match self {
            Master::Two(f) => f.set_real(&[vr], &[l]),
            Master::Three(f) => f.set_f64(&[vr], &[l]),
        }
    }
    /// fmi2SetRealInputDerivatives of l_MT, or fmi3SetFloat64 of der(l_MT).
    fn set_rate(&self, v: f64) -> i32 {
        match self {
            Master::Two(f) => f.set_derivative(Which::Mtu.vr("l_MT"), v),
            Master::Three(f) => f.set_f64(&[DER_L_MT], &[v]),
        }
    }
    fn step(&mut self, h: f64) -> i32 {
        match self {
            Master::Two(f) => f.do_step(h),
            Master::Three(f) => f.step(h),
        }
    }
    fn exit(&self) -> i32 {
        match self {
            Master::Two(f) => f.exit(),
            Master::Three(f) => f.exit(),
        }
    }
    /// The serialized FMU state and, where they can be read, every Real's bits (a refused
    /// read in the instantiated phase is not kept in the log).
    fn observe(&self) -> (Option<Vec<u8>>, Option<Vec<u64>>) {
        let seen = match self {
            Master::Two(f) => f.observe(),
            Master::Three(f) => {
                let reals = f.reals_bits();
                (f.snapshot_bytes(), reals)
            }
        };
        self.clear_log();
        seen
    }
    /// The one message logged with `status`.
    fn message(&self, status: i32) -> String {
        let log = self.log();
        let said: Vec<_> = log.iter().filter(|e| e.0 == status).collect();
        assert_eq!(said.len(), 1, "one message with status {status}: {log:?}");
        said[0].2.clone()
    }
}

/// Every number in `message` has at most 10 digits: none is printed with all the digits of
/// a huge or over-precise float.
fn assert_readable(message: &str) {
    for number in message.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
        let digits = number.chars().filter(char::is_ascii_digit).count();
        assert!(digits <= 10, "{number} in {message:?}");
    }
}

/// How a length past the longest is answered: fmi2Error, but in model exchange's
/// Continuous-Time Mode fmi2Discard (a finite input outside the model's domain, as an integrator's
/// trial may give: FMI 2.0 §2.1.3), the instance unchanged either way.
fn refusal(iface: Iface, phase: &str) -> i32 {
    match (iface, phase) {
        (Iface::Me, "continuous") => DISCARD,
        _ => ERROR,
    }
}

fn each_mode(mut check: impl FnMut(Standard, Iface, &str)) {
    for standard in [Standard::Fmi2, Standard::Fmi3] {
        for iface in [Iface::Cs, Iface::Me] {
            for &phase in phases(iface) {
                check(standard, iface, phase);
            }
        }
    }
}

#[test]
fn a_length_in_millimetres_for_metres_is_refused_in_every_mode_and_changes_nothing() {
    each_mode(|standard, iface, phase| {
        let m = reach(standard, iface, phase);
        let before = m.observe();
        let refused = refusal(iface, phase);
        assert_eq!(
            m.set_length(MM_FOR_M),
            refused,
            "{standard:?} {iface:?} {phase}"
        );
        let said = m.message(refused);
        for words in [
            "l_MT = 302.8 m is longer than the longest physical length 0.4020 m",
            "l_T0 · 1.10 + l_Mopt · 2.0",
            "lengths are in metres",
        ] {
            assert!(
                said.contains(words),
                "{standard:?} {iface:?} {phase}: {said}"
            );
        }
        assert_readable(&said);
        assert!(
            m.observe() == before,
            "{standard:?} {iface:?} {phase}: the refused length changed the instance"
        );
    });
}

#[test]
fn a_huge_length_is_refused_with_its_value_in_a_few_digits() {
    let m = reach(Standard::Fmi2, Iface::Cs, "step");
    assert_eq!(m.set_length(1e300), ERROR);
    let said = m.message(ERROR);
    assert!(said.contains("l_MT = 1e300 m is longer"), "{said}");
    assert_readable(&said);
}

#[test]
fn a_length_just_inside_the_longest_is_accepted_in_every_mode() {
    let inside = LONGEST * (1.0 - 1e-9);
    each_mode(|standard, iface, phase| {
        let m = reach(standard, iface, phase);
        assert_eq!(
            m.set_length(inside),
            OK,
            "{standard:?} {iface:?} {phase}: {:?}",
            m.log()
        );
        let m = reach(standard, iface, phase);
        assert_eq!(m.set_length(LONGEST * (1.0 + 1e-9)), refusal(iface, phase));
    });
}

/// A length set first and a tendon slack length set after it that makes it too long
/// (0.001 · 1.10 + 0.08 · 2.0 = 0.1611 m < 0.4 m): initialization is refused with the limit.
#[test]
fn a_start_length_a_later_parameter_makes_too_long_is_refused_at_initialization() {
    for standard in [Standard::Fmi2, Standard::Fmi3] {
        for iface in [Iface::Cs, Iface::Me] {
            let m = reach(standard, iface, "init");
            assert_eq!(m.set_length(0.4), OK);
            let l_t0 = Which::Mtu.vr("l_T0");
            let s = match &m {
                Master::Two(f) => f.set_real(&[l_t0], &[0.001]),
                Master::Three(f) => f.set_f64(&[l_t0], &[0.001]),
            };
            assert_eq!(s, OK);
            assert_eq!(m.exit(), ERROR, "{standard:?} {iface:?}");
            let said = m.message(ERROR);
            assert!(
                said.contains("l_MT = 0.4 m is longer than the longest physical length 0.1611 m"),
                "{said}"
            );
            assert_readable(&said);
        }
    }
}

/// From the start length 0.3028 m at 10 m/s the length passes 0.402 m after
/// (0.402 − 0.3028) / 10 = 9.92 ms: a step of 20 ms is discarded, naming that time, and
/// changes nothing; a step of 5 ms stays inside and is taken.
#[test]
fn a_step_whose_extrapolated_length_passes_the_longest_is_discarded_at_the_crossing() {
    for standard in [Standard::Fmi2, Standard::Fmi3] {
        let mut m = reach(standard, Iface::Cs, "init");
        assert_eq!(m.exit(), OK);
        assert_eq!(m.set_rate(10.0), OK, "{:?}", m.log());
        let before = m.observe();
        m.clear_log();
        assert_eq!(m.step(0.02), DISCARD, "{standard:?}: {:?}", m.log());
        let said = m.message(DISCARD);
        let crossing = (LONGEST - 0.3028) / 10.0;
        for words in [
            "passes the longest physical length 0.4020 m".to_string(),
            format!("at t = {crossing:.6} s"),
            "dl_MT/dt = 10 m/s".to_string(),
        ] {
            assert!(said.contains(&words), "{standard:?}: {words} not in {said}");
        }
        assert_readable(&said);
        let after = m.observe();
        assert_eq!(
            after.1, before.1,
            "{standard:?}: a discarded step changed outputs"
        );
        // FMI 3.0 stays in step mode and may retry shorter; FMI 2.0 recovers by a state.
        if standard == Standard::Fmi3 {
            assert!(m.step(0.005) <= WARNING, "{:?}", m.log());
        }
    }
}

#[test]
fn a_length_rate_faster_than_any_muscle_is_refused_and_changes_nothing() {
    for standard in [Standard::Fmi2, Standard::Fmi3] {
        for phase in ["instantiated", "init", "step"] {
            let m = reach(standard, Iface::Cs, phase);
            assert_eq!(m.set_rate(10.0), OK, "{standard:?} {phase}: {:?}", m.log());
            assert_eq!(m.set_rate(-10.0), OK);
            m.clear_log();
            let before = m.observe();
            for (rate, shown) in [(10.5, "10.5"), (-10.5, "-10.5"), (1e300, "1e300")] {
                assert_eq!(m.set_rate(rate), ERROR, "{standard:?} {phase} {rate}");
                let said = m.message(ERROR);
                assert!(said.contains(&format!("dl_MT/dt = {shown} m/s")), "{said}");
                assert!(
                    said.contains("faster than any musculotendon unit moves")
                        && said.contains("at most 10 m/s"),
                    "{said}"
                );
                assert_readable(&said);
                m.clear_log();
            }
            assert!(m.observe() == before, "{standard:?} {phase}");
        }
    }
    // FMI 3.0 model exchange has der(l_MT) as an input too; its bound is the same.
    let m = reach(Standard::Fmi3, Iface::Me, "init");
    assert_eq!(m.set_rate(10.5), ERROR);
    assert!(m
        .message(ERROR)
        .contains("faster than any musculotendon unit"));
}

/// The FMI 3.0 description declares the rate bound the FMU checks as der(l_MT)'s range.
#[test]
fn the_fmi3_description_declares_the_rate_bound_on_der_l_mt() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/modelDescription/MusculotendonUnit.xml"
    );
    let d = dropjump_modeldesc::read(&std::fs::read_to_string(path).unwrap()).unwrap();
    let (text, extras) = dropjump_modeldesc::fmi3::describe(&d).unwrap();
    let der = extras.iter().find(|e| e.name == "der(l_MT)").unwrap();
    assert_eq!(der.vr, DER_L_MT);
    assert_eq!(der.limit, Some(MAX_LENGTH_RATE));
    let element = text
        .lines()
        .find(|l| l.contains("name=\"der(l_MT)\""))
        .unwrap();
    assert!(
        element.contains("min=\"-10\"") && element.contains("max=\"10\""),
        "{element}"
    );
    // The other input derivative is not bounded.
    let excitation = extras.iter().find(|e| e.name == "der(excitation)").unwrap();
    assert_eq!(excitation.limit, None);
}
