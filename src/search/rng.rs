//! Random draws used by the searches, from any `rand` generator. Each is defined bit for bit (no platform math
//! beyond the portable [`crate::math`]), so the same seed gives the same run on every target.

use crate::math;
use rand::{Rng, RngExt};

/// Uniform integer in 0..n (n ≥ 1) without modulo bias worth caring about for n ≤ 512.
pub(crate) fn below(rng: &mut impl Rng, n: usize) -> usize {
    ((rng.next_u32() as u64 * n as u64) >> 32) as usize
}

/// Uniform in [0, 1): `rand`'s standard draw, the top 53 bits of one `u64` times 2⁻⁵³.
pub(crate) fn uniform(rng: &mut impl Rng) -> f64 {
    rng.random::<f64>()
}

/// Standard normal by Box–Muller (portable: no platform math beyond ln/sqrt/cos).
pub(crate) fn normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - uniform(rng);
    let u2 = uniform(rng);
    (-2.0 * math::ln(u1)).sqrt() * math::cos(std::f64::consts::TAU * u2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn uniform_is_the_top_53_bits() {
        let mut a = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let mut b = a.clone();
        for _ in 0..1000 {
            let bits = b.next_u64() >> 11;
            assert_eq!(uniform(&mut a), bits as f64 / (1u64 << 53) as f64);
        }
    }
}
