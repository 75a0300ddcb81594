//! The reference's rotational symmetry (k-fold or circular), detected from its self-similarity under the robust
//! fitness: an angle and its symmetric copies fit equally well, so the estimate reports them all.

use super::fitness::{halved_sdf, sdf_of, Level};
use crate::geometry::{angle_error, wrap_deg};
use crate::segment::field::Field;
use crate::segment::Silhouette;
use std::sync::Arc;

/// The reference's rotational symmetry, detected from its self-similarity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Symmetry {
    /// 1 none, k k-fold, 0 circular.
    pub order: u32,
}

impl Symmetry {
    /// Whether angles `a` and `b` are the same up to the symmetry, within `tol` degrees.
    pub fn equivalent(&self, a: f64, b: f64, tol: f64) -> bool {
        match self.order {
            0 => true,
            k => angle_error(a, b, 360.0 / k as f64) <= tol,
        }
    }

    /// The symmetric copies of `angle`, ascending (just `angle` for order 1 and 0).
    pub fn equivalents(&self, angle: f64) -> Vec<f64> {
        let k = self.order.max(1);
        let mut v: Vec<f64> = (0..k)
            .map(|j| wrap_deg(angle + 360.0 * j as f64 / k as f64))
            .collect();
        crate::order::sort_by_f64(&mut v, |&a| a);
        v
    }
}

/// Self-similarity score above which a rotation of the reference counts as "fits equally well".
const SYMMETRY_SCORE: f64 = 0.90;

/// Detects k-fold symmetry (k ≤ 12) or circularity: the reference is matched against itself rotated by 360/k
/// (with a small local search, since real objects are only nearly symmetric) using the robust fitness.
pub fn detect_symmetry(reference: &Silhouette) -> Symmetry {
    let sdf = sdf_of(reference);
    let sdf = if sdf.width.max(sdf.height) >= 64 {
        halved_sdf(&sdf)
    } else {
        sdf
    };
    symmetry_from_sdf(&Arc::new(sdf), reference)
}

/// [`detect_symmetry`] from the reference's signed distance field (at any level of the pyramid).
pub(crate) fn symmetry_from_sdf(sdf: &Arc<Field>, reference: &Silhouette) -> Symmetry {
    let factor = sdf.width as f64 / reference.width() as f64;
    let level = Level::new(
        sdf,
        Arc::clone(sdf),
        reference.centroid(),
        factor,
        2.0,
        128,
        2.0,
    );
    let fits = |angle: f64| {
        let g = [angle, 0.0, 0.0, 0.0];
        // Cheap screen first: a rotation that is far off at the nominal angle is not a symmetry.
        if level.score(&g) < 0.75 * SYMMETRY_SCORE {
            return false;
        }
        let g = level.refine(&g, 4);
        // Only a rotation close to the nominal one counts: 1° keeps 360/11 from passing for a 10-fold star
        // (adjacent orders up to 12 are more than 2.7° apart).
        angle_error(g[0], angle, 360.0) < 1.0 && level.score(&g) >= SYMMETRY_SCORE
    };
    // A circular object fits at unrelated angles as they are, without any local search.
    let circular = [13.0, 47.0, 101.0, 163.0]
        .iter()
        .all(|&a| level.score(&[a, 0.0, 0.0, 0.0]) >= SYMMETRY_SCORE);
    if circular {
        return Symmetry { order: 0 };
    }
    for k in (2..=12u32).rev() {
        if fits(360.0 / k as f64) {
            return Symmetry { order: k };
        }
    }
    Symmetry { order: 1 }
}
