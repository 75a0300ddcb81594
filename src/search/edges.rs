//! Edge-direction similarity (Steger, "Similarity measures for occlusion, clutter, and illumination invariant
//! object recognition", DAGM 2001): the score of a pose is the mean absolute cosine between the reference's image
//! gradient directions at its edge points and the test image's gradient directions where the pose maps them.
//!
//! It reads the images, not the silhouettes, so a shadow or stain fused to a silhouette of a camera frame, or a
//! chrome part the thresholds missed, does not move the angle: the reference's points lie on its sharp edges, and a
//! soft shadow boundary in the test barely answers them. The absolute value ignores contrast reversal (a dark
//! handle on a light bench, a bright shaft on a grey one). The robust search uses it to rank its niche leaders and
//! for the last polish whenever a silhouette came from flattened channels ([`crate::segment::locate`]).
//!
//! The polish places edge points, so it answers to where the edges are; the last word on the angle goes to which
//! way they run ([`Orientations`]): between two camera frames the same tool's edges do not lie exactly where a
//! rigid turn would put them (perspective, the parallax of a thick head, a side wall seen in one frame only), and
//! a positional fit splits those differences by turning a degree or two, while the long edges' directions stay.

use crate::image::ColorPlanes;
use crate::lanes::F4;
use crate::math;
use crate::search::fitness::Genes;
use crate::segment::field::Field;
use crate::segment::silhouette::Silhouette;
use std::sync::Arc;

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
    /// The test's gradient directions.
    test: Arc<Directions>,
    /// Model points: offset from the pivot (x, y) and unit gradient direction (x, y).
    points: Vec<[f32; 4]>,
    /// The same points four at a time (the last group padded), for [`EdgeLevel::score`].
    quads: Vec<[F4; 4]>,
}

impl EdgeLevel {
    /// The level of `model` (offsets from the reference pivot in this level's pixels, from [`model_points`]) laid
    /// on the test's `directions`; `pivot` is the reference pivot in working pixels, `factor` this level's pixels
    /// per working pixel.
    fn new(
        model: Vec<[f32; 4]>,
        directions: &Arc<Directions>,
        pivot: (f64, f64),
        factor: f64,
    ) -> Self {
        EdgeLevel {
            factor,
            pivot: (pivot.0 * factor, pivot.1 * factor),
            test: Arc::clone(directions),
            quads: model
                .chunks(4)
                .map(|c| {
                    std::array::from_fn(|k| {
                        F4::new(std::array::from_fn(|l| c.get(l).map_or(0.0, |p| p[k])))
                    })
                })
                .collect(),
            points: model,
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

    /// Each point's absolute cosine under the pose `g`, in the model's order, after its offset from the pivot and
    /// its unit gradient direction (the model's, unturned).
    pub fn point_scores(&self, g: &Genes) -> Vec<(f32, f32, f32, f32, f32)> {
        let (s, c) = math::sin_cos(g[0].to_radians());
        let k = math::exp(g[1]);
        let (a, b) = ((c * k) as f32, (s * k) as f32);
        let (cs, sn) = (c as f32, s as f32);
        let tx = (self.pivot.0 + self.factor * g[2]) as f32;
        let ty = (self.pivot.1 + self.factor * g[3]) as f32;
        self.points
            .iter()
            .map(|&[u, v, dx, dy]| {
                let (x, y) = (tx + a * u + b * v, ty - b * u + a * v);
                let (ex, ey) = self.test.at(x, y);
                (
                    u,
                    v,
                    dx,
                    dy,
                    ((cs * dx + sn * dy) * ex + (-sn * dx + cs * dy) * ey).abs(),
                )
            })
            .collect()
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
        // Four points at a time, each lane the arithmetic of one point; the cosines are summed one by one in the
        // model's order, so the score does not depend on the grouping.
        let [a4, b4, tx4, ty4, cs4, sn4, nsn4] = [a, b, tx, ty, cs, sn, -sn].map(F4::splat);
        let mut sum = 0f32;
        for (group, &[u, v, dx, dy]) in self.quads.iter().enumerate() {
            let x = tx4 + a4 * u + b4 * v;
            let y = ty4 - b4 * u + a4 * v;
            let (ex, ey) = self.test.at_lanes(x, y);
            let cosine = ((cs4 * dx + sn4 * dy) * ex + (nsn4 * dx + cs4 * dy) * ey).abs();
            let live = (self.points.len() - 4 * group).min(4);
            for c in &cosine.to_array()[..live] {
                sum += c;
            }
        }
        (sum / self.points.len() as f32) as f64
    }
}

/// Where an object's model points may lie.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Anywhere on the object or within `MODEL_REACH` of it: its outline and its inner edges (a grip's
    /// border, a colour boundary), which tell one object's two ends apart.
    Object,
    /// Within `MODEL_REACH` of its outline only: what another unit of the same model shares with it, whatever
    /// the colour of its grip (the copies [`crate::Reference::find`] looks for).
    Outline,
}

/// The model of an image's object: up to `n` of its strongest gradients where `model` allows near `silhouette`
/// (same resolution), spread along the outline, each an offset from `pivot` (x, y) and a unit gradient
/// direction (x, y).
pub(crate) fn model_points(
    reference: &Gradient,
    silhouette: &Silhouette,
    pivot: (f64, f64),
    n: usize,
    model: Model,
) -> Vec<[f32; 4]> {
    let near = near_mask(silhouette, MODEL_REACH);
    model_points_in(reference, silhouette, near, pivot, n, model)
}

/// [`model_points`] with the pixels within [`MODEL_REACH`] of `silhouette` (`near`) made already.
fn model_points_in(
    reference: &Gradient,
    silhouette: &Silhouette,
    mut near: Vec<bool>,
    pivot: (f64, f64),
    n: usize,
    model: Model,
) -> Vec<[f32; 4]> {
    let (rgx, rgy) = (&reference.x, &reference.y);
    let (w, h) = (reference.width, reference.height);
    // Candidates: pixels near the silhouette, strongest gradients first. (Magnitudes by sqrt, which is
    // IEEE-exact, not hypot, which is the platform's libm: see `crate::math`.)
    if model == Model::Outline {
        // The object's pixels farther than the reach from the background are inner: the background's own
        // neighbourhood, intersected with the object's, is the band about the outline.
        let outside = near_mask_of(
            silhouette.mask(),
            silhouette.width(),
            silhouette.height(),
            MODEL_REACH,
            false,
        );
        near.iter_mut().zip(&outside).for_each(|(n, &o)| *n &= o);
    }
    let mut candidates: Vec<(f32, usize)> = (0..w * h)
        .filter(|&i| near[i])
        .map(|i| ((rgx[i] * rgx[i] + rgy[i] * rgy[i]).sqrt(), i))
        .filter(|&(m, _)| m > 1.0)
        .collect();
    // The strongest 2n (a strict order: ties go to the earlier pixel, so the set is unique), thinned to n in
    // raster order so that the points spread along the outline.
    let order = |a: &(f32, usize), b: &(f32, usize)| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1));
    if candidates.len() > 2 * n {
        candidates.select_nth_unstable_by(2 * n, order);
    }
    candidates.truncate(2 * n);
    crate::order::sort_by_f64(&mut candidates, |c| c.1 as f64);
    let stride = candidates.len().div_ceil(n).max(1);
    candidates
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
        .collect()
}

/// Bins of an [`Orientations`] histogram over 180° (a quarter of a degree each).
const ORIENTATION_BINS: usize = 720;
/// [`ORIENTATION_BINS`] per degree.
const BINS_PER_DEGREE: f64 = ORIENTATION_BINS as f64 / 180.0;
/// Standard deviation of an [`Orientations`] histogram's Gaussian smoothing, in bins (1°): about the spread of
/// the Sobel directions along a real edge.
const ORIENTATION_SMOOTHING: f64 = 4.0;
/// How far [`Orientations::align`] may move a polished angle, in bins (10°): further than a positional fit strays
/// on camera frames, far from the 90° a rectangle's other sides would need.
const ORIENTATION_REACH: i64 = 40;
/// Least [`Orientations::concentration`] of both images for [`Orientations::align`]: an object whose edges run
/// every which way (an apple, a disc) gets nothing from their directions, and its positional fit stands.
const LEAST_CONCENTRATION: f64 = 0.2;

/// The distribution of an object's edge orientations modulo 180° (counter-clockwise on screen): each pixel within
/// `MODEL_REACH` of its silhouette adds its gradient magnitude at its gradient's orientation, and the histogram
/// is smoothed. It does not depend on where the edges lie, only on which way they run.
#[derive(Clone, Debug)]
pub struct Orientations {
    bins: Vec<f64>,
    /// Length of the magnitude-weighted mean of the doubled orientations, in [0, 1]: 1 when every edge runs one
    /// way, near 0 when no way prevails.
    concentration: f64,
}

impl Orientations {
    /// The histogram of `gradient` over the pixels within [`MODEL_REACH`] of the silhouette (`near`, the band
    /// its model points come from too; same resolution).
    pub(crate) fn of(gradient: &Gradient, near: &[bool]) -> Self {
        let mut raw = vec![0f64; ORIENTATION_BINS];
        let (mut doubled, mut total) = ((0.0, 0.0), 0.0);
        for i in (0..near.len()).filter(|&i| near[i]) {
            let (gx, gy) = (gradient.x[i] as f64, gradient.y[i] as f64);
            let m2 = gx * gx + gy * gy;
            if m2 <= 1.0 {
                continue;
            }
            let m = m2.sqrt();
            // (cos 2θ, sin 2θ) · m, from the components alone.
            doubled.0 += (gx * gx - gy * gy) / m;
            doubled.1 += 2.0 * gx * gy / m;
            total += m;
            // y grows downwards: −gy makes the angle counter-clockwise on screen. Linear binning keeps a fraction
            // of a bin.
            let pos = math::atan2(-gy, gx).to_degrees().rem_euclid(180.0) * BINS_PER_DEGREE;
            let lo = pos.floor();
            let frac = pos - lo;
            let lo = lo as usize % ORIENTATION_BINS;
            raw[lo] += m * (1.0 - frac);
            raw[(lo + 1) % ORIENTATION_BINS] += m * frac;
        }
        let radius = (4.0 * ORIENTATION_SMOOTHING).ceil() as i64;
        let kernel: Vec<f64> = (-radius..=radius)
            .map(|d| math::exp(-0.5 * (d as f64 / ORIENTATION_SMOOTHING).powi(2)))
            .collect();
        // The histogram with `radius` bins of the other end on either side, so that bin b's taps are the run
        // from b on (wrapping indices per tap cost more than the smoothing's arithmetic).
        let r = radius as usize;
        let bins = wrapped(&raw, ORIENTATION_BINS - r, ORIENTATION_BINS + 2 * r)
            .windows(kernel.len())
            .map(|taps| kernel.iter().zip(taps).map(|(k, v)| k * v).sum())
            .collect();
        let concentration = if total > 0.0 {
            (doubled.0 * doubled.0 + doubled.1 * doubled.1).sqrt() / total
        } else {
            0.0
        };
        Orientations {
            bins,
            concentration,
        }
    }

    /// How much one orientation prevails, in [0, 1].
    pub fn concentration(&self) -> f64 {
        self.concentration
    }

    /// Σ_b self(b) · test(b + shift) for each of `shifts` consecutive shifts from `first`: how well these
    /// orientations, turned by each shift in bins, lie on `test`'s. Each sum runs over b in order; the shifts are
    /// summed side by side (one chain of additions per shift, which run in parallel and in vector lanes).
    fn correlations(&self, test: &Orientations, first: i64, shifts: usize) -> Vec<f64> {
        // Bin b's terms are the test's bins (first + b + d) mod n for d in 0..shifts: a run of the wrapped copy.
        let from = first.rem_euclid(ORIENTATION_BINS as i64) as usize;
        let turned = wrapped(&test.bins, from, ORIENTATION_BINS + shifts);
        let mut sums = vec![0.0; shifts];
        for (v, run) in self.bins.iter().zip(turned.windows(shifts)) {
            for (sum, t) in sums.iter_mut().zip(run) {
                *sum += v * t;
            }
        }
        sums
    }

    /// The turn (degrees CCW) within `ORIENTATION_REACH` of `around` that lays these orientations best on
    /// `test`'s, to a fraction of a bin (a parabola through the peak). `None` when the best lies at the edge of the
    /// reach (no peak there) or either object's edges have no prevailing direction (`LEAST_CONCENTRATION`).
    pub fn align(&self, test: &Orientations, around: f64) -> Option<f64> {
        if self.concentration.min(test.concentration) < LEAST_CONCENTRATION {
            return None;
        }
        let centre = (around * BINS_PER_DEGREE).round() as i64;
        let scores = self.correlations(
            test,
            centre - ORIENTATION_REACH,
            2 * ORIENTATION_REACH as usize + 1,
        );
        // The first best, and none at either end of the reach.
        let best = (0..scores.len()).fold(0, |b, i| if scores[i] > scores[b] { i } else { b });
        if best == 0 || best == scores.len() - 1 {
            return None;
        }
        let (l, c, r) = (scores[best - 1], scores[best], scores[best + 1]);
        let curvature = l - 2.0 * c + r;
        let offset = if curvature < 0.0 {
            0.5 * (l - r) / curvature
        } else {
            0.0
        };
        Some(((centre + best as i64 - ORIENTATION_REACH) as f64 + offset) / BINS_PER_DEGREE)
    }
}

/// `len` bins of the circular histogram `bins` from bin `first` on, round past the last one as often as needed.
fn wrapped(bins: &[f64], first: usize, len: usize) -> Vec<f64> {
    bins[first..]
        .iter()
        .chain(bins.iter().cycle())
        .take(len)
        .copied()
        .collect()
}

/// The forward level (reference model onto the test) and the reverse one (test model onto the reference), so that
/// edges only one image has (a highlight, a shadow) weigh the same whichever image is the reference.
#[derive(Clone, Debug)]
pub struct EdgePair {
    forward: EdgeLevel,
    reverse: EdgeLevel,
    /// The reference's and the test's edge orientations, when the pair was made for an estimate.
    orientations: Option<(Arc<Orientations>, Orientations)>,
    /// Reference and test pivots in working pixels.
    pivots: ((f64, f64), (f64, f64)),
}

impl EdgePair {
    /// Both levels from the two images' gradients and their silhouettes (same resolution, `factor` × working
    /// pixels), each model's points where `model` allows.
    pub fn of(
        images: (&EdgeImage, &EdgeImage),
        silhouettes: (&Silhouette, &Silhouette),
        pivots: ((f64, f64), (f64, f64)),
        factor: f64,
        model: Model,
    ) -> Self {
        let forward = EdgePair::model(images.0, silhouettes.0, pivots.0, factor, model);
        EdgePair::of_reference(images, forward, silhouettes.1, pivots, factor, model)
    }

    /// One image's model points as [`EdgePair::of`] takes them (its pivot in working pixels): what a pair of the
    /// same reference and any test shares.
    pub fn model(
        image: &EdgeImage,
        silhouette: &Silhouette,
        pivot: (f64, f64),
        factor: f64,
        model: Model,
    ) -> Vec<[f32; 4]> {
        model_points(
            &image.gradient,
            silhouette,
            scaled(pivot, factor),
            EDGE_POINTS,
            model,
        )
    }

    /// [`EdgePair::of`] with the reference's model points made already (`forward`, [`EdgePair::model`] of the
    /// reference's image and silhouette); `test` is the test's silhouette.
    pub fn of_reference(
        images: (&EdgeImage, &EdgeImage),
        forward: Vec<[f32; 4]>,
        test: &Silhouette,
        pivots: ((f64, f64), (f64, f64)),
        factor: f64,
        model: Model,
    ) -> Self {
        let reverse = EdgePair::model(images.1, test, pivots.1, factor, model);
        EdgePair::with(
            (images.0, forward),
            (images.1, reverse),
            pivots,
            factor,
            None,
        )
    }

    /// The pair of the two images' model points (the reference's onto the test's directions and the test's onto
    /// the reference's), with their orientations if made.
    fn with(
        (r, forward): (&EdgeImage, Vec<[f32; 4]>),
        (t, reverse): (&EdgeImage, Vec<[f32; 4]>),
        pivots: ((f64, f64), (f64, f64)),
        factor: f64,
        orientations: Option<(Arc<Orientations>, Orientations)>,
    ) -> Self {
        EdgePair {
            forward: EdgeLevel::new(forward, &t.directions, pivots.0, factor),
            reverse: EdgeLevel::new(reverse, &r.directions, pivots.1, factor),
            orientations,
            pivots,
        }
    }

    /// The turn the two objects' edge orientations agree on near `around` ([`Orientations::align`]), when the
    /// pair has them.
    pub fn aligned_turn(&self, around: f64) -> Option<f64> {
        let (reference, test) = self.orientations.as_ref()?;
        reference.align(test, around)
    }

    /// True when either image gave no edge points.
    pub fn is_empty(&self) -> bool {
        self.forward.is_empty() || self.reverse.is_empty()
    }

    /// The forward level.
    pub fn forward(&self) -> &EdgeLevel {
        &self.forward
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
        self.pattern_search(g, 0.0, &[0, 2, 3], (1.0, LAST_STEP))
    }

    /// [`EdgePair::refine`] stopped once the angle's step is below `COARSE_STEP`: enough to rank poses
    /// whose last fraction of a degree the edge orientations settle.
    pub fn refine_coarse(&self, g: &Genes) -> (Genes, f64, usize) {
        self.pattern_search(g, 0.0, &[0, 2, 3], (1.0, COARSE_STEP))
    }

    /// What [`EdgePair::refine`] does after [`EdgePair::refine_coarse`]: the two in turn end where the one would.
    pub fn refine_finish(&self, g: &Genes) -> (Genes, f64, usize) {
        self.pattern_search(g, 0.0, &[0, 2, 3], (COARSE_STEP / 2.0, LAST_STEP))
    }

    /// [`EdgePair::refine`] of the shift alone, the angle and the scale held.
    pub fn refine_shift(&self, g: &Genes) -> (Genes, f64, usize) {
        self.pattern_search(g, 0.0, &[2, 3], (1.0, LAST_STEP))
    }

    /// [`EdgePair::refine`] with the log scale free within ±`ln_scale` too.
    pub fn refine_within(&self, g: &Genes, ln_scale: f64) -> (Genes, f64, usize) {
        self.pattern_search(g, ln_scale, &[0, 1, 2, 3], (1.0, LAST_STEP))
    }

    /// Pattern search on [`EdgePair::score`] from `g` over `genes`: each stepped both ways, steps halved when
    /// nothing improves, the angle's from `first` down to `last` degrees and the others' in proportion (a gene not
    /// searched still times the halvings). The scale (gene 1) stays where the silhouettes put it unless
    /// `ln_scale` is positive, which frees it within that bound: both frames come from one camera, and a free scale
    /// lets a stray edge pull the pose. Returns the genes, their score and the evaluations spent. (A method rather
    /// than a function of a closure: one copy of the scoring loop in the module.)
    fn pattern_search(
        &self,
        g: &Genes,
        ln_scale: f64,
        genes: &[usize],
        (first, last): (f64, f64),
    ) -> (Genes, f64, usize) {
        let mut best = *g;
        let mut value = self.score(g);
        // Steps in degrees, log scale and working pixels.
        let mut step: Genes = [1.0, 0.02, 0.5, 0.5].map(|s| s * first);
        let mut evaluations = 1;
        // Trials known to score no better than `best` at this step, a bit per (gene, sign): a pass that ends in a
        // move repeats the other genes' failed trials at the same pose, and stepping back from a move lands on
        // the pose left. They are not scored again (the same genes score the same), but they count towards
        // [`MAX_EVALUATIONS`] as trials, so every search ends where it did when they were.
        let mut failed = 0u8;
        let mut trials = 1;
        while step[0] >= last && trials < MAX_EVALUATIONS {
            let mut moved = false;
            for &d in genes {
                for (side, sign) in [1.0, -1.0].into_iter().enumerate() {
                    let bit = 1 << (2 * d + side);
                    if failed & bit != 0 {
                        trials += 1;
                        continue;
                    }
                    let mut trial = best;
                    trial[d] += sign * step[d];
                    if d == 1 && trial[1].abs() > ln_scale {
                        continue;
                    }
                    let s = self.score(&trial);
                    evaluations += 1;
                    trials += 1;
                    if s > value {
                        // The step back is the pose left only if it rounds back to it exactly.
                        let back = trial[d] - sign * step[d] == best[d];
                        failed = if back { 1 << (2 * d + 1 - side) } else { 0 };
                        (best, value, moved) = (trial, s, true);
                        break;
                    }
                    failed |= bit;
                }
            }
            if !moved {
                step.iter_mut().for_each(|v| *v *= 0.5);
                failed = 0;
            }
        }
        (best, value, evaluations)
    }
}

/// A point in working pixels at a level `factor` × finer.
fn scaled(p: (f64, f64), factor: f64) -> (f64, f64) {
    (p.0 * factor, p.1 * factor)
}

/// The reference's side of an [`EdgePair`] with [`Model::Object`] points: its image at the level, its model and
/// its edge orientations, which a prepared reference keeps for every test.
#[derive(Clone, Debug)]
pub struct EdgeModel {
    image: EdgeImage,
    points: Vec<[f32; 4]>,
    orientations: Arc<Orientations>,
}

impl EdgeModel {
    /// From the reference's planes and silhouette at the level (`factor` × working pixels) and its pivot in
    /// working pixels.
    pub fn new(
        planes: &ColorPlanes,
        silhouette: &Silhouette,
        pivot: (f64, f64),
        factor: f64,
    ) -> Self {
        let image = EdgeImage::new(planes);
        let (orientations, points) =
            object_side(&image.gradient, silhouette, scaled(pivot, factor));
        EdgeModel {
            image,
            points,
            orientations: Arc::new(orientations),
        }
    }

    /// The pair against the test's image and silhouette at the same level, with both objects' orientations.
    pub fn pair(
        &self,
        test: (&EdgeImage, &Silhouette),
        pivots: ((f64, f64), (f64, f64)),
        factor: f64,
    ) -> EdgePair {
        let (image, silhouette) = test;
        let (orientations, reverse) =
            object_side(&image.gradient, silhouette, scaled(pivots.1, factor));
        EdgePair::with(
            (&self.image, self.points.clone()),
            (image, reverse),
            pivots,
            factor,
            Some((Arc::clone(&self.orientations), orientations)),
        )
    }
}

/// One image's side of an estimate's pair: its edge orientations and its [`Model::Object`] points about `pivot`
/// (level pixels), both from the pixels within [`MODEL_REACH`] of its silhouette, found once.
fn object_side(
    gradient: &Gradient,
    silhouette: &Silhouette,
    pivot: (f64, f64),
) -> (Orientations, Vec<[f32; 4]>) {
    let near = near_mask(silhouette, MODEL_REACH);
    let orientations = Orientations::of(gradient, &near);
    let points = model_points_in(
        gradient,
        silhouette,
        near,
        pivot,
        EDGE_POINTS,
        Model::Object,
    );
    (orientations, points)
}

/// Bound on one pattern search's trials.
const MAX_EVALUATIONS: usize = 400;
/// The pattern search's last angle step is the first below this (degrees): 1/32°.
const LAST_STEP: f64 = 0.02;
/// [`EdgePair::refine_coarse`]'s last angle step (degrees).
const COARSE_STEP: f64 = 0.25;

/// One image's side of an [`EdgePair`]: its gradient (for its model) and its gradient directions (for the other
/// image's model), made once for every pair it is in.
#[derive(Clone, Debug)]
pub struct EdgeImage {
    gradient: Gradient,
    directions: Arc<Directions>,
}

/// An image's gradient, x and y, divided by √(|∇|² + τ²): about unit length on edges, small on flat or soft
/// parts. The two components are interleaved, so that a point's lookup reads one cell.
#[derive(Clone, Debug)]
pub(crate) struct Directions {
    width: usize,
    height: usize,
    data: Vec<[f32; 2]>,
}

impl Directions {
    /// Both components, bilinear at (x, y) in pixels (pixel centres at i + 0.5), clamped to the frame: the
    /// arithmetic of [`Field::cell`] and [`Field::bilinear`] on each.
    #[inline(always)]
    fn at(&self, x: f32, y: f32) -> (f32, f32) {
        let (idx, ax, ay) = Field::cell_of(self.width, self.height, x, y);
        let (w, d) = (self.width, &self.data);
        let (v00, v10, v01, v11) = (d[idx], d[idx + 1], d[idx + w], d[idx + w + 1]);
        let lerp = |k: usize| {
            let top = v00[k] + ax * (v10[k] - v00[k]);
            let bot = v01[k] + ax * (v11[k] - v01[k]);
            top + ay * (bot - top)
        };
        (lerp(0), lerp(1))
    }

    /// [`Directions::at`] on four points at once, lane by lane the same arithmetic.
    #[inline(always)]
    fn at_lanes(&self, x: F4, y: F4) -> (F4, F4) {
        let w = self.width;
        let (half, zero) = (F4::splat(0.5), F4::splat(0.0));
        let fx = F4::splat((w - 1) as f32 - 1e-3).pmin(zero.pmax(x - half));
        let fy = F4::splat((self.height - 1) as f32 - 1e-3).pmin(zero.pmax(y - half));
        let (i, j) = (fx.grid_index(), fy.grid_index());
        let (ax, ay) = (fx - i.to_f4(), fy - j.to_f4());
        let idx = j.mul_add(w as i32, i).to_array();
        let cells = crate::lanes::pair_cells(&self.data, idx.map(|k| k as usize), w);
        let lerp = |k: usize| {
            let [v00, v10, v01, v11] = cells[k];
            let top = v00 + ax * (v10 - v00);
            let bot = v01 + ax * (v11 - v01);
            top + ay * (bot - top)
        };
        (lerp(0), lerp(1))
    }
}

impl EdgeImage {
    /// The gradient of `planes` and its directions.
    pub fn new(planes: &ColorPlanes) -> Self {
        let gradient = gradient(planes);
        let (gx, gy) = (&gradient.x, &gradient.y);
        // τ: the image's typical gradient, so that noise and soft shadows count for little.
        let mags: Vec<f32> = gx
            .iter()
            .zip(gy)
            .map(|(x, y)| (x * x + y * y).sqrt())
            .collect();
        let mid = mags.len() / 2;
        let tau = kth_non_negative(mags, mid).max(1.0) * 2.0;
        let t2 = tau * tau;
        let directions = Arc::new(Directions {
            width: gradient.width,
            height: gradient.height,
            data: gx
                .iter()
                .zip(gy)
                .map(|(&x, &y)| {
                    let n = (x * x + y * y + t2).sqrt();
                    [x / n, y / n]
                })
                .collect(),
        });
        EdgeImage {
            gradient,
            directions,
        }
    }
}

/// The `k`-th smallest of `values`, which are all ≥ 0 (`k` < their count). Such values order as their bits do, so
/// one counting pass over the bits' top 13 finds the bucket that holds the `k`-th, and only that bucket (a few
/// per cent of an image's gradient magnitudes) goes through the selection.
fn kth_non_negative(mut values: Vec<f32>, k: usize) -> f32 {
    const SHIFT: u32 = 19;
    let bucket_of = |v: f32| (v.to_bits() >> SHIFT) as usize;
    let mut counts = vec![0usize; 1 << (32 - SHIFT)];
    values.iter().for_each(|&v| counts[bucket_of(v)] += 1);
    let (mut below, mut bucket) = (0, 0);
    for (b, &c) in counts.iter().enumerate() {
        if below + c > k {
            bucket = b;
            break;
        }
        below += c;
    }
    // The bucket's values, moved to the front in place.
    let mut n = 0;
    for i in 0..values.len() {
        let v = values[i];
        if bucket_of(v) == bucket {
            values[n] = v;
            n += 1;
        }
    }
    *values[..n]
        .select_nth_unstable_by(k - below, f32::total_cmp)
        .1
}

/// An image's gradient, x and y, row-major.
#[derive(Clone, Debug)]
pub(crate) struct Gradient {
    pub width: usize,
    pub height: usize,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
}

/// Gray-level (mean of the channels) gradient by Sobel, after one 3 × 3 box blur against JPEG noise; the border
/// repeats the edge pixels.
pub(crate) fn gradient(p: &ColorPlanes) -> Gradient {
    let (w, h) = (p.width, p.height);
    let [r, g, b] = &p.channels;
    let gray: Vec<f32> = r
        .iter()
        .zip(g)
        .zip(b)
        .map(|((r, g), b)| (r + g + b) / 3.0)
        .collect();
    // Each output row is zeroed just before it is written, while it is in cache, not the whole plane ahead.
    let mut blur = Vec::with_capacity(w * h);
    for y in 0..h {
        let rows = neighbour_rows(&gray, w, h, y);
        blur.resize((y + 1) * w, 0f32);
        three_by_three(&mut blur[y * w..], rows, |[u, m, d]| {
            (0.0 + u[0] + u[1] + u[2] + m[0] + m[1] + m[2] + d[0] + d[1] + d[2]) / 9.0
        });
    }
    let (mut gx, mut gy) = (Vec::with_capacity(w * h), Vec::with_capacity(w * h));
    for y in 0..h {
        let rows = neighbour_rows(&blur, w, h, y);
        gx.resize((y + 1) * w, 0f32);
        gy.resize((y + 1) * w, 0f32);
        three_by_three(&mut gx[y * w..], rows, |[u, m, d]| {
            (u[2] + 2.0 * m[2] + d[2] - u[0] - 2.0 * m[0] - d[0]) / 8.0
        });
        three_by_three(&mut gy[y * w..], rows, |[u, _, d]| {
            (d[0] + 2.0 * d[1] + d[2] - u[0] - 2.0 * u[1] - u[2]) / 8.0
        });
    }
    Gradient {
        width: w,
        height: h,
        x: gx,
        y: gy,
    }
}

/// Rows y − 1, y and y + 1 of a `w` × `h` plane, clamped at the top and bottom.
fn neighbour_rows(plane: &[f32], w: usize, h: usize, y: usize) -> [&[f32]; 3] {
    [y.saturating_sub(1), y, (y + 1).min(h - 1)].map(|r| &plane[r * w..(r + 1) * w])
}

/// `out[x] = f(the 3 × 3 neighbourhood of x in rows)`, as [left, centre, right] of each row, the border columns
/// repeated. The inner pixels go through equal-length slices, which the compiler vectorises.
fn three_by_three(out: &mut [f32], rows: [&[f32]; 3], f: impl Fn([[f32; 3]; 3]) -> f32) {
    let w = out.len();
    let at = |x: usize| {
        let (l, r) = (x.saturating_sub(1), (x + 1).min(w - 1));
        rows.map(|row| [row[l], row[x], row[r]])
    };
    if w > 2 {
        let n = w - 2;
        let [u, m, d] = rows.map(|row| [&row[..n], &row[1..n + 1], &row[2..n + 2]]);
        for (i, o) in out[1..n + 1].iter_mut().enumerate() {
            *o = f([
                [u[0][i], u[1][i], u[2][i]],
                [m[0][i], m[1][i], m[2][i]],
                [d[0][i], d[1][i], d[2][i]],
            ]);
        }
    }
    out[0] = f(at(0));
    out[w - 1] = f(at(w - 1));
}

/// Pixels within `reach` of the silhouette (a square neighbourhood, by two passes of running maxima).
fn near_mask(s: &Silhouette, reach: f64) -> Vec<bool> {
    near_mask_of(s.mask(), s.width(), s.height(), reach, true)
}

/// Pixels within `reach` of a pixel of `mask` (`w` × `h`) that equals `value`.
fn near_mask_of(mask: &[bool], w: usize, h: usize, reach: f64, value: bool) -> Vec<bool> {
    let r = reach.ceil() as usize;
    // Separable, each pass an OR of shifted slices (which vectorises): along the rows, then down the columns.
    let mut rows: Vec<bool> = mask.iter().map(|&m| m == value).collect();
    let hits = rows.clone();
    for (src, dst) in hits.chunks_exact(w).zip(rows.chunks_exact_mut(w)) {
        for d in 1..=r.min(w - 1) {
            for (o, &a) in dst[..w - d].iter_mut().zip(&src[d..]) {
                *o |= a;
            }
            for (o, &b) in dst[d..].iter_mut().zip(&src[..w - d]) {
                *o |= b;
            }
        }
    }
    let mut out = rows.clone();
    for d in 1..=r.min(h - 1) {
        let (head, tail) = (&rows[..(h - d) * w], &rows[d * w..]);
        for (o, &b) in out[..(h - d) * w].iter_mut().zip(tail) {
            *o |= b;
        }
        for (o, &a) in out[d * w..].iter_mut().zip(head) {
            *o |= a;
        }
    }
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::image::RgbaImage;

    /// A `w` × `h` image of dark shape on a light ground, each pixel covered to the share of its 4 × 4 sub-samples
    /// for which `inside(x, y)` holds, and the shape's mask (pixels at least half covered).
    pub(crate) fn drawn(
        w: usize,
        h: usize,
        inside: impl Fn(f64, f64) -> bool,
    ) -> (ColorPlanes, Silhouette) {
        let mut data = Vec::with_capacity(w * h * 4);
        let mut mask = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let hits = (0..16)
                    .filter(|k| {
                        let (sx, sy) = ((k % 4) as f64 + 0.5, (k / 4) as f64 + 0.5);
                        inside(x as f64 + sx / 4.0, y as f64 + sy / 4.0)
                    })
                    .count();
                let v = (220 - hits * 180 / 16) as u8;
                data.extend_from_slice(&[v, v, v, 255]);
                mask.push(hits >= 8);
            }
        }
        let image = RgbaImage::from_rgba(w as u32, h as u32, data).unwrap();
        let planes = ColorPlanes::from_rgba(&image);
        (planes, Silhouette::from_mask(w, h, mask).unwrap())
    }

    #[test]
    fn the_kth_non_negative_value_is_the_selections() {
        // Gradient-like magnitudes: many zeros and repeats, a spread over several octaves, values that share a
        // bucket, and one of each size.
        let mut seed = 7u32;
        let mut next = move || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            seed >> 8
        };
        for n in [1usize, 2, 3, 10, 257, 4096] {
            let values: Vec<f32> = (0..n)
                .map(|i| match next() % 4 {
                    0 => 0.0,
                    1 => (next() % 8) as f32,
                    2 => (next() % 1_000_000) as f32 / 1000.0,
                    _ => 1.0 + i as f32 * 1e-6,
                })
                .collect();
            for k in [0, n / 2, n - 1] {
                let mut sorted = values.clone();
                sorted.sort_by(f32::total_cmp);
                assert_eq!(
                    kth_non_negative(values.clone(), k).to_bits(),
                    sorted[k].to_bits(),
                    "n {n}, k {k}"
                );
            }
        }
    }

    /// A 70 × 16 bar with a 24 × 24 head at one end, about the centre of a 120 px square, turned `deg` CCW on
    /// screen.
    pub(crate) fn drawn_tool(deg: f64) -> (ColorPlanes, Silhouette) {
        let (s, c) = deg.to_radians().sin_cos();
        drawn(120, 120, |x, y| {
            let (dx, dy) = (x - 60.0, y - 60.0);
            // Undo the turn: screen CCW is clockwise in (x, y-down) coordinates.
            let (u, v) = (c * dx - s * dy, s * dx + c * dy);
            (u.abs() <= 35.0 && v.abs() <= 8.0) || ((u - 35.0).abs() <= 12.0 && v.abs() <= 12.0)
        })
    }

    fn tool(deg: f64) -> Orientations {
        let (planes, silhouette) = drawn_tool(deg);
        Orientations::of(&gradient(&planes), &near_mask(&silhouette, MODEL_REACH))
    }

    /// The pattern search as it reads without its record of failed trials: every trial scored.
    fn every_trial_scored(
        pair: &EdgePair,
        g: &Genes,
        ln_scale: f64,
        genes: &[usize],
    ) -> (Genes, f64, usize) {
        let (mut best, mut value) = (*g, pair.score(g));
        let mut step: Genes = [1.0, 0.02, 0.5, 0.5];
        let mut evaluations = 1;
        while step[0] >= LAST_STEP && evaluations < MAX_EVALUATIONS {
            let mut moved = false;
            for &d in genes {
                for sign in [1.0, -1.0] {
                    let mut trial = best;
                    trial[d] += sign * step[d];
                    if d == 1 && trial[1].abs() > ln_scale {
                        continue;
                    }
                    let s = pair.score(&trial);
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

    #[test]
    fn the_pattern_search_scores_no_trial_twice_and_ends_where_scoring_every_trial_does() {
        let ((pa, sa), (pb, sb)) = (drawn_tool(20.0), drawn_tool(27.5));
        let (ia, ib) = (EdgeImage::new(&pa), EdgeImage::new(&pb));
        let pair = EdgePair::of(
            (&ia, &ib),
            (&sa, &sb),
            (sa.centroid(), sb.centroid()),
            1.0,
            Model::Object,
        );
        for start in [
            [4.0, 0.0, 1.0, -1.0],
            [11.0, 0.01, -2.0, 0.5],
            [7.5, 0.0, 0.0, 0.0],
        ] {
            let (plain, s_plain, n_plain) = every_trial_scored(&pair, &start, 0.0, &[0, 2, 3]);
            let (g, s, n) = pair.refine(&start);
            assert_eq!((g, s), (plain, s_plain), "from {start:?}");
            assert!(
                n < n_plain,
                "{n} trials scored, {n_plain} without the record"
            );
            let (plain, s_plain, n_plain) = every_trial_scored(&pair, &start, 0.05, &[0, 1, 2, 3]);
            let (g, s, n) = pair.refine_within(&start, 0.05);
            assert_eq!((g, s), (plain, s_plain), "from {start:?}, the scale free");
            assert!(n < n_plain, "{n} against {n_plain}, the scale free");
        }
    }

    #[test]
    fn a_coarse_then_finished_polish_ends_where_the_whole_one_does_and_an_estimates_pair_aligns() {
        let ((pa, sa), (pb, sb)) = (drawn_tool(20.0), drawn_tool(27.5));
        let (ia, ib) = (EdgeImage::new(&pa), EdgeImage::new(&pb));
        let pivots = (sa.centroid(), sb.centroid());
        let start = [4.0, 0.0, 1.0, -1.0];
        let pair = EdgePair::of((&ia, &ib), (&sa, &sb), pivots, 1.0, Model::Object);
        let (whole, s_whole, n_whole) = pair.refine(&start);
        let (coarse, _, n_coarse) = pair.refine_coarse(&start);
        let (finished, s_finished, n_finished) = pair.refine_finish(&coarse);
        assert_eq!((whole, s_whole), (finished, s_finished));
        // The finish re-scores its start once.
        assert_eq!(n_whole + 1, n_coarse + n_finished);
        assert!((whole[0] - 7.5).abs() < 1.0, "{whole:?}");
        // A pair made for [`crate::Reference::find`] has no orientations; one made from an `EdgeModel` has.
        assert_eq!(pair.aligned_turn(whole[0]), None);
        let model = EdgeModel::new(&pa, &sa, pivots.0, 1.0);
        let turn = model.pair((&ib, &sb), pivots, 1.0).aligned_turn(whole[0]);
        assert!((turn.unwrap() - 7.5).abs() < 0.3, "{turn:?}");
        // The shift alone, from the turn: the angle stays.
        let (shifted, _, _) = pair.refine_shift(&[7.5, 0.0, whole[2], whole[3]]);
        assert_eq!(shifted[0], 7.5);
    }

    #[test]
    fn orientations_give_the_turn_between_two_drawings() {
        let (a, b) = (tool(20.0), tool(27.5));
        assert!(a.concentration() > LEAST_CONCENTRATION);
        // Started 4° off either way, the turn comes back to 7.5°.
        for around in [3.5, 11.5] {
            let turn = a.align(&b, around).unwrap();
            assert!((turn - 7.5).abs() < 0.3, "{around}: {turn}");
        }
        // The reverse pair turns back; a start 180° away stays on its side of the half turn.
        assert!((b.align(&a, -9.0).unwrap() + 7.5).abs() < 0.3);
        assert!((a.align(&b, 185.0).unwrap() - 187.5).abs() < 0.3);
    }

    #[test]
    fn correlations_are_their_sums_over_the_wrapped_bins_bit_for_bit() {
        let (a, b) = (tool(20.0), tool(27.5));
        let n = ORIENTATION_BINS as i64;
        // Runs that wrap below bin 0, at it, in the middle and past the last bin.
        for first in [-40, -3, 0, 300, n - 50, n + 7] {
            let sums = a.correlations(&b, first, 81);
            for (d, sum) in (0..).zip(sums) {
                let direct: f64 = (0..n)
                    .map(|k| a.bins[k as usize] * b.bins[(k + first + d).rem_euclid(n) as usize])
                    .sum();
                assert_eq!(sum.to_bits(), direct.to_bits(), "first {first}, shift {d}");
            }
        }
    }

    #[test]
    fn orientations_decline_without_a_peak_or_a_prevailing_direction() {
        let (a, b) = (tool(20.0), tool(27.5));
        // The true turn lies 12.5° and 17.5° from these starts, beyond the reach: the best is at its edge.
        assert_eq!(a.align(&b, 20.0), None);
        assert_eq!(a.align(&b, 25.0), None);
        // A disc's edges run every way.
        let (planes, silhouette) = drawn(80, 80, |x, y| (x - 40.0).hypot(y - 40.0) <= 25.0);
        let disc = Orientations::of(&gradient(&planes), &near_mask(&silhouette, MODEL_REACH));
        assert!(
            disc.concentration() < LEAST_CONCENTRATION,
            "{}",
            disc.concentration()
        );
        assert_eq!(disc.align(&disc, 3.0), None);
        assert_eq!(a.align(&disc, 3.0), None);
    }
}
