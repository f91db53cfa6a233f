//! The FMU-state fuzz decoder (the cargo-fuzz target fmu_state): bytes into
//! fmi2DeSerializeFMUstate or fmi3DeserializeFMUState, either as they are or as edits of a real
//! serialized state (bytes flipped, overwritten with edge values, cut, inserted), resealed with
//! the format's checksum or not, given to an instance of the same or of the other model.
//!
//! Properties: no panic; a refused blob is refused with an Error that is logged, leaves the
//! output state NULL and the instance as it was; an accepted one serializes back to the same
//! bytes, and the state it holds, once set, gives finite outputs and survives a step and a
//! free.

use crate::fmi3::Fmu3;
use crate::fuzz::{check_panics, Bytes};
use crate::state_checks::{CoSimFmu, FmuState};
use crate::{Fmu, Which, ERROR, OK, WARNING};

/// Runs one input: Ok(whether the blob was accepted), or Err with the first broken property.
pub fn run_state(data: &[u8]) -> Result<bool, String> {
    let flags = data.first().copied().unwrap_or(0);
    if flags & 1 == 0 {
        run_with::<Fmu>(flags, &data[data.len().min(1)..])
    } else {
        run_with::<Fmu3>(flags, &data[data.len().min(1)..])
    }
}

fn run_with<F: CoSimFmu>(flags: u8, rest: &[u8]) -> Result<bool, String> {
    let which = if flags & 2 == 0 {
        Which::Mtu
    } else {
        Which::Leg
    };
    let mut b = Bytes::new(rest);
    let blob = if flags & 16 == 0 {
        rest.to_vec()
    } else {
        // A real state of the model, taken in the phase the flags name, then edited.
        let mut src = F::new_cs(which);
        match (flags >> 2) & 3 {
            0 => {}
            1 => src.init(),
            _ => {
                src.init();
                src.run_sine(1 + (flags >> 6) as usize * 3, 1e-3);
            }
        }
        let (s, st) = src.get_state();
        if s != OK {
            return Err(format!("get state: {s}"));
        }
        let mut blob = src.serialize(st).map_err(|s| format!("serialize: {s}"))?;
        src.free_state(st);
        while !b.done() && !blob.is_empty() {
            let at = (b.byte() as usize | (b.byte() as usize) << 8) % blob.len();
            match b.byte() % 4 {
                0 => blob[at] ^= b.byte(),
                1 => {
                    let x = b.f64().to_le_bytes();
                    let end = (at + 8).min(blob.len());
                    blob[at..end].copy_from_slice(&x[..end - at]);
                }
                2 => blob.truncate(at),
                _ => {
                    let k = b.byte() as usize % 16;
                    let bytes: Vec<u8> = (0..k).map(|_| b.byte()).collect();
                    blob.splice(at..at, bytes);
                }
            }
        }
        if flags & 32 != 0 && blob.len() > 8 {
            crate::reseal(&mut blob);
        }
        blob
    };
    let target = if flags & 128 != 0 && flags & 16 == 0 {
        which.other()
    } else {
        which
    };
    let mut f = F::new_cs(target);
    if flags & 8 != 0 {
        f.init();
    }
    let before = f.snapshot_bytes();
    let logged = f.log().len();
    let (s, st) = f.deserialize(&blob);
    check_panics(16)?;
    if !(0..=4).contains(&s) {
        return Err(format!("deserialize returned {s}"));
    }
    if s != OK {
        if s != ERROR {
            return Err(format!("deserialize refused with {s}, not an error"));
        }
        if !st.is_null() {
            return Err("a refused deserialize gave a state".into());
        }
        if !f.log()[logged..].iter().any(|(s, _, _)| *s == ERROR) {
            return Err("a refused deserialize logged no error".into());
        }
        if f.snapshot_bytes() != before {
            return Err("a refused deserialize changed the instance".into());
        }
        return Ok(false);
    }
    accepted(&mut f, st, &blob).map(|()| true)
}

/// An accepted blob: it is the state it says, exactly, and a usable one.
fn accepted<F: CoSimFmu>(f: &mut F, st: FmuState, blob: &[u8]) -> Result<(), String> {
    match f.serialize(st) {
        Ok(again) if again == blob => {}
        Ok(again) => {
            let diff: Vec<String> = (0..blob.len().max(again.len()))
                .filter(|&i| blob.get(i) != again.get(i))
                .take(12)
                .map(|i| format!("{i}: {:02x?} -> {:02x?}", blob.get(i), again.get(i)))
                .collect();
            return Err(format!(
                "an accepted state ({} bytes) serializes to other bytes: {}",
                blob.len(),
                diff.join(", ")
            ));
        }
        Err(s) => return Err(format!("an accepted state does not serialize: {s}")),
    }
    let before = f.snapshot_bytes();
    let logged = f.log().len();
    let s = f.set_state(st);
    check_panics(14)?;
    if s > WARNING {
        // Refused: a state of the other interface type, or of a phase this instance's
        // interface has not. Said, and harmless.
        if s != ERROR || !f.log()[logged..].iter().any(|(s, _, _)| *s == ERROR) {
            return Err(format!("set of an accepted state: {s}: {:?}", f.log()));
        }
        if f.snapshot_bytes() != before {
            return Err("a refused set of a state changed the instance".into());
        }
        return match f.free_state(st) {
            OK => Ok(()),
            s => Err(format!("free of a deserialized state: {s}")),
        };
    }
    if let Some(bits) = f.reals_bits() {
        if let Some(x) = bits
            .iter()
            .map(|&b| f64::from_bits(b))
            .find(|x| !x.is_finite())
        {
            return Err(format!("a restored state reads {x}"));
        }
    }
    // A step, where the restored phase allows one; whatever it answers, nothing breaks.
    let s = f.step_status(1e-3);
    check_panics(11)?;
    if !(0..=4).contains(&s) {
        return Err(format!("a step from a restored state returned {s}"));
    }
    if f.free_state(st) != OK {
        return Err("free of a deserialized state".into());
    }
    Ok(())
}
