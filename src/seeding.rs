//! Seed derivation: every random stream comes from (run seed, purpose, index), so runs are
//! reproducible and streams independent (design.md "Everything is seeded").

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Derives a seed from a run seed, a purpose tag and an index.
pub fn derive(seed: u64, purpose: &str, index: u64) -> u64 {
    let mut h = splitmix64(seed);
    for b in purpose.bytes() {
        h = splitmix64(h ^ b as u64);
    }
    splitmix64(h ^ index)
}

/// Derives a seed from a run seed, a purpose tag and a name (e.g. an episode id).
pub fn derive_named(seed: u64, purpose: &str, name: &str) -> u64 {
    let mut h = derive(seed, purpose, name.len() as u64);
    for b in name.bytes() {
        h = splitmix64(h ^ b as u64);
    }
    h
}

/// A ChaCha8 generator seeded from [`derive`].
pub fn rng(seed: u64, purpose: &str, index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive(seed, purpose, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_by_purpose_and_index_and_repeat() {
        assert_eq!(derive(1, "house", 3), derive(1, "house", 3));
        assert_ne!(derive(1, "house", 3), derive(1, "house", 4));
        assert_ne!(derive(1, "house", 3), derive(1, "episode", 3));
        assert_ne!(derive(1, "house", 3), derive(2, "house", 3));
        assert_eq!(
            derive_named(1, "eval", "ep-1"),
            derive_named(1, "eval", "ep-1")
        );
        assert_ne!(
            derive_named(1, "eval", "ep-1"),
            derive_named(1, "eval", "ep-2")
        );
    }
}
