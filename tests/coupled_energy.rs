//! The energy test of the whole coupled drop jump with `virtualWork`: E_kin + E_pot
//! of the leg plus n_legs · (E_T + E_SE + E_PE − W_CE) of the muscle stays within 0.5 % of
//! the peak E_kin at h = 1e-4 s and its drift halves when h halves.
//!
//! `W_CE` is the work the contractile element has done (positive when it shortens under
//! load), the only energy that leaves or enters the system.
//!
//! The leg side (E_kin, E_pot, conservation with a spring for a muscle) is tested in
//! `tests/contact_events.rs`.

use dropjump_fmu::ffi::fmi2::*;
use dropjump_testkit::*;

fn vr(which: Which, name: &str) -> u32 {
    which
        .info()
        .by_name(name)
        .unwrap_or_else(|| panic!("{} has no variable {name} (yet)", which.info().identifier))
        .vr
}

/// The drop jump of `cli/src/app/dropjump.rs` with `virtualWork` and `contactEvents`, to
/// lift-off: the largest drift of the system's energy and the peak E_kin.
fn coupled_drift(h: f64) -> (f64, f64) {
    let (mut leg, mut mus) = (Fmu::new(Which::Leg), Fmu::new(Which::Mtu));
    for f in [&leg, &mus] {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    assert_eq!(leg.set_integer(&[vr(Which::Leg, "torqueModel")], &[2]), OK);
    let on = 1;
    assert_eq!(
        unsafe { fmi2SetBoolean(leg.c, &vr(Which::Leg, "contactEvents"), 1, &on) },
        OK
    );
    let n_legs = 2.0;
    let leg_l = vr(Which::Leg, "l_MT");
    let leg_v = vr(Which::Leg, "v_MT");
    let leg_f = vr(Which::Leg, "F_MT");
    let (mus_l, mus_f) = (vr(Which::Mtu, "l_MT"), vr(Which::Mtu, "F_MT"));
    let leg_energy = [vr(Which::Leg, "E_kin"), vr(Which::Leg, "E_pot")];
    let mus_energy = ["E_T", "E_SE", "E_PE", "W_CE"].map(|n| vr(Which::Mtu, n));
    let energy = |leg: &Fmu, mus: &Fmu| {
        let (s, l) = leg.get_real(&leg_energy);
        assert_eq!(s, OK);
        let (s, m) = mus.get_real(&mus_energy);
        assert_eq!(s, OK);
        (l[0] + l[1] + n_legs * (m[0] + m[1] + m[2] - m[3]), l[0])
    };
    let get = |f: &Fmu, r: u32| f.get_real(&[r]).1[0];
    let (l0, v0) = (get(&leg, leg_l), get(&leg, leg_v));
    assert_eq!(mus.set_real(&[mus_l], &[l0]), OK);
    assert_eq!(mus.set_derivative(mus_l, v0), OK);
    assert_eq!(mus.exit(), OK, "{:?}", mus.log());
    let (f0, df0) = (get(&mus, mus_f), mus.output_derivative(mus_f).1);
    assert_eq!(leg.set_real(&[leg_f], &[f0]), OK);
    assert_eq!(leg.set_derivative(leg_f, df0), OK);
    assert_eq!(leg.exit(), OK, "{:?}", leg.log());
    let (e0, _) = energy(&leg, &mus);
    let (mut drift, mut peak, mut l_prev) = (0.0f64, 0.0f64, l0);
    loop {
        let t = leg.time;
        if leg.do_step(h) == DISCARD {
            // Lift-off inside the step: the muscle follows the leg to it, and the run ends.
            let mut end = f64::NAN;
            assert_eq!(unsafe { fmi2GetRealStatus(leg.c, 2, &mut end) }, OK);
            let l1 = get(&leg, leg_l);
            if end > t {
                assert_eq!(mus.set_derivative(mus_l, (l1 - l_prev) / (end - t)), OK);
                assert!(mus.do_step(end - t) <= WARNING, "{:?}", mus.log());
            }
            let (e, kinetic) = energy(&leg, &mus);
            return (drift.max((e - e0).abs()), peak.max(kinetic));
        }
        assert!(leg.time < 0.22, "no lift-off in 0.22 s: {:?}", leg.log());
        let (l1, v1) = (get(&leg, leg_l), get(&leg, leg_v));
        assert_eq!(mus.set_derivative(mus_l, (l1 - l_prev) / h), OK);
        assert!(mus.do_step(h) <= WARNING, "{:?}", mus.log());
        assert_eq!(mus.set_real(&[mus_l], &[l1]), OK);
        assert_eq!(mus.set_derivative(mus_l, v1), OK);
        let (f, df) = (get(&mus, mus_f), mus.output_derivative(mus_f).1);
        assert_eq!(leg.set_real(&[leg_f], &[f]), OK);
        assert_eq!(leg.set_derivative(leg_f, df), OK);
        l_prev = l1;
        let (e, kinetic) = energy(&leg, &mus);
        drift = drift.max((e - e0).abs());
        peak = peak.max(kinetic);
    }
}

#[test]
fn the_coupled_virtual_work_drop_jump_conserves_energy_through_the_fmi_coupling() {
    let runs: Vec<(f64, f64, f64)> = [2e-4, 1e-4, 5e-5]
        .iter()
        .map(|&h| {
            let (drift, peak) = coupled_drift(h);
            eprintln!(
                "h = {h:e} s: drift {drift:.3e} J, {:.3e} of the peak E_kin {peak:.2} J",
                drift / peak
            );
            (h, drift, peak)
        })
        .collect();
    assert_energy_drift_converges(&runs);
}
