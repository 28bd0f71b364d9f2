//! OMG CDR, as ROS 2 serialises messages (XCDR1, little or big endian): a 4-byte
//! encapsulation header (`00 01 00 00` little endian, `00 00 00 00` big), then the fields in
//! order, each primitive aligned to its size counted from after the header; strings as a
//! u32 length (with the terminating NUL) then the bytes; sequences as a u32 count then the
//! elements.

/// Why bytes are not the message they should be.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// The bytes end before the message does.
    #[error("truncated: needs {needed} bytes at offset {at}, {len} in all")]
    Truncated {
        /// Where the read started, from the start of the message.
        at: usize,
        /// How many it needed.
        needed: usize,
        /// How many the message has.
        len: usize,
    },
    /// The encapsulation header is not plain CDR.
    #[error("encapsulation {0:#06x} is not plain CDR (0x0000 big or 0x0001 little endian)")]
    Encapsulation(u16),
    /// A string is not UTF-8 or lacks its terminating NUL.
    #[error("a string at offset {0} is not NUL-terminated UTF-8")]
    BadString(usize),
}

/// Reads one CDR message.
pub struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> CdrReader<'a> {
    /// A reader over a whole message, header included.
    pub fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        if data.len() < 4 {
            return Err(CdrError::Truncated {
                at: 0,
                needed: 4,
                len: data.len(),
            });
        }
        let kind = u16::from_be_bytes([data[0], data[1]]);
        let little = match kind {
            0x0001 => true,
            0x0000 => false,
            other => return Err(CdrError::Encapsulation(other)),
        };
        Ok(Self {
            data,
            pos: 4,
            little,
        })
    }

    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8], CdrError> {
        let body = self.pos - 4;
        let pad = (align - body % align) % align;
        let start = self.pos + pad;
        if start + n > self.data.len() {
            return Err(CdrError::Truncated {
                at: start,
                needed: n,
                len: self.data.len(),
            });
        }
        self.pos = start + n;
        Ok(&self.data[start..start + n])
    }

    /// A u8.
    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take(1, 1)?[0])
    }

    /// A u32.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        let b: [u8; 4] = self.take(4, 4)?.try_into().unwrap_or([0; 4]);
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    /// An i32.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(self.u32()? as i32)
    }

    /// An f64.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        let b: [u8; 8] = self.take(8, 8)?.try_into().unwrap_or([0; 8]);
        Ok(if self.little {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    /// A string.
    pub fn string(&mut self) -> Result<String, CdrError> {
        let n = self.u32()? as usize;
        let at = self.pos;
        let bytes = self.take(n, 1)?;
        match bytes.split_last() {
            Some((0, text)) => {
                String::from_utf8(text.to_vec()).map_err(|_| CdrError::BadString(at))
            }
            None => Ok(String::new()),
            _ => Err(CdrError::BadString(at)),
        }
    }

    /// A sequence of bytes (`uint8[]`), borrowed.
    pub fn bytes(&mut self) -> Result<&'a [u8], CdrError> {
        let n = self.u32()? as usize;
        self.take(n, 1)
    }

    /// A sequence's length.
    pub fn seq_len(&mut self) -> Result<usize, CdrError> {
        Ok(self.u32()? as usize)
    }

    /// `n` f64s (a fixed array).
    pub fn f64s<const N: usize>(&mut self) -> Result<[f64; N], CdrError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }
}

/// Writes one CDR message, little endian.
#[derive(Debug, Default)]
pub struct CdrWriter {
    data: Vec<u8>,
}

impl CdrWriter {
    /// A message with its little-endian header.
    pub fn new() -> Self {
        Self {
            data: vec![0, 1, 0, 0],
        }
    }

    fn align(&mut self, align: usize) {
        let body = self.data.len() - 4;
        let pad = (align - body % align) % align;
        self.data.extend(std::iter::repeat_n(0, pad));
    }

    /// A u8.
    pub fn u8(&mut self, v: u8) {
        self.data.push(v);
    }

    /// A u32.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.data.extend_from_slice(&v.to_le_bytes());
    }

    /// An i32.
    pub fn i32(&mut self, v: i32) {
        self.u32(v as u32);
    }

    /// An f64.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.data.extend_from_slice(&v.to_le_bytes());
    }

    /// A string.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.data.extend_from_slice(s.as_bytes());
        self.data.push(0);
    }

    /// A sequence of bytes.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.data.extend_from_slice(b);
    }

    /// The message.
    pub fn finish(self) -> Vec<u8> {
        self.data
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `std_msgs/String` "hi" as ROS 2 sends it: header, length 3, "hi\0".
    #[test]
    fn a_string_message_byte_for_byte() {
        let mut w = CdrWriter::new();
        w.string("hi");
        let bytes = w.finish();
        assert_eq!(bytes, [0, 1, 0, 0, 3, 0, 0, 0, b'h', b'i', 0]);
        assert_eq!(CdrReader::new(&bytes).unwrap().string().unwrap(), "hi");
    }

    /// Alignment counts from after the header: a u8 then an f64 pads to offset 8 of the body.
    #[test]
    fn primitives_align_to_their_size() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.5);
        w.u32(9);
        let bytes = w.finish();
        assert_eq!(bytes.len(), 4 + 8 + 8 + 4);
        let mut r = CdrReader::new(&bytes).unwrap();
        assert_eq!(
            (r.u8().unwrap(), r.f64().unwrap(), r.u32().unwrap()),
            (7, 1.5, 9)
        );
        // Big endian reads too.
        let be = [0, 0, 0, 0, 0, 0, 0, 5];
        assert_eq!(CdrReader::new(&be).unwrap().u32().unwrap(), 5);
    }

    #[test]
    fn bad_bytes_are_named() {
        assert!(matches!(
            CdrReader::new(&[0, 1]),
            Err(CdrError::Truncated { .. })
        ));
        assert!(matches!(
            CdrReader::new(&[0, 7, 0, 0]),
            Err(CdrError::Encapsulation(7))
        ));
        let mut r = CdrReader::new(&[0, 1, 0, 0, 9, 0, 0, 0, b'a']).unwrap();
        assert!(matches!(
            r.string(),
            Err(CdrError::Truncated { needed: 9, .. })
        ));
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2, 0, 0, 0, b'a', b'b']).unwrap();
        assert!(matches!(r.string(), Err(CdrError::BadString(_))));
    }
}
