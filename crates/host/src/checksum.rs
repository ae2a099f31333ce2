//! The content checksum of the files the platform writes and reads back.

/// FNV-1a, 64 bit: detects corrupt or edited files (not cryptographic).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_chunks(std::iter::once(bytes))
}

/// FNV-1a of the concatenation of `chunks`, without building it.
pub fn fnv1a_chunks<'a>(chunks: impl IntoIterator<Item = &'a [u8]>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for chunk in chunks {
        for &b in chunk {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_values_and_chunking() {
        // the reference values of 64-bit FNV-1a
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
        assert_eq!(
            fnv1a_chunks([&b"foo"[..], &b""[..], &b"bar"[..]]),
            fnv1a(b"foobar")
        );
    }
}
