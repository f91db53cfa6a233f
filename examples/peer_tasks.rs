//! The MusculotendonUnit on a prescribed-length task of `scripts/bench_peers.sh`, driven
//! through the exported C functions the way a master drives them, and timed.
//!
//! `peer_tasks TASK.csv --step H [--tolerance TOL] [--repeat N] [--out FORCE.csv] [--floor]`
//!
//! TASK.csv is `time,l_MT,v_MT,activation` sampled every 1e-4 s (`benches/peers/tasks.py`).
//! At each communication point t_k = k·H the unit gets l_MT(t_k) and its rate from the cubic
//! Hermite curve through the samples (so steps below 1e-4 s see the same C¹ signal) and the
//! activation of the sample at or before t_k. The inputs are computed before the clock starts:
//! a timed run is instantiation, initialization, every step with its set and get calls, and
//! freeing. It prints `{"steps": …, "median_s": …, "min_s": …, "repeats": …}` and writes
//! `time,F_MT` at every multiple of 1 ms (the comparison grid) to FORCE.csv.
//!
//! `--floor` runs the bare floor instead, the limit the FMU's step is read against: the same
//! equations (`dropjump_physics`, the FMU's start parameters) in plain Rust, no FMI, one
//! explicit Euler step of λ_CE per communication step, so one force-balance solve a step
//! and no error control.

use dropjump_testkit::workloads;

use dropjump_fmu::ffi::fmi2::*;
use dropjump_fmu::fmu::musculotendon_unit::interface::{start, vr, GUID};
use dropjump_physics::musculotendon::{
    configuration, isometric_equilibrium, Parameters, MIN_ACTIVATION,
};
use std::time::Instant;

const SAMPLE: f64 = 1e-4;
const GRID: f64 = 1e-3;

struct Task {
    length: Vec<f64>,
    rate: Vec<f64>,
    activation: Vec<f64>,
}

impl Task {
    fn read(path: &str) -> Task {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut task = Task {
            length: Vec::new(),
            rate: Vec::new(),
            activation: Vec::new(),
        };
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            task.length.push(v[1]);
            task.rate.push(v[2]);
            task.activation.push(v[3]);
        }
        task
    }

    fn duration(&self) -> f64 {
        (self.length.len() - 1) as f64 * SAMPLE
    }

    /// (l_MT, v_MT, activation) at t: the Hermite cubic between the samples around t.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let last = self.length.len() - 2;
        let i = ((t / SAMPLE + 1e-7).floor() as usize).min(last);
        let s = t / SAMPLE - i as f64;
        let (l0, l1) = (self.length[i], self.length[i + 1]);
        let (m0, m1) = (self.rate[i] * SAMPLE, self.rate[i + 1] * SAMPLE);
        let length = (2.0 * s * s * s - 3.0 * s * s + 1.0) * l0
            + (s * s * s - 2.0 * s * s + s) * m0
            + (-2.0 * s * s * s + 3.0 * s * s) * l1
            + (s * s * s - s * s) * m1;
        let rate = ((6.0 * s * s - 6.0 * s) * l0
            + (3.0 * s * s - 4.0 * s + 1.0) * m0
            + (-6.0 * s * s + 6.0 * s) * l1
            + (3.0 * s * s - 2.0 * s) * m1)
            / SAMPLE;
        (length, rate, self.activation[i])
    }
}

/// One run: F_MT at every communication point, or the first refused step.
fn run(
    inputs: &[[f64; 2]],
    rates: &[f64],
    h: f64,
    tolerance: f64,
    force: &mut [f64],
) -> Result<(), String> {
    let inputs_vr = [vr::L_MT, vr::ACTIVATION];
    let m = workloads::instantiate(GUID);
    unsafe {
        fmi2SetReal(m, &vr::TOLERANCE, 1, &tolerance);
        fmi2SetReal(m, inputs_vr.as_ptr(), 2, inputs[0].as_ptr());
        fmi2SetRealInputDerivatives(m, &vr::L_MT, 1, &1, &rates[0]);
        if fmi2ExitInitializationMode(m) != 0 {
            fmi2FreeInstance(m);
            return Err("fmi2ExitInitializationMode refused".into());
        }
        fmi2GetReal(m, &vr::F_MT, 1, &mut force[0]);
        for k in 0..inputs.len() - 1 {
            let status = fmi2DoStep(m, k as f64 * h, h, 1);
            if status > 1 {
                fmi2FreeInstance(m);
                return Err(format!("fmi2DoStep refused at t = {}", k as f64 * h));
            }
            fmi2GetReal(m, &vr::F_MT, 1, &mut force[k + 1]);
            fmi2SetReal(m, inputs_vr.as_ptr(), 2, inputs[k + 1].as_ptr());
            fmi2SetRealInputDerivatives(m, &vr::L_MT, 1, &1, &rates[k + 1]);
        }
        fmi2FreeInstance(m);
    }
    Ok(())
}

/// The bare floor: F_MT at every communication point from explicit Euler steps of λ_CE.
fn floor(inputs: &[[f64; 2]], h: f64, force: &mut [f64]) -> Result<(), String> {
    let p = Parameters {
        max_isometric_force: start::F_ISO,
        optimal_fiber_length: start::L_MOPT,
        tendon_slack_length: start::L_T0,
        max_velocity: start::V_MAX,
        optimal_pennation: start::PENNATION_OPT,
    };
    let per_l = 1.0 / p.optimal_fiber_length;
    let [length, activation] = inputs[0];
    let a = activation.max(MIN_ACTIVATION);
    let mut lambda_ce = isometric_equilibrium(&p, length * per_l, a)
        .map_err(|e| format!("no isometric start: {e:?}"))?;
    let mut lambda_se = f64::NAN;
    for (k, &[length, activation]) in inputs.iter().enumerate() {
        let a = activation.max(MIN_ACTIVATION);
        let c = configuration(&p, length * per_l, lambda_ce, a, lambda_se);
        force[k] = c.phi_t * p.max_isometric_force;
        lambda_se = c.lambda_se;
        lambda_ce += h * c.lambda_ce_rate(&p);
    }
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let option = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].clone())
    };
    let task = Task::read(&args[1]);
    let h: f64 = option("--step").map_or(1e-4, |s| s.parse().unwrap());
    let tolerance: f64 = option("--tolerance").map_or(1e-8, |s| s.parse().unwrap());
    let repeat: usize = option("--repeat").map_or(5, |s| s.parse().unwrap());

    let steps = (task.duration() / h).round() as usize;
    let (mut inputs, mut rates) = (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1));
    for k in 0..=steps {
        let (length, rate, activation) = task.at(k as f64 * h);
        inputs.push([length, activation]);
        rates.push(rate);
    }
    let mut force = vec![0.0; steps + 1];
    let mut times = Vec::with_capacity(repeat);
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let done = if args.iter().any(|a| a == "--floor") {
            floor(&inputs, h, &mut force)
        } else {
            run(&inputs, &rates, h, tolerance, &mut force)
        };
        if let Err(e) = done {
            eprintln!("{e}");
            std::process::exit(1);
        }
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{{\"steps\": {steps}, \"median_s\": {:e}, \"min_s\": {:e}, \"repeats\": {}}}",
        times[times.len() / 2],
        times[0],
        times.len()
    );
    if let Some(path) = option("--out") {
        let per_grid = (GRID / h).round() as usize;
        let mut out = String::from("time,F_MT\n");
        if per_grid >= 1 && ((per_grid as f64 * h) - GRID).abs() < 1e-12 {
            for k in (0..=steps).step_by(per_grid) {
                out.push_str(&format!("{:.4},{:e}\n", k as f64 * h, force[k]));
            }
        } else {
            for (k, f) in force.iter().enumerate() {
                out.push_str(&format!("{:.6},{:e}\n", k as f64 * h, f));
            }
        }
        std::fs::write(&path, out).unwrap_or_else(|e| panic!("{path}: {e}"));
    }
}
