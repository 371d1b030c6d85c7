//! Derivation of independent random streams from one run seed.
//!
//! Every random source (odometry noise, image noise, each GA, each particle filter, event
//! jitter) gets its own stream seeded by `stream_seed(run_seed, purpose)`, so adding a
//! noise source never shifts another. The mixing is SplitMix64 over the bytes of the
//! purpose label: fixed forever, independent of any crate's version.

/// One SplitMix64 step.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 32-byte ChaCha seed for the stream `purpose` of run `run_seed`.
pub fn stream_seed(run_seed: u64, purpose: &str) -> [u8; 32] {
    let mut h = splitmix(run_seed ^ 0x6669_656C_6473_696D); // "fieldsim"
    for b in purpose.bytes() {
        h = splitmix(h ^ u64::from(b));
    }
    let mut out = [0u8; 32];
    for (i, chunk) in out.chunks_mut(8).enumerate() {
        h = splitmix(h ^ i as u64);
        chunk.copy_from_slice(&h.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_purpose_and_seed_and_are_stable() {
        assert_ne!(stream_seed(1, "odometry"), stream_seed(1, "image-noise"));
        assert_ne!(stream_seed(1, "odometry"), stream_seed(2, "odometry"));
        assert_eq!(stream_seed(7, "mcl"), stream_seed(7, "mcl"));
        // golden (computed independently): the derivation must never change, it would
        // change every digest
        let s = stream_seed(42, "odometry");
        assert_eq!(
            u64::from_le_bytes(s[..8].try_into().unwrap()),
            0x1936_ffe8_5dd9_248b
        );
        assert_eq!(
            u64::from_le_bytes(s[24..].try_into().unwrap()),
            0x93d5_83c2_2b20_f850
        );
    }
}
