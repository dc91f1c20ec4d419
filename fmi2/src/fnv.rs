//! FNV-1a, the 64-bit Fowler–Noll–Vo hash: the FMU-state checksum, the layout
//! hash of serialised states and the GUID's two halves. Not a cryptographic
//! hash: it detects accidental change (truncation, a flipped byte, a source
//! edit), which is all these uses need.

/// The standard starting value of 64-bit FNV-1a.
pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a of `bytes` continued from `seed`: [`OFFSET_BASIS`] hashes afresh,
/// a previous result goes on hashing a stream, another seed gives an
/// independent hash of the same bytes.
pub fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(seed, |h, b| (h ^ u64::from(*b)).wrapping_mul(PRIME))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_published_test_vectors_and_continues_a_stream() {
        // The FNV authors' vectors for 64-bit FNV-1a.
        assert_eq!(fnv1a(OFFSET_BASIS, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(OFFSET_BASIS, b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(OFFSET_BASIS, b"foobar"), 0x8594_4171_f739_67e8);
        assert_eq!(fnv1a(fnv1a(OFFSET_BASIS, b"foo"), b"bar"), fnv1a(OFFSET_BASIS, b"foobar"));
    }
}
