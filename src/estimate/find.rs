//! Every copy of the reference object in a scene with several objects ([`Reference::find`]).
//!
//! Scanned, then verified ([`crate::search::scan`]):
//! 1. **Scan.** The outline of the reference object, as a model of edge points and directions, is slid over a
//!    300-px copy of the scene at every 3° turn, scored by the mean absolute cosine between its directions and the
//!    scene's gradient directions (Steger's similarity). No silhouette of the scene is needed, so a copy touching
//!    another tool, lying in a shadow or broken up by chrome still gives a peak, at about its turn.
//! 2. **Verify.** About each of the best peaks, the square of the scene the reference's square would cover is
//!    cut at up to the refinement size; the pose is polished on the two-way edge-direction similarity of the two
//!    squares (the estimate's last step for camera frames; the copy's silhouette there is the reference's, turned
//!    onto it), the scale free within [`FindOptions::scale_tolerance`]. A long straight tool's sides fit wherever it
//!    slides along them, so the pose is polished again from where its ends fit best along its long axis, and kept
//!    when it fits better.
//! 3. **Score.** The model's points are split into thirds along the reference's long axis (head, middle, end); a
//!    detection's score is the mean cosine of its weakest third, less [`SHADE_WEIGHT`] times the largest difference
//!    of a third's shade relative to the bench beside it ([`shade`]), less what the two-way fit falls short of
//!    [`TWO_WAY_KNEE`]. A straight handle or a bench edge fits one or two thirds of a tool, a copy all three;
//!    another tool lying along the outline has another shade inside it, and edges of its own. The
//!    points whose edges run across the long axis (the ends, a handle's shoulders) must fit too, within
//!    [`ACROSS_MARGIN`], and those of each end on their own (where they fit best within [`END_SLACK`] of the length
//!    along the axis): a straight edge as long as a thin tool (a tape strip, a box's side, a blade) fits all three
//!    thirds of its sides, never its ends, and a bar running out of the frame or on into another tool (a pair of
//!    pliers' handle) shows one end only. Inner edges are left out of the models, since another unit of the same
//!    model may have another grip.
//! 4. **Keep.** Detections closer than half the reference's radius to a better one are the same object.
//!
//! An estimate whose two located objects cannot be one object finds one of them again by steps 1–3 at 400 px
//! ([`Reference::relocated`]), scanning first only near what was located ([`near`]).
//!
//! The paper's mode searches one object, so there it is one estimate of the whole scene.

use super::shade::Shade;
use super::{draw_seed, Estimate, Mode, Reference};
use crate::error::{Error, Result};
use crate::geometry::{rotate_offset, wrap_deg};
use crate::image::{check_dimensions, ColorPlanes, ImageView, RgbaImage};
use crate::search::edges::{EdgeImage, EdgePair, Model};
use crate::search::scan::{scan, ScanModel};
use crate::search::symmetry::detect_symmetry;
use crate::search::Genes;
use crate::segment::field::PixelBox;
use crate::segment::locate::{Located, Location, Roi};
use crate::segment::object::region;
use crate::segment::Silhouette;
use std::borrow::Borrow;

/// What to look for in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct FindOptions {
    /// At most this many detections, best first.
    pub max_objects: usize,
    /// A detection's score (in [0, 1]: [`Detection::score`]) must reach this.
    pub min_score: f64,
    /// A copy's scale may differ from the reference's by at most this factor (≥ 1; 1.12 accepts 0.89–1.12). The
    /// default, 1, is the reference's own size: one camera at one height, as at an inspection station, sees every
    /// copy at it (the edge match absorbs a few per cent), and another size is another model. The scan looks at
    /// the reference's size; the verification moves the scale within this bound (on the shared scenes a free
    /// scale lets other tools' parts stretch onto the outline: 1.12 gives as many copies at twice the false
    /// detections).
    pub scale_tolerance: f64,
    /// Only this part of the scene is looked at.
    pub roi: Option<Roi>,
}

impl Default for FindOptions {
    fn default() -> Self {
        FindOptions {
            max_objects: 20,
            min_score: 0.50,
            scale_tolerance: 1.0,
            roi: None,
        }
    }
}

impl FindOptions {
    /// Checks the values (the region of interest is checked against the scene in [`Reference::find`]).
    pub fn validate(&self) -> Result<()> {
        if !(1..=1000).contains(&self.max_objects) {
            return Err(Error::option(
                "maxObjects",
                format!("must be 1..=1000, got {}", self.max_objects),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_score) {
            return Err(Error::option(
                "minScore",
                format!("must be in [0, 1], got {}", self.min_score),
            ));
        }
        if !(1.0..=100.0).contains(&self.scale_tolerance) {
            return Err(Error::option(
                "scaleTolerance",
                format!("must be in [1, 100], got {}", self.scale_tolerance),
            ));
        }
        Ok(())
    }
}

/// A rectangle turned about its centre: the reference object's box where a copy of it lies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    /// Centre (x, y), in scene pixels.
    pub center: (f64, f64),
    /// Width and height before the turn.
    pub size: (f64, f64),
    /// Counter-clockwise turn on screen, degrees.
    pub angle_deg: f64,
}

impl OrientedBox {
    /// The four corners, in order around the box.
    pub fn corners(&self) -> [(f64, f64); 4] {
        let (s, c) = crate::math::sin_cos(self.angle_deg.to_radians());
        let (hw, hh) = (self.size.0 / 2.0, self.size.1 / 2.0);
        // Counter-clockwise on screen (y down): (u, v) → (u cos + v sin, −u sin + v cos).
        [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
            .map(|(u, v)| (self.center.0 + u * c + v * s, self.center.1 - u * s + v * c))
    }
}

/// One copy of the reference object found in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// How well every part of the reference matches it, in [0, 1]: the mean edge-direction cosine of the worst
    /// fitting third of the reference's outline (its edges across the long axis, and those at each end, at most
    /// 0.15 below it) less 0.28 × the largest shade difference of a third (the edges alone for an object too thin to
    /// sample inside), less what the two-way edge fit (`estimate.fitness`) falls short of 0.8 (module
    /// documentation); in paper mode, the mean of the estimate's fitness and confidence.
    /// Detections are ranked by it.
    pub score: f64,
    /// Its turn from the reference and the rest of its estimate; `location` is where it is in the scene.
    pub estimate: Estimate,
    /// The reference object's box, turned and scaled onto it.
    pub oriented_box: OrientedBox,
}

/// Every copy found in a scene, best first, and the seed their estimates ran with.
#[derive(Clone, Debug, PartialEq)]
pub struct Findings {
    /// Best first.
    pub detections: Vec<Detection>,
    /// The seed every candidate's estimate ran with (given in the options, or drawn once for the scene).
    pub seed: u64,
}

impl<I: Borrow<RgbaImage> + Sync> Reference<I> {
    /// Every copy of the reference object in `scene`, best first (module documentation).
    pub fn find(&self, scene: &RgbaImage, find: &FindOptions) -> Result<Findings> {
        find.validate()?;
        check_dimensions(scene.width(), scene.height(), self.options().max_pixels)
            .map_err(|e| e.in_image("scene"))?;
        let seed = match self.options().seed {
            Some(s) => s,
            None => draw_seed()?,
        };
        let (view, offset) = region(scene, find.roi, "roi")?;
        if self.options().mode == Mode::Paper {
            let e = self.estimator_in(scene, find.roi, seed)?.finish();
            let d = self.detection(e);
            let detections = (d.score >= find.min_score)
                .then_some(d)
                .into_iter()
                .collect();
            return Ok(Findings { detections, seed });
        }
        let mut detections = self.scanned(&view, offset, find, seed, SCAN_SIZE, None)?;
        crate::order::sort_by_f64(&mut detections, |d| -d.score);
        let apart = self.located().radius / 2.0;
        let mut kept: Vec<Detection> = Vec::new();
        for d in detections {
            let c = d.estimate.location.centroid;
            let near = |k: &Detection| {
                let o = k.estimate.location.centroid;
                // Squared: `hypot` is the platform's libm (`crate::math`), and which copies are kept must not be.
                let (dx, dy) = (c.0 - o.0, c.1 - o.1);
                dx * dx + dy * dy < apart * apart
            };
            if !kept.iter().any(near) {
                kept.push(d);
            }
            if kept.len() == find.max_objects {
                break;
            }
        }
        Ok(Findings {
            detections: kept,
            seed,
        })
    }

    /// The object of a test's region `view` (at `offset` in the test) located again as the best copy of the
    /// reference there, when locating found something else ([`Reference::estimator`]): centroid and box of the
    /// copy, the reference's radius at the copy's scale, the background `at` was found against; and the copy's
    /// turn (degrees CCW). None when no copy scores [`FindOptions::min_score`], or the reference is too small to
    /// scan.
    pub(super) fn relocated(
        &self,
        view: &ImageView,
        offset: (f64, f64),
        at: &Located,
        seed: u64,
    ) -> Option<(Located, f64)> {
        let find = FindOptions {
            max_objects: 1,
            ..FindOptions::default()
        };
        // What was located is most often part of the copy, or the copy and a stain: the scan looks first only
        // where the copy's pivot can then lie, and over the whole view when no copy is there.
        let scan = |within| {
            self.scanned(view, offset, &find, seed, RELOCATE_SCAN_SIZE, within)
                .ok()
        };
        let copies = near(at, self.located().radius, (view.width(), view.height()))
            .and_then(|w| scan(Some(w)).filter(|c| !c.is_empty()))
            .or_else(|| scan(None))?;
        let best = copies
            .into_iter()
            .max_by(|a, b| a.score.total_cmp(&b.score))?;
        let c = best.estimate.location.centroid;
        let corners = best.oriented_box.corners();
        let (xs, ys) = (
            corners.map(|p| p.0 - offset.0),
            corners.map(|p| p.1 - offset.1),
        );
        let least = |v: [f64; 4]| v.into_iter().fold(f64::INFINITY, f64::min);
        let most = |v: [f64; 4]| v.into_iter().fold(f64::NEG_INFINITY, f64::max);
        let copy = Located {
            centroid: (c.0 - offset.0, c.1 - offset.1),
            bbox: (least(xs), least(ys), most(xs), most(ys)),
            radius: self.located().radius * best.estimate.scale,
            area: self.located().area * best.estimate.scale.powi(2),
            background: at.background.clone(),
            silhouette: None,
            planes: None,
            outline: None,
        };
        Some((copy, best.estimate.angle_deg))
    }

    /// Steps 1–3 of the module documentation: every verified peak scoring at least the minimum, in scan order.
    /// With `within` (x0, y0, x1, y1 in the view's pixels) only peaks there are looked for; the squares verified
    /// are cut from the whole view either way.
    fn scanned(
        &self,
        view: &ImageView,
        offset: (f64, f64),
        find: &FindOptions,
        seed: u64,
        scan_size: usize,
        within: Option<(f64, f64, f64, f64)>,
    ) -> Result<Vec<Detection>> {
        // 1. The scan, at a scale of the scene's input pixels that the reference's square shares.
        let fr = self.framed();
        let fc = (scan_size as f64 / view.width().max(view.height()) as f64).min(1.0);
        let side_c = ((fr.side() as f64 * fc).round() as usize).max(MIN_SIDE);
        let rs = self.scan_silhouette(side_c)?;
        let model = ScanModel::new(&fr.resized(side_c), &rs, rs.centroid(), SCAN_POINTS);
        let (sw, sh) = (
            ((view.width() as f64 * fc).round() as usize).max(1),
            ((view.height() as f64 * fc).round() as usize).max(1),
        );
        let step = (
            view.width() as f64 / sw as f64,
            view.height() as f64 / sh as f64,
        );
        let scene = view.resized(sw, sh);
        // The part of the scan's copy about `within`, with the model's reach to spare so that its gradients there
        // are the whole copy's; the model's pivot is laid only within `within` (the margin was 3.4 times as many
        // places), and the peaks are moved back to the whole copy's pixels.
        let (scene, corner, laid) = match within {
            Some((x0, y0, x1, y1)) => {
                let reach = self.located().radius;
                let at =
                    |v: f64, step: f64, n: usize| ((v / step).floor().max(0.0) as usize).min(n - 1);
                let (cx0, cy0) = (at(x0 - reach, step.0, sw), at(y0 - reach, step.1, sh));
                let (cx1, cy1) = (at(x1 + reach, step.0, sw), at(y1 + reach, step.1, sh));
                let part = scene.window(cx0, cy0, cx1 + 1 - cx0, cy1 + 1 - cy0);
                let laid = (
                    at(x0, step.0, sw) - cx0..at(x1, step.0, sw) + 1 - cx0,
                    at(y0, step.1, sh) - cy0..at(y1, step.1, sh) + 1 - cy0,
                );
                (part, (cx0 as f64, cy0 as f64), Some(laid))
            }
            None => (scene, (0.0, 0.0), None),
        };
        let mut peaks = scan(
            &model,
            &scene,
            SCAN_STEP_DEG,
            SCAN_FLOOR,
            APART * self.located().radius * fc,
            laid,
        );
        for p in &mut peaks {
            p.position = (p.position.0 + corner.0, p.position.1 + corner.1);
        }
        // 2. The verification level: the reference's square at up to the refinement size, made once.
        let side = fr.side();
        let m = self.options().refine_size.min(side).max(MIN_SIDE);
        let k = m as f64 / side as f64;
        let rf = self.cut_silhouette(m)?;
        let ref_planes = fr.resized(m);
        let reference = EdgeImage::new(&ref_planes);
        let pr = rf.centroid();
        let rf_box = crate::segment::field::bounding_box(rf.mask(), rf.width(), |m| m);
        // The reference's side of every peak's edge pair.
        let forward = EdgePair::model(&reference, &rf, pr, 1.0, Model::Outline);
        let axis = long_axis(&rf);
        // An object too thin to sample inside (a wire at this size) is scored on its edges alone.
        let shade = Shade::new(&ref_planes, &rf, pr, axis, self.is_monochrome());
        let monochrome = view.is_monochrome();
        let reference_location = fr.framing(m).locate(&rf);
        let symmetry =
            detect_symmetry(&self.cut_silhouette(self.options().working_size.max(MIN_SIDE))?);
        let ln_scale = crate::math::ln(find.scale_tolerance);
        let mut detections = Vec::new();
        for peak in peaks
            .into_iter()
            .take((PEAKS_PER_OBJECT * find.max_objects).max(MIN_PEAKS))
        {
            // The scene's square where the reference's square would lie: the peak is where its pivot falls.
            let c = (peak.position.0 * step.0, peak.position.1 * step.1);
            let o = ((c.0 - pr.0 / k).round(), (c.1 - pr.1 / k).round());
            let shift = ((c.0 - o.0) * k - pr.0, (c.1 - o.1) * k - pr.1);
            let Ok(copy) = turned(&rf, rf_box, pr, peak.angle_deg, shift) else {
                continue;
            };
            // The square at its own size when that is the verification's (m is at most the side): no copy.
            let square = cut(view, o, side);
            let test_planes = if m == side {
                square
            } else {
                square.resized(m, m)
            };
            let test = EdgeImage::new(&test_planes);
            let pair = EdgePair::of_reference(
                (&reference, &test),
                forward.clone(),
                &copy,
                (pr, copy.centroid()),
                1.0,
                Model::Outline,
            );
            if pair.is_empty() {
                continue;
            }
            let (mut g, mut fitness, mut n) =
                pair.refine_within(&[peak.angle_deg, 0.0, shift.0, shift.1], ln_scale);
            // Started again where the ends fit ([`slid`]), the pose is kept when it fits better.
            if let Some(start) = slid(&pair, &g, axis) {
                let (g2, f2, n2) = pair.refine_within(&start, ln_scale);
                n += n2;
                if f2 > fitness {
                    (g, fitness) = (g2, f2);
                }
            }
            // 3. The weakest third of the outline and of the shade, and how much better this turn fits than the
            // most different one.
            let mismatch = match &shade {
                Some(shade) => match shade.mismatch(&test_planes, &g, monochrome) {
                    Some(m) => m,
                    None => continue,
                },
                None => 0.0,
            };
            let points = pair.forward().point_scores(&g);
            let score = (weakest_part(&points, axis, &ends_moved(&pair, &g, &points, axis))
                - SHADE_WEIGHT * mismatch
                - (TWO_WAY_KNEE - fitness).max(0.0))
            .max(0.0);
            if score < find.min_score {
                continue;
            }
            let rival_turn = match symmetry.order {
                1 => Some(180.0),
                0 => None,
                k => Some(180.0 / k as f64),
            };
            let (rival, n_rival) = match rival_turn {
                Some(t) => {
                    let (_, r, n) = pair.refine(&[g[0] + t, g[1], g[2], g[3]]);
                    (r, n)
                }
                None => (fitness, 0),
            };
            let confidence = (fitness.clamp(0.0, 1.0) * ((fitness - rival) / 0.1).clamp(0.0, 1.0))
                .clamp(0.0, 1.0);
            let scale = crate::math::exp(g[1]);
            let mut angle = wrap_deg(g[0]);
            if self.options().fold_symmetry && symmetry.order >= 2 {
                angle = angle.rem_euclid(360.0 / symmetry.order as f64);
            }
            let centre = (
                offset.0 + o.0 + (pr.0 + g[2]) / k,
                offset.1 + o.1 + (pr.1 + g[3]) / k,
            );
            let (bx, by, bw, bh) = reference_location.bbox;
            let rc = reference_location.centroid;
            let estimate = Estimate {
                angle_deg: angle,
                fitness,
                confidence,
                symmetry_order: symmetry.order,
                equivalent_angles_deg: symmetry.equivalents(wrap_deg(g[0])),
                ambiguous: symmetry.order != 1 || fitness - rival < 0.02,
                scale,
                shift: (g[2], g[3]),
                generations: 0,
                evaluations: n + n_rival,
                mode: self.options().mode,
                seed,
                history: Vec::new(),
                location: Location {
                    centroid: centre,
                    // The reference's box about its centroid, at the copy's scale (unturned: the oriented box turns).
                    bbox: (
                        centre.0 - (rc.0 - bx) * scale,
                        centre.1 - (rc.1 - by) * scale,
                        bw * scale,
                        bh * scale,
                    ),
                },
                reference_location,
            };
            detections.push(Detection {
                score,
                ..self.detection(estimate)
            });
        }
        Ok(detections)
    }

    fn detection(&self, estimate: Estimate) -> Detection {
        let r: Location = estimate.reference_location;
        let (bx, by, bw, bh) = r.bbox;
        // The box centre relative to the reference centroid, turned and scaled onto the copy's centroid.
        let (u, v) = (
            (bx + bw / 2.0 - r.centroid.0) * estimate.scale,
            (by + bh / 2.0 - r.centroid.1) * estimate.scale,
        );
        let (s, c) = crate::math::sin_cos(estimate.angle_deg.to_radians());
        let t = estimate.location.centroid;
        Detection {
            score: 0.5 * (estimate.fitness + estimate.confidence),
            oriented_box: OrientedBox {
                center: (t.0 + u * c + v * s, t.1 - u * s + v * c),
                size: (bw * estimate.scale, bh * estimate.scale),
                angle_deg: estimate.angle_deg,
            },
            estimate,
        }
    }
}

/// Longest side of the copy of the scene the reference's outline is slid over: a tool a quarter of an 853-px
/// frame long stays about 70 px long, enough for 3° turns to move its ends by a pixel or more.
const SCAN_SIZE: usize = 300;
/// Longest side of the scan's copy when an estimate looks for its one object again ([`Reference::relocated`]): what
/// locating missed is often thin (a chrome blade under a pixel wide at 300 px of an 853-px frame), and it is rare.
const RELOCATE_SCAN_SIZE: usize = 400;
/// Points of the scan's model.
const SCAN_POINTS: usize = 60;
/// Turns the scan tries, degrees apart.
const SCAN_STEP_DEG: f64 = 3.0;
/// A peak of the scan must score this to be verified. Since the scan counts an edge fully from a quarter of the
/// reference's contrast, the bench's texture peaks at about 0.55: floors of 0.35–0.65 give the same detections on
/// the shared and the unseen tool types' scenes and the same estimates on the real pairs, 0.72 loses a copy. 0.6
/// verifies fewer peaks (the 40-tool scene: 1.39 G instructions against 1.47 G at 0.35).
const SCAN_FLOOR: f64 = 0.6;
/// Peaks closer than this many reference radii are one: those of copies as far apart as step 4 keeps stand, so a
/// copy lying beside a tool that fits the outline better is still verified. On the shared scenes 0.7 found 91.4 %
/// of the copies.
const APART: f64 = 0.5;
/// Peaks verified a wanted object, and never fewer than [`MIN_PEAKS`]: the scan ranks a copy among other tools'
/// parts, and verification sorts them.
const PEAKS_PER_OBJECT: usize = 3;
const MIN_PEAKS: usize = 60;
/// Weight of the shade difference in a score. On the shared scenes, of the detections whose outline fits well
/// (≥ 0.65), the copies differ by 0.1–0.55 (median 0.29: JPEG, reflections that turn with the tool), the false
/// ones by 0.55 and more (median 1.1: another tool's grip, bench inside the outline). It lifts recall at 0.1
/// false detections a frame from 79 to 92 %, weights 0.2–0.35 doing about as well. 0.28 since the difference
/// holds the hue's too ([`crate::estimate::shade`]); it was 0.3 without.
const SHADE_WEIGHT: f64 = 0.28;
/// A score loses what the two-way edge fit of the copy's square and the reference's falls short of this: the
/// other edges there (another tool lying on the copy, or the copy a part of a larger tool) fit no edge of the
/// reference's. On the shared and the unseen tool types' scenes the two-way fit of the copies has a median of 0.89,
/// that of false detections of 0.76–0.80.
const TWO_WAY_KNEE: f64 = 0.8;
/// Parts of the reference's outline, along its long axis, that must each fit.
const PARTS: usize = 3;
/// How far the points across the long axis may fall short of the score: fewer, at corners and often in a tool's
/// shadow, they fit less well on a copy too. On the shared scenes 0, 0.05, 0.1 and 0.15 find 87.2, 89.6, 90.6 and
/// 91.2 % of the copies, each at 0.02 false detections a frame (without the term 91.2 % at 0.04; docs/ACCURACY.md).
const ACROSS_MARGIN: f64 = 0.15;
/// How far along the long axis, as a share of the reference's length, each end of a copy is looked for.
const END_SLACK: f64 = 0.03;
/// How far, as a share of the reference's length, a verified pose is slid along the long axis for its ends
/// ([`slid`]). On the unseen tool types' scenes 0.04, 0.08 and 0.12 find 68.3, 69.5 and 69.3 % of the copies, 64.3 %
/// without the slide.
const SLIDE: f64 = 0.08;
/// The points across the axis count when they are at least one in this many (a disc's are most of its points, a
/// wire's hardly any), and those at one end when they are one in twice as many.
const ACROSS_LEAST: usize = 20;
/// Smallest side of a square.
const MIN_SIDE: usize = 16;

/// The direction (unit x, y) of the silhouette's long axis, from its second moments.
fn long_axis(s: &Silhouette) -> (f32, f32) {
    let (mu, _) = s.central_moments();
    let theta = 0.5 * crate::math::atan2(2.0 * mu[1], mu[0] - mu[2]);
    let (s, c) = crate::math::sin_cos(theta);
    (c as f32, s as f32)
}

/// A model point's offset (x, y), unit edge normal (x, y) and score
/// ([`crate::search::edges::EdgeLevel::point_scores`]).
type PointScore = (f32, f32, f32, f32, f32);

/// The mean score of the worst-fitting of [`PARTS`] equal parts of the points, split along `axis`, at most
/// [`ACROSS_MARGIN`] above the mean score of the points whose edges run across `axis`, and of those at either end
/// where they fit best: as in `points` or in one of the `moved` scores of the same points ([`ends_moved`]).
fn weakest_part(points: &[PointScore], axis: (f32, f32), moved: &[Vec<PointScore>]) -> f64 {
    let mut along: Vec<(f32, f32)> = points
        .iter()
        .map(|p| (p.0 * axis.0 + p.1 * axis.1, p.4))
        .collect();
    // `moved` holds the same points in the same order, so which end a point is at holds for every list.
    let ends = Ends::of(points, axis);
    let across = ends.sums(points);
    let count = ends.count;
    let n = points.len();
    let both = count[0] + count[1];
    let mut across_bound = if both * ACROSS_LEAST >= n {
        (across[0] + across[1]) / both as f64 + ACROSS_MARGIN
    } else {
        f64::INFINITY
    };
    // Each end on its own too, when it holds half that share: a bar running out of the frame, or on into another
    // tool, shows one end only.
    let best = moved.iter().fold(ends.means(points), |best, m| {
        let m = ends.means(m);
        [best[0].max(m[0]), best[1].max(m[1])]
    });
    for end in 0..2 {
        if count[end] * 2 * ACROSS_LEAST >= n {
            across_bound = across_bound.min(best[end] + ACROSS_MARGIN);
        }
    }
    crate::order::sort_by_f64(&mut along, |p| p.0 as f64);
    if n < PARTS {
        return 0.0;
    }
    (0..PARTS)
        .map(|p| {
            let part = &along[p * n / PARTS..(p + 1) * n / PARTS];
            part.iter().map(|q| q.1 as f64).sum::<f64>() / part.len() as f64
        })
        .fold(across_bound, f64::min)
}

/// The model's point scores under `g` moved along the reference's long axis by each whole pixel up to
/// [`END_SLACK`] of its length either way (`points` are those under `g`): each end is judged where it fits best,
/// since another unit of a model, or the lens, makes a copy a few per cent longer or shorter than the reference.
fn ends_moved(
    pair: &EdgePair,
    g: &Genes,
    points: &[PointScore],
    axis: (f32, f32),
) -> Vec<Vec<PointScore>> {
    let slack = (END_SLACK * length(points, axis)).round() as i32;
    (-slack..=slack)
        .filter(|&t| t != 0)
        .map(|t| pair.forward().point_scores(&moved_along(g, axis, t)))
        .collect()
}

/// `g` slid along the reference's long axis, by whole pixels up to [`SLIDE`] of its length either way, to where
/// the points whose edges run across the axis fit best (the mean of either end's mean), when that is not where `g`
/// lies. The sides of a long straight object fit wherever it slides along them and its ends only within a pixel or
/// two, so a refinement started a few pixels along the axis, as a scan at 300 px starts it, ends there: a
/// screwdriver's handle then fits but for its butt, and its blade's tip falls on the bench.
fn slid(pair: &EdgePair, g: &Genes, axis: (f32, f32)) -> Option<Genes> {
    let points = pair.forward().point_scores(g);
    let ends = Ends::of(&points, axis);
    if ends.count.contains(&0) {
        return None;
    }
    let fit = |scores: &[PointScore]| {
        let mean = ends.means(scores);
        (mean[0] + mean[1]) / 2.0
    };
    let reach = (SLIDE * length(&points, axis)).round() as i32;
    let (best, _) =
        (-reach..=reach)
            .filter(|&t| t != 0)
            .fold((0, fit(&points)), |(best, most), t| {
                let f = fit(&pair.forward().point_scores(&moved_along(g, axis, t)));
                if f > most {
                    (t, f)
                } else {
                    (best, most)
                }
            });
    (best != 0).then(|| moved_along(g, axis, best))
}

/// Which end of the reference's long axis each model point's edge runs across (0: the negative end), for the
/// points whose edge normal lies within 45° of the axis; `count` of each.
struct Ends {
    end: Vec<Option<usize>>,
    count: [usize; 2],
}

impl Ends {
    fn of(points: &[PointScore], axis: (f32, f32)) -> Ends {
        let end: Vec<Option<usize>> = points
            .iter()
            .map(|p| {
                ((p.2 * axis.0 + p.3 * axis.1).abs() >= std::f32::consts::FRAC_1_SQRT_2)
                    .then_some(usize::from(p.0 * axis.0 + p.1 * axis.1 > 0.0))
            })
            .collect();
        let mut count = [0usize; 2];
        end.iter().flatten().for_each(|&e| count[e] += 1);
        Ends { end, count }
    }

    /// Each end's sum of the scores, for `scores` of the same points in the same order.
    fn sums(&self, scores: &[PointScore]) -> [f64; 2] {
        let mut sum = [0f64; 2];
        for (p, end) in scores.iter().zip(&self.end) {
            if let Some(e) = end {
                sum[*e] += p.4 as f64;
            }
        }
        sum
    }

    /// Each end's mean score (0 for an end without points).
    fn means(&self, scores: &[PointScore]) -> [f64; 2] {
        let sum = self.sums(scores);
        [0, 1].map(|e| sum[e] / self.count[e].max(1) as f64)
    }
}

/// How far the points reach along `axis`, end to end.
fn length(points: &[PointScore], axis: (f32, f32)) -> f64 {
    let (lo, hi) = points.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        let a = p.0 * axis.0 + p.1 * axis.1;
        (lo.min(a), hi.max(a))
    });
    (hi - lo).max(0.0) as f64
}

/// Pose `g` moved by `t` whole pixels along the reference's `axis` as the pose turns it onto the test
/// (counter-clockwise on screen).
fn moved_along(g: &Genes, axis: (f32, f32), t: i32) -> Genes {
    let (sn, cs) = crate::math::sin_cos(g[0].to_radians());
    let (ax, ay) = (axis.0 as f64, axis.1 as f64);
    let t = t as f64;
    [
        g[0],
        g[1],
        g[2] + t * (cs * ax + sn * ay),
        g[3] + t * (-sn * ax + cs * ay),
    ]
}

/// Where the pivot of a copy (of a reference whose object has `radius`) can lie when `at`, located in a `size`
/// view, is a part of it or the copy with something fused to it: within the larger radius of `at`'s centroid,
/// and a fifth more. None when that is most of the view.
fn near(at: &Located, radius: f64, size: (usize, usize)) -> Option<(f64, f64, f64, f64)> {
    let r = NEAR_RADII * radius.max(at.radius);
    let (w, h) = (size.0 as f64, size.1 as f64);
    let (x0, y0) = ((at.centroid.0 - r).max(0.0), (at.centroid.1 - r).max(0.0));
    let (x1, y1) = ((at.centroid.0 + r).min(w), (at.centroid.1 + r).min(h));
    ((x1 - x0) * (y1 - y0) < NEAR_SHARE * w * h && x1 > x0 && y1 > y0).then_some((x0, y0, x1, y1))
}

/// [`near`]'s reach, in radii.
const NEAR_RADII: f64 = 1.2;
/// The share of a view above which [`near`] scans it whole.
const NEAR_SHARE: f64 = 0.6;

/// The `side` × `side` square of `view` from `origin` (input pixels). Beyond the view each pixel repeats the
/// nearest one of the view: the scene's border is not an edge, so a dark bar running out of the frame shows no end
/// there for an outline to fit (a flat fill drew one).
fn cut(view: &ImageView, origin: (f64, f64), side: usize) -> ColorPlanes {
    let (w, h) = (view.width() as i64, view.height() as i64);
    let (x0, y0) = (origin.0 as i64, origin.1 as i64);
    // The square's columns a..b lie inside the view and are copied a row at a time; those left of them repeat the
    // view's first column, those right of them its last.
    let a = (-x0).clamp(0, side as i64) as usize;
    let b = (w - x0).clamp(0, side as i64) as usize;
    let mut channels = [0; 3].map(|_| vec![0f32; side * side]);
    for j in 0..side {
        let y = (y0 + j as i64).clamp(0, h - 1) as usize;
        let [r, g, bl] = channels
            .each_mut()
            .map(|c| &mut c[j * side..(j + 1) * side]);
        if a < b {
            view.row_into(
                y,
                (x0 + a as i64) as usize,
                [&mut r[a..b], &mut g[a..b], &mut bl[a..b]],
            );
        }
        for (c, row) in [r, g, bl].into_iter().enumerate() {
            let (left, right) = (view.value(c, 0, y), view.value(c, w as usize - 1, y));
            row[..a].fill(left);
            row[b..].fill(right);
        }
    }
    ColorPlanes {
        width: side,
        height: side,
        channels,
    }
}

/// `s` turned by `angle_deg` (counter-clockwise on screen) about `pivot` and shifted by `shift`, in its own frame;
/// `bbox` is the box of its object (x0, y0, x1, y1 inclusive; None: it has none).
fn turned(
    s: &Silhouette,
    bbox: Option<PixelBox>,
    pivot: (f64, f64),
    angle_deg: f64,
    shift: (f64, f64),
) -> Result<Silhouette> {
    let (w, h) = (s.width(), s.height());
    let (sn, cs) = crate::math::sin_cos(angle_deg.to_radians());
    let mut mask = vec![false; w * h];
    // Only the box the object's box turns onto, and two pixels about it for the rounding, can hold the object: the
    // rows and columns of the frame outside it stay empty.
    let Some((x0, y0, x1, y1)) = bbox else {
        return Silhouette::from_mask(w, h, mask);
    };
    let corners = [(x0, y0), (x1 + 1, y0), (x0, y1 + 1), (x1 + 1, y1 + 1)].map(|(x, y)| {
        let (u, v) = rotate_offset(cs, sn, x as f64 - pivot.0, y as f64 - pivot.1);
        (pivot.0 + shift.0 + u, pivot.1 + shift.1 + v)
    });
    let span = |k: fn(&(f64, f64)) -> f64, n: usize| {
        let (lo, hi) = corners
            .iter()
            .map(k)
            .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let hi = ((hi + 2.0).max(0.0) as usize).min(n);
        (((lo - 2.0).max(0.0) as usize).min(hi), hi)
    };
    let ((xa, xb), (ya, yb)) = (span(|c| c.0, w), span(|c| c.1, h));
    // Back from the turned frame: q = pivot + shift + R(θ)(p − pivot), so p = pivot + R(−θ)(q − pivot − shift).
    // The products of a column's offset are made once for every row.
    let columns: Vec<(f64, f64)> = (xa..xb)
        .map(|x| {
            let dx = x as f64 + 0.5 - pivot.0 - shift.0;
            (cs * dx, sn * dx)
        })
        .collect();
    for y in ya..yb {
        let dy = y as f64 + 0.5 - pivot.1 - shift.1;
        let (sn_dy, cs_dy) = (sn * dy, cs * dy);
        for (m, &(cs_dx, sn_dx)) in mask[y * w + xa..y * w + xb].iter_mut().zip(&columns) {
            *m = s.get(
                floor(pivot.0 + (cs_dx - sn_dy)),
                floor(pivot.1 + (sn_dx + cs_dy)),
            );
        }
    }
    Silhouette::from_mask(w, h, mask)
}

/// `v.floor() as i64`. On x86-64 without SSE4.1's rounding `floor` is a call to libm: there it is made from the
/// truncation; wasm has the instruction.
#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn floor(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub(i64::from((t as f64) > v))
}

#[cfg(target_arch = "wasm32")]
#[inline(always)]
fn floor(v: f64) -> i64 {
    v.floor() as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn located_at(centroid: (f64, f64), radius: f64) -> Located {
        Located {
            centroid,
            bbox: (
                centroid.0 - radius,
                centroid.1 - radius,
                centroid.0 + radius,
                centroid.1 + radius,
            ),
            radius,
            area: radius * radius,
            background: None,
            silhouette: None,
            planes: None,
            outline: None,
        }
    }

    #[test]
    fn a_copy_is_looked_for_near_what_was_located_unless_that_is_most_of_the_view() {
        // A part (radius 20) of a copy of radius 90, in an 853 × 480 frame: 1.2 × 90 about its centroid.
        let w = near(&located_at((400.0, 300.0), 20.0), 90.0, (853, 480));
        assert_eq!(w, Some((292.0, 192.0, 508.0, 408.0)));
        // A stain fused to the located object makes it the larger one: its radius sets the reach.
        let w = near(&located_at((400.0, 300.0), 100.0), 90.0, (853, 480));
        assert_eq!(w, Some((280.0, 180.0, 520.0, 420.0)));
        // Clipped at the frame's border.
        let w = near(&located_at((30.0, 20.0), 20.0), 50.0, (853, 480));
        assert_eq!(w, Some((0.0, 0.0, 90.0, 80.0)));
        // Most of a 260-px crop: scanned whole.
        assert_eq!(
            near(&located_at((130.0, 130.0), 20.0), 90.0, (260, 260)),
            None
        );
    }

    #[test]
    fn floor_is_the_floor_cast() {
        for v in [
            -2.5,
            -2.0,
            -1e-12,
            -0.0,
            0.0,
            1e-12,
            0.5,
            1.0,
            2.999_999,
            1e15 + 0.5,
            -1e15 - 0.5,
        ] {
            assert_eq!(floor(v), v.floor() as i64, "{v}");
        }
        assert_eq!(
            (floor(f64::NAN), floor(1e300), floor(-1e300)),
            (0, i64::MAX, i64::MIN)
        );
    }

    #[test]
    fn a_turned_silhouette_is_the_whole_frame_mapped_back_pixel_by_pixel() {
        // An L-shaped object, off-centre, in a 40 × 30 frame.
        let (w, h) = (40usize, 30usize);
        let mask: Vec<bool> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                (8..30).contains(&x) && (10..14).contains(&y)
                    || (8..12).contains(&x) && (10..26).contains(&y)
            })
            .collect();
        let s = Silhouette::from_mask(w, h, mask).expect("a mask of the frame's size");
        let bbox = crate::segment::field::bounding_box(s.mask(), w, |m| m);
        let pivot = s.centroid();
        for (angle, shift) in [
            (0.0, (0.0, 0.0)),
            (37.5, (1.25, -2.5)),
            (90.0, (0.0, 0.0)),
            (200.0, (14.0, 9.0)),
            (311.0, (-30.0, 0.5)),
        ] {
            let (sn, cs) = crate::math::sin_cos(f64::to_radians(angle));
            let expected: Vec<bool> = (0..w * h)
                .map(|i| {
                    let (dx, dy) = (
                        (i % w) as f64 + 0.5 - pivot.0 - shift.0,
                        (i / w) as f64 + 0.5 - pivot.1 - shift.1,
                    );
                    let (u, v) = (cs * dx - sn * dy, sn * dx + cs * dy);
                    s.get((pivot.0 + u).floor() as i64, (pivot.1 + v).floor() as i64)
                })
                .collect();
            match turned(&s, bbox, pivot, angle, shift) {
                Ok(got) => assert_eq!(got.mask(), expected.as_slice(), "{angle}° {shift:?}"),
                // Shifted out of the frame: nothing left, as the whole frame mapped back says.
                Err(_) => assert!(expected.iter().all(|&m| !m), "{angle}° {shift:?}"),
            }
        }
        assert!(
            turned(&s, None, pivot, 10.0, (0.0, 0.0)).is_err(),
            "no box, no object"
        );
    }

    #[test]
    fn a_cut_repeats_the_border_outside_the_view() {
        // A 9 × 8 view whose pixel (x, y) holds 10 y + x in red, twice that in green and thrice in blue.
        let data = (0..8u8)
            .flat_map(|y| {
                (0..9u8).flat_map(move |x| [10 * y + x, 2 * (10 * y + x), 3 * (10 * y + x), 255])
            })
            .collect();
        let opaque = RgbaImage::from_rgba(9, 8, data).expect("a valid image");
        // The same with one pixel not quite opaque: its view holds planes (composited over a matte).
        let mut data = opaque.data().to_vec();
        data[4 * 13 + 3] = 254;
        let planes = RgbaImage::from_rgba(9, 8, data).expect("a valid image");
        for view in [ImageView::new(&opaque, None), ImageView::new(&planes, None)] {
            for (origin, side) in [
                ((-3.0, -2.0), 6),
                ((6.0, 5.0), 6),
                ((-20.0, 1.0), 4),
                ((12.0, -9.0), 3),
                ((1.0, 1.0), 3),
                ((-2.0, 0.0), 14),
            ] {
                let got = cut(&view, origin, side);
                for c in 0..3 {
                    let expected: Vec<f32> = (0..side as i64)
                        .flat_map(|j| {
                            let y = (origin.1 as i64 + j).clamp(0, 7) as usize;
                            (0..side as i64)
                                .map(move |i| ((origin.0 as i64 + i).clamp(0, 8) as usize, y))
                        })
                        .map(|(x, y)| view.value(c, x, y))
                        .collect();
                    assert_eq!(got.channels[c], expected, "{origin:?} {side} channel {c}");
                }
            }
        }
    }

    #[test]
    fn an_oriented_box_turns_counter_clockwise_on_screen() {
        let b = OrientedBox {
            center: (10.0, 10.0),
            size: (4.0, 2.0),
            angle_deg: 90.0,
        };
        // The box's right end (+u) turns to the top of the screen (−y).
        let [_, top_right, bottom_right, _] = b.corners();
        let right_mid = (
            (top_right.0 + bottom_right.0) / 2.0,
            (top_right.1 + bottom_right.1) / 2.0,
        );
        assert!((right_mid.0 - 10.0).abs() < 1e-9 && (right_mid.1 - 8.0).abs() < 1e-9);
    }

    /// A stick along x, 100 px long and 6 wide: its sides' points score `sides`, its two ends' `ends`.
    fn stick(sides: f32, ends: f32, end_points: usize) -> Vec<PointScore> {
        let mut p = Vec::new();
        for i in 0..100 {
            let u = i as f32 - 49.5;
            p.push((u, -3.0, 0.0, -1.0, sides));
            p.push((u, 3.0, 0.0, 1.0, sides));
        }
        for i in 0..end_points {
            let v = -3.0 + 6.0 * i as f32 / end_points as f32;
            p.push((-50.0, v, -1.0, 0.0, ends));
            p.push((50.0, v, 1.0, 0.0, ends));
        }
        p
    }

    #[test]
    fn a_straight_edge_that_fits_a_sticks_sides_but_not_its_ends_scores_low() {
        let axis = (1.0, 0.0);
        // A copy: every part fits.
        assert!((weakest_part(&stick(0.9, 0.9, 8), axis, &[]) - 0.9).abs() < 1e-6);
        // A straight edge along the sides: the thirds fit, the ends do not.
        assert!((weakest_part(&stick(0.9, 0.2, 8), axis, &[]) - 0.35).abs() < 1e-6);
        // Ends a little worse than the sides (corners, shadow) pass within the margin: the end thirds (8 end
        // points and 64 of the sides' each) decide.
        let thirds = (8.0 * 0.8 + 64.0 * 0.9) / 72.0;
        assert!((weakest_part(&stick(0.9, 0.8, 8), axis, &[]) - thirds).abs() < 1e-5);
        // Too few points across the axis to judge by (4 of 204): the thirds alone.
        let thirds = (2.0 * 0.2 + 66.0 * 0.9) / 68.0;
        assert!((weakest_part(&stick(0.9, 0.2, 2), axis, &[]) - thirds).abs() < 1e-5);
    }

    #[test]
    fn a_bar_that_shows_one_end_of_a_stick_scores_low() {
        let axis = (1.0, 0.0);
        // The sides and the left end fit; the right end runs on (out of the frame, into another tool's body).
        let mut p = stick(0.9, 0.9, 8);
        p.iter_mut().filter(|q| q.0 == 50.0).for_each(|q| q.4 = 0.0);
        // Both ends together (0.45 + 0.15) would pass it at 0.6; the right end alone bounds it.
        assert!((weakest_part(&p, axis, &[]) - 0.15).abs() < 1e-6);
        // The same end fitting a few pixels further along (a copy a little longer) is judged where it fits.
        let longer = stick(0.9, 0.9, 8);
        assert!((weakest_part(&p, axis, &[longer]) - (0.45 + 0.15)).abs() < 1e-6);
        // Ends of too few points each (2 of 204) are not judged on their own.
        let mut p = stick(0.9, 0.9, 2);
        p.iter_mut().filter(|q| q.0 == 50.0).for_each(|q| q.4 = 0.0);
        let thirds = (2.0 * 0.0 + 66.0 * 0.9) / 68.0;
        assert!((weakest_part(&p, axis, &[]) - thirds).abs() < 1e-5);
    }

    #[test]
    fn a_pose_left_along_a_bars_sides_is_slid_to_where_its_ends_fit() {
        // A bar 160 × 6 px, and the same bar turned 30° counter-clockwise on screen.
        let bar_at = |deg: f64| {
            let (s, c) = deg.to_radians().sin_cos();
            crate::search::edges::tests::drawn(200, 200, move |x, y| {
                let (dx, dy) = (x - 100.0, y - 100.0);
                let (u, v) = (c * dx - s * dy, s * dx + c * dy);
                u.abs() <= 80.0 && v.abs() <= 3.0
            })
        };
        let (planes, bar) = bar_at(0.0);
        let reference = EdgeImage::new(&planes);
        let pivot = bar.centroid();
        let axis = long_axis(&bar);
        for (deg, along) in [(0.0, 10.0), (0.0, -8.0), (30.0, 9.0)] {
            let (test_planes, test_bar) = bar_at(deg);
            let test = EdgeImage::new(&test_planes);
            let (s, c) = f64::to_radians(deg).sin_cos();
            // `along` pixels along the turned bar: its sides fit there too, its ends do not.
            let g = [deg, 0.0, along * c, -along * s];
            let pair = EdgePair::of(
                (&reference, &test),
                (&bar, &test_bar),
                (pivot, test_bar.centroid()),
                1.0,
                Model::Outline,
            );
            let start = slid(&pair, &g, axis).unwrap();
            assert!(
                start[0] == deg && start[2].hypot(start[3]) <= 1.0,
                "{g:?} → {start:?}"
            );
            // Where the ends fit, it stays (within a pixel, the turned bar's pixels).
            let stays = slid(&pair, &[deg, 0.0, 0.0, 0.0], axis);
            assert!(stays.map_or(0.0, |g| g[2].hypot(g[3])) <= 1.0, "{stays:?}");
            if deg == 0.0 {
                assert_eq!(stays, None);
            }
        }
    }

    #[test]
    fn options_out_of_range_are_refused() {
        for bad in [
            FindOptions {
                max_objects: 0,
                ..Default::default()
            },
            FindOptions {
                min_score: 1.5,
                ..Default::default()
            },
            FindOptions {
                scale_tolerance: 0.9,
                ..Default::default()
            },
        ] {
            assert_eq!(bad.validate().unwrap_err().code(), "BAD_OPTION");
        }
    }
}
