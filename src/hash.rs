//! Stable content hashes: the 64-bit FNV-1a hash, the same on every machine, build and
//! version.
//!
//! It sits here, in a module of its own that uses nothing else in the crate, because it is a
//! pure utility that modules on every level use: file fingerprints of frozen trunks and goal
//! detectors (`policy`, `pretrain`), observation hashes that check an exact resume (`train`),
//! house-spec hashes of frame datasets (`dataset`), episode-list hashes of eval shards
//! (`eval`), and per-name colours (`render`). `seeding` is no home for it: a seed there comes
//! from the one SplitMix64 mixing rule, and this is no seed. It is not a cryptographic hash.

/// The 64-bit FNV-1a hash of `bytes` (offset basis `0xcbf29ce484222325`, prime
/// `0x100000001b3`).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// [`fnv1a`] of `bytes` as 16 lower-case hex digits: how file fingerprints and list hashes are
/// recorded.
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    format!("{:016x}", fnv1a(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    // the published FNV-1a test vectors
    #[test]
    fn fnv1a_matches_the_published_vectors() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}
