//! A small FMI 3.0 master on the C ABI of this library (co-simulation and model exchange), for
//! the FMI 3.0 hostile-caller, state and many-instance tests. Like the FMI 2.0 master (`fmi2.rs`) it
//! calls the `extern "C"` exports directly with raw pointers and records every logged message
//! per instance.

use crate::{nx, CoSimFmu, Entry, Which, OK, WARNING};
use dropjump_fmu::ffi::fmi3::*;
use std::ffi::{c_char, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::{Arc, Mutex};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Iface {
    Cs,
    Me,
}

impl Iface {
    pub fn name(self) -> &'static str {
        match self {
            Iface::Cs => "cs",
            Iface::Me => "me",
        }
    }
    pub fn parse(s: &str) -> Iface {
        match s {
            "cs" => Iface::Cs,
            "me" => Iface::Me,
            _ => panic!("{s}"),
        }
    }
}

pub struct Book3 {
    pub entries: Mutex<Vec<Entry>>,
}

pub fn new_book3() -> Arc<Book3> {
    Arc::new(Book3 {
        entries: Mutex::new(Vec::new()),
    })
}

/// fmi3LogMessageCallback: records (status, category, message).
///
/// # Safety
/// `env` is a log book of `new_book3` that outlives the instance, and `category` and
/// `message` are NULL or NUL-terminated, as the FMU passes them.
pub unsafe extern "C" fn record3(
    env: *mut c_void,
    status: i32,
    category: *const c_char,
    message: *const c_char,
) {
    let book = unsafe { &*(env as *const Book3) };
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    book.entries
        .lock()
        .unwrap()
        .push((status, s(category), s(message)));
}

/// fmi3InstantiateCoSimulation / ModelExchange with name, token and logger under the test's
/// control.
pub fn instantiate3(
    iface: Iface,
    name: Option<&str>,
    token: Option<&str>,
    book: Option<&Book3>,
) -> Fmi3Instance {
    let name = name.map(|s| CString::new(s).unwrap());
    let token = token.map(|s| CString::new(s).unwrap());
    let name_p = name.as_ref().map_or(null(), |s| s.as_ptr());
    let token_p = token.as_ref().map_or(null(), |s| s.as_ptr());
    let env = book.map_or(null_mut(), |b| b as *const Book3 as *mut c_void);
    let logger = book.map(|_| record3 as unsafe extern "C" fn(_, _, _, _));
    unsafe {
        match iface {
            Iface::Cs => fmi3InstantiateCoSimulation(
                name_p,
                token_p,
                null(),
                0,
                1,
                0,
                0,
                null(),
                0,
                env,
                logger,
                None,
            ),
            Iface::Me => fmi3InstantiateModelExchange(name_p, token_p, null(), 0, 1, env, logger),
        }
    }
}

/// One FMI 3.0 instance with its own log.
pub struct Fmu3 {
    pub c: Fmi3Instance,
    pub which: Which,
    pub iface: Iface,
    /// Shared, not boxed, as `Fmu`'s (the FMU holds a pointer into it).
    pub book: Arc<Book3>,
    pub time: f64,
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.c) };
    }
}

impl Fmu3 {
    pub fn new(which: Which, iface: Iface) -> Fmu3 {
        let book = new_book3();
        let c = instantiate3(
            iface,
            Some(which.name()),
            Some(which.info().guid),
            Some(&book),
        );
        assert!(
            !c.is_null(),
            "fmi3Instantiate of {which:?} {iface:?} returned NULL"
        );
        Fmu3 {
            c,
            which,
            iface,
            book,
            time: 0.0,
        }
    }

    pub fn log(&self) -> Vec<Entry> {
        self.book.entries.lock().unwrap().clone()
    }
    pub fn clear_log(&self) {
        self.book.entries.lock().unwrap().clear();
    }
    // (`assert_logged`: `CoSimFmu`'s, for both standards.)

    // --- calls, each returning the fmi3Status

    pub fn enter(&self, start: f64) -> i32 {
        unsafe { fmi3EnterInitializationMode(self.c, 0, 0.0, start, 0, 0.0) }
    }
    pub fn exit(&self) -> i32 {
        unsafe { fmi3ExitInitializationMode(self.c) }
    }
    pub fn terminate(&self) -> i32 {
        unsafe { fmi3Terminate(self.c) }
    }
    pub fn reset(&mut self) -> i32 {
        self.time = 0.0;
        unsafe { fmi3Reset(self.c) }
    }
    pub fn set_f64(&self, vr: &[u32], v: &[f64]) -> i32 {
        unsafe { fmi3SetFloat64(self.c, vr.as_ptr(), vr.len(), v.as_ptr(), v.len()) }
    }
    pub fn get_f64(&self, vr: &[u32]) -> (i32, Vec<f64>) {
        let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0001); vr.len()];
        let s =
            unsafe { fmi3GetFloat64(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr(), out.len()) };
        (s, out)
    }
    pub fn value(&self, name: &str) -> f64 {
        let (s, v) = self.get_f64(&[self.which.vr(name)]);
        assert_eq!(s, OK, "{name}: {:?}", self.log());
        v[0]
    }
    /// fmi3DoStep from the instance's time; (status, terminateSimulation, lastSuccessfulTime).
    pub fn do_step(&mut self, h: f64) -> (i32, u8, f64) {
        let (mut event, mut term, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
        let s = unsafe {
            fmi3DoStep(
                self.c, self.time, h, 1, &mut event, &mut term, &mut early, &mut last,
            )
        };
        if s <= WARNING {
            self.time += h;
        }
        (s, term, last)
    }
    pub fn step(&mut self, h: f64) -> i32 {
        self.do_step(h).0
    }
    pub fn output_derivative(&self, vr: u32) -> (i32, f64) {
        let mut d = f64::NAN;
        let s = unsafe { fmi3GetOutputDerivatives(self.c, &vr, 1, &1, &mut d, 1) };
        (s, d)
    }
    /// fmi3GetDirectionalDerivative: ∂unknowns/∂knowns · seed.
    pub fn directional(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> (i32, Vec<f64>) {
        self.derivative(
            fmi3GetDirectionalDerivative,
            unknowns,
            knowns,
            seed,
            unknowns.len(),
        )
    }
    /// fmi3GetAdjointDerivative: seedᵀ · ∂unknowns/∂knowns.
    pub fn adjoint(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> (i32, Vec<f64>) {
        self.derivative(
            fmi3GetAdjointDerivative,
            unknowns,
            knowns,
            seed,
            knowns.len(),
        )
    }
    fn derivative(
        &self,
        call: unsafe extern "C" fn(
            Fmi3Instance,
            *const u32,
            usize,
            *const u32,
            usize,
            *const f64,
            usize,
            *mut f64,
            usize,
        ) -> i32,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        n_out: usize,
    ) -> (i32, Vec<f64>) {
        let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0002); n_out];
        let s = unsafe {
            call(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        };
        (s, out)
    }
    pub fn get_state(&self) -> (i32, Fmi3FmuState) {
        let mut st: Fmi3FmuState = null_mut();
        let s = unsafe { fmi3GetFMUState(self.c, &mut st) };
        (s, st)
    }
    pub fn set_state(&self, st: Fmi3FmuState) -> i32 {
        unsafe { fmi3SetFMUState(self.c, st) }
    }
    pub fn free_state(&self, mut st: Fmi3FmuState) -> i32 {
        unsafe { fmi3FreeFMUState(self.c, &mut st) }
    }
    pub fn serialize(&self, st: Fmi3FmuState) -> Result<Vec<u8>, i32> {
        let mut n = 0usize;
        let s = unsafe { fmi3SerializedFMUStateSize(self.c, st, &mut n) };
        if s != OK {
            return Err(s);
        }
        let mut bytes = vec![0u8; n];
        let s = unsafe { fmi3SerializeFMUState(self.c, st, bytes.as_mut_ptr(), n) };
        if s != OK {
            return Err(s);
        }
        Ok(bytes)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (i32, Fmi3FmuState) {
        let mut st: Fmi3FmuState = null_mut();
        let s = unsafe { fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut st) };
        (s, st)
    }

    // model exchange
    pub fn enter_event_mode(&self) -> i32 {
        unsafe { fmi3EnterEventMode(self.c) }
    }
    pub fn enter_ct(&self) -> i32 {
        unsafe { fmi3EnterContinuousTimeMode(self.c) }
    }
    pub fn set_time(&self, t: f64) -> i32 {
        unsafe { fmi3SetTime(self.c, t) }
    }
    pub fn states(&self) -> (i32, Vec<f64>) {
        let mut x = vec![f64::NAN; nx(self.which)];
        let s = unsafe { fmi3GetContinuousStates(self.c, x.as_mut_ptr(), x.len()) };
        (s, x)
    }
    pub fn set_states(&self, x: &[f64]) -> i32 {
        unsafe { fmi3SetContinuousStates(self.c, x.as_ptr(), x.len()) }
    }
    pub fn derivatives(&self) -> (i32, Vec<f64>) {
        let mut dx = vec![f64::NAN; nx(self.which)];
        let s = unsafe { fmi3GetContinuousStateDerivatives(self.c, dx.as_mut_ptr(), dx.len()) };
        (s, dx)
    }
    pub fn completed_integrator_step(&self) -> (i32, u8, u8) {
        let (mut enter, mut term) = (7u8, 7u8);
        let s = unsafe { fmi3CompletedIntegratorStep(self.c, 1, &mut enter, &mut term) };
        (s, enter, term)
    }

    // --- composite helpers

    // (`snapshot_bytes`: `CoSimFmu`'s, for both standards.)
    pub fn reals_bits(&self) -> Option<Vec<u64>> {
        let (s, v) = self.get_f64(&self.which.real_vrs());
        (s == OK).then(|| v.iter().map(|x| x.to_bits()).collect())
    }
    /// Everything a master can observe without changing the instance (Reals first, as
    /// `common::Fmu::observe` explains).
    pub fn observe(&self) -> (Option<Vec<u8>>, Option<Vec<u64>>) {
        let reals = self.reals_bits();
        (self.snapshot_bytes(), reals)
    }

    /// Initialization at the default start values (the leg's force 3000 N): Step Mode (CS)
    /// or Event Mode (ME) at t = 0.
    pub fn init(&mut self) {
        assert_eq!(self.enter(0.0), OK, "{:?}", self.log());
        if self.which == Which::Leg {
            assert_eq!(self.set_f64(&[self.which.input()], &[3000.0]), OK);
        }
        assert_eq!(self.exit(), OK, "{:?}", self.log());
        self.time = 0.0;
    }

    /// In continuous-time mode: explicit Euler steps through the FMI 3.0 model-exchange calls.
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

    /// A short standard run of the instance's interface from a fresh or reset instance.
    pub fn standard_run(&mut self, steps: usize) -> Vec<Vec<u64>> {
        self.init();
        let mut out = vec![self.reals_bits().expect("readable")];
        match self.iface {
            Iface::Cs => {
                for _ in 0..steps {
                    assert_eq!(self.step(1e-3), OK, "{:?}", self.log());
                    out.push(self.reals_bits().expect("readable"));
                }
            }
            Iface::Me => {
                assert_eq!(self.enter_ct(), OK, "{:?}", self.log());
                out.extend(self.me_steps(steps, 1e-3));
            }
        }
        out
    }

    /// The instance works after fmi3Reset exactly like a new one.
    pub fn assert_usable_after_reset(&mut self) {
        assert_eq!(self.reset(), OK, "fmi3Reset: {:?}", self.log());
        let mine = self.standard_run(5);
        let mut fresh = Fmu3::new(self.which, self.iface);
        assert!(
            mine == fresh.standard_run(5),
            "after fmi3Reset the run differs from a fresh instance's"
        );
    }

    /// The sine input of `common` at the instance's time, with its derivative (FMI 3.0 has no
    /// input derivatives: the value only), then one co-simulation step; every Real after it.
    pub fn run_sine(&mut self, steps: usize, h: f64) -> Vec<Vec<u64>> {
        let input = self.which.input();
        (0..steps)
            .map(|_| {
                let (x, _) = crate::sine_input(self.which, self.time);
                assert_eq!(self.set_f64(&[input], &[x]), OK, "{:?}", self.log());
                let s = self.step(h);
                assert!(
                    s <= WARNING,
                    "step to {}: {s} {:?}",
                    self.time + h,
                    self.log()
                );
                self.reals_bits().unwrap()
            })
            .collect()
    }
}

/// FMI 3.0 co-simulation for the checks shared with FMI 2.0 (`common::state_checks`).
impl CoSimFmu for Fmu3 {
    const GET_FMU_STATE: &'static str = "fmi3GetFMUState";
    const FREE_FMU_STATE: &'static str = "fmi3FreeFMUState";

    fn new_cs(which: Which) -> Fmu3 {
        Fmu3::new(which, Iface::Cs)
    }
    fn reals_bits(&self) -> Option<Vec<u64>> {
        Fmu3::reals_bits(self)
    }
    fn step_status(&mut self, h: f64) -> i32 {
        self.step(h)
    }
    fn init(&mut self) {
        Fmu3::init(self)
    }
    fn run_sine(&mut self, steps: usize, h: f64) -> Vec<Vec<u64>> {
        Fmu3::run_sine(self, steps, h)
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn time_mut(&mut self) -> &mut f64 {
        &mut self.time
    }
    fn log(&self) -> Vec<Entry> {
        Fmu3::log(self)
    }
    fn get_state(&self) -> (i32, Fmi3FmuState) {
        Fmu3::get_state(self)
    }
    fn set_state(&self, st: Fmi3FmuState) -> i32 {
        Fmu3::set_state(self, st)
    }
    fn free_state(&self, st: Fmi3FmuState) -> i32 {
        Fmu3::free_state(self, st)
    }
    fn serialize(&self, st: Fmi3FmuState) -> Result<Vec<u8>, i32> {
        Fmu3::serialize(self, st)
    }
    fn deserialize(&self, bytes: &[u8]) -> (i32, Fmi3FmuState) {
        Fmu3::deserialize(self, bytes)
    }
    unsafe fn raw_get_state(&self, st: *mut Fmi3FmuState) -> i32 {
        unsafe { fmi3GetFMUState(self.c, st) }
    }
    unsafe fn raw_free_state(&self, st: *mut Fmi3FmuState) -> i32 {
        unsafe { fmi3FreeFMUState(self.c, st) }
    }
}
