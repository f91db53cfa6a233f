//! Model exchange outside the model's domain: a variable-step integrator whose first trial
//! overshoots gets fmi2Discard (FMI 2.0 §2.1.3: "a function is outside of its domain"),
//! nothing in the FMU changes, and the integrator recovers with shorter steps to the same
//! answer as a fine fixed-step run.
//!
//! The muscle with activation dynamics, at rest (excitation 0, activation a_min = 0.01), then
//! fully excited: da/dt = (1 − a)/τ_act, about 70 s⁻¹ at the start, so an explicit trial of
//! 0.05 s puts the activation state near 3, no activation at all.

use dropjump_testkit::*;

const END: f64 = 0.05; // s

/// A muscle with activation dynamics in continuous-time mode at t = 0, started at rest and
/// then fully excited.
fn excited() -> Fmu {
    let w = Which::Mtu;
    let f = Fmu::new_me(w);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    assert_eq!(f.set_boolean(&[w.vr("activationDynamics")], &[1]), OK);
    assert_eq!(f.set_real(&[w.vr("excitation")], &[0.0]), OK);
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    assert_eq!(f.enter_ct(), OK, "{:?}", f.log());
    assert_eq!(
        f.set_real(&[w.vr("excitation")], &[1.0]),
        OK,
        "{:?}",
        f.log()
    );
    f
}

/// Sets the states and reads the derivatives there: None where the FMU discards either.
fn rates(f: &mut Fmu, t: f64, x: &[f64]) -> Option<Vec<f64>> {
    assert_eq!(f.set_time(t), OK);
    match f.set_states(x) {
        OK => {}
        DISCARD => return None,
        s => panic!("fmi2SetContinuousStates: status {s}, log {:?}", f.log()),
    }
    match f.derivatives() {
        (OK, dx) => Some(dx),
        (DISCARD, _) => None,
        (s, _) => panic!("fmi2GetDerivatives: status {s}, log {:?}", f.log()),
    }
}

#[test]
fn an_overshooting_trial_is_discarded_and_the_integrator_recovers() {
    let mut f = excited();
    let (_, mut x) = f.states();
    let start = x.clone();
    // Heun–Euler with step-size control, the first trial far too long.
    let (mut t, mut h, tol): (f64, f64, f64) = (0.0, 1.0, 1e-9);
    let (mut discards, mut steps) = (0, 0);
    while t < END {
        h = h.min(END - t);
        let k1 = rates(&mut f, t, &x).expect("the accepted state is inside the domain");
        let euler: Vec<f64> = x.iter().zip(&k1).map(|(x, k)| x + h * k).collect();
        let Some(k2) = rates(&mut f, t + h, &euler) else {
            discards += 1;
            // The FMU kept the last state it accepted: the accepted one's rates again.
            let (_, kept) = f.states();
            assert_eq!(kept, x, "a discarded state changed the FMU's");
            h *= 0.5;
            continue;
        };
        let heun: Vec<f64> = (0..x.len())
            .map(|i| x[i] + 0.5 * h * (k1[i] + k2[i]))
            .collect();
        let error = (0..x.len())
            .map(|i| (heun[i] - euler[i]).abs() / (1.0 + x[i].abs()))
            .fold(0.0, f64::max);
        if error <= tol {
            t += h;
            x = heun;
            steps += 1;
            assert_eq!(rates(&mut f, t, &x).map(|_| ()), Some(()));
            let (s, enter, _) = f.completed_integrator_step();
            assert_eq!((s, enter), (OK, 0), "{:?}", f.log());
        }
        h *= (0.9 * (tol / error.max(1e-300)).sqrt()).clamp(0.2, 2.0);
    }
    assert!(discards >= 1, "the first trial did not leave the domain");
    assert!(steps > 10, "{steps} steps");

    // The same from the same start by explicit Euler at 1e-6 s, in a second instance.
    let mut g = excited();
    let mut y = start;
    let n = (END / 1e-6).round() as usize;
    for k in 0..n {
        let dy = rates(&mut g, k as f64 * 1e-6, &y).expect("inside the domain");
        y = y.iter().zip(&dy).map(|(y, d)| y + 1e-6 * d).collect();
    }
    assert!(
        (x[0] - y[0]).abs() < 1e-5,
        "λ_CE at {END} s: {} recovered, {} fine Euler",
        x[0],
        y[0]
    );
    // The activation against its closed form a(t) = 1 − (1 − a₀) e^(−t/τ_act).
    let (_, tau) = f.get_real(&[Which::Mtu.vr("tau_act")]);
    let exact = 1.0 - (1.0 - start_activation()) * (-END / tau[0]).exp();
    assert!(
        (x[1] - exact).abs() < 1e-6,
        "a({END} s) = {}, exactly {exact}",
        x[1]
    );
}

fn start_activation() -> f64 {
    excited().states().1[1]
}

#[test]
fn a_finite_length_outside_the_domain_is_discarded_and_a_non_finite_one_refused() {
    let f = excited();
    let l = Which::Mtu.vr("l_MT");
    let before = f.observe();
    f.clear_log();
    // Past the longest physical length l_T0 · 1.10 + l_Mopt · 2.0 = 0.402 m.
    assert_eq!(f.set_real(&[l], &[0.5]), DISCARD, "{:?}", f.log());
    assert!(
        before == f.observe(),
        "the discarded set changed the instance"
    );
    for bad in [f64::NAN, f64::INFINITY] {
        assert_eq!(f.set_real(&[l], &[bad]), ERROR, "{:?}", f.log());
        assert!(
            before == f.observe(),
            "the refused set changed the instance"
        );
        // Also beside a state, as CasADi sets every input and state in one call.
        let lambda_ce = Which::Mtu.vr("lambda_CE");
        assert_eq!(
            f.set_real(&[lambda_ce, l], &[1.0, bad]),
            ERROR,
            "{:?}",
            f.log()
        );
        assert!(
            before == f.observe(),
            "the refused set changed the instance"
        );
    }
    // Outside the declared range, or not a length at all: the master's mistake, an Error.
    for (name, bad) in [
        ("excitation", 1.5),
        ("excitation", -0.1),
        ("l_MT", -0.3),
        ("l_MT", 0.0),
    ] {
        assert_eq!(
            f.set_real(&[Which::Mtu.vr(name)], &[bad]),
            ERROR,
            "{name} = {bad}: {:?}",
            f.log()
        );
        assert!(
            before == f.observe(),
            "the refused set changed the instance"
        );
    }
    assert_eq!(f.set_real(&[l], &[0.3]), OK, "{:?}", f.log());
    assert_eq!(f.derivatives().0, OK);
}
