//! The fuzz target: bytes decoded into a sequence of FMI 2.0 calls on up to four instances of
//! either FMU, with random value references and values (NaN, infinities, huge, tiny, negative
//! and zero among them), random step sizes and mutated serialized states.
//!
//! After every call: no panic was caught inside the FMU, the logger was only ever called with
//! the format "%s", every status is a valid fmi2Status, every fmi2Discard or fmi2Error came
//! with a message of that status, and, for an instance past
//! initialization (fmi2GetRealStatus answers), every Real it reports with fmi2OK is finite.
//! A step may well return fmi2Discard or fmi2Error: what is checked is that nothing breaks.

use crate::*;
use dropjump_fmu::ffi::fmi2::*;
use std::cell::Cell;
use std::collections::BTreeSet;

thread_local! {
    /// A panic happened on this thread (the FMU runs a call on its caller's thread).
    static PANICKED: Cell<bool> = const { Cell::new(false) };
}

/// Records every panic, also those the FMU catches at its C ABI, so none goes unnoticed.
pub fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        PANICKED.with(|p| p.set(true));
        default(info);
    }));
}

/// Err if a panic happened since the last check (also one the FMU caught at its C ABI).
pub(crate) fn check_panics(op: u8) -> Result<(), String> {
    if PANICKED.with(|p| p.replace(false)) {
        return Err(format!("op {op}: a panic"));
    }
    Ok(())
}

/// Values the decoder prefers: edges of every kind, and the models' own scales.
const INTERESTING: [f64; 32] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1.0,
    -1.0,
    1e-9,
    1e-300,
    5e-324,
    1e300,
    -1e300,
    f64::MAX,
    f64::MIN_POSITIVE,
    0.5,
    2.0,
    0.3028,
    0.25,
    0.2501,
    0.32,
    0.4,
    1e-6,
    3000.0,
    -3000.0,
    1e5,
    7000.0,
    0.08,
    0.22,
    0.9424777960769379,
    std::f64::consts::FRAC_PI_2,
    1e-4,
    1e-3,
];

const STEPS: [f64; 12] = [
    1e-9,
    1e-6,
    1e-4,
    1e-3,
    1e-2,
    0.1,
    1.0,
    0.0,
    -1e-3,
    f64::NAN,
    f64::INFINITY,
    5e-324,
];

/// A value's kind: NaN, ±infinite, zero, negative, tiny, huge, ordinary.
pub(crate) fn kind_of(x: f64) -> u32 {
    match x {
        x if x.is_nan() => 0,
        x if x.is_infinite() => 1,
        0.0 => 2,
        x if x < 0.0 => 3,
        x if x < 1e-6 => 4,
        x if x > 1e6 => 5,
        _ => 6,
    }
}

/// The input, read a byte at a time (zeros past its end).
pub(crate) struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Bytes { data, at: 0 }
    }
    pub(crate) fn u8(&mut self) -> Option<u8> {
        let b = *self.data.get(self.at)?;
        self.at += 1;
        Some(b)
    }
    pub(crate) fn byte(&mut self) -> u8 {
        self.u8().unwrap_or(0)
    }
    pub(crate) fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()])
    }
    pub(crate) fn f64(&mut self) -> f64 {
        let sel = self.byte();
        match sel {
            0..=127 => INTERESTING[sel as usize % INTERESTING.len()],
            128..=191 => {
                // A value near a scale: ± (1 + k/64) · 10^e
                let k = self.byte();
                let e = (self.byte() % 24) as i32 - 12;
                let sign = if k & 1 == 0 { 1.0 } else { -1.0 };
                sign * (1.0 + (k >> 1) as f64 / 64.0) * 10f64.powi(e)
            }
            _ => f64::from_le_bytes(std::array::from_fn(|_| self.byte())),
        }
    }
    pub(crate) fn step(&mut self) -> f64 {
        let sel = self.byte();
        if sel < 240 {
            STEPS[sel as usize % STEPS.len()]
        } else {
            self.f64()
        }
    }
    pub(crate) fn done(&self) -> bool {
        self.at >= self.data.len()
    }
}

struct Slot {
    f: Fmu,
    vrs: Vec<u32>,
    /// A model-exchange instance.
    me: bool,
    /// Model exchange: known to be past initialization (set by an accepted
    /// fmi2ExitInitializationMode, cleared by fmi2Reset and fmi2SetFMUstate, which may restore
    /// an earlier phase). Before it, outputs show a start that may not exist yet.
    initialized: bool,
}

/// What one input reached, as (model, operation, status, past initialization, detail), the
/// detail being the value reference and the kind of value set, or the kind of step size: the fuzzer keeps inputs
/// that reach new ones.
pub type Coverage = BTreeSet<(u8, u8, i32, bool, u32)>;

/// Which FMI 2.0 instances an input makes: both interface types (what `examples/fuzz_calls.rs`
/// and the committed corpus in fuzz/corpus use), or only co-simulation or only model
/// exchange (the cargo-fuzz targets fmi2_cs and fmi2_me, which also call stale and made-up
/// handles).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Mixed,
    Cs,
    Me,
}

/// Runs one input with both interface types ([`Mode::Mixed`]). Err describes the first
/// broken property.
pub fn run(data: &[u8], coverage: &mut Coverage) -> Result<(), String> {
    run_mode(data, coverage, Mode::Mixed)
}

/// How many calls an input makes of a stale or made-up handle: each is refused with an error
/// and nothing is read behind it (FMU states of live instances are passed along).
pub(crate) const STALE_OPS: u8 = 10;

fn stale_call2(b: &mut Bytes, bad: Fmi2Component, states: &[Fmi2FmuState]) -> Result<(), String> {
    let op = b.byte() % STALE_OPS;
    let vr = [b.byte() as u32 % 40];
    let mut x = [0.0f64];
    let mut st: Fmi2FmuState = states.first().copied().unwrap_or(std::ptr::null_mut());
    let mut size = 0usize;
    let status = unsafe {
        match op {
            0 => fmi2GetReal(bad, vr.as_ptr(), 1, x.as_mut_ptr()),
            1 => fmi2SetReal(bad, vr.as_ptr(), 1, x.as_ptr()),
            2 => fmi2DoStep(bad, 0.0, 1e-3, 1),
            3 => fmi2EnterInitializationMode(bad),
            4 => fmi2Reset(bad),
            5 => fmi2GetFMUstate(bad, &mut st),
            6 => fmi2SetFMUstate(bad, st),
            7 => fmi2SerializedFMUstateSize(bad, st, &mut size),
            8 => fmi2SetTime(bad, 0.5),
            _ => {
                // Nothing to return, nothing to free: the handle stays refused after it.
                fmi2FreeInstance(bad);
                fmi2Terminate(bad)
            }
        }
    };
    if status != ERROR {
        return Err(format!("stale handle {bad:?}: call {op} returned {status}"));
    }
    Ok(())
}

/// A handle no instance has: stale (freed), made up, or an FMI 3.0 instance's.
fn bad_handle(b: &mut Bytes, freed: &[usize], fmi3: &mut Option<crate::fmi3::Fmu3>) -> usize {
    match b.byte() % 4 {
        0 | 1 if !freed.is_empty() => freed[b.byte() as usize % freed.len()],
        2 => {
            let f = fmi3
                .get_or_insert_with(|| crate::fmi3::Fmu3::new(Which::Mtu, crate::fmi3::Iface::Cs));
            f.c as usize
        }
        _ => {
            // (generation << 32) | (slot + 1), as the registry makes them, or anything.
            let lo = b.u32() as usize;
            let hi = b.byte() as usize;
            (hi << 32) | lo
        }
    }
}

/// Runs one input. Err describes the first broken property.
pub fn run_mode(data: &[u8], coverage: &mut Coverage, mode: Mode) -> Result<(), String> {
    let mut b = Bytes { data, at: 0 };
    let mut freed: Vec<usize> = Vec::new();
    let mut fmi3_instance: Option<crate::fmi3::Fmu3> = None;
    let mut slots: Vec<Option<Slot>> = (0..4).map(|_| None).collect();
    let mut states: Vec<Fmi2FmuState> = Vec::new();
    let mut n_calls = 0;
    let result = (|| {
        while !b.done() && n_calls < 2000 {
            n_calls += 1;
            let op = b.byte() % if mode == Mode::Mixed { 25 } else { 26 };
            let k = b.byte() as usize % slots.len();
            if op == 25 {
                let mut bad = bad_handle(&mut b, &freed, &mut fmi3_instance);
                if slots.iter().flatten().any(|s| s.f.c as usize == bad) {
                    bad = 0; // made up, but live: NULL instead
                }
                stale_call2(&mut b, bad as Fmi2Component, &states)?;
                check_panics(op)?;
                coverage.insert((9, op, ERROR, false, 0));
                continue;
            }
            if op == 1 && slots[k].is_some() {
                if let Some(s) = slots[k].take() {
                    if freed.len() < 8 {
                        freed.push(s.f.c as usize);
                    }
                }
                continue;
            }
            if slots[k].is_none() || op == 0 {
                // Instantiate: either GUID, now and then a wrong one.
                let which = BOTH[b.byte() as usize % 2];
                if b.byte() == 255 {
                    let bad = instantiate_raw(Some("fuzz"), 1, Some("{wrong}"), None);
                    if !bad.is_null() {
                        return Err("instantiate accepted a wrong GUID".into());
                    }
                }
                // A quarter of the instances for model exchange.
                let me = match mode {
                    Mode::Mixed => b.byte().is_multiple_of(4),
                    Mode::Cs => false,
                    Mode::Me => true,
                };
                let f = Fmu::new_of_type(which, if me { 0 } else { 1 });
                if let Some(old) = slots[k].take() {
                    if freed.len() < 8 {
                        freed.push(old.f.c as usize);
                    }
                }
                slots[k] = Some(Slot {
                    vrs: which.real_vrs(),
                    f,
                    me,
                    initialized: false,
                });
                coverage.insert((which as u8, 0, me as i32, false, 0));
                continue;
            }
            let slot = slots[k].as_mut().unwrap();
            let vrs = &slot.vrs;
            let f = &mut slot.f;
            let c = f.c;
            let vr = |b: &mut Bytes| {
                let s = b.byte();
                if s < 240 {
                    vrs[s as usize % vrs.len()]
                } else {
                    b.u32()
                }
            };
            let n = (b.byte() % 4) as usize;
            let mut detail = 0u32;
            // What a refusal must leave as it was (calls that only set or read values).
            let before = REFUSAL_KEEPS.contains(&op).then(|| f.observe());
            f.clear_log();
            let status = unsafe {
                match op {
                    2 => fmi2SetupExperiment(
                        c,
                        b.byte() as i32 & 1,
                        b.f64(),
                        b.f64(),
                        b.byte() as i32 & 1,
                        b.f64(),
                    ),
                    3 => fmi2EnterInitializationMode(c),
                    4 => fmi2ExitInitializationMode(c),
                    5 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let x: Vec<f64> = (0..n).map(|_| b.f64()).collect();
                        if n > 0 {
                            detail = v[0].min(1000) * 8 + kind_of(x[0]);
                        }
                        fmi2SetReal(c, v.as_ptr(), n, x.as_ptr())
                    }
                    6 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let mut x = vec![0.0; n];
                        fmi2GetReal(c, v.as_ptr(), n, x.as_mut_ptr())
                    }
                    7 => {
                        let v: Vec<u32> = (0..n).map(|_| (b.byte() % 34) as u32).collect();
                        let x: Vec<i32> = (0..n).map(|_| b.byte() as i8 as i32).collect();
                        if b.byte() & 1 == 0 {
                            fmi2SetInteger(c, v.as_ptr(), n, x.as_ptr())
                        } else {
                            let mut y = vec![0; n];
                            fmi2GetInteger(c, v.as_ptr(), n, y.as_mut_ptr())
                        }
                    }
                    8 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let mut x = vec![0; n];
                        let mut s = vec![std::ptr::null(); n];
                        match b.byte() % 4 {
                            0 => fmi2SetBoolean(c, v.as_ptr(), n, x.as_ptr()),
                            1 => fmi2GetBoolean(c, v.as_ptr(), n, x.as_mut_ptr()),
                            2 => fmi2SetString(c, v.as_ptr(), n, s.as_ptr()),
                            _ => fmi2GetString(c, v.as_ptr(), n, s.as_mut_ptr()),
                        }
                    }
                    9 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let order: Vec<i32> = (0..n).map(|_| (b.byte() % 3) as i32).collect();
                        let x: Vec<f64> = (0..n).map(|_| b.f64()).collect();
                        fmi2SetRealInputDerivatives(c, v.as_ptr(), n, order.as_ptr(), x.as_ptr())
                    }
                    10 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let order: Vec<i32> = (0..n).map(|_| (b.byte() % 3) as i32).collect();
                        let mut x = vec![0.0; n];
                        fmi2GetRealOutputDerivatives(
                            c,
                            v.as_ptr(),
                            n,
                            order.as_ptr(),
                            x.as_mut_ptr(),
                        )
                    }
                    11 | 12 => {
                        // Mostly at the current time, as a master would.
                        let t = if b.byte() < 230 { f.time } else { b.f64() };
                        let h = b.step();
                        detail = kind_of(h) + 8 * (t == f.time) as u32;
                        fmi2DoStep(c, t, h, 1)
                    }
                    13 => {
                        let mut st = std::ptr::null_mut();
                        let s = fmi2GetFMUstate(c, &mut st);
                        if s == OK && states.len() < 8 {
                            states.push(st);
                        } else if s == OK {
                            fmi2FreeFMUstate(c, &mut st);
                        }
                        s
                    }
                    14 if !states.is_empty() => {
                        // Possibly another instance's, possibly the other model's.
                        let st = states[b.byte() as usize % states.len()];
                        fmi2SetFMUstate(c, st)
                    }
                    15 if !states.is_empty() => {
                        let i = b.byte() as usize % states.len();
                        let mut st = states.swap_remove(i);
                        fmi2FreeFMUstate(c, &mut st)
                    }
                    16 if !states.is_empty() => {
                        let st = states[b.byte() as usize % states.len()];
                        match f.serialize(st) {
                            Err(s) => s,
                            Ok(mut blob) => {
                                for _ in 0..b.byte() % 4 {
                                    let at = b.byte() as usize % blob.len();
                                    blob[at] ^= b.byte();
                                }
                                if b.byte() < 32 {
                                    blob.truncate(b.byte() as usize % blob.len());
                                }
                                let (s, st) = f.deserialize(&blob);
                                if s == OK && states.len() < 8 {
                                    states.push(st);
                                } else if s == OK {
                                    f.free_state(st);
                                }
                                s
                            }
                        }
                    }
                    17 => f.reset(),
                    18 => fmi2Terminate(c),
                    // Model exchange (refused in co-simulation instances).
                    20 => {
                        let t = if b.byte() < 200 {
                            f.time + 1e-4 * b.byte() as f64
                        } else {
                            b.f64()
                        };
                        let s = fmi2SetTime(c, t);
                        if s == OK {
                            f.time = t;
                        }
                        s
                    }
                    21 => {
                        // Mostly the state perturbed, sometimes anything, sometimes too few.
                        let nx = f.which.info().states.len();
                        let m = if b.byte() < 240 { nx } else { n };
                        let mut x = vec![0.0; nx.max(m)];
                        fmi2GetContinuousStates(c, x.as_mut_ptr(), nx);
                        for v in x.iter_mut() {
                            *v = if b.byte() < 200 {
                                *v * (1.0 + 1e-3 * (b.byte() as f64 - 128.0) / 128.0)
                            } else {
                                b.f64()
                            };
                        }
                        detail = (m == nx) as u32 * 8 + kind_of(x[0]);
                        fmi2SetContinuousStates(c, x.as_ptr(), m)
                    }
                    22 => {
                        let info = f.which.info();
                        let (nx, nz) = (info.states.len(), info.event_indicators.len());
                        let which = b.byte() % 4;
                        let right = if which == 1 { nz } else { nx };
                        let m = if b.byte() < 240 { right } else { n };
                        let mut x = vec![0.0; m.max(1)];
                        detail = which as u32 * 2 + (m == right) as u32;
                        let s = match which {
                            0 => fmi2GetDerivatives(c, x.as_mut_ptr(), m),
                            1 => fmi2GetEventIndicators(c, x.as_mut_ptr(), m),
                            2 => fmi2GetContinuousStates(c, x.as_mut_ptr(), m),
                            _ => fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), m),
                        };
                        if s == OK {
                            if let Some(bad) = x[..m].iter().find(|v| !v.is_finite()) {
                                return Err(format!("op 22/{which} returned OK with {bad}"));
                            }
                        }
                        s
                    }
                    23 => match b.byte() % 4 {
                        0 => fmi2EnterEventMode(c),
                        1 => {
                            let mut info = EventInfo::default();
                            fmi2NewDiscreteStates(c, &mut info)
                        }
                        2 => fmi2EnterContinuousTimeMode(c),
                        _ => {
                            let (mut enter, mut terminate) = (0, 0);
                            fmi2CompletedIntegratorStep(c, 1, &mut enter, &mut terminate)
                        }
                    },
                    19 => {
                        let cats = [
                            c"logAll".as_ptr(),
                            c"logStatusError".as_ptr(),
                            c"nonsense".as_ptr(),
                        ];
                        let n = b.byte() as usize % 4;
                        fmi2SetDebugLogging(c, b.byte() as i32 & 1, n, cats.as_ptr())
                    }
                    _ => {
                        let mut x = 0.0;
                        let mut y = 0;
                        match b.byte() % 3 {
                            0 => fmi2GetRealStatus(c, (b.byte() % 5) as i32, &mut x),
                            1 => fmi2GetBooleanStatus(c, (b.byte() % 5) as i32, &mut y),
                            _ => fmi2CancelStep(c),
                        }
                    }
                }
            };
            if !(0..=4).contains(&status) {
                return Err(format!("op {op} returned status {status}"));
            }
            if let (Some(before), ERROR) = (before, status) {
                let after = f.observe();
                if before != after {
                    return Err(format!(
                        "op {op} was refused and changed the instance: {:?}",
                        f.log()
                    ));
                }
            }
            if slot.me && status <= WARNING {
                match op {
                    4 => slot.initialized = true,
                    14 | 17 => slot.initialized = false,
                    _ => {}
                }
            }
            let running = check(f, op, status, slot.me.then_some(slot.initialized))?;
            coverage.insert((f.which as u8, op, status, running, detail));
        }
        Ok(())
    })();
    // Free what is left; states with any live instance (states do not belong to one).
    let mut any = slots.iter().flatten().next().map(|s| s.f.c);
    let spare = any.is_none().then(|| Fmu::new(Which::Mtu));
    if let Some(s) = &spare {
        any = Some(s.c);
    }
    for mut st in states {
        unsafe { fmi2FreeFMUstate(any.unwrap(), &mut st) };
    }
    result
}

/// The FMI 2.0 calls (by op) whose refusal must leave the instance unchanged: sets and gets
/// of values and derivatives, the state setter, the experiment and the logging categories.
const REFUSAL_KEEPS: [u8; 9] = [2, 5, 6, 7, 8, 9, 10, 14, 19];

/// The properties after one call; Ok(true) if the instance is past initialization.
/// `model_exchange`: Some(whether initialized) for a model-exchange instance.
fn check(f: &mut Fmu, op: u8, status: i32, model_exchange: Option<bool>) -> Result<bool, String> {
    if let Some(format) = f.bad_format() {
        return Err(format!("logger called with format {format:?}"));
    }
    check_panics(op)?;
    let log = f.log();
    if let Some((_, _, m)) = log.iter().find(|(_, _, m)| m.contains("caught panic")) {
        return Err(format!("op {op}: a panic inside the FMU: {m}"));
    }
    // Every refusal says why, with its own status.
    if status >= DISCARD && !log.iter().any(|(s, _, _)| *s == status) {
        return Err(format!(
            "op {op} returned {status} and logged nothing with it: {log:?}"
        ));
    }
    f.clear_log();
    if let Some(initialized) = model_exchange {
        // Model exchange: once initialized, the outputs are finite whenever they can be read.
        if !initialized {
            return Ok(false);
        }
        let vars = f.which.reals();
        let (s, v) = f.get_real(&f.which.real_vrs());
        f.clear_log();
        if s == OK {
            if let Some((var, x)) = vars.iter().zip(&v).find(|(_, x)| !x.is_finite()) {
                return Err(format!(
                    "op {op} returned {status}, then {} = {x}",
                    var.name
                ));
            }
        }
        return Ok(s == OK);
    }
    // Past initialization? fmi2GetRealStatus answers exactly then, with the time.
    let mut t = 0.0;
    if unsafe { fmi2GetRealStatus(f.c, 2, &mut t) } != OK {
        f.clear_log();
        return Ok(false);
    }
    f.time = t;
    if status > WARNING {
        return Ok(true);
    }
    let vars = f.which.reals();
    let (s, v) = f.get_real(&f.which.real_vrs());
    if s == OK {
        if let Some((var, x)) = vars.iter().zip(&v).find(|(_, x)| !x.is_finite()) {
            return Err(format!(
                "op {op} returned {status}, then {} = {x} at t = {t}",
                var.name
            ));
        }
    }
    f.clear_log();
    Ok(true)
}
