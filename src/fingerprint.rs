//! FNV-1a (64 bit): the content fingerprint of input files (suites, worlds,
//! vehicles), so outputs can say which inputs they came from.

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}
