//! FMI 2.0 model exchange on the C ABI, beside the co-simulation master of `fmi2.rs`: an instance of
//! fmuType fmi2ModelExchange, the model-exchange calls, and a fixed explicit-Euler run that
//! a test can compare bit for bit.

use crate::*;
use dropjump_fmu::ffi::fmi2::*;

pub const ME: i32 = 0;
pub const CS: i32 = 1;

impl Fmu {
    /// A model-exchange instance (fmuType = fmi2ModelExchange).
    pub fn new_me(which: Which) -> Fmu {
        let book = new_book();
        let cb = callbacks(&*book);
        let c = instantiate_raw(Some(which.name()), ME, Some(which.info().guid), Some(&cb));
        assert!(
            !c.is_null(),
            "fmi2Instantiate(ME) of {which:?} returned NULL"
        );
        Fmu {
            c,
            which,
            book,
            time: 0.0,
        }
    }

    pub fn enter_event_mode(&self) -> i32 {
        unsafe { fmi2EnterEventMode(self.c) }
    }
    pub fn enter_ct(&self) -> i32 {
        unsafe { fmi2EnterContinuousTimeMode(self.c) }
    }
    pub fn set_time(&self, t: f64) -> i32 {
        unsafe { fmi2SetTime(self.c, t) }
    }
    pub fn states(&self) -> (i32, Vec<f64>) {
        let mut x = vec![f64::NAN; nx(self.which)];
        let s = unsafe { fmi2GetContinuousStates(self.c, x.as_mut_ptr(), x.len()) };
        (s, x)
    }
    pub fn set_states(&self, x: &[f64]) -> i32 {
        unsafe { fmi2SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }
    pub fn derivatives(&self) -> (i32, Vec<f64>) {
        let mut dx = vec![f64::NAN; nx(self.which)];
        let s = unsafe { fmi2GetDerivatives(self.c, dx.as_mut_ptr(), dx.len()) };
        (s, dx)
    }
    pub fn event_indicators(&self) -> (i32, Vec<f64>) {
        let mut z = vec![f64::NAN; nz(self.which)];
        let s = unsafe { fmi2GetEventIndicators(self.c, z.as_mut_ptr(), z.len()) };
        (s, z)
    }
    pub fn nominals(&self) -> (i32, Vec<f64>) {
        let mut x = vec![f64::NAN; nx(self.which)];
        let s = unsafe { fmi2GetNominalsOfContinuousStates(self.c, x.as_mut_ptr(), x.len()) };
        (s, x)
    }
    pub fn new_discrete_states(&self) -> (i32, EventInfo) {
        let mut info = EventInfo::default();
        let s = unsafe { fmi2NewDiscreteStates(self.c, &mut info) };
        (s, info)
    }
    pub fn completed_integrator_step(&self) -> (i32, i32, i32) {
        let (mut enter, mut terminate) = (-7, -7);
        let s = unsafe { fmi2CompletedIntegratorStep(self.c, 1, &mut enter, &mut terminate) };
        (s, enter, terminate)
    }

    /// setupExperiment, initialization at the default start values (the leg's force 3000 N),
    /// exit: the instance is in event mode at t = 0.
    pub fn init_me(&mut self) {
        self.init();
    }

    /// In continuous-time mode: `steps` explicit Euler steps of `h` through
    /// fmi2GetDerivatives, fmi2SetTime, fmi2SetContinuousStates, fmi2CompletedIntegratorStep,
    /// every Real after each step as bits.
    pub fn me_steps(&mut self, steps: usize, h: f64) -> Vec<Vec<u64>> {
        let mut out = Vec::new();
        for _ in 0..steps {
            let (s, x) = self.states();
            assert_eq!(s, OK, "{:?}", self.log());
            let (s, dx) = self.derivatives();
            assert_eq!(s, OK, "{:?}", self.log());
            let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
            self.time += h;
            assert_eq!(self.set_time(self.time), OK, "{:?}", self.log());
            assert_eq!(self.set_states(&next), OK, "{:?}", self.log());
            let (s, enter, _) = self.completed_integrator_step();
            assert_eq!((s, enter), (OK, 0), "{:?}", self.log());
            out.push(self.reals_bits().expect("readable"));
        }
        out
    }

    /// A short standard model-exchange run from a fresh or reset instance.
    pub fn me_standard_run(&mut self, steps: usize) -> Vec<Vec<u64>> {
        self.init_me();
        let mut out = vec![self.reals_bits().expect("readable")];
        assert_eq!(self.enter_ct(), OK, "{:?}", self.log());
        out.extend(self.me_steps(steps, 1e-3));
        out
    }

    /// The model-exchange instance works after fmi2Reset exactly like a new one.
    pub fn assert_me_usable_after_reset(&mut self) {
        assert_eq!(self.reset(), OK, "fmi2Reset: {:?}", self.log());
        let mine = self.me_standard_run(5);
        let mut fresh = Fmu::new_me(self.which);
        assert!(
            mine == fresh.me_standard_run(5),
            "after fmi2Reset the model-exchange run differs from a fresh instance's"
        );
    }
}
