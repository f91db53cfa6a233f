//! Every named muscle set, held isometric at its optimal length through the C ABI: the force
//! is F_iso · cos φ_opt times the curves' values there, computed here from the curves alone.


use dropjump_testkit::*;
use dropjump_physics::curves::{Curve, ForceLength, ParallelElastic, SeriesElastic, Tendon};
use dropjump_physics::muscle_sets::{MuscleSet, SETS};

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
