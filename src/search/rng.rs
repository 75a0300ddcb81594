//! Random draws used by the searches, from any `rand_core` generator (portable: same seed, same bits).

use crate::math;
use rand_core::Rng;

/// Uniform integer in 0..n (n ≥ 1) without modulo bias worth caring about for n ≤ 512.
pub(crate) fn below(rng: &mut impl Rng, n: usize) -> usize {
    ((rng.next_u32() as u64 * n as u64) >> 32) as usize
}

/// Uniform in [0, 1) from 53 random bits.
pub(crate) fn uniform(rng: &mut impl Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Standard normal by Box–Muller (portable: no platform math beyond ln/sqrt/cos).
pub(crate) fn normal(rng: &mut impl Rng) -> f64 {
    let u1 = 1.0 - uniform(rng);
    let u2 = uniform(rng);
    (-2.0 * math::ln(u1)).sqrt() * math::cos(std::f64::consts::TAU * u2)
}
