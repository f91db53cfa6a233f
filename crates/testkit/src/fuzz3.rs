//! The FMI 3.0 fuzz decoder: bytes decoded into a sequence of FMI 3.0 calls on up to four
//! co-simulation or model-exchange instances of either FMU (the cargo-fuzz targets fmi3_cs and
//! fmi3_me), with the value decoding of `fuzz` (NaN, infinities, huge, tiny), wrong counts,
//! NULL arrays, stale, made-up and FMI 2.0 handles, mutated serialized states.
//!
//! After every call, as for FMI 2.0: no panic anywhere (also none the FMU caught), every status
//! a valid fmi3Status, every fmi3Discard or fmi3Error logged with its status while the
//! instance logs, a refused set or get leaves the instance as it was, and once the instance is
//! past initialization every Float64 it reports with fmi3OK is finite.

use crate::fmi3::{Fmu3, Iface};
use crate::fuzz::{check_panics, kind_of, Bytes, Coverage};
use crate::{Which, BOTH, DISCARD, ERROR, OK, WARNING};
use dropjump_fmu::ffi::fmi3::*;
use std::ptr::{null, null_mut};

struct Slot {
    f: Fmu3,
    vrs: Vec<u32>,
    /// fmi3SetDebugLogging turned logging off: refusals are not logged.
    quiet: bool,
    /// Model exchange: past an accepted fmi3ExitInitializationMode (cleared by a reset or a
    /// restored state).
    initialized: bool,
}

/// Array arguments as a master may get them wrong: the right length, NULL, or a count that
/// is off.
fn count(b: &mut Bytes, right: usize) -> usize {
    match b.byte() {
        0..=223 => right,
        224..=239 => right + 1,
        240..=247 => right.saturating_sub(1),
        _ => b.byte() as usize,
    }
}

fn stale_call3(b: &mut Bytes, bad: Fmi3Instance, states: &[Fmi3FmuState]) -> Result<u8, String> {
    let op = b.byte() % 10;
    let vr = [b.byte() as u32 % 40];
    let mut x = [0.0f64];
    let mut st: Fmi3FmuState = states.first().copied().unwrap_or(null_mut());
    let (mut e, mut t, mut r, mut last) = (0u8, 0u8, 0u8, 0.0);
    let mut size = 0usize;
    let status = unsafe {
        match op {
            0 => fmi3GetFloat64(bad, vr.as_ptr(), 1, x.as_mut_ptr(), 1),
            1 => fmi3SetFloat64(bad, vr.as_ptr(), 1, x.as_ptr(), 1),
            2 => fmi3DoStep(bad, 0.0, 1e-3, 1, &mut e, &mut t, &mut r, &mut last),
            3 => fmi3EnterInitializationMode(bad, 0, 0.0, 0.0, 0, 0.0),
            4 => fmi3Reset(bad),
            5 => fmi3GetFMUState(bad, &mut st),
            6 => fmi3SetFMUState(bad, st),
            7 => fmi3SerializedFMUStateSize(bad, st, &mut size),
            8 => fmi3SetTime(bad, 0.5),
            _ => {
                fmi3FreeInstance(bad);
                fmi3Terminate(bad)
            }
        }
    };
    if status != ERROR {
        return Err(format!("bad handle {bad:?}: call {op} returned {status}"));
    }
    Ok(op)
}

/// The ops whose refusal must leave the instance unchanged (sets and gets of values,
/// derivatives, the state setter, the logging categories, the counts).
const REFUSAL_KEEPS: [u8; 9] = [5, 6, 7, 8, 9, 14, 19, 24, 25];

/// Runs one input on FMI 3.0 instances of `iface`. Err describes the first broken property.
pub fn run3(data: &[u8], coverage: &mut Coverage, iface: Iface) -> Result<(), String> {
    let mut b = Bytes::new(data);
    let mut slots: Vec<Option<Slot>> = (0..4).map(|_| None).collect();
    let mut states: Vec<Fmi3FmuState> = Vec::new();
    let mut freed: Vec<usize> = Vec::new();
    let mut fmi2_instance: Option<crate::Fmu> = None;
    let me = iface == Iface::Me;
    let mut n_calls = 0;
    let result = (|| {
        while !b.done() && n_calls < 2000 {
            n_calls += 1;
            let op = b.byte() % 28;
            let k = b.byte() as usize % slots.len();
            if op == 27 {
                // A handle no FMI 3.0 instance has: freed, made up, an FMI 2.0 instance's.
                let mut bad = match b.byte() % 4 {
                    0 | 1 if !freed.is_empty() => freed[b.byte() as usize % freed.len()],
                    2 => {
                        fmi2_instance
                            .get_or_insert_with(|| crate::Fmu::new(Which::Leg))
                            .c as usize
                    }
                    _ => ((b.byte() as usize) << 32) | b.u32() as usize,
                };
                if slots.iter().flatten().any(|s| s.f.c as usize == bad) {
                    bad = 0;
                }
                let call = stale_call3(&mut b, bad as Fmi3Instance, &states)?;
                check_panics(op)?;
                coverage.insert((9, op, ERROR, false, call as u32));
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
                let which = BOTH[b.byte() as usize % 2];
                match b.byte() {
                    255 => {
                        let bad = crate::fmi3::instantiate3(iface, Some("x"), Some("{0}"), None);
                        if !bad.is_null() {
                            return Err("instantiate accepted a wrong token".into());
                        }
                    }
                    254 => {
                        let bad =
                            crate::fmi3::instantiate3(iface, None, Some(which.info().guid), None);
                        if !bad.is_null() {
                            return Err("instantiate accepted a NULL name".into());
                        }
                    }
                    _ => {}
                }
                let f = Fmu3::new(which, iface);
                if let Some(old) = slots[k].take() {
                    if freed.len() < 8 {
                        freed.push(old.f.c as usize);
                    }
                }
                slots[k] = Some(Slot {
                    vrs: which.real_vrs(),
                    f,
                    quiet: false,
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
            let before = REFUSAL_KEEPS.contains(&op).then(|| f.observe());
            f.clear_log();
            let status = unsafe {
                match op {
                    2 => {
                        let start = if b.byte() < 200 { 0.0 } else { b.f64() };
                        fmi3EnterInitializationMode(
                            c,
                            b.byte() & 1,
                            b.f64(),
                            start,
                            b.byte() & 1,
                            b.f64(),
                        )
                    }
                    3 => fmi3ExitInitializationMode(c),
                    4 => match b.byte() % 4 {
                        0 => fmi3EnterConfigurationMode(c),
                        1 => fmi3ExitConfigurationMode(c),
                        2 => fmi3EnterStepMode(c),
                        _ => fmi3EvaluateDiscreteStates(c),
                    },
                    5 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let m = count(&mut b, n);
                        let x: Vec<f64> = (0..m.max(n)).map(|_| b.f64()).collect();
                        if n > 0 {
                            detail = v[0].min(1000) * 8 + kind_of(x[0]);
                        }
                        let p = if b.byte() == 0 { null() } else { x.as_ptr() };
                        fmi3SetFloat64(c, v.as_ptr(), n, p, m)
                    }
                    6 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let m = count(&mut b, n);
                        let mut x = vec![0.0; m.max(n)];
                        fmi3GetFloat64(c, v.as_ptr(), n, x.as_mut_ptr(), m)
                    }
                    7 => {
                        let v: Vec<u32> = (0..n).map(|_| (b.byte() % 40) as u32).collect();
                        let m = count(&mut b, n);
                        let x32: Vec<i32> = (0..m.max(n)).map(|_| b.byte() as i8 as i32).collect();
                        let x64: Vec<i64> = x32.iter().map(|&x| x as i64).collect();
                        let mut y32 = vec![0i32; m.max(n)];
                        let mut y64 = vec![0i64; m.max(n)];
                        let mut y8 = vec![0u8; m.max(n)];
                        match b.byte() % 6 {
                            0 => fmi3SetInt32(c, v.as_ptr(), n, x32.as_ptr(), m),
                            1 => fmi3GetInt32(c, v.as_ptr(), n, y32.as_mut_ptr(), m),
                            2 => fmi3SetInt64(c, v.as_ptr(), n, x64.as_ptr(), m),
                            3 => fmi3GetInt64(c, v.as_ptr(), n, y64.as_mut_ptr(), m),
                            4 => fmi3GetUInt8(c, v.as_ptr(), n, y8.as_mut_ptr(), m),
                            _ => fmi3SetUInt8(c, v.as_ptr(), n, y8.as_ptr(), m),
                        }
                    }
                    8 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let m = count(&mut b, n);
                        let mut x = vec![b.byte() & 1; m.max(n)];
                        let mut s = vec![null(); m.max(n)];
                        let mut f32s = vec![0f32; m.max(n)];
                        match b.byte() % 6 {
                            0 => fmi3SetBoolean(c, v.as_ptr(), n, x.as_ptr(), m),
                            1 => fmi3GetBoolean(c, v.as_ptr(), n, x.as_mut_ptr(), m),
                            2 => fmi3SetString(c, v.as_ptr(), n, s.as_ptr(), m),
                            3 => fmi3GetString(c, v.as_ptr(), n, s.as_mut_ptr(), m),
                            4 => fmi3GetFloat32(c, v.as_ptr(), n, f32s.as_mut_ptr(), m),
                            _ => fmi3SetFloat32(c, v.as_ptr(), n, f32s.as_ptr(), m),
                        }
                    }
                    9 => {
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let order: Vec<i32> = (0..n).map(|_| (b.byte() % 3) as i32).collect();
                        let m = count(&mut b, n);
                        let mut x = vec![0.0; m.max(n)];
                        let s = fmi3GetOutputDerivatives(
                            c,
                            v.as_ptr(),
                            n,
                            order.as_ptr(),
                            x.as_mut_ptr(),
                            m,
                        );
                        if s == OK {
                            if let Some(bad) = x[..n].iter().find(|v| !v.is_finite()) {
                                return Err(format!("GetOutputDerivatives: OK with {bad}"));
                            }
                        }
                        s
                    }
                    10..=12 => {
                        let t = if b.byte() < 230 { f.time } else { b.f64() };
                        let h = b.step();
                        detail = kind_of(h) + 8 * (t == f.time) as u32;
                        let (mut e, mut term, mut early, mut last) = (7u8, 7u8, 7u8, f64::NAN);
                        let s = if b.byte() == 0 {
                            fmi3DoStep(c, t, h, 1, null_mut(), &mut term, &mut early, &mut last)
                        } else {
                            fmi3DoStep(c, t, h, 1, &mut e, &mut term, &mut early, &mut last)
                        };
                        if s <= WARNING {
                            f.time = t + h;
                            if !last.is_finite() {
                                return Err(format!("DoStep {s}: lastSuccessfulTime {last}"));
                            }
                        }
                        s
                    }
                    13 => {
                        let mut st = null_mut();
                        let s = fmi3GetFMUState(c, &mut st);
                        if s == OK && states.len() < 8 {
                            states.push(st);
                        } else if s == OK {
                            fmi3FreeFMUState(c, &mut st);
                        }
                        s
                    }
                    14 if !states.is_empty() => {
                        let st = states[b.byte() as usize % states.len()];
                        fmi3SetFMUState(c, st)
                    }
                    15 if !states.is_empty() => {
                        let i = b.byte() as usize % states.len();
                        let mut st = states.swap_remove(i);
                        fmi3FreeFMUState(c, &mut st)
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
                                if b.byte() < 64 && blob.len() > 8 {
                                    crate::reseal(&mut blob);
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
                    18 => fmi3Terminate(c),
                    19 => {
                        let cats = [
                            c"logAll".as_ptr(),
                            c"logStatusError".as_ptr(),
                            c"nonsense".as_ptr(),
                            null(),
                        ];
                        let n = b.byte() as usize % 5;
                        let on = b.byte().is_multiple_of(8) as u8 ^ 1;
                        let s = fmi3SetDebugLogging(c, on, n, cats.as_ptr());
                        if s == OK && on == 0 {
                            slot.quiet = true;
                        }
                        s
                    }
                    20 => {
                        let t = if b.byte() < 200 {
                            f.time + 1e-4 * b.byte() as f64
                        } else {
                            b.f64()
                        };
                        let s = fmi3SetTime(c, t);
                        if s == OK {
                            f.time = t;
                        }
                        s
                    }
                    21 => {
                        let nx = crate::nx(f.which);
                        let m = count(&mut b, nx);
                        let mut x = vec![0.0; nx.max(m)];
                        fmi3GetContinuousStates(c, x.as_mut_ptr(), nx);
                        for v in x.iter_mut() {
                            *v = if b.byte() < 200 {
                                *v * (1.0 + 1e-3 * (b.byte() as f64 - 128.0) / 128.0)
                            } else {
                                b.f64()
                            };
                        }
                        detail = (m == nx) as u32 * 8 + kind_of(x[0]);
                        fmi3SetContinuousStates(c, x.as_ptr(), m)
                    }
                    22 => {
                        let (nx, nz) = (crate::nx(f.which), crate::nz(f.which));
                        let which = b.byte() % 4;
                        let right = if which == 1 { nz } else { nx };
                        let m = count(&mut b, right);
                        let mut x = vec![0.0; m.max(1)];
                        detail = which as u32 * 2 + (m == right) as u32;
                        let s = match which {
                            0 => fmi3GetContinuousStateDerivatives(c, x.as_mut_ptr(), m),
                            1 => fmi3GetEventIndicators(c, x.as_mut_ptr(), m),
                            2 => fmi3GetContinuousStates(c, x.as_mut_ptr(), m),
                            _ => fmi3GetNominalsOfContinuousStates(c, x.as_mut_ptr(), m),
                        };
                        if s == OK {
                            if let Some(bad) = x[..m].iter().find(|v| !v.is_finite()) {
                                return Err(format!("op 22/{which} returned OK with {bad}"));
                            }
                        }
                        s
                    }
                    23 => match b.byte() % 4 {
                        0 => fmi3EnterEventMode(c),
                        1 => {
                            let mut o = [7u8; 5];
                            let mut next = 0.0;
                            let [a, bb, cc, d, e] = &mut o;
                            fmi3UpdateDiscreteStates(c, a, bb, cc, d, e, &mut next)
                        }
                        2 => fmi3EnterContinuousTimeMode(c),
                        _ => {
                            let (mut enter, mut term) = (7u8, 7u8);
                            if b.byte() == 0 {
                                fmi3CompletedIntegratorStep(c, 1, null_mut(), &mut term)
                            } else {
                                fmi3CompletedIntegratorStep(c, 1, &mut enter, &mut term)
                            }
                        }
                    },
                    24 => {
                        let mut m = usize::MAX;
                        let s = if b.byte() & 1 == 0 {
                            fmi3GetNumberOfContinuousStates(c, &mut m)
                        } else {
                            fmi3GetNumberOfEventIndicators(c, &mut m)
                        };
                        if s == OK && m > 64 {
                            return Err(format!("a count of {m}"));
                        }
                        s
                    }
                    25 => {
                        // Directional derivatives of any value references, and clocks (refused: none here).
                        let v: Vec<u32> = (0..n).map(|_| vr(&mut b)).collect();
                        let mut x = vec![0.0; n.max(1)];
                        let mut q = vec![0i32; n.max(1)];
                        match b.byte() % 3 {
                            0 => fmi3GetDirectionalDerivative(
                                c,
                                v.as_ptr(),
                                n,
                                v.as_ptr(),
                                n,
                                x.as_ptr(),
                                n,
                                x.as_mut_ptr(),
                                n,
                            ),
                            1 => fmi3GetIntervalDecimal(
                                c,
                                v.as_ptr(),
                                n,
                                x.as_mut_ptr(),
                                q.as_mut_ptr(),
                            ),
                            _ => {
                                let mut bools = vec![0u8; n.max(1)];
                                fmi3GetClock(c, v.as_ptr(), n, bools.as_mut_ptr())
                            }
                        }
                    }
                    _ => {
                        // Op 26 and the state ops without a state: a call on a NULL state.
                        let mut st: Fmi3FmuState = null_mut();
                        let mut size = 0usize;
                        match b.byte() % 3 {
                            0 => fmi3SetFMUState(c, null_mut()),
                            1 => fmi3FreeFMUState(c, &mut st),
                            _ => fmi3SerializedFMUStateSize(c, null_mut(), &mut size),
                        }
                    }
                }
            };
            if !(0..=4).contains(&status) {
                return Err(format!("op {op} returned status {status}"));
            }
            if let (Some(before), ERROR) = (before, status) {
                if f.observe() != before {
                    return Err(format!(
                        "op {op} was refused and changed the instance: {:?}",
                        f.log()
                    ));
                }
            }
            if me && status <= WARNING {
                match op {
                    3 => slot.initialized = true,
                    14 | 17 => slot.initialized = false,
                    _ => {}
                }
            }
            let running = check3(slot, op, status, me)?;
            coverage.insert((slot.f.which as u8, op, status, running, detail));
        }
        Ok(())
    })();
    let any = slots.iter().flatten().next().map(|s| s.f.c);
    let spare = any.is_none().then(|| Fmu3::new(Which::Mtu, iface));
    let any = any.unwrap_or_else(|| spare.as_ref().unwrap().c);
    for mut st in states {
        unsafe { fmi3FreeFMUState(any, &mut st) };
    }
    result
}

/// The properties after one call; Ok(true) if the instance is past initialization.
fn check3(slot: &mut Slot, op: u8, status: i32, me: bool) -> Result<bool, String> {
    check_panics(op)?;
    let f = &mut slot.f;
    let log = f.log();
    if let Some((_, _, m)) = log.iter().find(|(_, _, m)| m.contains("caught panic")) {
        return Err(format!("op {op}: a panic inside the FMU: {m}"));
    }
    if status >= DISCARD && !slot.quiet && !log.iter().any(|(s, _, _)| *s == status) {
        return Err(format!(
            "op {op} returned {status} and logged nothing with it: {log:?}"
        ));
    }
    f.clear_log();
    if me && !slot.initialized {
        return Ok(false);
    }
    // Past initialization? The outputs read, and are finite.
    let vars = f.which.reals();
    let (s, v) = f.get_f64(&f.which.real_vrs());
    f.clear_log();
    if s != OK {
        return Ok(false);
    }
    if !me && status > WARNING {
        return Ok(true);
    }
    // Co-simulation: in Instantiated and Initialization Mode the reads show start values,
    // which are finite too.
    if let Some((var, x)) = vars.iter().zip(&v).find(|(_, x)| !x.is_finite()) {
        return Err(format!(
            "op {op} returned {status}, then {} = {x}",
            var.name
        ));
    }
    Ok(true)
}
