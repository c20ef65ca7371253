//! Seed derivation: every random stream comes from (run seed, purpose, index), so runs are
//! reproducible and streams independent (`docs/decisions.md#everything-is-seeded`).
//!
//! There is one mixing rule: a seed absorbs its parts one at a time as
//! `h ← splitmix64(h ^ part)`. [`derive()`] absorbs the run seed, the purpose's bytes and the
//! index from `h = 0`; [`derive_named`] goes on with a name's length and bytes; [`derive_parts`]
//! absorbs numeric parts only, from `h` = SplitMix64's increment (the start the
//! preference-inference streams have always used, so their tables stay byte-identical).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64's increment (the golden ratio in 64 bits).
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// `h` after absorbing each of `parts` (the module's one mixing rule).
fn absorb(h: u64, parts: impl IntoIterator<Item = u64>) -> u64 {
    parts.into_iter().fold(h, |h, p| splitmix64(h ^ p))
}

/// Derives a seed from a run seed, a purpose tag and an index.
pub fn derive(seed: u64, purpose: &str, index: u64) -> u64 {
    let bytes = purpose.bytes().map(u64::from);
    absorb(0, std::iter::once(seed).chain(bytes).chain([index]))
}

/// Derives a seed from a run seed, a purpose tag and a name (e.g. an episode id).
pub fn derive_named(seed: u64, purpose: &str, name: &str) -> u64 {
    absorb(
        derive(seed, purpose, name.len() as u64),
        name.bytes().map(u64::from),
    )
}

/// Derives a seed from numeric parts (a run seed and indices; the purpose is a part too).
pub fn derive_parts(parts: &[u64]) -> u64 {
    absorb(GOLDEN, parts.iter().copied())
}

/// A ChaCha8 generator seeded from [`derive()`].
pub fn rng(seed: u64, purpose: &str, index: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive(seed, purpose, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    // fixed vectors: a change to the mixing rule changes every seeded output, so it must fail here
    #[test]
    fn derived_seeds_match_their_fixed_vectors() {
        assert_eq!(derive(1, "house", 3), 0x96c2_2e49_9034_e811);
        assert_eq!(derive(1, "house", 4), 0xf89b_b5a2_b2fc_117c);
        assert_eq!(derive(1, "episode", 3), 0xfaab_fcfe_089c_e8b3);
        assert_eq!(derive(2, "house", 3), 0xa002_9694_c897_5d78);
        assert_eq!(derive(0, "", 0), 0xa706_dd2f_4d19_7e6f);
        assert_eq!(derive_named(1, "eval", "ep-1"), 0xca8c_d6cc_a715_c62c);
        assert_eq!(derive_named(1, "eval", "ep-2"), 0x3fed_efe2_291c_f839);
    }

    #[test]
    fn part_seeds_match_their_fixed_vectors() {
        assert_eq!(derive_parts(&[1, 2, 3]), 0x48cf_5028_b6df_10db);
        assert_eq!(derive_parts(&[1, 2, 4]), 0xe985_f2fa_5c94_8ceb);
        assert_eq!(derive_parts(&[2, 1, 3]), 0x44cc_71da_7cfc_4e83);
        assert_eq!(derive_parts(&[]), GOLDEN);
    }
}
