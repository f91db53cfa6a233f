//! Every named muscle set, held isometric at its optimal length through the C ABI: the force
//! is F_iso · cos φ_opt times the curves' values there, computed here from the curves alone.

use dropjump_physics::curves::{Curve, ForceLength, ParallelElastic, SeriesElastic, Tendon};
use dropjump_physics::muscle_sets::{MuscleSet, SETS};
use dropjump_testkit::*;

/// The unit at full activation, at rest, with its CE at the peak of the force–length curve
/// (λ_CE,opt = 0.71545): the CE force is the peak, the SE carries it, λ_M = λ_CE + λ_SE
/// (1 to rounding, so the fibre is at φ_opt: λ_M · sin φ = sin φ_opt), the PE carries
/// φ_PE(λ_M) beside it, and the tendon (φ_SE + φ_PE) · cos φ. Returns (l_MT [m], F_MT [N], φ).
fn isometric_at_optimum(set: &MuscleSet) -> (f64, f64, f64) {
    let lambda_ce = ForceLength::optimal_length();
    let phi_ce = ForceLength.value(lambda_ce);
    let lambda_se = SeriesElastic.length_at(phi_ce);
    let lambda_m = lambda_ce + lambda_se;
    let pennation = (set.pennation_opt.sin() / lambda_m).asin();
    let phi_t =
        (SeriesElastic.value(lambda_se) + ParallelElastic.value(lambda_m)) * pennation.cos();
    let lambda_t0 = set.tendon_slack_length / set.optimal_fiber_length;
    let lambda_t = lambda_t0 * (1.0 + Tendon.strain_at(phi_t));
    let l_mt = set.optimal_fiber_length * (lambda_t + lambda_m * pennation.cos());
    (l_mt, phi_t * set.max_isometric_force, pennation)
}

fn get(f: &Fmu, name: &str) -> f64 {
    let (s, v) = f.get_real(&[f.which.vr(name)]);
    assert_eq!(s, OK, "{name}: {:?}", f.log());
    v[0]
}

#[test]
fn each_set_held_at_its_optimal_length_carries_f_iso_cos_pennation_times_the_curves() {
    for set in &SETS {
        let (l_mt, force, pennation) = isometric_at_optimum(set);
        let f = Fmu::new(Which::Mtu);
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
        for (name, value) in set.parameters() {
            assert_eq!(
                f.set_real(&[f.which.vr(name)], &[value]),
                OK,
                "{}: {name}",
                set.name
            );
        }
        assert_eq!(f.set_real(&[f.which.vr("activation")], &[1.0]), OK);
        assert_eq!(
            f.set_real(&[f.which.vr("l_MT")], &[l_mt]),
            OK,
            "{:?}",
            f.log()
        );
        assert_eq!(f.exit(), OK, "{}: {:?}", set.name, f.log());
        let f_mt = get(&f, "F_MT");
        println!(
            "{:<16} l_MT {l_mt:.6} m, F_MT {f_mt:.3} N (expected {force:.3} N = F_iso {} · cos {:.2}° · {:.6})",
            set.name,
            set.max_isometric_force,
            set.pennation_opt.to_degrees(),
            force / set.max_isometric_force / set.pennation_opt.cos()
        );
        assert!(
            (f_mt - force).abs() <= 1e-9 * set.max_isometric_force,
            "{}: F_MT {f_mt} N, expected {force} N",
            set.name
        );
        // The curves' product is the peak at the optimum (PE still slack at λ_M = 1).
        let expected = set.max_isometric_force * set.pennation_opt.cos();
        assert!((force - expected).abs() < 1e-4 * expected, "{}", set.name);
        assert!((get(&f, "lambda_CE") - ForceLength::optimal_length()).abs() < 1e-9);
        assert!(
            (get(&f, "pennation") - pennation).abs() < 1e-9,
            "{}",
            set.name
        );
        assert!(get(&f, "v_CE").abs() < 1e-9);
    }
}

/// F_MT of `set` held at its optimal length after the excitation steps from the floor to 1
/// (activation dynamics on): the time it takes to reach 63 % of its rise over 0.5 s [s].
fn force_rise_time(set: &MuscleSet, v_max: f64) -> f64 {
    let (l_mt, _, _) = isometric_at_optimum(set);
    let mut f = Fmu::new(Which::Mtu);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter(), OK);
    for (name, value) in set.parameters() {
        assert_eq!(f.set_real(&[f.which.vr(name)], &[value]), OK, "{name}");
    }
    assert_eq!(f.set_real(&[f.which.vr("v_max")], &[v_max]), OK);
    assert_eq!(f.set_boolean(&[f.which.vr("activationDynamics")], &[1]), OK);
    assert_eq!(f.set_real(&[f.which.vr("excitation")], &[0.0]), OK);
    assert_eq!(f.set_real(&[f.which.vr("l_MT")], &[l_mt]), OK);
    assert_eq!(f.exit(), OK, "{}: {:?}", set.name, f.log());
    assert_eq!(f.set_real(&[f.which.vr("excitation")], &[1.0]), OK);
    let h = 1e-3;
    let mut force = vec![get(&f, "F_MT")];
    for _ in 0..500 {
        assert!(f.do_step(h) <= WARNING, "{}: {:?}", set.name, f.log());
        force.push(get(&f, "F_MT"));
    }
    let (start, end) = (force[0], *force.last().unwrap());
    let k = force
        .iter()
        .position(|&x| x - start >= 0.63 * (end - start))
        .unwrap();
    k as f64 * h
}

/// A set is its source's muscle in speed too: with the fastest shortening its source states
/// (10 l_Mopt/s, v_max 5) the CE takes up the tendon after an excitation step within tens of
/// milliseconds, five times as fast as at the thesis' v_max of 1 (2 l_Mopt/s).
#[test]
fn a_set_with_its_sources_fastest_shortening_rises_at_its_sources_speed() {
    for set in SETS.iter().filter(|s| s.max_contraction_velocity == 10.0) {
        assert_eq!(set.v_max(), 5.0, "{}", set.name);
        let fast = force_rise_time(set, set.v_max());
        let thesis = force_rise_time(set, 1.0);
        println!(
            "{:<16} 63 % of the force rise after {:.0} ms at v_max {} (the thesis' 1: {:.0} ms)",
            set.name,
            1e3 * fast,
            set.v_max(),
            1e3 * thesis
        );
        assert!(fast < 0.1, "{}: {fast} s", set.name);
        assert!(thesis > 2.0 * fast, "{}: {thesis} s vs {fast} s", set.name);
    }
}
