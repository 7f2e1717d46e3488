//! A small, hand-written CDR (XCDR1, little-endian) encoder and decoder for the handful of ROS 2
//! messages we record. Written by hand because no maintained pure-Rust crate serialises ROS 2
//! messages without a ROS installation, and the subset needed here (primitives, strings,
//! sequences of bytes) is a page of code.
//!
//! Layout: a 4-byte encapsulation header (`00 01 00 00`, CDR little-endian), then the fields in
//! order, each primitive aligned to its own size counted from the end of the header; strings are
//! a `u32` length that includes the terminating NUL, the bytes and the NUL; sequences are a `u32`
//! element count followed by the elements.

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Builds one CDR message.
#[derive(Debug, Default)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    /// An empty message (the encapsulation header written).
    pub fn new() -> Self {
        Self {
            buf: CDR_LE_HEADER.to_vec(),
        }
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    /// A `uint8` (also `int8` as its bit pattern, and `bool` as 0 or 1).
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `string`.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// A `uint8[]` (or `int8[]` as bit patterns).
    pub fn bytes(&mut self, data: &[u8]) {
        self.u32(data.len() as u32);
        self.buf.extend_from_slice(data);
    }

    /// The finished message.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads one CDR message; every read checks the bounds and says what was being read.
#[derive(Debug)]
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header (little-endian plain CDR only).
    pub fn new(buf: &'a [u8]) -> Result<Self, String> {
        match buf.get(..4) {
            Some(h) if h[..2] == CDR_LE_HEADER[..2] => Ok(Self { buf, pos: 4 }),
            Some(h) => Err(format!(
                "encapsulation {:02x}{:02x} is not little-endian CDR (0001)",
                h[0], h[1]
            )),
            None => Err(format!("{} bytes: too short for a CDR message", buf.len())),
        }
    }

    fn align(&mut self, n: usize) {
        let off = (self.pos - 4) % n;
        if off != 0 {
            self.pos += n - off;
        }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let s = &self.buf[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(format!(
                "message ends at byte {} while reading {what} ({n} bytes at {})",
                self.buf.len(),
                self.pos
            )),
        }
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        self.align(N);
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, what)?);
        Ok(a)
    }

    /// A `uint8`.
    pub fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }

    /// A `uint32`.
    pub fn u32(&mut self, what: &str) -> Result<u32, String> {
        self.array::<4>(what).map(u32::from_le_bytes)
    }

    /// An `int32`.
    pub fn i32(&mut self, what: &str) -> Result<i32, String> {
        self.array::<4>(what).map(i32::from_le_bytes)
    }

    /// A `float32`.
    pub fn f32(&mut self, what: &str) -> Result<f32, String> {
        self.array::<4>(what).map(f32::from_le_bytes)
    }

    /// A `float64`.
    pub fn f64(&mut self, what: &str) -> Result<f64, String> {
        self.array::<8>(what).map(f64::from_le_bytes)
    }

    /// A `string` (UTF-8, NUL-terminated).
    pub fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)? as usize;
        let raw = self.take(n, what)?;
        let text = raw.strip_suffix(&[0]).unwrap_or(raw);
        String::from_utf8(text.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }

    /// A `uint8[]`.
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8], String> {
        let n = self.u32(what)? as usize;
        self.take(n, what)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.5);
        w.string("ab");
        w.u8(1);
        w.u32(9);
        let buf = w.finish();
        // header 4 + u8 1 + pad 7 + f64 8 + len 4 + "ab\0" 3 + u8 1 + u32 4 (aligned at 20).
        assert_eq!(buf.len(), 4 + 1 + 7 + 8 + 4 + 3 + 1 + 4);
        let mut r = CdrReader::new(&buf).unwrap();
        assert_eq!(r.u8("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 1.5);
        assert_eq!(r.string("c").unwrap(), "ab");
        assert_eq!(r.u8("d").unwrap(), 1);
        assert_eq!(r.u32("e").unwrap(), 9);
        assert!(r.u8("f").unwrap_err().contains("while reading f"));
    }

    #[test]
    fn big_endian_is_refused() {
        assert!(CdrReader::new(&[0, 0, 0, 0, 1]).is_err());
        assert!(CdrReader::new(&[0, 1]).is_err());
    }
}
