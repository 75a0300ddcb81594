//! Baseline: image moments — the principal axis, with the third moment choosing its direction.

use super::paper::OverlapFitness;
use super::symmetry::detect_symmetry;
use super::{about_centroids, Candidate, Conclusion, Search, Symmetry};
use crate::geometry::wrap_deg;
use crate::math;
use crate::segment::Silhouette;
use rand_pcg::Pcg64Mcg;

/// The moments baseline as a one-generation search, scored with the paper's overlap.
pub struct Moments {
    angle: f64,
    /// The overlap at `angle`.
    at_angle: f64,
    fitness: OverlapFitness,
}

impl Moments {
    /// The angle of the pair's principal axes.
    pub fn new(fitness: OverlapFitness) -> Self {
        let angle = moments_angle(fitness.reference(), fitness.test());
        Moments {
            angle,
            at_angle: fitness.evaluate(angle),
            fitness,
        }
    }
}

impl Search for Moments {
    fn step(&mut self, _rng: &mut Pcg64Mcg) {}
    fn done(&self) -> bool {
        true
    }
    fn best(&self) -> Candidate {
        about_centroids(self.angle, self.at_angle, &self.fitness)
    }
    fn population(&self) -> Vec<(f64, f64)> {
        vec![(self.angle, self.at_angle)]
    }
    fn evaluations(&self) -> usize {
        1
    }
    fn symmetry(&self, reference: &Silhouette) -> Symmetry {
        detect_symmetry(reference)
    }
    /// The angle as it is; its rival is the opposite direction of the axis (unless the reference is symmetric).
    fn conclude(&self, symmetry: &Symmetry) -> Conclusion {
        let flipped = self.fitness.evaluate(wrap_deg(self.angle + 180.0));
        Conclusion {
            best: Search::best(self),
            rival: if symmetry.order == 1 { flipped } else { 0.0 },
            evaluations: 2,
        }
    }
}

/// Orientation of the principal axis, as a unit direction whose third moment along it is non-negative
/// (so the 180° ambiguity of the axis is resolved by the skew of the shape).
fn principal_direction(s: &Silhouette) -> (f64, f64) {
    let ([m20, m11, m02], _) = s.central_moments();
    let phi = 0.5 * math::atan2(2.0 * m11, m20 - m02);
    let (dy, dx) = math::sin_cos(phi);
    let (cx, cy) = s.centroid();
    let mut skew = 0.0;
    for (i, _) in s.mask().iter().enumerate().filter(|(_, &m)| m) {
        let t = ((i % s.width()) as f64 + 0.5 - cx) * dx + ((i / s.width()) as f64 + 0.5 - cy) * dy;
        skew += t * t * t;
    }
    if skew < 0.0 {
        (-dx, -dy)
    } else {
        (dx, dy)
    }
}

/// Moments baseline: the angle between the principal axes, with the third-moment sign choosing the direction.
/// Returns the CCW angle in [0, 360).
pub fn moments_angle(reference: &Silhouette, test: &Silhouette) -> f64 {
    let (rx, ry) = principal_direction(reference);
    let (tx, ty) = principal_direction(test);
    // Directions are measured with y down; a CCW-on-screen rotation by θ decreases that angle by θ.
    wrap_deg((math::atan2(ry, rx) - math::atan2(ty, tx)).to_degrees())
}
