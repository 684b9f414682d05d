//! The candidate stream's generator: xoshiro256++ (Blackman & Vigna, "Scrambled linear
//! pseudorandom number generators", ACM TOMS 47, 36, 2021). Four 64-bit words of state, a
//! period of 2^256 − 1, and one output costs a handful of adds, shifts and rotates (no
//! 128-bit multiply as in PCG-64), which matters at ~20 draws per accepted collision.
//! Replicas take disjoint subsequences: replica r starts r jumps of 2^128 steps ahead.

use core::convert::Infallible;

use rand::TryRng;

/// xoshiro256++ with SplitMix64 seeding and 2^128-step jumps between replica streams.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Xoshiro256PlusPlus {
    s: [u64; 4],
}

/// One SplitMix64 step, used to expand a 64-bit seed into the state.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Xoshiro256PlusPlus {
    /// Stream `stream` of `seed`: the state seeded from `seed` by SplitMix64, advanced by
    /// `stream` jumps of 2^128 steps.
    pub(crate) fn new(seed: u64, stream: u64) -> Self {
        let mut sm = seed;
        let mut s = [0u64; 4];
        for word in &mut s {
            *word = splitmix64(&mut sm);
        }
        // SplitMix64 is a bijection of its counter, so four consecutive outputs are never
        // all zero.
        let mut rng = Self { s };
        for _ in 0..stream {
            rng.jump();
        }
        rng
    }

    /// Advances the state by 2^128 steps.
    fn jump(&mut self) {
        const JUMP: [u64; 4] = [
            0x180e_c6d3_3cfd_0aba,
            0xd5a6_1266_f0c9_392c,
            0xa958_2618_e03f_c9aa,
            0x39ab_dc45_29b1_661c,
        ];
        let mut t = [0u64; 4];
        for word in JUMP {
            for bit in 0..64 {
                if word & (1u64 << bit) != 0 {
                    for (acc, s) in t.iter_mut().zip(&self.s) {
                        *acc ^= s;
                    }
                }
                self.step();
            }
        }
        self.s = t;
    }

    #[inline(always)]
    fn step(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }
}

impl TryRng for Xoshiro256PlusPlus {
    type Error = Infallible;

    #[inline(always)]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok((self.step() >> 32) as u32)
    }

    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.step())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let bytes = self.step().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn matches_the_reference_output() {
        // The reference implementation from the state {1, 2, 3, 4}.
        let mut rng = Xoshiro256PlusPlus { s: [1, 2, 3, 4] };
        let expected = [
            41943041u64,
            58720359,
            3588806011781223,
            3591011842654386,
            9228616714210784205,
            9973669472204895162,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn streams_differ_and_repeat() {
        let mut a = Xoshiro256PlusPlus::new(5, 0);
        let mut b = Xoshiro256PlusPlus::new(5, 1);
        let mut c = Xoshiro256PlusPlus::new(5, 1);
        let (xa, xb, xc) = (a.next_u64(), b.next_u64(), c.next_u64());
        assert_ne!(xa, xb);
        assert_eq!(xb, xc);
    }
}
