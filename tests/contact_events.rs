//! The leg's contact phase through the C ABI: with `contactEvents` lift-off ends it inside
//! a step (fmi2Discard, fmi2Terminated, fmi2LastSuccessfulTime at lift-off) and heel contact
//! is refused with its time; with the default, nothing changes. And the leg's energy
//! outputs: with `virtualWork` and a spring for a muscle, E_kin + E_pot + the spring's energy
//! is conserved through the FMI coupling, to an error that falls with the step.
//!
//! Reference times are from `tests/python/leg_reference.py` (an independent Lagrangian,
//! scipy DOP853 at rtol 1e-12 with event location); `test_footshank_contact.py` recomputes them.

use dropjump_fmu::ffi::fmi2::*;
use dropjump_testkit::*;

const TERMINATED: i32 = 3;
const LAST_SUCCESSFUL_TIME: i32 = 2;

fn real(f: &Fmu, name: &str) -> f64 {
    let (s, v) = f.get_real(&[Which::Leg.vr(name)]);
    assert_eq!(s, OK);
    v[0]
}

fn boolean(f: &Fmu, name: &str) -> bool {
    let mut x = -1;
    let s = unsafe { fmi2GetBoolean(f.c, &Which::Leg.vr(name), 1, &mut x) };
    assert_eq!(s, OK);
    assert!(x == 0 || x == 1);
    x == 1
}

fn terminated(f: &Fmu) -> bool {
    let mut x = -1;
    assert_eq!(unsafe { fmi2GetBooleanStatus(f.c, TERMINATED, &mut x) }, OK);
    x == 1
}

fn last_successful_time(f: &Fmu) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, LAST_SUCCESSFUL_TIME, &mut t) },
        OK
    );
    t
}

/// A leg in step mode under a constant soleus force, with the given torque model.
fn leg(torque_model: i32, force: f64, contact_events: bool) -> Fmu {
    let f = Fmu::new(Which::Leg);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(
        f.set_integer(&[Which::Leg.vr("torqueModel")], &[torque_model]),
        OK
    );
    let on = contact_events as i32;
    let s = unsafe { fmi2SetBoolean(f.c, &Which::Leg.vr("contactEvents"), 1, &on) };
    assert_eq!(s, OK, "{:?}", f.log());
    assert_eq!(f.set_real(&[Which::Leg.input()], &[force]), OK);
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    f
}

/// Steps of `h` until the leg refuses one: (status, time before the refused step).
fn run_until_refused(f: &mut Fmu, h: f64, stop: f64) -> (i32, f64) {
    while f.time < stop {
        let t = f.time;
        let s = f.do_step(h);
        if s > WARNING {
            return (s, t);
        }
    }
    (OK, f.time)
}

/// leg_reference.py, virtualWork, F = 6000 N from the contact state: GRF reaches 0.
const LIFT_OFF_AT_6000_N: f64 = 0.09490126280752334;
/// leg_reference.py, thesis torque, F = 2000 N: footAngle reaches 0.
const HEEL_CONTACT_AT_2000_N: f64 = 0.05633709480771379;

#[test]
fn lift_off_ends_the_contact_inside_the_step_with_discard_and_terminated() {
    for h in [1e-4, 1e-3, 1e-2] {
        let mut f = leg(2, 6000.0, true);
        let (s, before) = run_until_refused(&mut f, h, 0.5);
        assert_eq!(s, DISCARD, "h = {h}: {:?}", f.log());
        let log = f.log();
        assert!(
            log.iter().any(|(s, _, m)| *s == DISCARD
                && m.contains("fmi2DoStep")
                && m.contains("lift-off")),
            "{log:?}"
        );
        assert!(terminated(&f), "fmi2Terminated after lift-off");
        let at = last_successful_time(&f);
        assert!(
            before < at && at <= before + h,
            "h = {h}: lift-off at {at} is inside the step from {before}"
        );
        assert!(
            (at - LIFT_OFF_AT_6000_N).abs() < 1e-7,
            "h = {h}: lift-off at {at}, reference {LIFT_OFF_AT_6000_N}"
        );
        assert_eq!(real(&f, "time"), at, "the outputs are those at lift-off");
        assert!(boolean(&f, "liftOff"));
        let grf = real(&f, "GRF");
        assert!(
            (0.0..1e-3).contains(&grf),
            "h = {h}: GRF = {grf} N at lift-off"
        );
        // The take-off outputs follow from the take-off state.
        let (v_knee, v_com) = (real(&f, "v_takeoff"), real(&f, "v_takeoff_com"));
        assert!(v_knee > 0.0 && v_com > 0.0, "{v_knee} {v_com}");
        let rise = real(&f, "rebound_height");
        assert!((rise - v_com * v_com / (2.0 * 9.81)).abs() < 1e-15);
        // No step after the end; the master terminates.
        assert_eq!(f.do_step(h), ERROR);
        assert_eq!(f.terminate(), OK);
        assert!(terminated(&f), "still terminated after fmi2Terminate");
    }
}

#[test]
fn lift_off_time_does_not_depend_on_the_communication_step() {
    let at = |h: f64| {
        let mut f = leg(2, 6000.0, true);
        run_until_refused(&mut f, h, 0.5);
        last_successful_time(&f)
    };
    let (fine, coarse) = (at(1e-4), at(2.5e-2));
    assert!(
        (fine - coarse).abs() < 1e-8,
        "{fine} at 1e-4 s, {coarse} at 2.5e-2 s"
    );
}

#[test]
fn before_lift_off_the_take_off_outputs_are_zero_and_nothing_is_terminated() {
    let mut f = leg(2, 6000.0, true);
    assert_eq!(f.do_step(1e-2), OK);
    assert!(!boolean(&f, "liftOff"));
    assert!(!terminated(&f));
    for name in ["v_takeoff", "v_takeoff_com", "rebound_height"] {
        assert_eq!(real(&f, name), 0.0, "{name}");
    }
}

#[test]
fn heel_contact_is_refused_at_its_time_and_the_state_kept() {
    let mut f = leg(1, 2000.0, true);
    let mut before = None;
    while before.is_none() {
        let (_, st) = f.get_state();
        let reals = f.reals_bits();
        let t = f.time;
        match f.do_step(1e-3) {
            OK => {
                f.free_state(st);
            }
            s => {
                assert_eq!(s, DISCARD, "{:?}", f.log());
                before = Some((t, reals, st));
            }
        }
    }
    let (t, reals, st) = before.unwrap();
    assert_eq!(
        f.reals_bits(),
        reals,
        "the state stays at the last good point"
    );
    assert!(
        !terminated(&f),
        "heel contact is not the end of the contact"
    );
    assert_eq!(last_successful_time(&f), t);
    let log = f.log();
    assert!(
        log.iter()
            .any(|(s, _, m)| *s == DISCARD && m.contains("heel contact")),
        "{log:?}"
    );
    // The time of heel contact from the FMU's answers alone: a step from the saved state that
    // ends before it is taken, one that ends after it is discarded.
    let (mut taken, mut discarded) = (0.0, 1e-3);
    while discarded - taken > 1e-11 {
        let h = 0.5 * (taken + discarded);
        assert_eq!(f.set_state(st), OK);
        f.time = t;
        match f.do_step(h) {
            OK => taken = h,
            DISCARD => discarded = h,
            s => panic!("a step of {h} s from t = {t} s: {s} {:?}", f.log()),
        }
    }
    let at = t + taken;
    assert!(t < at && at < t + 1e-3, "{at} inside the step from {t}");
    assert!(
        (at - HEEL_CONTACT_AT_2000_N).abs() < 1e-7,
        "heel contact at {at}, reference {HEEL_CONTACT_AT_2000_N}"
    );
    // Restored, a step to just before heel contact goes through.
    assert_eq!(f.set_state(st), OK);
    f.free_state(st);
    f.time = t;
    assert_eq!(f.do_step(0.999 * (at - t)), OK, "{:?}", f.log());
    assert!(real(&f, "footAngle") > 0.0);
}

#[test]
fn without_contact_events_the_leg_goes_on_as_before() {
    // Past lift-off (GRF < 0) and past heel contact alike, as the thesis' runs do.
    let mut f = leg(2, 6000.0, false);
    let (s, _) = run_until_refused(&mut f, 1e-3, 0.12);
    assert!(s <= WARNING, "{:?}", f.log());
    assert!(
        real(&f, "GRF") < 0.0,
        "the toes pull on the ground, silently"
    );
    assert!(!boolean(&f, "liftOff"));
    let mut f = leg(1, 2000.0, false);
    let (s, _) = run_until_refused(&mut f, 1e-3, 0.07);
    assert!(s <= WARNING, "{:?}", f.log());
    assert!(
        real(&f, "footAngle") < 0.0,
        "the heel goes through the ground"
    );
}

#[test]
fn a_serialized_lift_off_state_restores_it_and_its_outputs() {
    let mut f = leg(2, 6000.0, true);
    run_until_refused(&mut f, 1e-3, 0.5);
    let (_, st) = f.get_state();
    let blob = f.serialize(st).unwrap();
    f.free_state(st);
    let outputs = f.reals_bits();
    let mut g = Fmu::new(Which::Leg);
    g.init();
    let (s, st) = g.deserialize(&blob);
    assert_eq!(s, OK, "{:?}", g.log());
    assert_eq!(g.set_state(st), OK);
    g.free_state(st);
    assert_eq!(g.reals_bits(), outputs);
    assert!(boolean(&g, "liftOff") && terminated(&g));
    assert_eq!(last_successful_time(&g), last_successful_time(&f));
}

#[test]
fn contact_events_refuses_a_start_with_the_heel_through_the_ground() {
    let f = Fmu::new(Which::Leg);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    let s = unsafe { fmi2SetBoolean(f.c, &Which::Leg.vr("contactEvents"), 1, &1) };
    assert_eq!(s, OK);
    assert_eq!(
        f.set_real(&[Which::Leg.vr("theta1_start")], &[30f64.to_radians()]),
        OK
    );
    assert_eq!(f.exit(), ERROR);
    f.assert_logged(&["theta1_start", "heel"]);
}

#[test]
fn contact_events_refuses_a_start_without_gravity() {
    // v²/(2g) has no finite value: the lift-off would be a discard without an end.
    let f = Fmu::new(Which::Leg);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    let s = unsafe { fmi2SetBoolean(f.c, &Which::Leg.vr("contactEvents"), 1, &1) };
    assert_eq!(s, OK);
    assert_eq!(f.set_real(&[Which::Leg.vr("g")], &[0.0]), OK);
    assert_eq!(f.exit(), ERROR);
    f.assert_logged(&["g = 0", "contactEvents"]);
}

#[test]
fn contact_events_takes_only_fmi2_true_and_false() {
    let f = Fmu::new(Which::Leg);
    for x in [2, -1, i32::MAX] {
        let s = unsafe { fmi2SetBoolean(f.c, &Which::Leg.vr("contactEvents"), 1, &x) };
        assert_eq!(s, ERROR);
        f.assert_logged(&["contactEvents", &x.to_string()]);
    }
    let s = unsafe { fmi2SetBoolean(f.c, &Which::Leg.vr("liftOff"), 1, &1) };
    assert_eq!(s, ERROR, "an output is not settable");
}

// --- energy through the FMI coupling ---------------------------------------------------------

/// The drop jump's leg with `virtualWork` and, for a muscle, a spring of the MT length in
/// each leg, F = k (l_MT − l0) for l_MT > l0 (it stays above), coupled by a master that sets the force and
/// its rate dF/dt = k v_MT at every communication point. Returns the largest drift of
/// E_kin + E_pot + n_legs · ½ k (l_MT − l0)₊² over 0.12 s (the leg is thrown up until the spring is slack at 0.138 s) and the peak E_kin.
fn spring_drift(h: f64) -> (f64, f64) {
    let (k, n_legs) = (1.0e5, 2.0);
    let mut f = Fmu::new(Which::Leg);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_integer(&[Which::Leg.vr("torqueModel")], &[2]), OK);
    // Tight enough that the coupling, not the integration inside the steps, sets the error.
    assert_eq!(f.set_real(&[Which::Leg.vr("tolerance")], &[1e-12]), OK);
    // 5000 N at the start, and never slack over the run: the master's linear extrapolation
    // of the force across the spring's kink at l0 would add an error of its own.
    let l0 = real(&f, "l_MT") - 0.05;
    let vr = |n: &str| Which::Leg.vr(n);
    let spring = |l: f64, v: f64| {
        if l > l0 {
            (k * (l - l0), k * v, 0.5 * k * (l - l0).powi(2))
        } else {
            (0.0, 0.0, 0.0)
        }
    };
    let couple = |f: &Fmu| {
        let (s, x) = f.get_real(&[vr("l_MT"), vr("v_MT"), vr("E_kin"), vr("E_pot")]);
        assert_eq!(s, OK);
        let (force, rate, stored) = spring(x[0], x[1]);
        assert_eq!(f.set_real(&[Which::Leg.input()], &[force]), OK);
        assert_eq!(f.set_derivative(Which::Leg.input(), rate), OK);
        (x[2] + x[3] + n_legs * stored, x[2])
    };
    let (start, _) = couple(&f);
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    let (e0, _) = couple(&f);
    assert_eq!(e0, start, "initialization keeps the energy");
    let (mut drift, mut peak) = (0.0f64, 0.0f64);
    let n = (0.12 / h).round() as usize;
    for _ in 0..n {
        assert!(f.do_step(h) <= WARNING, "{:?}", f.log());
        let (e, kinetic) = couple(&f);
        drift = drift.max((e - e0).abs());
        assert!(
            real(&f, "l_MT") > l0,
            "the spring went slack at t = {}",
            f.time
        );
        peak = peak.max(kinetic);
    }
    (drift, peak)
}

#[test]
fn virtual_work_with_a_spring_muscle_conserves_energy_through_the_coupling() {
    let runs: Vec<(f64, f64, f64)> = [2e-4, 1e-4, 5e-5]
        .iter()
        .map(|&h| {
            let (drift, peak) = spring_drift(h);
            (h, drift, peak)
        })
        .collect();
    for &(h, drift, peak) in &runs {
        eprintln!(
            "h = {h:e} s: energy drift {drift:.3e} J = {:.3e} of the peak E_kin {peak:.2} J",
            drift / peak
        );
    }
    assert_energy_drift_converges(&runs);
}

#[test]
fn a_force_that_makes_the_ground_pull_ends_the_contact_at_the_start_of_the_step() {
    let mut f = leg(1, 3000.0, true);
    for _ in 0..10 {
        assert_eq!(f.do_step(1e-3), OK);
    }
    let t = f.time;
    // The soleus pulling the heel down harder than the body weighs: GRF < 0 at once.
    assert_eq!(f.set_real(&[Which::Leg.input()], &[-1e5]), OK);
    let theta1 = real(&f, "theta1");
    assert_eq!(f.do_step(1e-3), DISCARD, "{:?}", f.log());
    assert!(terminated(&f));
    assert_eq!(last_successful_time(&f).to_bits(), t.to_bits());
    assert_eq!(
        real(&f, "theta1"),
        theta1,
        "lift-off where the step started"
    );
    assert!(boolean(&f, "liftOff"));
    // Reported with the force that ended the contact: the pull the ground would have to give.
    assert!(real(&f, "GRF") < 0.0);
}

/// Random forces, force rates, steps and torque models with `contactEvents`: every step is
/// OK, a Discard that says why (lift-off: terminated, at a time inside the step, liftOff set,
/// GRF not below 0 unless the force just set ended the contact; heel contact: not
/// terminated, state kept), and with OK every output is finite and the contact still on.
#[test]
fn random_runs_with_contact_events_keep_the_contract() {
    let mut rng = Rng(0x005e_ed1e_af0f_f5e7);
    let (mut lift_offs, mut heels) = (0, 0);
    for run in 0..300 {
        let force = [0.0, 1000.0, 3000.0, 6000.0, 9000.0, 2e4, -2e4][rng.below(7)];
        let mut f = leg(1 + rng.below(2) as i32, force, true);
        for _ in 0..60 {
            if rng.below(4) == 0 {
                let x = force * (0.5 + rng.unit());
                assert_eq!(f.set_real(&[Which::Leg.input()], &[x]), OK);
                assert_eq!(
                    f.set_derivative(Which::Leg.input(), 1e5 * (rng.unit() - 0.5)),
                    OK
                );
            }
            let h = [1e-5, 1e-4, 1e-3, 1e-2, 5e-2][rng.below(5)];
            let (t, before) = (f.time, f.reals_bits());
            f.clear_log();
            match f.do_step(h) {
                OK | WARNING => {
                    assert!(!boolean(&f, "liftOff") && !terminated(&f));
                    let (s, v) = f.get_real(&Which::Leg.real_vrs());
                    assert_eq!(s, OK);
                    assert!(v.iter().all(|x| x.is_finite()), "run {run}: {v:?}");
                    assert!(
                        real(&f, "footAngle") > 0.0,
                        "run {run}: the heel went through"
                    );
                }
                DISCARD => {
                    let log = f.log();
                    assert!(log.iter().any(|(s, _, _)| *s == DISCARD), "{log:?}");
                    let at = last_successful_time(&f);
                    if terminated(&f) {
                        lift_offs += 1;
                        assert!(boolean(&f, "liftOff"));
                        assert!(
                            t <= at && at <= t + h,
                            "run {run}: {at} not in [{t}, {}]",
                            t + h
                        );
                        assert!(at == t || real(&f, "GRF") >= 0.0, "run {run}");
                        let (s, v) = f.get_real(&Which::Leg.real_vrs());
                        assert_eq!(s, OK);
                        assert!(v.iter().all(|x| x.is_finite()), "run {run}: {v:?}");
                    } else {
                        assert_eq!(at, t);
                        assert_eq!(
                            f.reals_bits(),
                            before,
                            "run {run}: a discard kept the state"
                        );
                        heels += log.iter().any(|(_, _, m)| m.contains("heel contact")) as u32;
                    }
                    break;
                }
                s => panic!("run {run}: status {s}: {:?}", f.log()),
            }
        }
    }
    eprintln!("{lift_offs} lift-offs, {heels} heel contacts in 300 random runs");
    assert!(
        lift_offs > 20 && heels > 20,
        "{lift_offs} lift-offs, {heels} heel contacts"
    );
}
