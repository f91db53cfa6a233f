//! Each muscle group's path length and moment arms in the planar jumper at the joint angles
//! given, as CSV on stdout, for tests written apart from the Rust code
//! (`tests/python/test_jumper_paths.py`).
//!
//!   cargo run --release -p dropjump-physics --example jumper_paths -- HIP,KNEE,ANKLE ...
//!
//! Each argument is one posture: hip_flexion, knee_angle and ankle_angle in radians, the
//! pelvis at the origin, untilted. One row per posture and group: the angles, the group,
//! l_MT [m] and r = −∂l_MT/∂θ about hip, knee and ankle [m], every number as Rust prints an
//! f64 (the shortest text that reads back to the same value).

use dropjump_physics::jumper::body::{ANKLE, DOF, HIP, KNEE};
use dropjump_physics::jumper::paths::GROUPS;
use dropjump_physics::jumper::Jumper;
use std::process::ExitCode;

fn posture(arg: &str) -> Result<[f64; 3], String> {
    let angles: Vec<f64> = arg
        .split(',')
        .map(|a| a.trim().parse::<f64>().map_err(|e| format!("{a:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match angles[..] {
        [hip, knee, ankle] if angles.iter().all(|a| a.is_finite()) => Ok([hip, knee, ankle]),
        _ => Err(format!(
            "{arg:?} is not three finite angles HIP,KNEE,ANKLE [rad]"
        )),
    }
}

fn main() -> ExitCode {
    let postures: Result<Vec<[f64; 3]>, String> =
        std::env::args().skip(1).map(|a| posture(&a)).collect();
    let postures = match postures {
        Ok(p) if !p.is_empty() => p,
        Ok(_) => {
            eprintln!("jumper_paths: give one or more postures HIP,KNEE,ANKLE [rad]");
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("jumper_paths: {e}");
            return ExitCode::FAILURE;
        }
    };
    let jumper = Jumper::gait10dof18musc();
    println!("hip,knee,ankle,group,l_MT,r_hip,r_knee,r_ankle");
    for [hip, knee, ankle] in postures {
        let mut q = [0.0; DOF];
        (q[HIP], q[KNEE], q[ANKLE]) = (hip, knee, ankle);
        let paths = Jumper::paths(&jumper.frames(&q));
        for (group, path) in GROUPS.iter().zip(&paths) {
            println!(
                "{hip},{knee},{ankle},{},{},{},{},{}",
                group.name,
                path.length,
                path.moment_arm(HIP),
                path.moment_arm(KNEE),
                path.moment_arm(ANKLE)
            );
        }
    }
    ExitCode::SUCCESS
}
