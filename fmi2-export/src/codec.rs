//! A small, explicit byte format for FMU state: little-endian fixed-width fields, every read checked.
//!
//! Models write their internal state with [`StateWriter`] and read it back with [`StateReader`]; the
//! export layer wraps it in a versioned, checksummed envelope (see `snapshot.rs`). A truncated or
//! foreign buffer is an error, never undefined behaviour.

/// Why a state buffer could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateError(pub String);

impl std::fmt::Display for StateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StateError {}

/// Appends fields to a byte buffer.
#[derive(Debug, Default)]
pub struct StateWriter {
    buf: Vec<u8>,
}

impl StateWriter {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }

    /// The bytes written so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Writes a u8.
    pub fn u8(&mut self, x: u8) {
        self.buf.push(x);
    }

    /// Writes a u32.
    pub fn u32(&mut self, x: u32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Writes a u64.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Writes an i32.
    pub fn i32(&mut self, x: i32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Writes an f64 bit-exactly.
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
    }

    /// Writes a bool.
    pub fn bool(&mut self, x: bool) {
        self.buf.push(u8::from(x));
    }

    /// Writes a length-prefixed slice of f64.
    pub fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
    }

    /// Writes length-prefixed bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.buf.extend_from_slice(b);
    }
}

/// Reads fields back, failing cleanly at the end of the buffer.
#[derive(Debug)]
pub struct StateReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    /// Reads from `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        StateReader { buf, pos: 0 }
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        if self.remaining() < n {
            return Err(StateError(format!(
                "state buffer truncated: needed {n} more bytes at offset {}, {} left",
                self.pos,
                self.remaining()
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], StateError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    /// Reads a u8.
    pub fn u8(&mut self) -> Result<u8, StateError> {
        Ok(self.take(1)?[0])
    }

    /// Reads a u32.
    pub fn u32(&mut self) -> Result<u32, StateError> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    /// Reads a u64.
    pub fn u64(&mut self) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    /// Reads an i32.
    pub fn i32(&mut self) -> Result<i32, StateError> {
        Ok(i32::from_le_bytes(self.array()?))
    }

    /// Reads an f64.
    pub fn f64(&mut self) -> Result<f64, StateError> {
        Ok(f64::from_bits(u64::from_le_bytes(self.array()?)))
    }

    /// Reads a bool (only 0 or 1 are accepted).
    pub fn bool(&mut self) -> Result<bool, StateError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(StateError(format!(
                "invalid boolean byte {b} at offset {}",
                self.pos - 1
            ))),
        }
    }

    /// Reads exactly `out.len()` f64 values written by [`StateWriter::f64s`].
    pub fn f64s_into(&mut self, out: &mut [f64]) -> Result<(), StateError> {
        let n = self.u64()?;
        if n != out.len() as u64 {
            return Err(StateError(format!(
                "expected {} values, buffer holds {n}",
                out.len()
            )));
        }
        for x in out.iter_mut() {
            *x = self.f64()?;
        }
        Ok(())
    }

    /// Reads length-prefixed bytes.
    pub fn bytes(&mut self) -> Result<&'a [u8], StateError> {
        let n = self.u64()?;
        let n =
            usize::try_from(n).map_err(|_| StateError("length does not fit in memory".into()))?;
        self.take(n)
    }

    /// Fails unless the whole buffer was consumed.
    pub fn finish(&self) -> Result<(), StateError> {
        if self.remaining() != 0 {
            return Err(StateError(format!(
                "{} unexpected trailing bytes in state buffer",
                self.remaining()
            )));
        }
        Ok(())
    }
}

/// FNV-1a, 64 bit: a checksum that makes random or damaged buffers fail loudly. Not cryptographic.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}
