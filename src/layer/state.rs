//! The serialized FMU state: a versioned, checksummed byte format.
//!
//! Layout: magic `DJFMU\0` · format version (u16 LE) · length-prefixed model identifier ·
//! length-prefixed GUID · payload length (u32 LE) · payload · FNV-1a 64 checksum (u64 LE) of
//! everything before it. The payload is little-endian fields written by the layer and model.

use super::variables::ModelInfo;

const MAGIC: &[u8; 6] = b"DJFMU\0";
/// The one format this library writes and reads; a state of any other version is refused,
/// so the number moves on whenever the layer's or a model's fields change.
pub const FORMAT_VERSION: u16 = 4;

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

pub struct Writer {
    header: Vec<u8>,
    payload: Vec<u8>,
}

impl Writer {
    pub fn new(info: &ModelInfo) -> Self {
        let mut header = MAGIC.to_vec();
        header.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        for s in [info.identifier, info.guid] {
            header.extend_from_slice(&(s.len() as u16).to_le_bytes());
            header.extend_from_slice(s.as_bytes());
        }
        Writer {
            header,
            payload: Vec::new(),
        }
    }
    pub fn put_u8(&mut self, x: u8) {
        self.payload.push(x);
    }
    pub fn put_f64(&mut self, x: f64) {
        self.payload.extend_from_slice(&x.to_le_bytes());
    }
    pub fn put_i32(&mut self, x: i32) {
        self.payload.extend_from_slice(&x.to_le_bytes());
    }
    pub fn finish(self) -> Vec<u8> {
        let mut out = self.header;
        out.extend_from_slice(&(self.payload.len() as u32).to_le_bytes());
        out.extend_from_slice(&self.payload);
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }
}

pub struct Reader<'a> {
    payload: &'a [u8],
}

impl<'a> Reader<'a> {
    /// Checks magic, version, checksum and that the state belongs to this model.
    pub fn open(info: &ModelInfo, bytes: &'a [u8]) -> Result<Self, String> {
        let n = bytes.len();
        if n < MAGIC.len() + 2 + 8 || &bytes[..MAGIC.len()] != MAGIC {
            return Err(format!(
                "{n} bytes are not a serialized FMU state of this project"
            ));
        }
        let (body, sum) = bytes.split_at(n - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err("the serialized FMU state is corrupted (checksum mismatch)".into());
        }
        let mut at = MAGIC.len();
        let take = |at: &mut usize, k: usize| -> Result<&'a [u8], String> {
            let s = body
                .get(*at..*at + k)
                .ok_or("the serialized FMU state is truncated")?;
            *at += k;
            Ok(s)
        };
        let version = u16::from_le_bytes(take(&mut at, 2)?.try_into().unwrap());
        if version != FORMAT_VERSION {
            return Err(format!(
                "serialized FMU state format {version} is not {FORMAT_VERSION}"
            ));
        }
        for (what, expected) in [("model", info.identifier), ("GUID", info.guid)] {
            let k = u16::from_le_bytes(take(&mut at, 2)?.try_into().unwrap()) as usize;
            let found = take(&mut at, k)?;
            if found != expected.as_bytes() {
                let found = String::from_utf8_lossy(found);
                return Err(format!(
                    "the serialized FMU state is of {what} {found}, not {expected}"
                ));
            }
        }
        let k = u32::from_le_bytes(take(&mut at, 4)?.try_into().unwrap()) as usize;
        let payload = take(&mut at, k)?;
        if at != body.len() {
            return Err("the serialized FMU state has trailing bytes".into());
        }
        Ok(Reader { payload })
    }
    fn take<const K: usize>(&mut self) -> Result<[u8; K], String> {
        if self.payload.len() < K {
            return Err("the serialized FMU state is truncated".into());
        }
        let (head, rest) = self.payload.split_at(K);
        self.payload = rest;
        Ok(head.try_into().unwrap())
    }
    pub fn get_u8(&mut self) -> Result<u8, String> {
        Ok(self.take::<1>()?[0])
    }
    pub fn get_f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    pub fn get_i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take()?))
    }
    pub fn end(&self) -> Result<(), String> {
        if self.payload.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "the serialized FMU state has {} unread bytes",
                self.payload.len()
            ))
        }
    }
}

/// One list of fields serves both directions: a model names each field once, in order, and
/// the [`Writer`] writes it or the [`Reader`] reads it back into place.
pub trait Fields {
    fn f64(&mut self, x: &mut f64) -> Result<(), String>;
    fn u32(&mut self, x: &mut u32) -> Result<(), String>;
    fn bool(&mut self, x: &mut bool) -> Result<(), String>;
}

impl Fields for Writer {
    fn f64(&mut self, x: &mut f64) -> Result<(), String> {
        self.put_f64(*x);
        Ok(())
    }
    fn u32(&mut self, x: &mut u32) -> Result<(), String> {
        self.payload.extend_from_slice(&x.to_le_bytes());
        Ok(())
    }
    fn bool(&mut self, x: &mut bool) -> Result<(), String> {
        self.put_u8(*x as u8);
        Ok(())
    }
}

impl Fields for Reader<'_> {
    fn f64(&mut self, x: &mut f64) -> Result<(), String> {
        *x = self.get_f64()?;
        Ok(())
    }
    fn u32(&mut self, x: &mut u32) -> Result<(), String> {
        *x = u32::from_le_bytes(self.take()?);
        Ok(())
    }
    fn bool(&mut self, x: &mut bool) -> Result<(), String> {
        *x = match self.get_u8()? {
            0 => false,
            1 => true,
            b => return Err(format!("the serialized FMU state holds {b} for a flag")),
        };
        Ok(())
    }
}
