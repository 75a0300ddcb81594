//! The robust fitness, shared by the robust GA, the exhaustive grid and the refinement: a coarse-to-fine pyramid
//! and Gauss–Newton refinement on it.
//!
//! The fitness is a truncated signed-distance match: reference points on a band around the boundary must land
//! where the test's signed distance equals their own. It is smooth (bilinear), sub-pixel (the signed distance is
//! refined from the anti-aliased soft mask), and robust to occlusion (a hidden part of the boundary costs a
//! bounded amount, and the shift is searched rather than taken from centroids).

// Small fixed-size linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::edges::EdgePair;
use crate::lanes::{Quads, F4};
use crate::math;
use crate::segment::field::{signed_distance, Field};
use crate::segment::Silhouette;
use std::sync::Arc;

/// Signed distance field of a silhouette's soft mask, capped.
pub fn sdf_of(s: &Silhouette) -> Field {
    signed_distance(s.soft(), s.width(), s.height(), SDF_CAP)
}

/// The signed distance field at half resolution, in that resolution's pixels.
pub fn halved_sdf(f: &Field) -> Field {
    let mut h = f.halved();
    h.data.iter_mut().for_each(|v| *v *= 0.5);
    h
}

/// Genes of one robust individual, in the working frame: angle (degrees, CCW), ln(scale), shift x, shift y (px).
pub type Genes = [f64; 4];

/// One level of the pyramid for the signed-distance fitness.
#[derive(Clone, Debug)]
pub struct Level {
    /// Pixels of this level per working pixel.
    factor: f64,
    /// Reference pivot (its centroid) in this level's pixels.
    pivot: (f32, f32),
    /// The test's signed distance field (shared: the reverse level's is the reference's own).
    test_sdf: Arc<Field>,
    /// Reference band points: offset from the pivot (x, y) and their own signed distance.
    points: Quads,
    /// Truncation of the squared residual, in this level's pixels.
    tau: f32,
}

/// Reference points of the GA's (coarse) fitness: the cost of one evaluation is proportional to it.
const COARSE_POINTS: usize = 128;
/// Groups of four points between the checks of [`Level::score_above`].
const BOUND_GROUPS: usize = 8;
/// Reference points of the working-level polish.
const WORK_POINTS: usize = 500;
/// Reference points of the soft-mask refinement.
const SOFT_POINTS: usize = 500;

/// Cap of the signed distance fields (level pixels): beyond it every mismatch costs the same.
const SDF_CAP: f32 = 8.0;

impl Level {
    /// Builds a level from the signed distance fields of reference and test (same resolution).
    pub fn new(
        ref_sdf: &Field,
        test_sdf: Arc<Field>,
        pivot: (f64, f64),
        factor: f64,
        band: f32,
        max_points: usize,
        tau: f32,
    ) -> Self {
        let points = Level::model(ref_sdf, pivot, factor, band, max_points);
        Level::of(points, test_sdf, pivot, factor, tau)
    }

    /// The reference's band points of a level (what [`Level::new`] takes from `ref_sdf`).
    fn model(
        ref_sdf: &Field,
        pivot: (f64, f64),
        factor: f64,
        band: f32,
        max_points: usize,
    ) -> Quads {
        let pivot = ((pivot.0 * factor) as f32, (pivot.1 * factor) as f32);
        band_points(ref_sdf, pivot, max_points, |d| d.abs() <= band)
    }

    /// A level from the reference's band points ([`Level::model`]) and the test's signed distance.
    fn of(points: Quads, test_sdf: Arc<Field>, pivot: (f64, f64), factor: f64, tau: f32) -> Self {
        Level {
            factor,
            pivot: ((pivot.0 * factor) as f32, (pivot.1 * factor) as f32),
            test_sdf,
            points,
            tau,
        }
    }

    /// The transform coefficients for `g` at this level: (a, b, tx, ty) with x' = tx + a·u + b·v,
    /// y' = ty − b·u + a·v (CCW on screen).
    #[inline]
    fn coefficients(&self, g: &Genes) -> (f32, f32, f32, f32) {
        let (s, c) = math::sin_cos(g[0].to_radians());
        let k = math::exp(g[1]);
        let f = self.factor;
        (
            (c * k) as f32,
            (s * k) as f32,
            (self.pivot.0 as f64 + f * g[2]) as f32,
            (self.pivot.1 as f64 + f * g[3]) as f32,
        )
    }

    /// Number of reference sample points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the level has no sample points (never, for a validated silhouette).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Fitness in [0, 1]: 1 − mean truncated squared signed-distance residual / τ².
    pub fn score(&self, g: &Genes) -> f64 {
        self.score_above(g, f64::NEG_INFINITY)
    }

    /// [`Level::score`] where only a score above `bound` matters: the residual sum only grows, so the points
    /// stop once the score of the sum so far is no more than `bound`, and that score (≤ `bound`) is returned.
    /// A score above `bound` is exact: it is the same sum in the same order.
    pub fn score_above(&self, g: &Genes, bound: f64) -> f64 {
        let (a, b, tx, ty) = self.coefficients(g);
        let t2 = self.tau * self.tau;
        let (a, b, tx, ty, t2v) = (
            F4::splat(a),
            F4::splat(b),
            F4::splat(tx),
            F4::splat(ty),
            F4::splat(t2),
        );
        let norm = self.points.len() as f32 * t2;
        // Four points per step, one partial sum per lane (the padding lanes weigh 0).
        let mut sum = F4::splat(0.0);
        for chunk in self.points.groups().chunks(BOUND_GROUPS) {
            for q in chunk {
                let x = tx + a * q.x + b * q.y;
                let y = ty - b * q.x + a * q.y;
                let d = self.test_sdf.sample_lanes(x, y) - q.value;
                sum = sum + t2v.pmin(d * d) * q.live;
            }
            let s = 1.0 - (sum.sum() / norm) as f64;
            if s <= bound {
                return s;
            }
        }
        1.0 - (sum.sum() / norm) as f64
    }

    /// Gauss–Newton (Levenberg–Marquardt damped) on the signed-distance residuals with Tukey weights,
    /// `iterations` steps. Returns the refined genes.
    pub fn refine(&self, g: &Genes, iterations: usize) -> Genes {
        let f = F4::splat(self.factor as f32);
        let (zero, one) = (F4::splat(0.0), F4::splat(1.0));
        let c2 = F4::splat(self.tau * self.tau);
        // Multiplying by the reciprocal: a division per point was the refinement's bottleneck.
        let inv_c = F4::splat(1.0 / self.tau);
        gauss_newton(g, iterations, |g| {
            let (a, b, tx, ty) = self.coefficients(g);
            let (a, b, nb) = (F4::splat(a), F4::splat(b), F4::splat(-b));
            let (tx, ty) = (F4::splat(tx), F4::splat(ty));
            let mut acc = Lanes::default();
            for q in self.points.groups() {
                let qx = a * q.x + b * q.y;
                let qy = nb * q.x + a * q.y;
                let (v, gx, gy) = self.test_sdf.sample_grad_lanes(tx + qx, ty + qy);
                let r = v - q.value;
                // Tukey's biweight, (1 − u²)² for |u| < 1 and 0 beyond: points beyond τ (occluded or clutter)
                // do not pull.
                let u = r * inv_c;
                let t = zero.pmax(one - u * u);
                acc.add(
                    &pose_jacobian(gx, gy, qx, qy, f),
                    r,
                    t * t * q.live,
                    c2.pmin(r * r) * q.live,
                );
            }
            acc.normal()
        })
    }
}

/// An even, deterministic subsample of the samples of `field` for which `in_band` holds: every stride-th one in
/// raster order, at most `max_points`, as (offset x, offset y from `pivot`, value). It keeps the cost of one
/// evaluation bounded. The band is counted first, so that only the kept samples are stored.
fn band_points(
    field: &Field,
    pivot: (f32, f32),
    max_points: usize,
    in_band: impl Fn(f32) -> bool,
) -> Quads {
    let total = field.data.iter().filter(|&&d| in_band(d)).count();
    let stride = total.div_ceil(max_points.max(1)).max(1);
    let mut points: Vec<[f32; 3]> = Vec::with_capacity(total.div_ceil(stride));
    let mut skip = 0;
    for (y, row) in field.data.chunks_exact(field.width).enumerate() {
        let fy = y as f32 + 0.5 - pivot.1;
        for (x, &d) in row.iter().enumerate() {
            if in_band(d) {
                if skip == 0 {
                    points.push([x as f32 + 0.5 - pivot.0, fy, d]);
                    skip = stride;
                }
                skip -= 1;
            }
        }
    }
    Quads::new(&points)
}

/// Jacobian of four residuals in the test field with gradients (`gx`, `gy`) at the transformed offsets (`qx`, `qy`)
/// (working-frame offsets rotated and scaled) with respect to the genes: angle in degrees, ln scale, shift ×
/// `factor` (level pixels). One row of lanes per gene, in single precision.
#[inline(always)]
fn pose_jacobian(gx: F4, gy: F4, qx: F4, qy: F4, factor: F4) -> [F4; 4] {
    // d q / d θ(rad) = (qy, −qx), and d/dθ° = d/dθrad · π/180; d q / d ln s = q; d / d shift = factor.
    let deg = F4::splat(std::f32::consts::PI / 180.0);
    [
        (gx * qy - gy * qx) * deg,
        gx * qx + gy * qy,
        gx * factor,
        gy * factor,
    ]
}

/// The normal equations of [`Normal`] accumulated four points at a time in single precision, one partial sum per
/// lane, so that a linearisation vectorises like the fitness does; the lanes are summed in double precision. The
/// upper triangle of JᵀWJ is stored row by row.
#[derive(Default)]
struct Lanes {
    jtj: [F4; 10],
    jtr: [F4; 4],
    cost: F4,
}

impl Lanes {
    /// Adds four points: Jacobian rows `j` (one per gene), residuals, weights and costs per lane.
    #[inline(always)]
    fn add(&mut self, j: &[F4; 4], r: F4, w: F4, cost: F4) {
        let wr = w * r;
        self.cost = self.cost + cost;
        for a in 0..4 {
            self.jtr[a] = self.jtr[a] + j[a] * wr;
        }
        let mut i = 0;
        for a in 0..4 {
            let wa = w * j[a];
            for b in a..4 {
                self.jtj[i] = self.jtj[i] + wa * j[b];
                i += 1;
            }
        }
    }

    /// The accumulated normal equations, lanes summed in double precision.
    fn normal(&self) -> Normal {
        let mut n = Normal {
            cost: self.cost.sum_f64(),
            ..Normal::default()
        };
        let mut i = 0;
        for a in 0..4 {
            n.jtr[a] = self.jtr[a].sum_f64();
            for b in a..4 {
                n.jtj[a][b] = self.jtj[i].sum_f64();
                i += 1;
            }
        }
        n
    }
}

/// Normal equations accumulator for a 4-parameter robust least-squares step.
#[derive(Default)]
struct Normal {
    jtj: [[f64; 4]; 4],
    jtr: [f64; 4],
    cost: f64,
}

/// Levenberg–Marquardt loop over a function that linearises the problem at `g`.
fn gauss_newton(g: &Genes, iterations: usize, linearise: impl Fn(&Genes) -> Normal) -> Genes {
    let mut cur = *g;
    let mut n = linearise(&cur);
    let mut lambda = 1e-3;
    for _ in 0..iterations {
        let mut m = n.jtj;
        for a in 0..4 {
            for b in 0..a {
                m[a][b] = m[b][a];
            }
            m[a][a] *= 1.0 + lambda;
            m[a][a] += 1e-9;
        }
        let Some(delta) = solve4(m, n.jtr.map(|v| -v)) else {
            break;
        };
        let mut next = cur;
        for a in 0..4 {
            next[a] += delta[a];
        }
        next[1] = next[1].clamp(LN_SCALE_RANGE.0, LN_SCALE_RANGE.1);
        let nn = linearise(&next);
        if nn.cost <= n.cost {
            cur = next;
            n = nn;
            lambda = (lambda * 0.3).max(1e-7);
            if delta[0].abs() < 1e-5 && delta[2].abs() < 1e-5 && delta[3].abs() < 1e-5 {
                break;
            }
        } else {
            // A rejected step that small means the pose has converged: more damping would only shrink it.
            if delta[0].abs() < 1e-5 && delta[2].abs() < 1e-5 && delta[3].abs() < 1e-5 {
                break;
            }
            lambda *= 10.0;
            if lambda > 1e4 {
                break;
            }
        }
    }
    cur
}

/// Solves a 4×4 linear system by Gaussian elimination with partial pivoting.
fn solve4(mut m: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for col in 0..4 {
        let piv = (col..4).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..4 {
            let f = m[row][col] / m[col][col];
            for k in col..4 {
                m[row][k] -= f * m[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0f64; 4];
    for row in (0..4).rev() {
        let s: f64 = (row + 1..4).map(|k| m[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / m[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The soft-mask level for the final sub-pixel refinement: intensity alignment of blurred anti-aliased masks.
#[derive(Clone, Debug)]
pub struct SoftLevel {
    factor: f64,
    pivot: (f32, f32),
    /// The test soft mask, blurred once (σ ≈ 1 px) to widen the basin of the intensity match.
    test: Field,
    /// Reference band points of the equally blurred reference: offset x, y from the pivot and value.
    points: Quads,
}

impl SoftLevel {
    /// The reference's band points of the level, from its soft mask at the refinement resolution.
    fn model(reference: &Silhouette, pivot: (f64, f64), factor: f64) -> Quads {
        let pivot = ((pivot.0 * factor) as f32, (pivot.1 * factor) as f32);
        band_points(&blurred_soft(reference), pivot, SOFT_POINTS, |v| {
            v > 0.01 && v < 0.99
        })
    }

    /// The level from the reference's band points ([`SoftLevel::model`]) and the test's soft mask.
    fn of(points: Quads, test: &Silhouette, pivot: (f64, f64), factor: f64) -> Self {
        SoftLevel {
            factor,
            pivot: ((pivot.0 * factor) as f32, (pivot.1 * factor) as f32),
            test: blurred_soft(test),
            points,
        }
    }

    /// Refines `g` by Gauss–Newton on the blurred soft masks.
    pub fn refine(&self, g: &Genes, iterations: usize) -> Genes {
        let f = self.factor;
        let (test, points) = (&self.test, &self.points);
        gauss_newton(g, iterations, |g| {
            let (s, c) = math::sin_cos(g[0].to_radians());
            let k = math::exp(g[1]);
            let (a, b) = ((c * k) as f32, (s * k) as f32);
            let (tx, ty) = (
                (self.pivot.0 as f64 + f * g[2]) as f32,
                (self.pivot.1 as f64 + f * g[3]) as f32,
            );
            let (a, b, nb) = (F4::splat(a), F4::splat(b), F4::splat(-b));
            let (tx, ty) = (F4::splat(tx), F4::splat(ty));
            let (one, sixteen, fj) = (F4::splat(1.0), F4::splat(16.0), F4::splat(f as f32));
            let mut acc = Lanes::default();
            for q in points.groups() {
                let qx = a * q.x + b * q.y;
                let qy = nb * q.x + a * q.y;
                let (val, gx, gy) = test.sample_grad_lanes(tx + qx, ty + qy);
                let r = val - q.value;
                // Cauchy weights, 1 / (1 + (r / 0.25)²): a hidden (occluded) part disagrees by ~0.5 and is
                // down-weighted. The Cauchy loss only judges trial steps.
                let spread = one + sixteen * r * r;
                let cost = F4::splat(0.0625) * spread.map(math::ln_f32) * q.live;
                acc.add(&pose_jacobian(gx, gy, qx, qy, fj), r, q.live / spread, cost);
            }
            acc.normal()
        })
    }
}

/// Allowed range of the log-scale gene: the test object may be 0.7× to 1.4× the reference.
pub const LN_SCALE_RANGE: (f64, f64) = (-0.356_674_943_938_732_4, 0.336_472_236_621_212_9);

/// Everything the robust search needs about a reference/test pair, precomputed once.
#[derive(Clone, Debug)]
pub struct Problem {
    /// GA level (half resolution when the working frame is large enough).
    pub coarse: Level,
    /// Working-resolution level: Gauss–Newton on signed distance, final scoring.
    pub work: Level,
    /// Refinement level (up to the refine resolution); None when `edges` polishes instead.
    pub fine: Option<SoftLevel>,
    /// Initial genes from moments: angle 0, scale from the area ratio, shift from the centroids.
    pub init: Genes,
    /// Working frame size (longest side), for bounds on the shift.
    pub frame: f64,
    /// The reference's signed distance at the GA level, kept for the symmetry analysis.
    pub reference_sdf: Arc<Field>,
    /// Test band points matched against the reference's signed distance (the inverse pose).
    pub reverse: Level,
    /// Reference and test centroids (pivots of the forward and reverse levels).
    pub pivots: ((f64, f64), (f64, f64)),
    /// Edge-direction similarity on the images ([`crate::search::edges`]), when the silhouettes came from camera
    /// frames: it ranks the leaders and gives the last polish.
    pub edges: Option<EdgePair>,
}

/// What the pyramid needs of the reference alone: its signed distance fields and each level's band points. A
/// prepared reference ([`crate::Reference`]) keeps it for every test of one working and refinement size.
#[derive(Clone, Debug)]
pub struct ReferenceFit {
    /// Signed distance at the working level (shared with every problem's reverse level).
    sdf: Arc<Field>,
    /// At the GA level: halved when the working frame is 64 px or more (`halved`; the test's is halved too, and
    /// its residuals are truncated at `coarse_tau`).
    coarse_sdf: Arc<Field>,
    halved: bool,
    coarse_tau: f32,
    coarse_factor: f64,
    coarse_points: Quads,
    work_points: Quads,
    /// Band points of the soft level, and its pixels per working pixel.
    fine_points: Quads,
    fine_factor: f64,
}

impl ReferenceFit {
    /// From the working silhouette and the (optional, larger) refinement one.
    pub fn new(reference: &Silhouette, fine: Option<&Silhouette>) -> Self {
        let pivot = reference.centroid();
        let frame = reference.width().max(reference.height()) as f64;
        let sdf = Arc::new(sdf_of(reference));
        let halved = frame >= 64.0;
        let (coarse_sdf, coarse_factor, coarse_band, coarse_tau) = if halved {
            let rc = halved_sdf(&sdf);
            let factor = rc.width as f64 / sdf.width as f64;
            (Arc::new(rc), factor, 2.0, 2.0)
        } else {
            (Arc::clone(&sdf), 1.0, 2.5, 3.0)
        };
        let coarse_points = Level::model(
            &coarse_sdf,
            pivot,
            coarse_factor,
            coarse_band,
            COARSE_POINTS,
        );
        let work_points = Level::model(&sdf, pivot, 1.0, 2.5, WORK_POINTS);
        let (fine_points, fine_factor) = match fine {
            Some(r) => {
                let f = r.width() as f64 / reference.width() as f64;
                (SoftLevel::model(r, pivot, f), f)
            }
            None => (SoftLevel::model(reference, pivot, 1.0), 1.0),
        };
        ReferenceFit {
            sdf,
            coarse_sdf,
            halved,
            coarse_tau,
            coarse_factor,
            coarse_points,
            work_points,
            fine_points,
            fine_factor,
        }
    }
}

/// A silhouette's soft mask, blurred once (σ ≈ 1 px).
fn blurred_soft(s: &Silhouette) -> Field {
    Field::blur_of(s.soft(), s.width(), s.height(), 1)
}

impl Problem {
    /// Precomputes the pyramid from the working silhouettes and the (optional, larger) refinement silhouettes.
    pub fn new(
        reference: &Silhouette,
        test: &Silhouette,
        fine: Option<(&Silhouette, &Silhouette)>,
    ) -> Self {
        let fit = ReferenceFit::new(reference, fine.map(|f| f.0));
        Problem::with(&fit, reference, test, fine.map(|f| f.1), None)
    }

    /// [`Problem::new`] with the reference's part made already (`fit`, from the same `reference` and refinement
    /// silhouette); `fine` is the test's refinement silhouette. With `edges` (camera frames), the edge directions
    /// give the last polish, so the soft refinement level is not made.
    pub fn with(
        fit: &ReferenceFit,
        reference: &Silhouette,
        test: &Silhouette,
        fine: Option<&Silhouette>,
        edges: Option<EdgePair>,
    ) -> Self {
        let pivot = reference.centroid();
        let frame = reference.width().max(reference.height()) as f64;
        let ts = Arc::new(sdf_of(test));
        let coarse_test = if fit.halved {
            Arc::new(halved_sdf(&ts))
        } else {
            Arc::clone(&ts)
        };
        let coarse = Level::of(
            fit.coarse_points.clone(),
            coarse_test,
            pivot,
            fit.coarse_factor,
            fit.coarse_tau,
        );
        // The reverse direction — test boundary onto the reference — scores what the forward one cannot see,
        // such as a test boundary that the pose leaves unexplained; it arbitrates between niche leaders.
        let test_pivot = test.centroid();
        let reverse = Level::new(
            &ts,
            Arc::clone(&fit.sdf),
            test_pivot,
            1.0,
            2.5,
            WORK_POINTS,
            3.0,
        );
        let work = Level::of(fit.work_points.clone(), ts, pivot, 1.0, 3.0);
        let fine = edges.is_none().then(|| {
            SoftLevel::of(
                fit.fine_points.clone(),
                fine.unwrap_or(test),
                pivot,
                fit.fine_factor,
            )
        });
        let (rc, tc) = (reference.centroid(), test.centroid());
        let ln_s = (0.5 * math::ln(test.area() as f64 / reference.area() as f64)).clamp(-0.2, 0.2);
        Problem {
            coarse,
            work,
            reverse,
            pivots: (pivot, test_pivot),
            fine,
            init: [0.0, ln_s, tc.0 - rc.0, tc.1 - rc.1],
            frame,
            reference_sdf: Arc::clone(&fit.coarse_sdf),
            edges,
        }
    }

    /// Quick polish of a niche leader at the GA level, so that rivals are compared at their best. Returns the
    /// genes and their coarse score.
    pub fn polish_coarse(&self, g: &Genes) -> (Genes, f64) {
        let r = self.coarse.refine(g, 4);
        let (s, s0) = (self.coarse.score(&r), self.coarse.score(g));
        if s >= s0 {
            (r, s)
        } else {
            (*g, s0)
        }
    }

    /// Two-way agreement at the working level: the mean of the forward score (reference onto test) and the
    /// reverse score (test onto reference under the inverse pose).
    pub fn two_way_score(&self, g: &Genes) -> f64 {
        self.two_way_score_with(g, self.work.score(g))
    }

    /// [`Problem::two_way_score`] when the forward score `self.work.score(g)` is already known.
    pub fn two_way_score_with(&self, g: &Genes, forward: f64) -> f64 {
        let ((prx, pry), (ptx, pty)) = self.pivots;
        let k = math::exp(-g[1]);
        let (s, c) = math::sin_cos(g[0].to_radians());
        // d' = P_r − P_t + (1/s)·R(−θ)(P_t − P_r − d): the inverse similarity about the test pivot.
        let (ox, oy) = crate::geometry::rotate_offset(c, -s, ptx - prx - g[2], pty - pry - g[3]);
        let inverse = [-g[0], -g[1], prx - ptx + k * ox, pry - pty + k * oy];
        0.5 * (forward + self.reverse.score(&inverse))
    }

    /// Full refinement of one candidate: signed-distance Gauss–Newton at the working level. Returns genes and the
    /// working-level score.
    pub fn polish(&self, g: &Genes) -> (Genes, f64) {
        let r = self.work.refine(g, 5);
        let s = self.work.score(&r);
        let g0 = self.work.score(g);
        if s >= g0 {
            (r, s)
        } else {
            (*g, g0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A soft disc (1 inside, 0 outside, anti-aliased over a pixel) of radius `r` about `c` on a 40 × 40 grid.
    fn disc(c: (f32, f32), r: f32) -> Vec<f32> {
        (0..40 * 40)
            .map(|i| {
                let (x, y) = ((i % 40) as f32 + 0.5 - c.0, (i / 40) as f32 + 0.5 - c.1);
                (r + 0.5 - (x * x + y * y).sqrt()).clamp(0.0, 1.0)
            })
            .collect()
    }

    #[test]
    fn a_bounded_score_is_the_score_above_its_bound_and_at_most_the_bound_below_it() {
        let sdf = |soft: Vec<f32>| signed_distance(&soft, 40, 40, SDF_CAP);
        let reference = sdf(disc((20.0, 20.0), 9.0));
        let test = Arc::new(sdf(disc((23.0, 18.0), 9.0)));
        let level = Level::new(&reference, test, (20.0, 20.0), 1.0, 2.5, 128, 3.0);
        for g in [
            [0.0, 0.0, 3.0, -2.0],
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.2, 6.0, 4.0],
        ] {
            let exact = level.score(&g);
            for bound in [-1.0, exact - 0.3, exact - 1e-6] {
                assert_eq!(
                    level.score_above(&g, bound).to_bits(),
                    exact.to_bits(),
                    "{g:?} {bound}"
                );
            }
            for bound in [exact, exact + 0.05, 1.0] {
                let s = level.score_above(&g, bound);
                assert!(s <= bound && s >= exact, "{g:?} {bound}: {s} vs {exact}");
            }
        }
        // The test disc's own pose scores best.
        assert!(level.score(&[0.0, 0.0, 3.0, -2.0]) > level.score(&[0.0, 0.2, 6.0, 4.0]));
    }

    #[test]
    fn solve4_solves() {
        let m = [
            [4.0, 1.0, 0.0, 0.0],
            [1.0, 3.0, 0.5, 0.0],
            [0.0, 0.5, 2.0, 0.1],
            [0.0, 0.0, 0.1, 1.0],
        ];
        let x = [1.0, -2.0, 0.5, 3.0];
        let b = [0, 1, 2, 3].map(|r| (0..4).map(|k| m[r][k] * x[k]).sum::<f64>());
        let got = solve4(m, b).unwrap();
        for k in 0..4 {
            assert!((got[k] - x[k]).abs() < 1e-12);
        }
    }
}
