//! The 64-bit checksum that seals a serialized FMU state (docs/fmu.md, "FMU state format") and a
//! stored start ([`crate::start`]), and the FNV-1a content hash of the FMU's GUID and of the scene
//! fingerprint.
//!
//! The bytes are read as little-endian 64-bit words (the last one zero-padded) and spread over
//! four lanes, word k to lane k mod 4; each lane absorbs its words as
//! `h = rotl((h ^ w) * M, 29) * K`. The lanes are then folded into one value together with the
//! byte count, each fold `h = mix(h ^ lane)`. Every step is a bijection of the 64-bit state for
//! a fixed word (xor, multiplication by an odd constant, rotation), so two inputs of the same
//! length that differ in a single word — any single corrupted byte — always give different
//! checksums; the four independent lanes keep the multiplications' latency out of the way.

/// Odd multipliers (the 64-bit golden ratio and two constants of good avalanche).
const M: u64 = 0x9e37_79b9_7f4a_7c15;
const K: u64 = 0xbf58_476d_1ce4_e5b9;
const F: u64 = 0x94d0_49bb_1331_11eb;

/// Initial lane states (distinct, so that lanes differ even on equal words).
const SEEDS: [u64; 4] = [
    0x243f_6a88_85a3_08d3,
    0x1319_8a2e_0370_7344,
    0xa409_3822_299f_31d0,
    0x082e_fa98_ec4e_6c89,
];

#[inline(always)]
fn absorb(h: u64, w: u64) -> u64 {
    ((h ^ w).wrapping_mul(M)).rotate_left(29).wrapping_mul(K)
}

/// A bijective finaliser (xor-shifts and odd multiplications).
#[inline(always)]
fn mix(mut h: u64) -> u64 {
    h ^= h >> 31;
    h = h.wrapping_mul(F);
    h ^= h >> 29;
    h = h.wrapping_mul(K);
    h ^ (h >> 32)
}

/// The checksum of `bytes`.
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut lanes = SEEDS;
    let mut blocks = bytes.chunks_exact(32);
    for b in &mut blocks {
        for (k, lane) in lanes.iter_mut().enumerate() {
            let w = u64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap());
            *lane = absorb(*lane, w);
        }
    }
    let rest = blocks.remainder();
    for (k, chunk) in rest.chunks(8).enumerate() {
        let mut w = [0u8; 8];
        w[..chunk.len()].copy_from_slice(chunk);
        lanes[k] = absorb(lanes[k], u64::from_le_bytes(w));
    }
    lanes
        .iter()
        .fold(mix(bytes.len() as u64), |h, &lane| mix(h ^ lane))
}

/// The FNV-1a offset basis.
pub const FNV_OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;

/// 64-bit FNV-1a of `bytes` from the offset basis: the content hash of a resolved scene (the
/// fingerprint of saved states) and, from two bases, of the model description (the GUID).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_from(bytes, FNV_OFFSET_BASIS)
}

/// 64-bit FNV-1a of `bytes` from the given basis.
pub fn fnv1a_from(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every single-byte change of a buffer (each position, several values) changes the
    /// checksum, and so does a change of length.
    #[test]
    fn every_single_byte_change_changes_the_checksum() {
        let base: Vec<u8> = (0..203u32).map(|i| (i * 37 % 251) as u8).collect();
        let c = checksum(&base);
        for k in 0..base.len() {
            for x in [1u8, 0x80, 0xff, 0x5a] {
                let mut b = base.clone();
                b[k] ^= x;
                assert_ne!(checksum(&b), c, "byte {k} ^ {x:#x}");
            }
        }
        assert_ne!(checksum(&base[..202]), c);
        let mut longer = base.clone();
        longer.push(0);
        assert_ne!(checksum(&longer), c);
        assert_eq!(checksum(&base), c);
    }
}
