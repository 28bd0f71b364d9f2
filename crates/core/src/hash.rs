//! 64-bit FNV-1a: a hash of bytes that is the same on every machine and every build, for the
//! keys of files kept between runs and for seeds drawn from names.

/// FNV-1a's state, fed bytes in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv1a(u64);

impl Fnv1a {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The hash of no bytes.
    pub const fn new() -> Self {
        Self(Self::OFFSET)
    }

    /// Feeds `bytes`.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// The hash of the bytes fed so far.
    pub const fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// FNV-1a of `parts`, each followed by a zero byte (so `["ab"]` and `["a", "b"]` differ).
pub fn fnv1a_parts(parts: &[&str]) -> u64 {
    let mut h = Fnv1a::new();
    for part in parts {
        h.bytes(part.as_bytes());
        h.bytes(&[0]);
    }
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_published_test_vectors() {
        let of = |s: &str| {
            let mut h = Fnv1a::new();
            h.bytes(s.as_bytes());
            h.finish()
        };
        assert_eq!(of(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(of("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(of("foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn parts_end_in_a_zero_byte() {
        let mut h = Fnv1a::new();
        h.bytes(b"a\0b\0");
        assert_eq!(fnv1a_parts(&["a", "b"]), h.finish());
        assert_ne!(fnv1a_parts(&["ab"]), fnv1a_parts(&["a", "b"]));
    }
}
