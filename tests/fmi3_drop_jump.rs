//! The coupled drop jump through the FMI 3.0 C functions (co-simulation, input derivatives
//! as the `der(l_MT)` and `der(F_MT)` input variables) is the FMI 2.0 run, bit for bit: one
//! layer and one model behind both ABIs, driven by the one coupling loop.

use dropjump_coupling::{self as coupling, Port};
use dropjump_fmu::ffi::fmi3::*;
use dropjump_fmu::fmu::{foot_shank, musculotendon_unit};
use dropjump_fmu::layer::model::Model;

use dropjump_testkit::{Driven, Fmu, Which, OK};

/// An FMI 3.0 co-simulation instance driven by `coupling`.
struct Fmi3(Fmi3Instance, &'static [(u32, u32)]);

impl Fmi3 {
    fn new<M: Model>() -> Fmi3 {
        let c = dropjump_testkit::workloads::instantiate_fmi3("fmi3", M::info().guid);
        assert_eq!(
            unsafe { fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0) },
            0
        );
        Fmi3(c, M::info().input_derivatives)
    }
    /// The FMI 3.0 variable holding the derivative of input `vr`.
    fn derivative_of(&self, vr: u32) -> u32 {
        self.1
            .iter()
            .find(|p| p.1 == vr)
            .expect("an input with a derivative")
            .0
    }
}

fn ok(status: i32) -> Result<(), i32> {
    if status <= 1 {
        Ok(())
    } else {
        Err(status)
    }
}

impl Port for Fmi3 {
    type Error = i32;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), i32> {
        ok(unsafe { fmi3SetFloat64(self.0, &vr, 1, &value, 1) })
    }
    fn get_real(&mut self, vr: u32) -> Result<f64, i32> {
        let mut x = f64::NAN;
        ok(unsafe { fmi3GetFloat64(self.0, &vr, 1, &mut x, 1) }).map(|()| x)
    }
    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), i32> {
        let d = self.derivative_of(vr);
        ok(unsafe { fmi3SetFloat64(self.0, &d, 1, &value, 1) })
    }
    fn output_derivative(&mut self, vr: u32) -> Result<f64, i32> {
        let mut x = f64::NAN;
        ok(unsafe { fmi3GetOutputDerivatives(self.0, &vr, 1, &1, &mut x, 1) }).map(|()| x)
    }
    fn exit_initialization(&mut self) -> Result<(), i32> {
        ok(unsafe { fmi3ExitInitializationMode(self.0) })
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, i32> {
        let (mut event, mut terminate, mut early, mut last) = (0, 0, 0, 0.0);
        let s = unsafe {
            fmi3DoStep(
                self.0,
                t,
                h,
                1,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        // FMI 3.0: the leg ends the simulation at lift-off with fmi3OK and terminateSimulation.
        if s <= 1 && terminate != 0 {
            return Ok(Some(last));
        }
        ok(s).map(|()| None)
    }
}

/// Every Real of both FMUs at every communication point, as bits.
fn fmi3_run(steps: usize, h: f64) -> Vec<Vec<u64>> {
    let mut leg = Fmi3::new::<foot_shank::FootShank>();
    let mut mus = Fmi3::new::<musculotendon_unit::MusculotendonUnit>();
    let (leg_vrs, mus_vrs) = (Which::Leg.real_vrs(), Which::Mtu.real_vrs());
    let mut rows = Vec::new();
    coupling::drop_jump(
        &mut leg,
        &mut mus,
        &dropjump_testkit::wiring(),
        steps,
        h,
        |_| (0.0, 0.0),
        |_, leg: &mut Fmi3, mus: &mut Fmi3| {
            let mut row = Vec::new();
            for &r in &leg_vrs {
                row.push(leg.get_real(r)?.to_bits());
            }
            for &r in &mus_vrs {
                row.push(mus.get_real(r)?.to_bits());
            }
            rows.push(row);
            Ok(())
        },
    )
    .unwrap();
    unsafe {
        fmi3FreeInstance(leg.0);
        fmi3FreeInstance(mus.0);
    }
    rows
}

fn fmi2_run(steps: usize, h: f64) -> Vec<Vec<u64>> {
    let (leg, mus) = (&mut Fmu::new(Which::Leg), &mut Fmu::new(Which::Mtu));
    for f in [&mut *leg, &mut *mus] {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    let mut rows = Vec::new();
    coupling::drop_jump(
        &mut Driven(leg),
        &mut Driven(mus),
        &dropjump_testkit::wiring(),
        steps,
        h,
        |_| (0.0, 0.0),
        |_, leg, mus| {
            let mut row = leg.0.reals_bits().unwrap();
            row.extend(mus.0.reals_bits().unwrap());
            rows.push(row);
            Ok(())
        },
    )
    .unwrap();
    rows
}

#[test]
fn the_fmi3_drop_jump_is_the_fmi2_one_bit_for_bit() {
    for (steps, h) in [(2200, 1e-4), (22, 1e-2)] {
        let (three, two) = (fmi3_run(steps, h), fmi2_run(steps, h));
        assert_eq!(three.len(), steps + 1);
        assert_eq!(three.len(), two.len());
        let first = three.iter().zip(&two).position(|(a, b)| a != b);
        assert_eq!(
            first, None,
            "h = {h}: FMI 3.0 differs from FMI 2.0 from point {first:?} on"
        );
    }
}
