//! A small FMI 2.0 master on the C ABI of the FMU library, for the hostile-caller tests.
//!
//! It calls the `extern "C"` exports directly (the crate is also an rlib) with raw pointers,
//! exactly as a C master would after dlopen: every argument crosses the same ABI. The logger
//! callback records each message per instance, so a test can assert what the FMU said.
use crate::state_checks::CoSimFmu;
use dropjump_coupling::{self as coupling, Port};
use dropjump_fmu::ffi::fmi2::*;
use dropjump_fmu::fmu::{FootShank, MusculotendonUnit};
use dropjump_fmu::layer::model::Model;
use dropjump_fmu::layer::variables::{Causality, Kind, ModelInfo, Variable};
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::{Arc, Mutex};

pub use crate::logger::{variadic_logger, Routed, Sink, VariadicLogger};

pub const OK: i32 = 0;
pub const WARNING: i32 = 1;
pub const DISCARD: i32 = 2;
pub const ERROR: i32 = 3;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    Mtu,
    Leg,
}

pub const BOTH: [Which; 2] = [Which::Mtu, Which::Leg];

impl Which {
    pub fn info(self) -> &'static ModelInfo {
        match self {
            Which::Mtu => MusculotendonUnit::info(),
            Which::Leg => FootShank::info(),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Which::Mtu => "mtu",
            Which::Leg => "leg",
        }
    }
    pub fn parse(s: &str) -> Which {
        match s {
            "mtu" => Which::Mtu,
            "leg" => Which::Leg,
            _ => panic!("unknown model {s}"),
        }
    }
    pub fn other(self) -> Which {
        match self {
            Which::Mtu => Which::Leg,
            Which::Leg => Which::Mtu,
        }
    }
    pub fn vr(self, name: &str) -> u32 {
        self.info()
            .by_name(name)
            .unwrap_or_else(|| panic!("{name}"))
            .vr
    }
    pub fn reals(self) -> Vec<&'static Variable> {
        self.info()
            .variables
            .iter()
            .filter(|v| v.kind == Kind::Real)
            .collect()
    }
    pub fn real_vrs(self) -> Vec<u32> {
        self.reals().iter().map(|v| v.vr).collect()
    }
    pub fn outputs(self) -> Vec<&'static Variable> {
        self.reals()
            .into_iter()
            .filter(|v| v.causality == Causality::Output)
            .collect()
    }
    /// The `min` attribute of a variable in the model description, if it has one.
    pub fn min(self, name: &str) -> Option<f64> {
        let xml = self.info().model_description;
        let at = xml.find(&format!("name=\"{name}\""))?;
        let end = at + xml[at..].find("</ScalarVariable>")?;
        let var = &xml[at..end];
        let m = var.find(" min=\"")? + 6;
        var[m..m + var[m..].find('"')?].parse().ok()
    }
    /// The input a test drives: l_MT or F_MT.
    pub fn input(self) -> u32 {
        match self {
            Which::Mtu => self.vr("l_MT"),
            Which::Leg => self.vr("F_MT"),
        }
    }
}

/// One logged message: status, category, message.
pub type Entry = (i32, String, String);

/// An instance's log, and its environment for the variadic logger (which finds the sink
/// `record` as its first field: see `crate::logger`).
#[repr(C)]
pub struct LogBook {
    sink: Sink,
    entries: Mutex<Vec<Entry>>,
    /// Set when the FMU called the logger with a format other than "%s".
    bad_format: Mutex<Option<String>>,
}

impl LogBook {
    pub fn entries(&self) -> Vec<Entry> {
        self.entries.lock().unwrap().clone()
    }
}

// The sink of every LogBook: the variadic logger formatted the message; the format the FMU
// gave is checked to be "%s".
unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let book = unsafe { &*(env as *const LogBook) };
    let s = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let format = s(format);
    if format != "%s" {
        *book.bad_format.lock().unwrap() = Some(format.clone());
    }
    let message = if message.is_null() {
        format
    } else {
        s(message)
    };
    book.entries
        .lock()
        .unwrap()
        .push((status, s(category), message));
}

/// Callbacks whose logger records into `book` (NULL: no log kept).
pub fn callbacks(book: *const LogBook) -> CallbackFunctions {
    CallbackFunctions {
        logger: Some(variadic_logger()),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: book as *mut c_void,
    }
}

/// An FMU instance with its own log.
pub struct Fmu {
    pub c: Fmi2Component,
    pub which: Which,
    /// Shared, not boxed: the FMU holds a pointer into it, which moving a `Box` (a unique
    /// owner) would invalidate under Miri's aliasing rules.
    pub book: Arc<LogBook>,
    pub time: f64,
}

pub fn new_book() -> Arc<LogBook> {
    Arc::new(LogBook {
        sink: record,
        entries: Mutex::new(Vec::new()),
        bad_format: Mutex::new(None),
    })
}

/// fmi2Instantiate with every argument under the test's control.
pub fn instantiate_raw(
    name: Option<&str>,
    fmu_type: c_int,
    guid: Option<&str>,
    functions: Option<&CallbackFunctions>,
) -> Fmi2Component {
    let name = name.map(|s| CString::new(s).unwrap());
    let guid = guid.map(|s| CString::new(s).unwrap());
    unsafe {
        fmi2Instantiate(
            name.as_ref().map_or(null(), |s| s.as_ptr()),
            fmu_type,
            guid.as_ref().map_or(null(), |s| s.as_ptr()),
            null(),
            functions.map_or(null(), |f| f as *const _),
            0,
            1,
        )
    }
}

impl Fmu {
    /// A co-simulation instance.
    pub fn new(which: Which) -> Fmu {
        Fmu::new_of_type(which, 1)
    }

    /// An instance of fmuType `fmu_type` (0 model exchange, 1 co-simulation).
    pub fn new_of_type(which: Which, fmu_type: c_int) -> Fmu {
        let book = new_book();
        let cb = callbacks(&*book);
        let c = instantiate_raw(
            Some(which.name()),
            fmu_type,
            Some(which.info().guid),
            Some(&cb),
        );
        assert!(!c.is_null(), "fmi2Instantiate of {which:?} returned NULL");
        Fmu {
            c,
            which,
            book,
            time: 0.0,
        }
    }

    // --- the log

    pub fn log(&self) -> Vec<Entry> {
        self.book.entries.lock().unwrap().clone()
    }
    pub fn clear_log(&self) {
        self.book.entries.lock().unwrap().clear();
    }
    pub fn bad_format(&self) -> Option<String> {
        self.book.bad_format.lock().unwrap().clone()
    }
    // (`assert_logged`: `CoSimFmu`'s, for both standards.)

    // --- calls, each returning the fmi2Status

    pub fn setup(&self, start: f64) -> i32 {
        unsafe { fmi2SetupExperiment(self.c, 0, 0.0, start, 0, 0.0) }
    }
    pub fn enter(&self) -> i32 {
        unsafe { fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&self) -> i32 {
        unsafe { fmi2ExitInitializationMode(self.c) }
    }
    pub fn terminate(&self) -> i32 {
        unsafe { fmi2Terminate(self.c) }
    }
    pub fn reset(&mut self) -> i32 {
        self.time = 0.0;
        unsafe { fmi2Reset(self.c) }
    }
    pub fn set_real(&self, vr: &[u32], v: &[f64]) -> i32 {
        assert_eq!(vr.len(), v.len());
        unsafe { fmi2SetReal(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }
    pub fn get_real(&self, vr: &[u32]) -> (i32, Vec<f64>) {
        let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0001); vr.len()];
        let s = unsafe { fmi2GetReal(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn set_integer(&self, vr: &[u32], v: &[i32]) -> i32 {
        unsafe { fmi2SetInteger(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }
    pub fn get_integer(&self, vr: &[u32]) -> (i32, Vec<i32>) {
        let mut out = vec![-12345; vr.len()];
        let s = unsafe { fmi2GetInteger(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out)
    }
    pub fn set_boolean(&self, vr: &[u32], v: &[i32]) -> i32 {
        unsafe { fmi2SetBoolean(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }
    pub fn get_boolean(&self, vr: &[u32]) -> (i32, Vec<i32>) {
        let mut out = vec![-12345; vr.len()];
        let s = unsafe { fmi2GetBoolean(self.c, vr.as_ptr(), vr.len(), out.as_mut_ptr()) };
        (s, out)
    }
    /// One Real by name (asserting fmi2OK).
    pub fn value(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(&[self.which.vr(name)]);
        assert_eq!(s, OK, "{name}: {:?}", self.log());
        v[0]
    }
    pub fn set_derivative(&self, vr: u32, v: f64) -> i32 {
        unsafe { fmi2SetRealInputDerivatives(self.c, &vr, 1, &1, &v) }
    }
    pub fn output_derivative(&self, vr: u32) -> (i32, f64) {
        let mut d = f64::NAN;
        let s = unsafe { fmi2GetRealOutputDerivatives(self.c, &vr, 1, &1, &mut d) };
        (s, d)
    }
    pub fn do_step(&mut self, h: f64) -> i32 {
        let s = unsafe { fmi2DoStep(self.c, self.time, h, 1) };
        if s <= WARNING {
            self.time += h;
        }
        s
    }
    /// fmi2GetDirectionalDerivative: ∂unknowns/∂knowns · seed.
    pub fn directional(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> (i32, Vec<f64>) {
        assert_eq!(knowns.len(), seed.len());
        let mut out = vec![f64::from_bits(0x7ff8_dead_beef_0002); unknowns.len()];
        let s = unsafe {
            fmi2GetDirectionalDerivative(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        (s, out)
    }
    pub fn get_state(&self) -> (i32, Fmi2FmuState) {
        let mut st: Fmi2FmuState = null_mut();
        let s = unsafe { fmi2GetFMUstate(self.c, &mut st) };
        (s, st)
    }
    pub fn set_state(&self, st: Fmi2FmuState) -> i32 {
        unsafe { fmi2SetFMUstate(self.c, st) }
    }
    pub fn free_state(&self, mut st: Fmi2FmuState) -> i32 {
        unsafe { fmi2FreeFMUstate(self.c, &mut st) }
    }
    pub fn serialize(&self, st: Fmi2FmuState) -> Result<Vec<u8>, i32> {
        let mut n = 0usize;
        let s = unsafe { fmi2SerializedFMUstateSize(self.c, st, &mut n) };
        if s != OK {
            return Err(s);
        }
        let mut bytes = vec![0u8; n];
        let s = unsafe { fmi2SerializeFMUstate(self.c, st, bytes.as_mut_ptr() as *mut c_char, n) };
        if s != OK {
            return Err(s);
        }
        Ok(bytes)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (i32, Fmi2FmuState) {
        let mut st: Fmi2FmuState = null_mut();
        let s = unsafe {
            fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut st,
            )
        };
        (s, st)
    }

    // --- composite helpers

    // (`snapshot_bytes`: `CoSimFmu`'s, for both standards.)

    /// Every Real variable, as bits (None where fmi2GetReal is refused).
    pub fn reals_bits(&self) -> Option<Vec<u64>> {
        let (s, v) = self.get_real(&self.which.real_vrs());
        (s == OK).then(|| v.iter().map(|x| x.to_bits()).collect())
    }

    /// Everything a master can observe without changing the instance.
    /// Reals are read first: in initialization mode the MT unit's first read settles its CE at
    /// the isometric equilibrium of the inputs, which the serialized state then holds (see the
    /// hostile case reading/mtu/init/state_unchanged).
    pub fn observe(&self) -> (Option<Vec<u8>>, Option<Vec<u64>>) {
        let reals = self.reals_bits();
        (self.snapshot_bytes(), reals)
    }

    /// setupExperiment, enter and exit initialization at the default start values.
    pub fn init(&mut self) {
        assert_eq!(self.setup(0.0), OK, "{:?}", self.log());
        assert_eq!(self.enter(), OK, "{:?}", self.log());
        if self.which == Which::Leg {
            assert_eq!(self.set_real(&[self.which.input()], &[3000.0]), OK);
        }
        assert_eq!(self.exit(), OK, "{:?}", self.log());
        self.time = 0.0;
    }

    /// A short standard run from a fresh or reset instance: every Real after each step, as bits.
    pub fn standard_run(&mut self, steps: usize) -> Vec<Vec<u64>> {
        self.init();
        let mut out = vec![self.reals_bits().expect("readable")];
        for _ in 0..steps {
            assert_eq!(self.do_step(1e-3), OK, "{:?}", self.log());
            out.push(self.reals_bits().expect("readable"));
        }
        out
    }

    /// The instance works after fmi2Reset exactly like a new one.
    pub fn assert_usable_after_reset(&mut self) {
        assert_eq!(self.reset(), OK, "fmi2Reset: {:?}", self.log());
        let mine = self.standard_run(5);
        let mut fresh = Fmu::new(self.which);
        assert!(
            mine == fresh.standard_run(5),
            "after fmi2Reset the run differs from a fresh instance's"
        );
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// FMI 2.0 for the checks shared with FMI 3.0 (`state_checks`).
impl CoSimFmu for Fmu {
    const GET_FMU_STATE: &'static str = "fmi2GetFMUstate";
    const FREE_FMU_STATE: &'static str = "fmi2FreeFMUstate";

    fn new_cs(which: Which) -> Fmu {
        Fmu::new(which)
    }
    fn reals_bits(&self) -> Option<Vec<u64>> {
        Fmu::reals_bits(self)
    }
    fn step_status(&mut self, h: f64) -> i32 {
        self.do_step(h)
    }
    fn init(&mut self) {
        Fmu::init(self)
    }
    fn run_sine(&mut self, steps: usize, h: f64) -> Vec<Vec<u64>> {
        Fmu::run_sine(self, steps, h)
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn time_mut(&mut self) -> &mut f64 {
        &mut self.time
    }
    fn log(&self) -> Vec<Entry> {
        Fmu::log(self)
    }
    fn get_state(&self) -> (i32, Fmi2FmuState) {
        Fmu::get_state(self)
    }
    fn set_state(&self, st: Fmi2FmuState) -> i32 {
        Fmu::set_state(self, st)
    }
    fn free_state(&self, st: Fmi2FmuState) -> i32 {
        Fmu::free_state(self, st)
    }
    fn serialize(&self, st: Fmi2FmuState) -> Result<Vec<u8>, i32> {
        Fmu::serialize(self, st)
    }
    fn deserialize(&self, bytes: &[u8]) -> (i32, Fmi2FmuState) {
        Fmu::deserialize(self, bytes)
    }
    unsafe fn raw_get_state(&self, st: *mut Fmi2FmuState) -> i32 {
        unsafe { fmi2GetFMUstate(self.c, st) }
    }
    unsafe fn raw_free_state(&self, st: *mut Fmi2FmuState) -> i32 {
        unsafe { fmi2FreeFMUstate(self.c, st) }
    }
}

/// FNV-1a 64, the checksum of the serialized state format (src/layer/state.rs), so a test can
/// build blobs that pass the checksum and must be refused for what they hold.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Re-signs a blob after editing: replaces its last 8 bytes by the checksum of the rest.
pub fn reseal(blob: &mut [u8]) {
    let n = blob.len();
    let sum = fnv1a(&blob[..n - 8]);
    blob[n - 8..].copy_from_slice(&sum.to_le_bytes());
}

/// Where the payload of a serialized state starts (after magic, version, identifier, GUID
/// and payload length); its first byte is the instance's phase.
pub fn payload_offset(which: Which) -> usize {
    let info = which.info();
    6 + 2 + 2 + info.identifier.len() + 2 + info.guid.len() + 4
}

/// A tiny deterministic PRNG (xorshift64*), so tests need no crate for randomness.
#[derive(Clone)]
pub struct Rng(pub u64);

impl Rng {
    #[allow(clippy::should_implement_trait)] // an endless stream, not an Iterator
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub fn vr_ptr(v: &[c_uint]) -> *const c_uint {
    v.as_ptr()
}

/// A smooth input for either FMU at time t, with its derivative: a 5 Hz sine in l_MT around
/// the start length, or in F_MT around 3000 N.
pub fn sine_input(which: Which, t: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * 5.0;
    match which {
        Which::Mtu => (0.3028 + 0.01 * (w * t).sin(), 0.01 * w * (w * t).cos()),
        Which::Leg => (3000.0 + 1000.0 * (w * t).sin(), 1000.0 * w * (w * t).cos()),
    }
}

impl Fmu {
    /// Sets the sine input at the current time, steps, and records every Real after each step.
    pub fn run_sine(&mut self, steps: usize, h: f64) -> Vec<Vec<u64>> {
        let input = self.which.input();
        (0..steps)
            .map(|_| {
                let (x, dx) = sine_input(self.which, self.time);
                assert_eq!(self.set_real(&[input], &[x]), OK, "{:?}", self.log());
                assert_eq!(self.set_derivative(input, dx), OK, "{:?}", self.log());
                let s = self.do_step(h);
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

impl Fmu {
    /// From initialization mode: the input at its start value, then exit.
    pub fn init_from_initialization_mode(&mut self) {
        if self.which == Which::Leg {
            assert_eq!(self.set_real(&[self.which.input()], &[3000.0]), OK);
        }
        assert_eq!(self.exit(), OK, "{:?}", self.log());
        self.time = 0.0;
    }
}

/// An instance as `dropjump_coupling` drives it; an error is the status, logged. (A
/// wrapper, so the trait's methods do not shadow `Fmu`'s own.)
pub struct Driven<'a>(pub &'a mut Fmu);

impl Port for Driven<'_> {
    type Error = String;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.checked(self.0.set_real(&[vr], &[value]), "fmi2SetReal")
    }
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let (s, x) = self.0.get_real(&[vr]);
        self.checked(s, "fmi2GetReal").map(|()| x[0])
    }
    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.checked(
            self.0.set_derivative(vr, value),
            "fmi2SetRealInputDerivatives",
        )
    }
    fn output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        let (s, d) = self.0.output_derivative(vr);
        self.checked(s, "fmi2GetRealOutputDerivatives").map(|()| d)
    }
    fn exit_initialization(&mut self) -> Result<(), String> {
        self.checked(self.0.exit(), "fmi2ExitInitializationMode")
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, String> {
        let s = unsafe { fmi2DoStep(self.0.c, t, h, 1) };
        self.checked(s, "fmi2DoStep")?;
        self.0.time = t + h;
        Ok(None)
    }
}

impl Driven<'_> {
    fn checked(&self, status: i32, function: &str) -> Result<(), String> {
        if status <= WARNING {
            Ok(())
        } else {
            Err(format!(
                "{function}: status {status}, log {:?}",
                self.0.log()
            ))
        }
    }
}

/// The thesis' drop jump through `dropjump_coupling` (the Rust master's loop):
/// `configure` sets the muscle's parameters in initialization mode, `each` sees both at
/// every communication point. Every step must succeed.
pub fn drop_jump(steps: usize, h: f64, configure: impl Fn(&Fmu), mut each: impl FnMut(&Fmu, &Fmu)) {
    let (leg, mus) = (&mut Fmu::new(Which::Leg), &mut Fmu::new(Which::Mtu));
    for f in [&mut *leg, &mut *mus] {
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter(), OK);
    }
    configure(mus);
    let end = coupling::drop_jump(
        &mut Driven(leg),
        &mut Driven(mus),
        &crate::wiring(),
        steps,
        h,
        |_| (0.0, 0.0),
        |_, leg, mus| {
            each(leg.0, mus.0);
            Ok(())
        },
    );
    assert!(end.is_ok(), "{end:?}");
}

/// (h, energy drift, peak kinetic energy) of runs at halving steps, the second at h = 1e-4 s:
/// the drift there is within 0.5 % of the peak kinetic energy, and at least halves with h.
pub fn assert_energy_drift_converges(runs: &[(f64, f64, f64)]) {
    let (_, drift, peak) = runs[1];
    assert!(
        drift < 0.005 * peak,
        "at h = 1e-4 s the drift {drift} J is not within 0.5 % of the peak E_kin {peak} J"
    );
    for w in runs.windows(2) {
        assert!(
            w[1].1 <= 0.5 * w[0].1,
            "halving h from {} to {} s took the drift from {} to {} J",
            w[0].0,
            w[1].0,
            w[0].1,
            w[1].1
        );
    }
}

/// Brings a new co-simulation instance into a phase of the FMI 2.0 co-simulation state
/// machine: instantiated, init, step, failed, terminated or error (the hostile suites').
pub fn reach_cs(which: Which, phase: &str) -> Fmu {
    let mut f = Fmu::new(which);
    match phase {
        "instantiated" => {}
        "init" => {
            assert_eq!(f.setup(0.0), OK);
            assert_eq!(f.enter(), OK);
        }
        "step" => {
            f.init();
            assert_eq!(f.do_step(1e-3), OK);
        }
        "failed" => {
            f.init();
            assert_eq!(f.do_step(1e-3), OK);
            let s = match which {
                // l_MT extrapolated 0.5 m shorter within the step, at the fastest rate
                // accepted: below zero.
                Which::Mtu => {
                    assert_eq!(f.set_derivative(which.input(), -10.0), OK);
                    f.do_step(0.05)
                }
                // No muscle force for half a second: the ankle reaches the ground.
                Which::Leg => {
                    assert_eq!(f.set_real(&[which.input()], &[0.0]), OK);
                    f.do_step(0.5)
                }
            };
            assert_eq!(s, DISCARD, "{:?}", f.log());
        }
        "terminated" => {
            f.init();
            assert_eq!(f.do_step(1e-3), OK);
            assert_eq!(f.terminate(), OK);
        }
        "error" => {
            // Only a caught panic leads there; a state whose phase byte says "error", with a
            // valid checksum, is the one way in from outside.
            f.init();
            assert_eq!(f.do_step(1e-3), OK);
            let mut blob = f.snapshot_bytes().unwrap();
            blob[payload_offset(which)] = 7;
            reseal(&mut blob);
            let (s, st) = f.deserialize(&blob);
            assert_eq!(s, OK, "{:?}", f.log());
            assert_eq!(f.set_state(st), OK);
            f.free_state(st);
            // In the error state fmi2GetReal still answers; fmi2DoStep does not.
            assert!(f.reals_bits().is_some());
            assert_eq!(f.do_step(1e-3), ERROR);
        }
        _ => panic!("unknown phase {phase}"),
    }
    f.clear_log();
    f
}

/// The number of continuous states of the model (model exchange).
pub fn nx(w: Which) -> usize {
    w.info().states.len()
}

/// The number of event indicators of the model (model exchange).
pub fn nz(w: Which) -> usize {
    w.info().event_indicators.len()
}

/// States fmi2SetContinuousStates and fmi3SetContinuousStates must refuse: non-finite in each position, and outside the
/// model's domain.
pub fn bad_states(w: Which) -> Vec<String> {
    let mut v = Vec::new();
    for i in 0..nx(w) {
        for x in ["nan", "inf", "-inf"] {
            v.push(format!("{}={x}", state_name(w, i)));
        }
    }
    match w {
        // θ1 in (0, π) with |l_foot/l_shank · cos θ1| < 1 (Eq. 21): the knee constraint.
        Which::Leg => {
            for x in ["-0.1", "0", "3.141592653589793", "3.5", "-3", "100"] {
                v.push(format!("theta1={x}"));
            }
        }
        // λ_CE ≤ 0 is no fibre; an activation state far outside [0, 1] no activation.
        Which::Mtu => {
            for x in ["0", "-0", "-0.5", "-1e300"] {
                v.push(format!("lambda_CE={x}"));
            }
            for x in ["2", "-1"] {
                v.push(format!("activationState={x}"));
            }
        }
    }
    v
}

pub fn state_name(w: Which, i: usize) -> &'static str {
    let vr = w.info().states[i];
    w.info().variables.iter().find(|v| v.vr == vr).unwrap().name
}

/// The hostile suites' core assertion but for the reset: `refused` returns fmi2Error, logs an
/// Error naming every word (through a "%s" format) and changes nothing observable.
pub fn assert_refused_unchanged(
    f: &mut Fmu,
    words: &[&str],
    refused: impl FnOnce(&mut Fmu) -> i32,
) {
    let before = f.observe();
    f.clear_log();
    let s = refused(f);
    assert_eq!(s, ERROR, "status {s}, log {:?}", f.log());
    f.assert_logged(words);
    assert_eq!(
        f.bad_format(),
        None,
        "logger called with a format other than %s"
    );
    let after = f.observe();
    assert!(
        before == after,
        "the refused call changed the instance:\nbefore {before:?}\nafter  {after:?}"
    );
}
