//! The saved FMU state (fmi2GetFMUstate) and its serialized form (fmi2SerializeFMUstate,
//! docs/fmu.md "FMU state format"), sealed with [`checksum`].
//!
//! The shell's part of a state is the mode, the communication time and the inputs; the model's
//! part is a fingerprint of its parameters and a payload with its own versioned bytes
//! ([`Payload`]).

use super::modes::Mode;
use crate::checksum::checksum;
use crate::model_description::guid;

const STATE_MAGIC: &[u8; 8] = b"TLDFMUst";
const STATE_VERSION: u32 = 2;

/// The model's part of a saved state: its own bytes and checks.
pub trait Payload: Sized {
    /// Size of [`Payload::write_to`]'s bytes.
    fn encoded_len(&self) -> usize;
    /// Write exactly [`Payload::encoded_len`] bytes.
    fn write_to(&self, out: &mut [u8]);
    /// Parse the bytes of [`Payload::write_to`].
    fn from_bytes(b: &[u8]) -> Result<Self, String>;
    /// The checks before the payload is used (sizes, finite values, ...).
    fn check(&self) -> Result<(), String>;
}

/// A saved FMU state: everything the next step reads.
#[derive(Clone, Debug)]
pub struct SavedState<P> {
    /// Mode at the save (stepComplete, stepFailed or terminated).
    pub mode: Mode,
    /// Communication time.
    pub time: f64,
    /// The inputs, in value-reference order.
    pub inputs: Vec<f64>,
    /// The model's fingerprint of its parameters: a state restores only into an instance with
    /// the same.
    pub fingerprint: u64,
    /// The model's state.
    pub payload: P,
}

struct Writer<'a> {
    b: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        self.b[self.pos..self.pos + bytes.len()].copy_from_slice(bytes);
        self.pos += bytes.len();
    }
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or("FMU state truncated")?;
        let s = &self.b[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
}

impl<P: Payload> SavedState<P> {
    /// The checks of a state before it is used (on deserialize and on fmi2SetFMUstate): one
    /// finite value per input (`n_inputs`), a finite time, and the payload's own checks.
    pub fn validate(&self, n_inputs: usize) -> Result<(), String> {
        if self.inputs.len() != n_inputs {
            return Err(format!(
                "the state holds {} inputs, this FMU has {n_inputs}",
                self.inputs.len()
            ));
        }
        if let Some(x) = self.inputs.iter().find(|x| !x.is_finite()) {
            return Err(format!("an input of the state is {x}"));
        }
        if !self.time.is_finite() {
            return Err(format!("the state's time {} is not finite", self.time));
        }
        self.payload.check()
    }

    /// Size of the serialized state ([`SavedState::write_to`]).
    pub fn encoded_len(&self) -> usize {
        8 + 4
            + 8
            + 4
            + guid().len()
            + 8
            + 1
            + 8
            + 4
            + 8 * self.inputs.len()
            + 8
            + self.payload.encoded_len()
            + 8
    }

    /// Serialise (fmi2SerializeFMUstate) into `out` of exactly [`SavedState::encoded_len`]
    /// bytes, little-endian: magic "TLDFMUst", format version (u32), total size (u64), GUID
    /// (u32 length + bytes), fingerprint (u64), mode (u8: 0 stepComplete, 1 step failed,
    /// 2 terminated), time (f64), inputs (u32 count + f64 each), the payload's own versioned
    /// bytes (u64 length + bytes), and last the [`checksum`] of all the bytes before it (u64).
    pub fn write_to(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.encoded_len(), "FMU state buffer size");
        let g = guid().as_bytes();
        let mut w = Writer { b: out, pos: 0 };
        w.put(STATE_MAGIC);
        w.put(&STATE_VERSION.to_le_bytes());
        w.put(&(w.b.len() as u64).to_le_bytes());
        w.put(&(g.len() as u32).to_le_bytes());
        w.put(g);
        w.put(&self.fingerprint.to_le_bytes());
        w.put(&[match self.mode {
            Mode::StepFailed => 1,
            Mode::Terminated => 2,
            _ => 0,
        }]);
        w.put(&self.time.to_le_bytes());
        w.put(&(self.inputs.len() as u32).to_le_bytes());
        for x in &self.inputs {
            w.put(&x.to_le_bytes());
        }
        let sl = self.payload.encoded_len();
        w.put(&(sl as u64).to_le_bytes());
        self.payload.write_to(&mut w.b[w.pos..w.pos + sl]);
        w.pos += sl;
        let sum = checksum(&w.b[..w.pos]);
        w.put(&sum.to_le_bytes());
        debug_assert_eq!(w.pos, w.b.len());
    }

    /// Serialise ([`SavedState::write_to`]) into a new vector.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = vec![0; self.encoded_len()];
        self.write_to(&mut out);
        out
    }

    /// Parse bytes of [`SavedState::write_to`] for an FMU of `n_inputs` inputs: magic, version,
    /// size and checksum first (any corrupted byte is refused here), then the GUID, the mode,
    /// and [`SavedState::validate`].
    pub fn from_bytes(b: &[u8], n_inputs: usize) -> Result<SavedState<P>, String> {
        let mut r = Reader { b, pos: 0 };
        if r.take(8)? != STATE_MAGIC {
            return Err("not a state of this FMU (bad magic)".into());
        }
        let version = r.u32()?;
        if version != STATE_VERSION {
            return Err(format!(
                "FMU state format version {version}, this FMU reads version {STATE_VERSION}"
            ));
        }
        let total = r.u64()?;
        if total != b.len() as u64 {
            return Err(format!(
                "FMU state is {} bytes, its header says {total}",
                b.len()
            ));
        }
        let (body, sum) = b.split_at(b.len().checked_sub(8).ok_or("FMU state truncated")?);
        if checksum(body).to_le_bytes() != sum {
            return Err(
                "FMU state checksum mismatch: the bytes were corrupted after serialization".into(),
            );
        }
        let mut r = Reader {
            b: body,
            pos: r.pos,
        };
        let gl = r.u32()? as usize;
        let g = r.take(gl)?;
        if g != guid().as_bytes() {
            return Err(format!(
                "FMU state was saved by a different FMU build (GUID {}, this FMU {})",
                String::from_utf8_lossy(g),
                guid()
            ));
        }
        let fingerprint = r.u64()?;
        let mode = match r.take(1)?[0] {
            0 => Mode::StepComplete,
            1 => Mode::StepFailed,
            2 => Mode::Terminated,
            m => return Err(format!("FMU state mode {m} is not 0, 1 or 2")),
        };
        let time = r.f64()?;
        let ni = r.u32()? as usize;
        if ni != n_inputs {
            return Err(format!(
                "the state holds {ni} inputs, this FMU has {n_inputs}"
            ));
        }
        let inputs = (0..ni)
            .map(|_| r.f64())
            .collect::<Result<Vec<f64>, String>>()?;
        let sl = usize::try_from(r.u64()?).map_err(|_| "FMU state truncated")?;
        let payload = P::from_bytes(r.take(sl)?)?;
        if r.pos != body.len() {
            return Err("trailing bytes after the FMU state".into());
        }
        let st = SavedState {
            mode,
            time,
            inputs,
            fingerprint,
            payload,
        };
        st.validate(n_inputs)?;
        Ok(st)
    }
}
