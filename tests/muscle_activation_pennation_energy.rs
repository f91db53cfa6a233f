//! What the MusculotendonUnit adds to the thesis' model, through the C ABI, each against a closed
//! form or a law of physics: activation dynamics (Zajac 1989), constant-thickness pennation,
//! the work done on the unit and by its CE against the energy it stores, and slack and zero
//! activation as ordinary use.

use dropjump_physics::musculotendon::MIN_ACTIVATION;
use dropjump_testkit::*;

const TAU_ACT: f64 = 0.010;
const TAU_DEACT: f64 = 0.040;

/// A muscle in initialization mode with `configure` applied.
fn muscle_in_init(configure: impl Fn(&Fmu)) -> Fmu {
    let f = Fmu::new(Which::Mtu);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    configure(&f);
    f
}

fn set(f: &Fmu, name: &str, x: f64) -> i32 {
    f.set_real(&[f.which.vr(name)], &[x])
}

fn with_dynamics(f: &Fmu) {
    assert_eq!(f.set_boolean(&[f.which.vr("activationDynamics")], &[1]), OK);
}

/// The stored energies and the work since initialization [J].
struct Energy {
    stored: f64,
    work: f64,
    largest: f64,
}

fn energy(f: &Fmu) -> Energy {
    let e = [f.value("E_T"), f.value("E_SE"), f.value("E_PE")];
    Energy {
        stored: e.iter().sum(),
        work: f.value("W_MT") + f.value("W_CE"),
        largest: e.iter().fold(0.0f64, |m, x| m.max(x.abs())),
    }
}

/// Follows E_T + E_SE + E_PE − (their start) − (W_MT + W_CE) over a run; returns the largest
/// mismatch relative to the largest energy seen.
#[derive(Default)]
struct Balance {
    start: Option<f64>,
    worst: f64,
    largest: f64,
}

impl Balance {
    fn add(&mut self, f: &Fmu) {
        let e = energy(f);
        let start = *self.start.get_or_insert(e.stored);
        self.worst = self.worst.max((e.stored - start - e.work).abs());
        self.largest = self.largest.max(e.largest);
    }
    fn relative(&self) -> f64 {
        self.worst / self.largest
    }
}

// --- 1. excitation and activation dynamics

/// da/dt = (u − a) k(u), k = u/τ_act + (1 − u)/τ_deact: for constant u,
/// a(t) = u + (a0 − u) e^{−k t}, held at a_min where it would go below.
fn closed_form(u: f64, a0: f64, t: f64) -> f64 {
    let k = u / TAU_ACT + (1.0 - u) / TAU_DEACT;
    (u + (a0 - u) * (-k * t).exp()).max(MIN_ACTIVATION)
}

#[test]
fn alpha_follows_the_closed_form_of_zajacs_activation_after_each_step_of_excitation() {
    let mut f = muscle_in_init(|f| {
        with_dynamics(f);
        assert_eq!(set(f, "excitation", 0.2), OK);
    });
    assert_eq!(f.exit(), OK, "{:?}", f.log());
    assert_eq!(f.value("alpha"), 0.2, "a starts at the excitation");
    let h = 1e-3;
    let mut a0 = 0.2;
    let mut worst = 0.0f64;
    for &(u, duration) in &[
        (0.9f64, 0.1f64),
        (0.05, 0.2),
        (0.6, 0.05),
        (0.0, 0.3),
        (1.0, 0.1),
    ] {
        assert!(set(&f, "excitation", u) <= WARNING);
        let steps = (duration / h).round() as usize;
        for k in 1..=steps {
            assert!(f.do_step(h) <= WARNING, "{:?}", f.log());
            let expected = closed_form(u, a0, k as f64 * h);
            let alpha = f.value("alpha");
            worst = worst.max((alpha - expected).abs());
            assert!(
                (alpha - expected).abs() <= 1e-6,
                "u = {u}, {k} ms after the step: alpha {alpha} vs {expected}"
            );
        }
        a0 = f.value("alpha");
    }
    println!("alpha against the closed form: largest difference {worst:.2e}");
}

/// The times at which a rising or falling activation crosses 10 % and 90 % of its step,
/// interpolated linearly between communication points.
fn crossing_times(trace: &[(f64, f64)], from: f64, to: f64) -> (f64, f64) {
    let cross = |level: f64| {
        let above = |a: f64| (a - level) * (to - from).signum() >= 0.0;
        let k = trace.iter().position(|&(_, a)| above(a)).unwrap();
        let ((t0, a0), (t1, a1)) = (trace[k - 1], trace[k]);
        t0 + (level - a0) / (a1 - a0) * (t1 - t0)
    };
    (
        cross(from + 0.1 * (to - from)),
        cross(from + 0.9 * (to - from)),
    )
}

#[test]
fn rise_and_fall_times_are_tau_ln_9() {
    let mut f = muscle_in_init(|f| {
        with_dynamics(f);
        assert_eq!(set(f, "excitation", 0.0), OK);
    });
    assert_eq!(f.exit(), OK);
    assert_eq!(f.value("alpha"), MIN_ACTIVATION, "a starts at its floor");
    let h = 1e-4;
    let mut run = |u: f64, steps: usize| {
        assert!(set(&f, "excitation", u) <= WARNING);
        let t0 = f.time;
        let mut trace = vec![(0.0, f.value("alpha"))];
        for _ in 0..steps {
            assert!(f.do_step(h) <= WARNING);
            trace.push((f.time - t0, f.value("alpha")));
        }
        trace
    };
    let rise = run(1.0, 1000);
    let (t10, t90) = crossing_times(&rise, MIN_ACTIVATION, 1.0);
    let expected = TAU_ACT * 9f64.ln();
    println!(
        "rise 10–90 %: {:.6} s, τ_act ln 9 = {expected:.6} s",
        t90 - t10
    );
    assert!(((t90 - t10) / expected - 1.0).abs() < 0.01);
    let fall = run(0.0, 3000);
    let (t90, t10) = crossing_times(&fall, 1.0, 0.0);
    let expected = TAU_DEACT * 9f64.ln();
    println!(
        "fall 90–10 %: {:.6} s, τ_deact ln 9 = {expected:.6} s",
        t10 - t90
    );
    assert!(((t10 - t90) / expected - 1.0).abs() < 0.01);
    assert_eq!(fall.last().unwrap().1, MIN_ACTIVATION, "held at the floor");
}

#[test]
fn with_dynamics_excitation_1_and_activation_1_the_drop_jump_is_the_thesis_run() {
    let outputs: Vec<u32> = Which::Mtu.outputs().iter().map(|v| v.vr).collect();
    let run = |dynamics: bool| {
        let mut rows = Vec::new();
        drop_jump(
            2200,
            1e-4,
            |m| {
                if dynamics {
                    with_dynamics(m);
                }
            },
            |_, m| rows.push(m.get_real(&outputs).1),
        );
        rows
    };
    let (thesis, dynamic) = (run(false), run(true));
    assert_eq!(thesis.len(), 2201);
    for (k, (a, b)) in thesis.iter().zip(&dynamic).enumerate() {
        let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "communication point {k} differs: {a:?} vs {b:?}");
    }
}

// --- 2. pennation

#[test]
fn pennated_geometry_holds_over_a_sweep_of_lengths_at_25_degrees() {
    let opt = 25f64.to_radians();
    let mut worst = [0.0f64; 3];
    let mut check = |f: &Fmu, when: &str| {
        let (lm, phi) = (f.value("lambda_M"), f.value("pennation"));
        let residuals = [
            lm * phi.sin() - opt.sin(),
            f.value("lambda_MT") - f.value("lambda_T") - lm * phi.cos(),
            f.value("phi_T") - (f.value("phi_SE") + f.value("phi_PE")) * phi.cos(),
        ];
        for (w, r) in worst.iter_mut().zip(residuals) {
            *w = w.max(r.abs());
            assert!(r.abs() <= 1e-9, "{when}: residuals {residuals:?}");
        }
        assert!(
            phi > 0.0 && phi < std::f64::consts::FRAC_PI_2,
            "{when}: φ = {phi}"
        );
    };
    for k in 0..=30 {
        let l = 0.26 + 0.0025 * k as f64;
        let f = muscle_in_init(|f| {
            assert_eq!(set(f, "pennation_opt", opt), OK);
            assert_eq!(set(f, "l_MT", l), OK);
        });
        assert_eq!(f.exit(), OK, "l_MT = {l}: {:?}", f.log());
        check(&f, &format!("isometric start at l_MT = {l}"));
    }
    // And while the unit moves: a 2 Hz swing between 0.26 and 0.33 m.
    let mut f = muscle_in_init(|f| {
        assert_eq!(set(f, "pennation_opt", opt), OK);
        assert_eq!(set(f, "l_MT", 0.295), OK);
    });
    assert_eq!(f.exit(), OK);
    let w = 2.0 * std::f64::consts::PI * 2.0;
    for k in 0..1000 {
        let t = f.time;
        let l_vr = f.which.vr("l_MT");
        assert_eq!(f.set_real(&[l_vr], &[0.295 + 0.035 * (w * t).sin()]), OK);
        assert_eq!(f.set_derivative(l_vr, 0.035 * w * (w * t).cos()), OK);
        assert!(f.do_step(1e-3) <= WARNING, "{:?}", f.log());
        check(&f, &format!("swing step {k}"));
    }
    println!("pennation identities, largest residuals: {worst:?}");
}

#[test]
fn pennation_makes_the_unit_weaker_along_the_tendon_and_is_zero_by_default() {
    // At the same length the fibre's force projects onto the tendon by cos φ < 1.
    let force = |opt: f64| {
        let f = muscle_in_init(|f| assert_eq!(set(f, "pennation_opt", opt), OK));
        assert_eq!(f.exit(), OK);
        (f.value("F_MT"), f.value("pennation"))
    };
    let (plain, zero) = force(0.0);
    let (pennated, phi) = force(25f64.to_radians());
    assert_eq!(zero, 0.0);
    assert!(
        phi > 0.0 && pennated < plain,
        "{pennated} N at φ = {phi} vs {plain} N"
    );
}

// --- 3. work and energy

fn assert_balance(balance: &Balance, what: &str, bound: f64) {
    println!(
        "{what}: |ΔE − W| ≤ {:.2e} J = {:.2e} of the largest energy {:.3} J",
        balance.worst,
        balance.relative(),
        balance.largest
    );
    assert!(
        balance.relative() <= bound,
        "{what}: {}",
        balance.relative()
    );
}

#[test]
fn stored_energy_changes_by_the_work_done_over_the_drop_jump() {
    for (name, opt, dynamics) in [
        ("the thesis' drop jump", 0.0, false),
        (
            "the drop jump at 25° pennation with activation dynamics",
            25f64.to_radians(),
            true,
        ),
    ] {
        let mut balance = Balance::default();
        let mut zero_at_start = true;
        drop_jump(
            2200,
            1e-4,
            |m| {
                assert_eq!(set(m, "pennation_opt", opt), OK);
                if dynamics {
                    with_dynamics(m);
                }
            },
            |_, m| {
                if balance.start.is_none() {
                    zero_at_start = m.value("W_MT") == 0.0 && m.value("W_CE") == 0.0;
                }
                balance.add(m)
            },
        );
        assert!(zero_at_start, "{name}: the work starts at zero");
        assert_balance(&balance, name, 1e-6);
    }
}

/// A continuous, piecewise linear length history with random slopes between 0.27 and
/// 0.32 m and random step sizes; with `excitation`, random excitations too.
fn random_history(
    f: &mut Fmu,
    steps: usize,
    longest_step: f64,
    seed: u64,
    excitation: bool,
    mut each: impl FnMut(&Fmu),
) {
    let mut rng = Rng(seed);
    let l_vr = f.which.vr("l_MT");
    let mut length = f.value("l_MT");
    each(f);
    for k in 0..steps {
        let h = longest_step * (0.05 + 0.95 * rng.unit());
        let target = 0.27 + 0.05 * rng.unit();
        let rate = ((target - length) / h).clamp(-0.3, 0.3);
        assert_eq!(f.set_real(&[l_vr], &[length]), OK);
        assert_eq!(f.set_derivative(l_vr, rate), OK);
        if excitation && k % 20 == 0 {
            assert!(set(f, "excitation", rng.unit()) <= WARNING);
        }
        let s = f.do_step(h);
        assert!(s <= WARNING, "step {k}: {s} {:?}", f.log());
        length += rate * h;
        each(f);
    }
}

/// The work integrals ride on the steps that the error control of λ_CE and a chooses (at
/// `tolerance`, default 1e-8): their error per step is of the order of the tolerance, so over
/// 20 000 steps of up to 0.2 ms the balance holds to 1e-6; with steps up to 2 ms it holds to
/// the tolerance that the master chooses (printed, and asserted at tolerance 1e-10).
#[test]
fn stored_energy_changes_by_the_work_done_over_random_length_histories() {
    for (name, opt, dynamics, longest, tolerance, bound) in [
        ("random lengths", 0.0, false, 2e-4, 1e-8, 1e-6),
        (
            "random lengths at 25° pennation",
            25f64.to_radians(),
            false,
            2e-4,
            1e-8,
            1e-6,
        ),
        (
            "random lengths and excitations",
            0.0,
            true,
            2e-4,
            1e-8,
            1e-6,
        ),
        (
            "random lengths, steps up to 2 ms",
            0.0,
            false,
            2e-3,
            1e-8,
            1e-5,
        ),
        (
            "random lengths, steps up to 2 ms, tolerance 1e-10",
            0.0,
            false,
            2e-3,
            1e-10,
            1e-6,
        ),
    ] {
        let mut f = muscle_in_init(|f| {
            assert_eq!(set(f, "pennation_opt", opt), OK);
            assert_eq!(set(f, "tolerance", tolerance), OK);
            if dynamics {
                with_dynamics(f);
            }
        });
        assert_eq!(f.exit(), OK);
        let mut balance = Balance::default();
        let steps = (2.0 / longest) as usize;
        random_history(
            &mut f,
            steps,
            longest,
            0xba1a_4ce0 + opt.to_bits(),
            dynamics,
            |f| balance.add(f),
        );
        assert_balance(&balance, name, bound);
    }
}

#[test]
fn w_mt_is_the_integral_of_force_along_the_length() {
    // The trapezoid of F_MT dl_MT over the communication points, at steps h and 2h: its error
    // falls as h², so the difference of the two, /3, estimates the error at h (Richardson).
    let trapezoid = |h: f64| {
        let mut f = muscle_in_init(|_| {});
        assert_eq!(f.exit(), OK);
        let l_vr = f.which.vr("l_MT");
        let w = 2.0 * std::f64::consts::PI * 3.0;
        let (mut sum, mut last) = (0.0, (f.value("F_MT"), f.value("l_MT")));
        let n = (0.5 / h).round() as usize;
        for k in 0..n {
            let t = k as f64 * h;
            assert_eq!(f.set_real(&[l_vr], &[0.3028 + 0.02 * (w * t).sin()]), OK);
            assert_eq!(f.set_derivative(l_vr, 0.02 * w * (w * t).cos()), OK);
            assert!(f.do_step(h) <= WARNING);
            let now = (f.value("F_MT"), f.value("l_MT"));
            sum += 0.5 * (now.0 + last.0) * (now.1 - last.1);
            last = now;
        }
        (sum, f.value("W_MT"))
    };
    let (fine, w_mt) = trapezoid(1e-4);
    let (coarse, _) = trapezoid(2e-4);
    let interpolation = (fine - coarse).abs() / 3.0;
    println!(
        "W_MT = {w_mt:.9} J, trapezoid {fine:.9} J (estimated error {interpolation:.2e} J), difference {:.2e} J",
        (w_mt - fine).abs()
    );
    assert!(
        (w_mt - fine).abs() <= 2.0 * interpolation + 1e-9,
        "W_MT {w_mt} vs trapezoid {fine} ± {interpolation}"
    );
}

// --- 5. zero activation and slack

#[test]
fn a_unit_shortened_to_slack_at_zero_activation_and_back_runs_and_balances_its_energy() {
    let mut f = muscle_in_init(|_| {});
    assert_eq!(f.exit(), OK);
    let (l_vr, a_vr) = (f.which.vr("l_MT"), f.which.vr("activation"));
    let h = 1e-3;
    // 0.3028 m down to 0.24 m in 0.4 s, 0.2 s there, back in 0.4 s, 0.2 s there; activation 0
    // from 0.3 s to 0.8 s.
    let length = |t: f64| -> (f64, f64) {
        let (hi, lo) = (0.3028, 0.24);
        let v = (hi - lo) / 0.4;
        match t {
            t if t < 0.4 => (hi - v * t, -v),
            t if t < 0.6 => (lo, 0.0),
            t if t < 1.0 => (lo + v * (t - 0.6), v),
            _ => (hi, 0.0),
        }
    };
    let mut balance = Balance::default();
    balance.add(&f);
    let (mut warnings, mut min_force, mut min_se) = (0, f64::INFINITY, f64::INFINITY);
    for k in 0..1200 {
        let t = k as f64 * h;
        let (l, dl) = length(t);
        assert_eq!(f.set_real(&[l_vr], &[l]), OK, "{:?}", f.log());
        assert_eq!(f.set_derivative(l_vr, dl), OK);
        let a = if (0.3..0.8).contains(&t) { 0.0 } else { 1.0 };
        assert_eq!(f.set_real(&[a_vr], &[a]), OK, "{:?}", f.log());
        let s = f.do_step(h);
        assert!(s <= WARNING, "t = {t}: {s} {:?}", f.log());
        warnings += (s == WARNING) as usize;
        let (status, values) = f.get_real(&f.which.real_vrs());
        assert_eq!(status, OK);
        assert!(values.iter().all(|x| x.is_finite()), "t = {t}: {values:?}");
        let force = f.value("F_MT");
        assert!(force >= 0.0, "t = {t}: F_MT = {force}");
        min_force = min_force.min(force);
        min_se = min_se.min(f.value("lambda_SE"));
        if (0.3..0.8).contains(&t) {
            assert_eq!(f.value("alpha"), MIN_ACTIVATION);
        }
        balance.add(&f);
    }
    println!(
        "slack and back: F_MT down to {min_force:.3} N, λ_SE down to {min_se:.4}, {warnings} warnings"
    );
    assert!(min_force < 10.0, "the unit went slack ({min_force} N)");
    assert!(
        f.log()
            .iter()
            .filter(|(_, _, m)| m.contains("floor"))
            .count()
            == 1,
        "the floor is warned about once: {:?}",
        f.log()
    );
    assert_balance(&balance, "slack and back at zero activation", 1e-6);
}

#[test]
fn a_start_at_zero_activation_or_slack_is_accepted() {
    for (l, a) in [(0.3028, 0.0), (0.25, 1.0), (0.24, 0.0), (0.20, 0.3)] {
        let mut f = muscle_in_init(|f| {
            assert_eq!(set(f, "l_MT", l), OK);
            assert_eq!(set(f, "activation", a), OK);
        });
        assert_eq!(f.exit(), OK, "l_MT {l}, activation {a}: {:?}", f.log());
        assert_eq!(f.value("alpha"), a.max(MIN_ACTIVATION));
        assert!(f.value("v_CE").abs() < 1e-9, "an isometric start");
        assert!(f.do_step(1e-3) <= WARNING, "{:?}", f.log());
        assert!(f.value("F_MT") >= 0.0);
    }
}

#[test]
fn a_slack_pennated_start_keeps_the_fibre_below_90_degrees_and_steps() {
    // Slack, the constant-thickness fibre turns towards 90° (λ_M → sin φ_opt); the start's
    // force balance has its root within 1e-9 of that point, where a clamped Newton step
    // could land exactly: an OK start whose every step would then be discarded.
    for (phi, l) in [(60.0f64, 0.12), (60.0, 0.21), (45.0, 0.12), (25.0, 0.20)] {
        let mut f = muscle_in_init(|f| {
            assert_eq!(set(f, "pennation_opt", phi.to_radians()), OK);
            assert_eq!(set(f, "l_MT", l), OK);
        });
        assert_eq!(f.exit(), OK, "{phi}°, l_MT {l}: {:?}", f.log());
        let pennation = f.value("pennation");
        assert!(
            pennation < std::f64::consts::FRAC_PI_2,
            "{phi}°, {l} m: φ = {pennation}"
        );
        for _ in 0..100 {
            assert!(f.do_step(1e-4) <= WARNING, "{phi}°, {l} m: {:?}", f.log());
        }
        assert!(f.value("F_MT") >= 0.0 && f.value("F_MT").is_finite());
    }
}

#[test]
fn the_excitation_read_back_stays_in_its_range_and_can_be_set_again() {
    // Extrapolated by its rate past 1 inside a step, the input is used (and reported) at 1.
    let mut f = muscle_in_init(|f| {
        with_dynamics(f);
        assert_eq!(set(f, "excitation", 0.95), OK);
    });
    assert_eq!(f.exit(), OK);
    assert_eq!(f.set_derivative(f.which.vr("excitation"), 10.0), OK);
    assert!(f.do_step(0.01) <= WARNING, "{:?}", f.log());
    let u = f.value("excitation");
    assert_eq!(u, 1.0, "{u}");
    assert_eq!(set(&f, "excitation", u), OK, "{:?}", f.log());
}

// --- bad input

#[test]
fn bad_values_of_the_new_variables_are_refused_naming_the_value() {
    let nan = f64::NAN;
    let cases: &[(&str, &[f64])] = &[
        ("excitation", &[nan, f64::INFINITY, -0.1, 1.5]),
        ("activation", &[nan, -f64::INFINITY, -1e-9, 1.0 + 1e-9]),
        ("tau_act", &[0.0, -0.01, nan]),
        ("tau_deact", &[0.0, -1.0, nan, f64::INFINITY]),
        (
            "pennation_opt",
            &[-0.01, std::f64::consts::FRAC_PI_3 + 1e-6, nan],
        ),
    ];
    for &(name, values) in cases {
        for &x in values {
            let f = muscle_in_init(|_| {});
            let before = f.value(name);
            assert_eq!(set(&f, name, x), ERROR, "{name} = {x}");
            f.assert_logged(&[name]);
            // The message gives the value exactly, in a few digits.
            let exact = |m: &str| {
                m.split(&format!("{name} = "))
                    .nth(1)
                    .and_then(|rest| rest.split(' ').next())
                    .and_then(|n| n.parse::<f64>().ok())
                    .is_some_and(|n| n.to_bits() == x.to_bits() || (n.is_nan() && x.is_nan()))
            };
            let log = f.log();
            assert!(
                log.iter()
                    .any(|(s, _, m)| *s == ERROR && exact(m) && m.len() < 200),
                "no Error message gives {name} = {x}: {log:?}"
            );
            assert_eq!(
                f.value(name).to_bits(),
                before.to_bits(),
                "{name} unchanged"
            );
        }
    }
    let f = muscle_in_init(|_| {});
    let vr = f.which.vr("activationDynamics");
    assert_eq!(f.set_boolean(&[vr], &[2]), ERROR);
    f.assert_logged(&["2", "fmi2True"]);
    assert_eq!(f.get_boolean(&[vr]), (OK, vec![0]));
    // After initialization the Boolean is fixed.
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    assert_eq!(f.set_boolean(&[vr], &[1]), ERROR);
}

// --- FMU states

#[test]
fn a_serialized_state_with_activation_dynamics_pennation_and_work_replays_bit_for_bit() {
    let configure = |f: &Fmu| {
        with_dynamics(f);
        assert_eq!(set(f, "pennation_opt", 20f64.to_radians()), OK);
        assert_eq!(set(f, "excitation", 0.3), OK);
    };
    let mut f = muscle_in_init(configure);
    assert_eq!(f.exit(), OK);
    let run = |f: &mut Fmu, steps: usize, seed: u64| {
        let mut rows = Vec::new();
        random_history(f, steps, 1e-3, seed, true, |f| {
            rows.push(f.reals_bits().unwrap())
        });
        rows
    };
    run(&mut f, 200, 1);
    let (s, st) = f.get_state();
    assert_eq!(s, OK);
    let bytes = f.serialize(st).unwrap();
    f.free_state(st);
    let (w_mt, alpha) = (f.value("W_MT"), f.value("alpha"));
    assert!(
        w_mt != 0.0 && alpha != 0.3,
        "the state holds work and activation"
    );
    let original = run(&mut f, 300, 2);
    let mut g = Fmu::new(Which::Mtu);
    let (s, st) = g.deserialize(&bytes);
    assert_eq!(s, OK, "{:?}", g.log());
    assert_eq!(g.set_state(st), OK);
    g.free_state(st);
    g.time = g.value("time"); // the instance's time is the restored state's
    assert_eq!(g.value("W_MT").to_bits(), w_mt.to_bits());
    assert_eq!(g.value("alpha").to_bits(), alpha.to_bits());
    let replayed = run(&mut g, 300, 2);
    assert!(
        original == replayed,
        "the restored instance continues bit for bit"
    );
}
