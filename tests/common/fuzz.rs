//! The fuzz target: bytes decoded into a sequence of FMI 2.0 calls on up to four instances of
//! either FMU, with random value references and values (NaN, infinities, huge, tiny, negative
//! and zero among them), random step sizes and mutated serialized states.
//!
//! After every call: no panic was caught inside the FMU, the logger was only ever called with
//! the format "%s", every status is a valid fmi2Status, every fmi2Discard or fmi2Error came
//! with a message of that status, and, for an instance past
//! initialization (fmi2GetRealStatus answers), every Real it reports with fmi2OK is finite.
//! A step may well return fmi2Discard or fmi2Error: what is checked is that nothing breaks.

use super::*;
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, Ordering};

static PANICKED: AtomicBool = AtomicBool::new(false);

/// Records every panic, also those the FMU catches at its C ABI, so none goes unnoticed.
pub fn install_panic_hook() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        PANICKED.store(true, Ordering::SeqCst);
        default(info);
    }));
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
    1.5707963267948966,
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
fn kind_of(x: f64) -> u32 {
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

struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> Option<u8> {
        let b = *self.data.get(self.at)?;
        self.at += 1;
        Some(b)
    }
    fn byte(&mut self) -> u8 {
        self.u8().unwrap_or(0)
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()])
    }
    fn f64(&mut self) -> f64 {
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
    fn step(&mut self) -> f64 {
        let sel = self.byte();
        if sel < 240 {
            STEPS[sel as usize % STEPS.len()]
        } else {
            self.f64()
        }
    }
    fn done(&self) -> bool {
        self.at >= self.data.len()
    }
}

struct Slot {
    f: Fmu,
    vrs: Vec<u32>,
}

/// What one input reached, as (model, operation, status, past initialization, detail), the
/// detail being the value reference and the kind of value set, or the kind of step size: the fuzzer keeps inputs
/// that reach new ones.
pub type Coverage = BTreeSet<(u8, u8, i32, bool, u32)>;

/// Runs one input. Err describes the first broken property.
pub fn run(data: &[u8], coverage: &mut Coverage) -> Result<(), String> {
    let mut b = Bytes { data, at: 0 };
    let mut slots: Vec<Option<Slot>> = (0..4).map(|_| None).collect();
    let mut states: Vec<Fmi2FmuState> = Vec::new();
    let mut n_calls = 0;
    let result = (|| {
        while !b.done() && n_calls < 2000 {
            n_calls += 1;
            let op = b.byte() % 21;
            let k = b.byte() as usize % slots.len();
            if op == 1 && slots[k].is_some() {
                slots[k] = None;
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
                let f = Fmu::new(which);
                slots[k] = Some(Slot {
                    vrs: which.real_vrs(),
                    f,
                });
                coverage.insert((which as u8, 0, 0, false, 0));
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
            let running = check(f, op, status)?;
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

/// The properties after one call; Ok(true) if the instance is past initialization.
fn check(f: &mut Fmu, op: u8, status: i32) -> Result<bool, String> {
    if let Some(format) = f.bad_format() {
        return Err(format!("logger called with format {format:?}"));
    }
    if PANICKED.swap(false, Ordering::SeqCst) {
        return Err(format!("op {op}: a panic"));
    }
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
