//! Extreme but legal use of both FMUs through the C ABI: lengths at the edge of slack, a
//! vanishing activation, steps of 1e-9 s and of 1 s, a million steps in a row. Outputs stay
//! finite, forces non-negative and physically bounded, the leg's angles inside its geometry.
//! What the FMUs do at the edges is printed (run with --nocapture).

use dropjump_fmu::fmu::{foot_shank, musculotendon_unit};
use dropjump_physics::curves::Tendon;
use dropjump_physics::musculotendon::Parameters;
use dropjump_testkit::*;

fn mt_params() -> Parameters {
    use musculotendon_unit::interface::start;
    Parameters {
        max_isometric_force: start::F_ISO,
        optimal_fiber_length: start::L_MOPT,
        tendon_slack_length: start::L_T0,
        max_velocity: start::V_MAX,
        optimal_pennation: start::PENNATION_OPT,
    }
}

fn get(f: &Fmu, name: &str) -> f64 {
    let (s, v) = f.get_real(&[f.which.vr(name)]);
    assert_eq!(s, OK);
    v[0]
}

/// The MT unit's physical invariants at one instant:
/// - every Real finite;
/// - F_MT = φ_T · F_iso ≥ 0, and at most the tendon force at the longest the tendon can be,
///   the whole MT length (λ_M ≥ 0): F_MT ≤ F_iso · φ_T((l_MT − l_T0) / l_T0);
/// - lengths add up (λ_MT = λ_T + λ_SE + λ_CE), every length non-negative;
/// - the force balance φ_T = φ_SE + φ_PE holds to 1e-6 (relative to max(1, φ_T));
/// - v_CE inside [−2, 2.5], φ_CE ≥ 0.
fn assert_mt_physical(f: &Fmu, when: &str) {
    let (s, v) = f.get_real(&f.which.real_vrs());
    assert_eq!(s, OK);
    for (var, x) in f.which.reals().iter().zip(&v) {
        assert!(x.is_finite(), "{when}: {} = {x}", var.name);
    }
    let p = mt_params();
    let g = |n: &str| get(f, n);
    let (l_mt, force) = (g("l_MT"), g("F_MT"));
    let bound = p.max_isometric_force
        * Tendon
            .value_and_derivative((l_mt - p.tendon_slack_length) / p.tendon_slack_length)
            .0;
    assert!(force >= 0.0, "{when}: F_MT = {force}");
    assert!(
        force <= bound * (1.0 + 1e-9),
        "{when}: F_MT = {force} N > {bound} N at l_MT = {l_mt}"
    );
    assert!((g("phi_T") * p.max_isometric_force - force).abs() <= 1e-9 * force.max(1.0));
    let (lt, lse, lce) = (g("lambda_T"), g("lambda_SE"), g("lambda_CE"));
    assert!(
        lt >= 0.0 && lse >= 0.0 && lce > 0.0,
        "{when}: λ_T {lt}, λ_SE {lse}, λ_CE {lce}"
    );
    let sum = lt + lse + lce;
    assert!(
        (sum - g("lambda_MT")).abs() <= 1e-9 * sum,
        "{when}: lengths do not add up"
    );
    let (pt, pse, ppe) = (g("phi_T"), g("phi_SE"), g("phi_PE"));
    assert!(
        (pt - pse - ppe).abs() <= 1e-6 * pt.max(1.0),
        "{when}: φ_T {pt} ≠ φ_SE {pse} + φ_PE {ppe}"
    );
    let v_ce = g("v_CE");
    assert!((-2.0..=2.5).contains(&v_ce), "{when}: v_CE = {v_ce}");
    assert!(g("phi_CE") >= 0.0, "{when}: φ_CE < 0");
}

/// Stored energies are the integrals of the force curves from slack: never negative for the
/// tendon (at least the SE's floor force stretches it) and the PE; for the SE negative only
/// below its slack length, where it is its floor force's potential 1e-3 (λ_SE − λ_SE0).
fn assert_mt_energies(f: &Fmu, when: &str) {
    for e in ["E_T", "E_PE"] {
        let x = get(f, e);
        assert!(x >= 0.0, "{when}: {e} = {x}");
    }
    let (e, lse) = (get(f, "E_SE"), get(f, "lambda_SE"));
    let p = mt_params();
    let slack = dropjump_physics::curves::SeriesElastic::slack_length();
    if lse >= slack {
        assert!(e >= 0.0, "{when}: E_SE = {e} at λ_SE = {lse}");
    } else {
        let floor = 1e-3 * (lse - slack) * p.max_isometric_force * p.optimal_fiber_length;
        assert!(
            (e - floor).abs() <= 1e-12,
            "{when}: E_SE = {e}, floor potential {floor}"
        );
    }
}

/// The leg inside its geometry: 0 < θ1 < π, |l1/l2 cos θ1| < 1, θ2 = acos(−l1/l2 cos θ1),
/// knee above the ground, everything finite.
fn assert_leg_in_geometry(f: &Fmu, when: &str) {
    use foot_shank::interface::start;
    let (s, v) = f.get_real(&f.which.real_vrs());
    assert_eq!(s, OK);
    for (var, x) in f.which.reals().iter().zip(&v) {
        assert!(x.is_finite(), "{when}: {} = {x}", var.name);
    }
    let (t1, t2) = (get(f, "theta1"), get(f, "theta2"));
    let ratio = start::L_FOOT / start::L_SHANK;
    assert!(t1 > 0.0 && t1 < std::f64::consts::PI, "{when}: θ1 = {t1}");
    assert!(
        (ratio * t1.cos()).abs() < 1.0,
        "{when}: θ1 = {t1} out of reach"
    );
    assert!(
        (t2 - (-ratio * t1.cos()).acos()).abs() < 1e-12,
        "{when}: θ2 = {t2}, θ1 = {t1}"
    );
    let knee = get(f, "kneeHeight");
    assert!(
        knee > 0.0 && knee <= start::L_FOOT + start::L_SHANK,
        "{when}: knee at {knee}"
    );
    let l = get(f, "l_MT");
    assert!(l > 0.0 && l < 1.0, "{when}: l_MT = {l}");
    // Every mass is above the ground the toes stand on while the ankle is (θ1 in (0, π)).
    let (kinetic, potential) = (get(f, "E_kin"), get(f, "E_pot"));
    assert!(
        kinetic >= 0.0 && potential > 0.0,
        "{when}: E_kin = {kinetic}, E_pot = {potential}"
    );
}

fn mtu_at(l_mt: f64, activation: f64) -> (Fmu, i32) {
    let f = Fmu::new(Which::Mtu);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    let vr = [f.which.vr("l_MT"), f.which.vr("activation")];
    assert_eq!(f.set_real(&vr, &[l_mt, activation]), OK, "{:?}", f.log());
    let s = f.exit();
    (f, s)
}

#[test]
fn mt_unit_just_above_its_shortest_length() {
    let min = mt_params().min_mt_length();
    for above in [1e-4, 1e-3] {
        let l = min + above;
        let (mut f, s) = mtu_at(l, 1.0);
        assert_eq!(s, OK, "l_MT = min + {above}: {:?}", f.log());
        assert_mt_physical(&f, &format!("l_MT = min + {above} m"));
        for h in [1e-9, 1e-6, 1e-3, 1.0] {
            let s = f.do_step(h);
            assert!(s <= WARNING, "min + {above}, step {h}: {s} {:?}", f.log());
            assert_mt_physical(
                &f,
                &format!("l_MT = min + {above} m, after a step of {h} s"),
            );
        }
        println!(
            "l_MT = min + {above:e} m: F_MT = {:.6e} N after steps up to 1 s",
            get(&f, "F_MT")
        );
    }
    // At the shortest length itself the CE rests at λ_CEmin (see the test below for closer).
    for above in [0.0, 1e-12] {
        let (f, s) = mtu_at(min + above, 1.0);
        assert_eq!(s, OK, "min + {above}: {:?}", f.log());
        assert_mt_physical(&f, &format!("start at min + {above} m"));
    }
    // Just below, and far below: slack, and no error: the SE at its floor force.
    for l in [min * (1.0 - 1e-12), min - 1e-3, 0.23] {
        let (mut f, s) = mtu_at(l, 1.0);
        assert_eq!(s, OK, "l_MT = {l}: {:?}", f.log());
        assert_mt_physical(&f, &format!("a slack start at {l} m"));
        assert_eq!(
            get(&f, "phi_SE"),
            1e-3,
            "slack: the SE carries its floor force"
        );
        assert!(f.do_step(1e-2) <= WARNING);
        assert_mt_physical(&f, &format!("10 ms after a slack start at {l} m"));
    }
}

/// Within about 2.4e-5 m of min_mt_length the tendon is stretched just enough to carry the
/// SE's floor force 1e-3 F_iso and the SE is below slack: the CE rests at λ_CEmin, where it
/// holds exactly that floor force (v_CE = 0). This was once refused as "too long".
#[test]
fn mt_unit_starts_within_micrometres_of_its_shortest_length() {
    for above in [1e-7, 1e-6, 1e-5, 2e-5] {
        let (mut f, s) = mtu_at(mt_params().min_mt_length() + above, 1.0);
        assert_eq!(s, OK, "min + {above} m: {:?}", f.log());
        assert!(get(&f, "v_CE").abs() < 1e-12, "an isometric start");
        assert_mt_physical(&f, &format!("start at min + {above} m"));
        assert_eq!(f.do_step(1e-3), OK, "{:?}", f.log());
        assert_mt_physical(&f, &format!("1 ms after a start at min + {above} m"));
    }
}

/// Below an activation of about 2e-3 the CE cannot hold the SE's floor force 1e-3 F_iso
/// anywhere, so the activation in use is floored at a_min = 0.01: a start at 1e-6 starts at 0.01, isometric, with one warning at the first
/// step naming the value.
#[test]
fn mt_unit_starts_at_an_activation_of_1e_minus_6_at_the_floor() {
    let (mut f, s) = mtu_at(0.3028, 1e-6);
    assert_eq!(s, OK, "{:?}", f.log());
    assert_eq!(get(&f, "alpha"), 0.01);
    assert_eq!(get(&f, "activation"), 1e-6);
    assert!(get(&f, "v_CE").abs() < 1e-9);
    assert_eq!(f.do_step(1e-3), WARNING);
    assert!(f
        .log()
        .iter()
        .any(|(_, _, m)| m.contains("0.000001") && m.contains("floor")));
    assert_eq!(f.do_step(1e-3), OK, "warned once");
    assert_mt_physical(&f, "after a start at activation 1e-6");
}

/// E_SE and E_T count only stretch beyond slack: the swing of
/// mt_unit_a_million_steps_down_to_the_edge_of_slack down to 0.1 mm above the shortest length
/// once gave a negative E_SE (the floor force integrated below slack).
#[test]
fn energies_stay_non_negative_down_to_the_edge_of_slack() {
    let mut f = swing_start();
    for k in 0..=10_000 {
        swing_step(&mut f, k);
        if k % 500 == 0 {
            assert_mt_energies(&f, &format!("swing step {k}, t = {} s", f.time));
        }
    }
}

#[test]
fn mt_unit_at_a_vanishing_activation_during_a_run() {
    for l in [0.27, 0.3028, 0.32] {
        let (mut f, s) = mtu_at(l, 1.0);
        assert_eq!(s, OK);
        assert_eq!(f.set_real(&[f.which.vr("activation")], &[1e-6]), OK);
        let mut warned = false;
        for h in [1e-9, 1e-3, 1e-3, 1e-2] {
            let s = f.do_step(h);
            assert!(
                s <= WARNING,
                "activation 1e-6, l_MT = {l}, step {h}: {s} {:?}",
                f.log()
            );
            warned |= s == WARNING;
            assert_mt_physical(&f, &format!("activation 1e-6, l_MT = {l}, step {h} s"));
        }
        println!(
            "activation 1e-6 from t = 0, l_MT = {l}: F_MT = {:.6e} N at t = {} s, rupture warning: {warned}",
            get(&f, "F_MT"),
            f.time
        );
    }
}

/// Once a finding: at activation 1e-6 the CE could not hold the SE force, v_CE was held at
/// 2.5 and λ_CE kept growing; after a 1 s step at l_MT = 0.27 m λ_SE was −2.17. With the
/// activation floored at a_min = 0.01 the CE holds the SE force and the lengths stay physical.
#[test]
fn se_length_stays_positive_after_a_second_at_activation_1e_minus_6() {
    let (mut f, s) = mtu_at(0.27, 1.0);
    assert_eq!(s, OK);
    assert_eq!(f.set_real(&[f.which.vr("activation")], &[1e-6]), OK);
    assert!(f.do_step(1.0) <= WARNING);
    assert_mt_physical(&f, "a 1 s step at activation 1e-6, l_MT = 0.27 m");
}

#[test]
fn mt_unit_a_thousand_steps_of_a_nanosecond_and_ten_of_a_second() {
    let mut f = Fmu::new(Which::Mtu);
    f.init();
    let (vr, l0) = (f.which.input(), 0.3028);
    f.set_derivative(vr, -0.05);
    for k in 0..1000 {
        assert_eq!(f.do_step(1e-9), OK);
        if k % 100 == 0 {
            assert_mt_physical(&f, &format!("nanosecond step {k}"));
        }
    }
    assert!((f.time - 1e-6).abs() < 1e-15, "time {}", f.time);
    assert!((get(&f, "l_MT") - (l0 - 0.05e-6)).abs() < 1e-12);
    // Now one-second steps at constant length: the unit settles to its isometric force.
    f.set_derivative(vr, 0.0);
    let mut forces = Vec::new();
    for k in 0..10 {
        let s = f.do_step(1.0);
        assert!(s <= WARNING, "1 s step {k}: {s} {:?}", f.log());
        assert_mt_physical(&f, &format!("1 s step {k}"));
        forces.push(get(&f, "F_MT"));
    }
    println!("F_MT after 1 s steps: {forces:.3?}");
    let spread = forces[5..]
        .iter()
        .fold(0.0f64, |m, x| m.max((x - forces[9]).abs()));
    assert!(spread < 1e-6 * forces[9], "not settled: {forces:?}");
}

/// 100 s of a 1 Hz length swing from 0.1 mm above the shortest length to 0.34 m.
fn swing_length(t: f64) -> (f64, f64) {
    let (lo, hi) = (mt_params().min_mt_length() + 1e-4, 0.34);
    let w = 2.0 * std::f64::consts::PI;
    let s = 0.5 - 0.5 * (w * t).cos();
    (lo + (hi - lo) * s, (hi - lo) * 0.5 * w * (w * t).sin())
}

const SWING_H: f64 = 1e-4;

fn swing_start() -> Fmu {
    let (f, s) = mtu_at(swing_length(0.0).0, 1.0);
    assert_eq!(s, OK);
    f
}

/// One step of the swing; returns the status (OK or Warning, asserted).
fn swing_step(f: &mut Fmu, k: usize) -> i32 {
    let vr = f.which.input();
    let t = k as f64 * SWING_H;
    let (l, dl) = swing_length(t);
    assert_eq!(
        f.set_real(&[vr], &[l]),
        OK,
        "step {k}: {:?}",
        f.log().last()
    );
    assert_eq!(f.set_derivative(vr, dl), OK);
    let s = f.do_step(SWING_H);
    assert!(
        s <= WARNING,
        "step {k} at t = {t}: {s} {:?}",
        f.log().last()
    );
    f.clear_log();
    s
}

#[test]
fn mt_unit_a_million_steps_down_to_the_edge_of_slack() {
    let mut f = swing_start();
    let (mut f_max, mut f_min) = (0.0f64, f64::INFINITY);
    let mut warnings = 0;
    for k in 0..1_000_000 {
        warnings += (swing_step(&mut f, k) == WARNING) as u32;
        let force = get(&f, "F_MT");
        f_max = f_max.max(force);
        f_min = f_min.min(force);
        if k % 10_000 == 0 {
            assert_mt_physical(&f, &format!("step {k}, t = {:.4} s", f.time));
        }
    }
    assert_mt_physical(&f, "after a million steps");
    println!("a million MT steps: F_MT in [{f_min:.3e}, {f_max:.1}] N, {warnings} warnings");
}

#[test]
fn leg_steps_of_a_nanosecond_and_a_second() {
    let mut f = Fmu::new(Which::Leg);
    f.init();
    for k in 0..1000 {
        assert_eq!(f.do_step(1e-9), OK);
        if k % 100 == 0 {
            assert_leg_in_geometry(&f, &format!("nanosecond step {k}"));
        }
    }
    // A 1 s step with 3000 N: the leg collapses long before; the step must be discarded
    // with the state kept, or complete inside the geometry.
    let before = f.snapshot_bytes();
    match f.do_step(1.0) {
        OK | WARNING => assert_leg_in_geometry(&f, "after a 1 s step"),
        DISCARD => {
            assert_eq!(f.snapshot_bytes().map(|b| b.len()), before.map(|b| b.len()));
            println!(
                "leg, 1 s step from contact at 3000 N: {}",
                f.log().last().unwrap().2
            );
        }
        s => panic!("1 s step: {s} {:?}", f.log()),
    }
}

#[test]
fn the_coupled_drop_jump_in_a_million_steps_stays_in_the_geometry() {
    // The whole 0.22 s contact in 10^6 steps of 0.22 µs: the leg stays inside its geometry,
    // the muscle within its bounds, and the final angles are the thesis' Figure 18 ones.
    let n = 1_000_000;
    let h = 0.22 / n as f64;
    let mut lowest = f64::INFINITY;
    let mut points = 0usize;
    let (mut foot, mut ankle) = (f64::NAN, f64::NAN);
    drop_jump(
        n,
        h,
        |_| {},
        |leg, mus| {
            lowest = lowest.min(get(leg, "footAngle"));
            if points.is_multiple_of(20_000) || points == n {
                let when = format!("point {points}");
                assert_leg_in_geometry(leg, &when);
                assert_mt_physical(mus, &when);
                leg.clear_log();
                mus.clear_log();
            }
            if points == n {
                (foot, ankle) = (
                    get(leg, "footAngle").to_degrees(),
                    get(leg, "ankleAngle").to_degrees(),
                );
            }
            points += 1;
        },
    );
    println!(
        "drop jump in 10^6 steps: final foot {foot:.3}°, ankle {ankle:.3}°, lowest foot {:.3}°",
        lowest.to_degrees()
    );
    assert!(
        (foot - 19.7).abs() <= 0.1 && (ankle - 6.0).abs() <= 0.1,
        "final {foot}°, {ankle}°"
    );
    assert!((lowest.to_degrees() - 7.8).abs() <= 0.1);
}
