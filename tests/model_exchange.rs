//! The coupled drop jump with both FMUs in Model Exchange, integrated as one ODE by a Rust
//! master through the FMI 2.0 C functions (dropjump_testkit::workloads): it reaches the converged
//! poses of the co-simulation runs (h → 0), with no coupling error to converge away.

use dropjump_testkit::workloads;

use dropjump_fmu::fmu::foot_shank::interface::vr;
use workloads::model_exchange_drop_jump;

/// The converged drop jump (co-simulation, h → 0): foot and ankle angle [°] at the lowest
/// point and at 0.22 s (tests/python/test_model_exchange.py, docs/thesis-notes.md).
const LOWEST: (f64, f64) = (7.763, -9.699);
const FINAL: (f64, f64) = (19.708, 5.932);

#[test]
fn the_model_exchange_drop_jump_reaches_the_converged_poses() {
    let mut lowest = (f64::INFINITY, 0.0, 0.0);
    let foot_final = model_exchange_drop_jump(0.22, 2200, 1e-10, |t, jump| {
        let foot = jump.get(jump.leg, vr::FOOTANGLE).to_degrees();
        let ankle = jump.get(jump.leg, vr::ANKLEANGLE).to_degrees();
        if foot < lowest.0 {
            lowest = (foot, ankle, t);
        }
        if (t - 0.22).abs() < 1e-12 {
            assert!((foot - FINAL.0).abs() <= 0.01, "final foot {foot}°");
            assert!((ankle - FINAL.1).abs() <= 0.01, "final ankle {ankle}°");
        }
    });
    assert!((foot_final.to_degrees() - FINAL.0).abs() <= 0.01);
    let (foot, ankle, t) = lowest;
    println!("lowest {foot:.4}° / {ankle:.4}° at {t:.4} s");
    assert!((foot - LOWEST.0).abs() <= 0.01, "lowest foot {foot}°");
    assert!((ankle - LOWEST.1).abs() <= 0.01, "lowest ankle {ankle}°");
    assert!((t - 0.0852).abs() <= 1e-4);
}
