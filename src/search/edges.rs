//! Edge-direction similarity (Steger, "Similarity measures for occlusion, clutter, and illumination invariant
//! object recognition", DAGM 2001): the score of a pose is the mean absolute cosine between the reference's image
//! gradient directions at its edge points and the test image's gradient directions where the pose maps them.
//!
//! It reads the images, not the silhouettes, so a shadow or stain fused to a silhouette of a camera frame, or a
//! chrome part the thresholds missed, does not move the angle: the reference's points lie on its sharp edges, and a
//! soft shadow boundary in the test barely answers them. The absolute value ignores contrast reversal (a dark
//! handle on a light bench, a bright shaft on a grey one). The robust search uses it to rank its niche leaders and
//! for the last polish whenever a silhouette came from flattened channels ([`crate::segment::locate`]).

use crate::image::ColorPlanes;
use crate::math;
use crate::search::fitness::Genes;
use crate::segment::field::Field;
use crate::segment::silhouette::Silhouette;

/// Model points taken from the reference's edges.
const EDGE_POINTS: usize = 300;
/// Reference pixels this far outside its silhouette (level pixels) still give model points: the outline's
/// gradient peaks on the boundary, half inside and half outside.
const MODEL_REACH: f64 = 2.0;

/// The reference's edge model and the test's gradient directions at one resolution.
#[derive(Clone, Debug)]
pub struct EdgeLevel {
    /// Pixels of this level per working pixel.
    factor: f64,
    /// Reference pivot in this level's pixels.
    pivot: (f64, f64),
    /// Test gradient, x and y, divided by √(|∇|² + τ²): about unit length on edges, small on flat or soft parts.
    test: (Field, Field),
    /// Model points: offset from the pivot (x, y) and unit gradient direction (x, y).
    points: Vec<[f32; 4]>,
}

impl EdgeLevel {
    /// Builds the model from the reference's gradient and silhouette (same resolution) and the test's gradient
    /// directions (gradients from [`gradient`], with their planes' width and height); `pivot` is the reference
    /// pivot in working pixels, `factor` this level's pixels per working pixel.
    fn new(
        reference: &Gradient,
        silhouette: &Silhouette,
        test: &Gradient,
        pivot: (f64, f64),
        factor: f64,
    ) -> Self {
        let pivot = (pivot.0 * factor, pivot.1 * factor);
        let (rgx, rgy) = (&reference.x, &reference.y);
        let (w, h) = (reference.width, reference.height);
        // Candidates: pixels near the silhouette, strongest gradients first. (Magnitudes by sqrt, which is
        // IEEE-exact, not hypot, which is the platform's libm: see `crate::math`.)
        let near = near_mask(silhouette, MODEL_REACH);
        let mut candidates: Vec<(f32, usize)> = (0..w * h)
            .filter(|&i| near[i])
            .map(|i| ((rgx[i] * rgx[i] + rgy[i] * rgy[i]).sqrt(), i))
            .filter(|&(m, _)| m > 1.0)
            .collect();
        // The strongest 2N (a strict order: ties go to the earlier pixel, so the set is unique), thinned to N in
        // raster order so that the points spread along the outline.
        let order = |a: &(f32, usize), b: &(f32, usize)| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1));
        if candidates.len() > 2 * EDGE_POINTS {
            candidates.select_nth_unstable_by(2 * EDGE_POINTS, order);
        }
        candidates.truncate(2 * EDGE_POINTS);
        candidates.sort_by_key(|c| c.1);
        let stride = candidates.len().div_ceil(EDGE_POINTS).max(1);
        let points = candidates
            .iter()
            .step_by(stride)
            .map(|&(m, i)| {
                let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                [
                    (x - pivot.0) as f32,
                    (y - pivot.1) as f32,
                    rgx[i] / m,
                    rgy[i] / m,
                ]
            })
            .collect();
        let (tgx, tgy) = (&test.x, &test.y);
        // τ: the test's typical gradient, so that noise and soft shadows count for little.
        let mut mags: Vec<f32> = tgx
            .iter()
            .zip(tgy)
            .map(|(x, y)| (x * x + y * y).sqrt())
            .collect();
        let mid = mags.len() / 2;
        let tau = mags.select_nth_unstable_by(mid, f32::total_cmp).1.max(1.0) * 2.0;
        let t2 = tau * tau;
        let norm = |gx: &[f32], gy: &[f32], first: bool| -> Vec<f32> {
            gx.iter()
                .zip(gy)
                .map(|(&x, &y)| (if first { x } else { y }) / (x * x + y * y + t2).sqrt())
                .collect()
        };
        let (tw, th) = (test.width, test.height);
        EdgeLevel {
            factor,
            pivot,
            test: (
                Field {
                    width: tw,
                    height: th,
                    data: norm(tgx, tgy, true),
                },
                Field {
                    width: tw,
                    height: th,
                    data: norm(tgx, tgy, false),
                },
            ),
            points,
        }
    }

    /// Number of model points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the reference gave no edge points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Mean absolute cosine in [0, 1) between the model's directions, turned by the pose, and the test's.
    pub fn score(&self, g: &Genes) -> f64 {
        if self.points.is_empty() {
            return 0.0;
        }
        let (s, c) = math::sin_cos(g[0].to_radians());
        let k = math::exp(g[1]);
        let (a, b) = ((c * k) as f32, (s * k) as f32);
        let (cs, sn) = (c as f32, s as f32);
        let tx = (self.pivot.0 + self.factor * g[2]) as f32;
        let ty = (self.pivot.1 + self.factor * g[3]) as f32;
        let mut sum = 0f32;
        for &[u, v, dx, dy] in &self.points {
            let (x, y) = (tx + a * u + b * v, ty - b * u + a * v);
            // The two fields share their size: one cell lookup serves both.
            let (idx, ax, ay) = self.test.0.cell(x, y);
            let (ex, ey) = (
                self.test.0.bilinear(idx, ax, ay),
                self.test.1.bilinear(idx, ax, ay),
            );
            sum += ((cs * dx + sn * dy) * ex + (-sn * dx + cs * dy) * ey).abs();
        }
        (sum / self.points.len() as f32) as f64
    }
}

/// The forward level (reference model onto the test) and the reverse one (test model onto the reference), so that
/// edges only one image has (a highlight, a shadow) weigh the same whichever image is the reference.
#[derive(Clone, Debug)]
pub struct EdgePair {
    forward: EdgeLevel,
    reverse: EdgeLevel,
    /// Reference and test pivots in working pixels.
    pivots: ((f64, f64), (f64, f64)),
}

impl EdgePair {
    /// Both levels from the two images' planes and silhouettes at one resolution (`factor` × working pixels).
    pub fn new(
        planes: (&ColorPlanes, &ColorPlanes),
        silhouettes: (&Silhouette, &Silhouette),
        pivots: ((f64, f64), (f64, f64)),
        factor: f64,
    ) -> Self {
        let (r, t) = (gradient(planes.0), gradient(planes.1));
        EdgePair {
            forward: EdgeLevel::new(&r, silhouettes.0, &t, pivots.0, factor),
            reverse: EdgeLevel::new(&t, silhouettes.1, &r, pivots.1, factor),
            pivots,
        }
    }

    /// True when either image gave no edge points.
    pub fn is_empty(&self) -> bool {
        self.forward.is_empty() || self.reverse.is_empty()
    }

    /// Mean of the forward score and the reverse score under the inverse pose.
    pub fn score(&self, g: &Genes) -> f64 {
        let ((prx, pry), (ptx, pty)) = self.pivots;
        let k = math::exp(-g[1]);
        let (s, c) = math::sin_cos(g[0].to_radians());
        let (ox, oy) = crate::geometry::rotate_offset(c, -s, ptx - prx - g[2], pty - pry - g[3]);
        let inverse = [-g[0], -g[1], prx - ptx + k * ox, pry - pty + k * oy];
        0.5 * (self.forward.score(g) + self.reverse.score(&inverse))
    }

    /// Pattern search from `g` on [`EdgePair::score`]: each gene stepped both ways, steps halved when nothing
    /// improves. Returns the genes, their score and the evaluations spent.
    pub fn refine(&self, g: &Genes) -> (Genes, f64, usize) {
        pattern_search(g, |g| self.score(g))
    }
}

/// Pattern search on `score` from `g` over the angle and the shift: each stepped both ways, steps halved when
/// nothing improves. The scale stays where the silhouettes put it: both frames come from one camera, and a free
/// scale lets a stray edge pull the pose. Returns the genes, their score and the evaluations spent.
fn pattern_search(g: &Genes, score: impl Fn(&Genes) -> f64) -> (Genes, f64, usize) {
    let mut best = *g;
    let mut value = score(g);
    // Steps in degrees and working pixels.
    let mut step: Genes = [1.0, 0.0, 0.5, 0.5];
    let mut evaluations = 1;
    while step[0] >= 0.02 && evaluations < MAX_EVALUATIONS {
        let mut moved = false;
        for d in [0, 2, 3] {
            for sign in [1.0, -1.0] {
                let mut trial = best;
                trial[d] += sign * step[d];
                let s = score(&trial);
                evaluations += 1;
                if s > value {
                    (best, value, moved) = (trial, s, true);
                    break;
                }
            }
        }
        if !moved {
            step.iter_mut().for_each(|v| *v *= 0.5);
        }
    }
    (best, value, evaluations)
}

/// Bound on one pattern search.
const MAX_EVALUATIONS: usize = 400;

/// An image's gradient, x and y, row-major.
struct Gradient {
    width: usize,
    height: usize,
    x: Vec<f32>,
    y: Vec<f32>,
}

/// Gray-level (mean of the channels) gradient by Sobel, after one 3 × 3 box blur against JPEG noise.
fn gradient(p: &ColorPlanes) -> Gradient {
    let (w, h) = (p.width, p.height);
    let gray: Vec<f32> = (0..w * h)
        .map(|i| (p.channels[0][i] + p.channels[1][i] + p.channels[2][i]) / 3.0)
        .collect();
    let at = |x: usize, y: usize| gray[y * w + x];
    let mut blur = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for yy in [y.saturating_sub(1), y, (y + 1).min(h - 1)] {
                for xx in [x.saturating_sub(1), x, (x + 1).min(w - 1)] {
                    s += at(xx, yy);
                }
            }
            blur[y * w + x] = s / 9.0;
        }
    }
    let b = |x: usize, y: usize| blur[y * w + x];
    let (mut gx, mut gy) = (vec![0f32; w * h], vec![0f32; w * h]);
    for y in 0..h {
        let (u, d) = (y.saturating_sub(1), (y + 1).min(h - 1));
        for x in 0..w {
            let (l, r) = (x.saturating_sub(1), (x + 1).min(w - 1));
            gx[y * w + x] =
                (b(r, u) + 2.0 * b(r, y) + b(r, d) - b(l, u) - 2.0 * b(l, y) - b(l, d)) / 8.0;
            gy[y * w + x] =
                (b(l, d) + 2.0 * b(x, d) + b(r, d) - b(l, u) - 2.0 * b(x, u) - b(r, u)) / 8.0;
        }
    }
    Gradient {
        width: w,
        height: h,
        x: gx,
        y: gy,
    }
}

/// Pixels within `reach` of the silhouette (a square neighbourhood, by two passes of running maxima).
fn near_mask(s: &Silhouette, reach: f64) -> Vec<bool> {
    let (w, h) = (s.width(), s.height());
    let r = reach.ceil() as usize;
    let m = s.mask();
    let mut rows = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if m[y * w + x] {
                rows[y * w + x.saturating_sub(r)..=y * w + (x + r).min(w - 1)].fill(true);
            }
        }
    }
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            if rows[y * w + x] {
                for yy in y.saturating_sub(r)..=(y + r).min(h - 1) {
                    out[yy * w + x] = true;
                }
            }
        }
    }
    out
}
