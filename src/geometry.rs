//! Angles and in-plane poses. Angles are counter-clockwise **as seen on screen** (x right, y down), in degrees.

use crate::math;

/// Wraps any angle into [0, 360).
pub fn wrap_deg(a: f64) -> f64 {
    let r = a.rem_euclid(360.0);
    if r >= 360.0 {
        0.0
    } else {
        r
    }
}

/// Smallest absolute difference between two angles modulo `period` degrees (360 / symmetry order).
pub fn angle_error(a: f64, b: f64, period: f64) -> f64 {
    let d = (a - b).rem_euclid(period);
    d.min(period - d)
}

/// Rotation that turns a reference offset into a test offset for a CCW-on-screen angle: with y pointing down,
/// `x' = x cos θ + y sin θ`, `y' = −x sin θ + y cos θ` (a point to the right of the pivot moves up for θ = 90°).
#[inline]
pub fn rotate_offset(cos: f64, sin: f64, x: f64, y: f64) -> (f64, f64) {
    (cos * x + sin * y, -sin * x + cos * y)
}

/// A similarity transform from the reference frame to the test frame: rotate by `angle_deg` (CCW on screen) and
/// scale by `scale` about `pivot` (in reference pixels), then translate so the pivot lands on `pivot + shift`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// CCW angle in degrees.
    pub angle_deg: f64,
    /// Isotropic scale factor (test size / reference size).
    pub scale: f64,
    /// Where the reference pivot lands, minus the pivot: (dx, dy) in pixels.
    pub shift: (f64, f64),
}

impl Pose {
    /// Maps a reference point to the test frame, rotating about `pivot`.
    #[inline]
    pub fn apply(&self, pivot: (f64, f64), p: (f64, f64)) -> (f64, f64) {
        let (s, c) = math::sin_cos(self.angle_deg.to_radians());
        let (x, y) = rotate_offset(c * self.scale, s * self.scale, p.0 - pivot.0, p.1 - pivot.1);
        (pivot.0 + self.shift.0 + x, pivot.1 + self.shift.1 + y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_error() {
        assert_eq!(wrap_deg(-10.0), 350.0);
        assert_eq!(wrap_deg(720.0), 0.0);
        assert!((angle_error(359.0, 1.0, 360.0) - 2.0).abs() < 1e-12);
        assert!((angle_error(10.0, 185.0, 180.0) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn ccw_on_screen_moves_right_to_up() {
        let p = Pose {
            angle_deg: 90.0,
            scale: 1.0,
            shift: (0.0, 0.0),
        };
        let (x, y) = p.apply((0.0, 0.0), (1.0, 0.0));
        assert!(x.abs() < 1e-12 && (y + 1.0).abs() < 1e-12);
    }
}
