//! The transcendental functions the estimators use, from the `libm` crate on every target. Natively `f64::sin`
//! and friends call the platform's C library (glibc), in wasm Rust's own port of musl: the two differ in the last
//! bit now and then (the moments baseline's `atan2` did on a bundled sample), and one different bit can send a
//! genetic algorithm down another path. One implementation everywhere keeps same seed, same result.
//! (`sqrt` and the arithmetic are IEEE-exact on every target and need no help.)

/// (sin x, cos x).
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// cos x.
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// eˣ.
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// ln x.
#[inline]
pub(crate) fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// ln x in single precision.
#[inline]
pub(crate) fn ln_f32(x: f32) -> f32 {
    libm::logf(x)
}

/// atan2(y, x).
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}
