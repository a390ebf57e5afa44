//! The RNGs the learning tests draw from (tests only): a 64-bit LCG, and one whose every draw is
//! greedy at epsilon 0.

use rand_core::RngCore;

/// Knuth's MMIX LCG, the high 32 bits per draw.
pub(crate) struct Lcg(pub(crate) u64);

impl rand_core::SeedableRng for Lcg {
    type Seed = [u8; 8];
    fn from_seed(seed: [u8; 8]) -> Self {
        Lcg(u64::from_le_bytes(seed))
    }
}

impl RngCore for Lcg {
    fn next_u32(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 32) as u32
    }
    fn next_u64(&mut self) -> u64 {
        u64::from(self.next_u32()) << 32 | u64::from(self.next_u32())
    }
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        dest.iter_mut().for_each(|b| *b = self.next_u32() as u8);
    }
}

/// An RNG whose every draw is greedy at epsilon 0.
pub(crate) struct Greedy;

impl RngCore for Greedy {
    fn next_u32(&mut self) -> u32 {
        0x8000_0000
    }
    fn next_u64(&mut self) -> u64 {
        0x8000_0000
    }
    fn fill_bytes(&mut self, dest: &mut [u8]) {
        dest.fill(0);
    }
}
