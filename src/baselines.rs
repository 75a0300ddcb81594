//! Classical baselines on the same silhouettes, so comparisons are made on identical inputs:
//! an exhaustive angle grid with the robust fitness, and image moments.

use crate::geometry::wrap_deg;
use crate::math;
use crate::robust::{Genes, Problem};
use crate::silhouette::Silhouette;

/// Angle step of the exhaustive grid, degrees.
pub const GRID_STEP_DEG: f64 = 1.0;

/// Exhaustive search state: the grid is evaluated in chunks so that it can be animated like a GA.
pub struct Exhaustive {
    /// (genes, fitness) for each grid angle evaluated so far.
    pub grid: Vec<(Genes, f64)>,
    next: usize,
}

impl Exhaustive {
    /// Number of grid angles.
    pub fn len() -> usize {
        (360.0 / GRID_STEP_DEG).round() as usize
    }

    /// A fresh search.
    pub fn new() -> Self {
        Exhaustive {
            grid: Vec::with_capacity(Self::len()),
            next: 0,
        }
    }

    /// Evaluates the next `chunk` grid angles at the working level (scale and shift from the moments).
    pub fn step(&mut self, problem: &Problem, chunk: usize) {
        let end = (self.next + chunk).min(Self::len());
        for i in self.next..end {
            let mut g = problem.init;
            g[0] = i as f64 * GRID_STEP_DEG;
            self.grid.push((g, problem.work.score(&g)));
        }
        self.next = end;
    }

    /// True when the whole grid has been evaluated.
    pub fn done(&self) -> bool {
        self.next >= Self::len()
    }

    /// Up to `k` local maxima of the (circular) grid, best first.
    pub fn peaks(&self, k: usize) -> Vec<(Genes, f64)> {
        let n = self.grid.len();
        let mut peaks: Vec<(Genes, f64)> = (0..n)
            .filter(|&i| {
                let f = self.grid[i].1;
                f >= self.grid[(i + n - 1) % n].1 && f > self.grid[(i + 1) % n].1
            })
            .map(|i| self.grid[i])
            .collect();
        peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
        peaks.truncate(k);
        peaks
    }
}

impl Default for Exhaustive {
    fn default() -> Self {
        Self::new()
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
