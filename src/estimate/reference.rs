//! A reference prepared once for many test images (a dashboard teaches one part, then watches a stream): its
//! object is found once, and its silhouettes at each size asked for and its symmetry are kept, so that each
//! estimate segments only the test. [`Estimator::new`] goes through a `Reference` too: a prepared reference
//! gives the same bits as the one-shot call.

use super::{draw_seed, Cut, Estimate, Estimator, Mode, Options};
use crate::error::{Error, Result};
use crate::image::{check_dimensions, ColorPlanes, ImageView, RgbaImage};
use crate::parallel::{join, SIDE_BY_SIDE_PIXELS};
use crate::search::edges::EdgeModel;
use crate::search::{ReferenceFit, Search, Symmetry};
use crate::segment::locate::{locate, Framed, Located, Roi};
use crate::segment::object::{needs_cut, region, whole, whole_frame_silhouette};
use crate::segment::Silhouette;
use std::borrow::Borrow;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// A reference image, its object found and its segmentations kept for every test estimated against it. It owns a
/// copy of the image; a one-shot estimate borrows it instead (`I = &RgbaImage`).
pub struct Reference<I: Borrow<RgbaImage> = RgbaImage> {
    image: I,
    options: Options,
    /// Where the region of interest starts in the image.
    offset: (f64, f64),
    located: Located,
    /// The silhouette that locating made, when it was made at the image's own size (taken out of `located`).
    located_silhouette: Option<Silhouette>,
    /// Size of the region looked at.
    size: (usize, usize),
    /// Whether the reference alone asks for the square cut about its object.
    cut: bool,
    /// The region's planes: the ones locating made, when it located at the image's own size.
    planes: OnceLock<ColorPlanes>,
    /// The whole frame's silhouette at the working size.
    whole: OnceLock<Result<Silhouette>>,
    /// Its silhouette at the refinement size, when that is finer and it segments.
    whole_fine: OnceLock<Option<Silhouette>>,
    framed: OnceLock<Framed>,
    /// Silhouettes of the square cut about the object, by side.
    cuts: Cache<usize, Result<Silhouette>>,
    /// Symmetry by (cut side or None for the whole frame, seen through the robust fitness).
    symmetries: Cache<(Option<usize>, bool), Symmetry>,
    /// The robust fitness's reference part by (cut side or None for the whole frame, refinement side).
    fits: Cache<FitKey, Arc<ReferenceFit>>,
    /// The edge-direction level's reference side by (working cut side, its level's side).
    edges: Cache<(usize, usize), Arc<EdgeModel>>,
    /// Whether the region looked at has no colour ([`ImageView::is_monochrome`]).
    monochrome: OnceLock<bool>,
}

/// The largest factor between the radii of the reference's and the test's located objects that one object at one
/// scale explains. Beyond it, one of them lost a part (a thin chrome blade the levels missed) or gained one (a
/// stain fused to it): on the real pairs and the unseen tool types' pairs, 9 of the 11 estimates beyond it were
/// more than 5° off, and every other pair lay within 0.75–1.10. The search's scale range (0.7–1.4) cannot bridge
/// it. A copy is then looked for at the other object's size: one camera at one height.
const SIZE_DISAGREEMENT: f64 = 1.5;

/// The largest factor between the shares of their circles (area / radius²) that two located objects fill when
/// they are one object at two scales: a crop against a frame twice as large gave 1.28, one ratchet turned
/// between two frames 1.21. An object that lost or gained a part fills another share: 2.1–4.7 on the real and
/// unseen pairs whose radii disagree.
const FILL_DISAGREEMENT: f64 = 1.6;

/// Whether two located objects can be one object at one scale or two: their radii within [`SIZE_DISAGREEMENT`],
/// or the shares of their circles they fill (area / radius²) within [`FILL_DISAGREEMENT`].
fn one_object(a: &Located, b: &Located) -> bool {
    let within = |x: f64, y: f64, most: f64| (1.0 / most..=most).contains(&(x / y));
    let fill = |l: &Located| l.area / (l.radius * l.radius);
    within(a.radius, b.radius, SIZE_DISAGREEMENT) || within(fill(a), fill(b), FILL_DISAGREEMENT)
}

/// A copy this close to where the object it copies lies in the other frame, as a share of its radius, …
const STILL_SHIFT: f64 = 0.25;
/// … and turned by at most this many degrees, has not moved between the frames.
const STILL_TURN: f64 = 2.0;

/// Whether a copy at input position `moved.0`, turned by `turn` degrees from an object of `radius` at input
/// position `moved.1` in the other frame, lies where that object lies. One fixed camera sees the bench's stains
/// and marks where they were in every frame; when the reference's own object lies apart from such a copy, the
/// copy is a mark that stayed, not the tool, which the test's locating missed (a test region holding only bench
/// would otherwise match its stain to the same stain in the reference, confidently).
fn still(moved: ((f64, f64), (f64, f64)), turn: f64, radius: f64) -> bool {
    let ((a, b), (x, y)) = moved;
    // Squared: `hypot` is the platform's libm (`crate::math`), and the same seed must refuse the same copies in wasm.
    let (dx, dy, most) = (a - x, b - y, STILL_SHIFT * radius);
    dx * dx + dy * dy <= most * most && crate::geometry::angle_error(turn, 0.0, 360.0) <= STILL_TURN
}

/// An image's object found again ([`Reference::found_again`]): where the test's lies, or a reference over the same
/// image whose object is the copy.
// One value an estimate, returned at once: boxing the reference would only add an allocation.
#[allow(clippy::large_enum_variant)]
enum FoundAgain<'a> {
    Test(Located),
    Reference(Reference<&'a RgbaImage>),
}

/// A test image's region looked at, where it starts, and its object found there.
pub(super) type TestSide<'t> = (ImageView<'t>, (f64, f64), Located);

/// The test's side of [`Reference::estimator_as`] up to its located object, which needs nothing of the reference.
pub(super) fn locate_test<'t>(test: &'t RgbaImage, options: &Options) -> Result<TestSide<'t>> {
    check_dimensions(test.width(), test.height(), options.max_pixels)
        .map_err(|e| e.in_image("test"))?;
    let (tv, t_off) = region(test, options.test_roi, "testRoi")?;
    let lt = locate(&tv, options.thresholds).map_err(|e| e.in_image("test"))?;
    Ok((tv, t_off, lt))
}

/// Whether a reference's side and a test's are worth running side by side ([`crate::parallel`]).
pub(super) fn side_by_side(reference: &RgbaImage, test: &RgbaImage) -> bool {
    let pixels = |i: &RgbaImage| i.width() as usize * i.height() as usize;
    pixels(reference) + pixels(test) >= SIDE_BY_SIDE_PIXELS
}

/// (Cut side or None for the whole frame, refinement side or None.)
type FitKey = (Option<usize>, Option<usize>);

/// Values by key. A reference meets one or two working sizes, so a list searched in order does (and it is a few
/// hundred bytes of the browsers' module smaller than a map per value type).
type Cache<K, V> = Mutex<Vec<(K, V)>>;

/// The guarded value, even if a thread panicked while holding it (the lists only ever gain whole entries).
fn locked<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The value `map` holds for `key`, made by `make` and kept the first time. The lock is not held while making
/// it: two threads may both make it once, and they make the same value.
fn cached<K: PartialEq, V: Clone>(map: &Cache<K, V>, key: K, make: impl FnOnce() -> V) -> V {
    if let Some((_, v)) = locked(map).iter().find(|(k, _)| *k == key) {
        return v.clone();
    }
    let v = make();
    locked(map).push((key, v.clone()));
    v
}

impl Reference {
    /// Checks the options, finds the reference's object (in its region of interest, if the options give one).
    pub fn new(image: &RgbaImage, options: &Options) -> Result<Self> {
        Reference::of(image.clone(), options)
    }
}

impl<I: Borrow<RgbaImage> + Sync> Reference<I> {
    /// [`Reference::new`] over an image it owns or borrows.
    pub(crate) fn of(image: I, options: &Options) -> Result<Self> {
        options.validate()?;
        let image_ref = image.borrow();
        check_dimensions(image_ref.width(), image_ref.height(), options.max_pixels)
            .map_err(|e| e.in_image("reference"))?;
        let (view, offset) = region(image_ref, options.reference_roi, "referenceRoi")?;
        let located = locate(&view, options.thresholds).map_err(|e| e.in_image("reference"))?;
        let framing = (
            needs_cut(&view, &located),
            (view.width(), view.height()),
            offset,
        );
        Ok(Reference::with_located(image, options, framing, located))
    }

    /// A reference over `image` whose object was found at `located`; `framing`: whether that asks for the square
    /// cut about it, and the size of the region looked at and where it starts.
    fn with_located(
        image: I,
        options: &Options,
        (cut, size, offset): (bool, (usize, usize), (f64, f64)),
        mut located: Located,
    ) -> Self {
        let planes = located
            .planes
            .take()
            .map_or_else(OnceLock::new, OnceLock::from);
        Reference {
            cut,
            size,
            offset,
            located_silhouette: located.silhouette.take(),
            located,
            image,
            options: options.clone(),
            planes,
            whole: OnceLock::new(),
            whole_fine: OnceLock::new(),
            framed: OnceLock::new(),
            cuts: Mutex::default(),
            symmetries: Mutex::default(),
            fits: Mutex::default(),
            edges: Mutex::default(),
            monochrome: OnceLock::new(),
        }
    }

    /// The options every estimate against this reference runs with.
    pub fn options(&self) -> &Options {
        &self.options
    }

    /// A steppable estimate of `test` against this reference.
    pub fn estimator(&self, test: &RgbaImage) -> Result<Estimator> {
        self.estimator_with(test, &self.options)
    }

    /// [`Reference::estimator`] looking only at `roi` of the test, with `seed`.
    pub(crate) fn estimator_in(
        &self,
        test: &RgbaImage,
        roi: Option<Roi>,
        seed: u64,
    ) -> Result<Estimator> {
        let options = Options {
            test_roi: roi,
            seed: Some(seed),
            ..self.options.clone()
        };
        self.estimator_with(test, &options)
    }

    /// Where the reference's object is, in its image's pixels.
    pub(crate) fn located(&self) -> &Located {
        &self.located
    }

    /// The estimator with `options`, which differ from the reference's at most in the test's region and the seed.
    fn estimator_with(&self, test: &RgbaImage, options: &Options) -> Result<Estimator> {
        self.estimator_as(test, options, true)
    }

    /// [`Reference::estimator_with`]; `relocate`: whether a disagreement of the two located objects' sizes may
    /// send either image's object to be found again.
    fn estimator_as(
        &self,
        test: &RgbaImage,
        options: &Options,
        relocate: bool,
    ) -> Result<Estimator> {
        self.estimator_located(test, locate_test(test, options)?, options, relocate)
    }

    /// [`Reference::estimator_as`] with the test's region and object found ([`locate_test`]).
    pub(super) fn estimator_located<'t>(
        &self,
        test: &'t RgbaImage,
        (tv, t_off, mut lt): TestSide<'t>,
        options: &Options,
        relocate: bool,
    ) -> Result<Estimator> {
        let seeded;
        let options = if relocate && self.sizes_disagree(&tv, &lt, options.mode) {
            // The copy is found with the estimate's seed, so that a drawn seed still replays the estimate.
            let seed = options.seed.map_or_else(draw_seed, Ok)?;
            seeded = Options {
                seed: Some(seed),
                ..options.clone()
            };
            match self.found_again(test, (&tv, t_off), &lt, &seeded) {
                Some(FoundAgain::Test(at)) => lt = at,
                Some(FoundAgain::Reference(r)) => return r.estimator_as(test, &seeded, false),
                None => {}
            }
            &seeded
        } else {
            options
        };
        if !(self.cut || needs_cut(&tv, &lt) || self.size != (tv.width(), tv.height())) {
            // The paper's frame: one object filling two frames of one size, segmented as they are.
            let tp = lt.planes.take().unwrap_or_else(|| tv.to_planes());
            let t = whole_frame_silhouette(
                lt.silhouette.take(),
                &tp,
                options.test_roi.is_none().then_some(test),
                options.working_size,
                options.thresholds,
            );
            // If the whole frame does not segment at the working size (the gray levels found the object in the
            // 256-px copy, but not once it is shrunk further), the square cut about it below still may.
            if let (Ok(r), Ok(t)) = (self.whole(), t) {
                let framings = (whole(self.planes(), r, self.offset), whole(&tp, &t, t_off));
                let fine = || {
                    let rf = self.whole_fine(r).as_ref()?;
                    let tf = tp.resized(rf.width(), rf.height());
                    Some((
                        rf.clone(),
                        Silhouette::from_planes(&tf, options.thresholds).ok()?,
                    ))
                };
                let symmetry = |s: &dyn Search, robust| self.symmetry((None, robust), s, r);
                let fit = |f: Option<&Silhouette>| self.fit(None, r, f);
                return Estimator::prepare(
                    r.clone(),
                    t,
                    fine,
                    None,
                    framings,
                    options,
                    symmetry,
                    fit,
                );
            }
        }
        // Resolution follows the object: each image is cut to a square about its object, and both squares are
        // brought to the same working size, so the two objects are about the same size in working pixels however
        // differently the images frame them.
        let fr = self.framed();
        let ft = Framed::around(&tv, &lt, t_off);
        let n = match options.working_size {
            0 => fr.side().max(ft.side()),
            w => w,
        };
        // The reference's side is made once: a prepared reference that met this size before has it.
        let side_by_side = side_by_side(self.image.borrow(), test) && !self.has_cut(n);
        let (r, t) = join(
            side_by_side,
            || self.cut_silhouette(n),
            || ft.silhouette(n, options.thresholds),
        );
        let (r, t) = (r?, t.map_err(|e| e.in_image("test"))?);
        let framings = (fr.framing(n), ft.framing(n));
        let fine = || {
            let m = options.refine_size.min(fr.side().max(ft.side()));
            if m <= r.width().max(r.height()) {
                return None;
            }
            let (rf, tf) = join(
                side_by_side,
                || self.cut_silhouette(m),
                || ft.silhouette(m, options.thresholds),
            );
            Some((rf.ok()?, tf.ok()?))
        };
        let symmetry = |s: &dyn Search, robust| self.symmetry((Some(n), robust), s, &r);
        let fit = |f: Option<&Silhouette>| self.fit(Some(n), &r, f);
        let edges = |f: &Silhouette, pivot, factor| self.edge_model(n, fr, f, pivot, factor);
        let cut = Cut {
            test: &ft,
            reference_flattened: fr.flattened(),
            reference_edges: &edges,
            side_by_side,
        };
        Estimator::prepare(
            r.clone(),
            t,
            fine,
            Some(cut),
            framings,
            options,
            symmetry,
            fit,
        )
    }

    /// Whether the square cut at `side` is made already.
    fn has_cut(&self, side: usize) -> bool {
        locked(&self.cuts).iter().any(|(k, _)| *k == side)
    }

    /// Estimates `test` against this reference in one call.
    pub fn estimate(&self, test: &RgbaImage) -> Result<Estimate> {
        Ok(self.estimator(test)?.finish())
    }

    fn view(&self) -> ImageView<'_> {
        ImageView::new(
            self.image.borrow(),
            self.options.reference_roi.map(|r| r.rect()),
        )
    }

    /// Whether the region looked at has no colour, found once: `find` asks on every scene.
    pub(super) fn is_monochrome(&self) -> bool {
        *self.monochrome.get_or_init(|| self.view().is_monochrome())
    }

    fn planes(&self) -> &ColorPlanes {
        self.planes.get_or_init(|| self.view().to_planes())
    }

    fn whole(&self) -> &Result<Silhouette> {
        self.whole.get_or_init(|| {
            whole_frame_silhouette(
                self.located_silhouette.clone(),
                self.planes(),
                self.options
                    .reference_roi
                    .is_none()
                    .then_some(self.image.borrow()),
                self.options.working_size,
                self.options.thresholds,
            )
        })
    }

    /// The whole frame at the refinement size, when it is larger than the working silhouette `work`.
    fn whole_fine(&self, work: &Silhouette) -> &Option<Silhouette> {
        self.whole_fine.get_or_init(|| {
            let rp = self.planes();
            if rp.width.max(rp.height) <= work.width().max(work.height()) {
                return None;
            }
            let rf = rp.resized_to_fit(self.options.refine_size);
            Silhouette::from_planes(&rf, self.options.thresholds).ok()
        })
    }

    /// Whether the test's located object `lt` and the reference's cannot be one object ([`one_object`]), when the
    /// square cut about the objects is taken (a camera frame, or an object small in its frame; a studio pair
    /// filling both frames is left as the paper has it). The robust search then looks for one image's object
    /// again as [`Reference::find`] looks for a copy.
    fn sizes_disagree(&self, tv: &ImageView, lt: &Located, mode: Mode) -> bool {
        mode == Mode::Robust && (self.cut || needs_cut(tv, lt)) && !one_object(lt, &self.located)
    }

    /// One image's object found again as the best copy of the other's located object there, with `options`'
    /// seed, when [`Reference::sizes_disagree`]: the test's object (`lt`, located in the test's region `tv` at
    /// `t_off`) as a copy of the reference's, or the reference's as a copy of the test's. The smaller object is
    /// more likely the one that lost a part (the levels miss a thin part more often than a stain fuses to a tool),
    /// so it is looked for first. None when neither is found.
    fn found_again(
        &self,
        test: &RgbaImage,
        (tv, t_off): (&ImageView, (f64, f64)),
        lt: &Located,
        options: &Options,
    ) -> Option<FoundAgain<'_>> {
        let seed = options.seed?;
        let in_test = || {
            self.relocated(tv, t_off, lt, seed)
                .map(|(at, _)| FoundAgain::Test(at))
        };
        let in_reference = || {
            let swapped = Options {
                reference_roi: options.test_roi,
                test_roi: None,
                ..options.clone()
            };
            let framing = (needs_cut(tv, lt), (tv.width(), tv.height()), t_off);
            let as_reference = Reference::with_located(test, &swapped, framing, lt.clone());
            self.relocated_reference(&as_reference, seed)
                .map(FoundAgain::Reference)
        };
        if lt.radius < self.located.radius {
            in_test().or_else(in_reference)
        } else {
            in_reference().or_else(in_test)
        }
    }

    /// This reference over the same image with its object found again as the best copy of `other`'s object there
    /// (the test's, as a reference): when the reference's located object is the one that lost or gained a part.
    /// None when `other`'s object cannot be scanned for or no copy is found, or when the copy is a mark of the
    /// bench ([`still`]).
    fn relocated_reference(
        &self,
        other: &Reference<&RgbaImage>,
        seed: u64,
    ) -> Option<Reference<&RgbaImage>> {
        let view = self.view();
        let (at, turn) = other.relocated(&view, self.offset, &self.located, seed)?;
        let input =
            |l: &Located, offset: (f64, f64)| (l.centroid.0 + offset.0, l.centroid.1 + offset.1);
        let apart = at.bbox.0 > self.located.bbox.2
            || at.bbox.2 < self.located.bbox.0
            || at.bbox.1 > self.located.bbox.3
            || at.bbox.3 < self.located.bbox.1;
        let moved = (
            input(&at, self.offset),
            input(other.located(), other.offset),
        );
        if apart && still(moved, turn, other.located().radius) {
            return None;
        }
        let framing = (needs_cut(&view, &at), self.size, self.offset);
        Some(Reference::with_located(
            self.image.borrow(),
            &self.options,
            framing,
            at,
        ))
    }

    pub(super) fn framed(&self) -> &Framed {
        self.framed
            .get_or_init(|| Framed::around(&self.view(), &self.located, self.offset))
    }

    /// The reference's square cut at `side` × `side`; its error names the reference image.
    pub(super) fn cut_silhouette(&self, side: usize) -> Result<Silhouette> {
        cached(&self.cuts, side, || {
            self.framed()
                .silhouette(side, self.options.thresholds)
                .map_err(|e| e.in_image("reference"))
        })
    }

    /// [`Reference::cut_silhouette`] at the scene scan's `side`. The scan shrinks the reference with the scene, so
    /// an object that is not the tool (a stain the locating took) may vanish: the error says where it was found.
    pub(super) fn scan_silhouette(&self, side: usize) -> Result<Silhouette> {
        self.cut_silhouette(side).map_err(|e| match e {
            Error::NoObject(m) => {
                let (x0, y0, x1, y1) = self.located.bbox;
                Error::NoObject(format!(
                    "{m}: the scan shrinks the reference with the scene, and its object, {:.0} x {:.0} px at \
                     x {:.0}, y {:.0}, is then too small; if it is not the tool, set a reference region of \
                     interest around the tool",
                    x1 - x0,
                    y1 - y0,
                    x0 + self.offset.0,
                    y0 + self.offset.1
                ))
            }
            other => other,
        })
    }

    fn symmetry(
        &self,
        key: (Option<usize>, bool),
        search: &dyn Search,
        reference: &Silhouette,
    ) -> Symmetry {
        cached(&self.symmetries, key, || search.symmetry(reference))
    }

    /// The robust fitness's part made of the reference alone, for the working silhouette of cut side `side` (None:
    /// the whole frame) and the refinement silhouette `fine`, which that key determines.
    fn fit(
        &self,
        side: Option<usize>,
        reference: &Silhouette,
        fine: Option<&Silhouette>,
    ) -> Arc<ReferenceFit> {
        cached(&self.fits, (side, fine.map(|f| f.width())), || {
            Arc::new(ReferenceFit::new(reference, fine))
        })
    }

    /// The edge-direction level's reference side for the square cut `framed` about the object, working cut side
    /// `side`, at the level of the reference's silhouette `at_level` (`factor` × working pixels); `pivot` is the
    /// working centroid, which `side` determines, as the level's side determines `at_level`.
    fn edge_model(
        &self,
        side: usize,
        framed: &Framed,
        at_level: &Silhouette,
        pivot: (f64, f64),
        factor: f64,
    ) -> Arc<EdgeModel> {
        let n = at_level.width();
        cached(&self.edges, (side, n), || {
            Arc::new(EdgeModel::new(&framed.resized(n), at_level, pivot, factor))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::Thresholds;

    /// The object located in a light `side` × `side` bench holding dark boxes (x0, y0, x1, y1), `k` times enlarged.
    fn located(side: usize, boxes: &[(usize, usize, usize, usize)], k: usize) -> Located {
        let n = side * k;
        let mut p = vec![200f32; n * n];
        for &(x0, y0, x1, y1) in boxes {
            for y in y0 * k..y1 * k {
                p[y * n + x0 * k..y * n + x1 * k].fill(40.0);
            }
        }
        let planes = ColorPlanes {
            width: n,
            height: n,
            channels: [p.clone(), p.clone(), p],
        };
        locate(&ImageView::Planes(planes), Thresholds::Otsu).expect("found")
    }

    #[test]
    fn a_part_of_an_object_is_not_the_object_but_the_object_at_twice_its_size_is() {
        // A screwdriver: a handle 12 × 40 px and a blade 4 × 80 px on from it.
        let (handle, blade) = ((114, 40, 126, 80), (118, 80, 122, 160));
        let tool = located(240, &[handle, blade], 1);
        let closer = located(240, &[handle, blade], 2);
        let handle_only = located(240, &[handle], 1);
        assert!(one_object(&tool, &closer), "{tool:?} / {closer:?}");
        assert!(
            !one_object(&tool, &handle_only),
            "{tool:?} / {handle_only:?}"
        );
        assert!(!one_object(&handle_only, &tool));
        // Another turn of the same object is one object.
        let turned = located(240, &[(80, 114, 120, 126), (120, 118, 200, 122)], 1);
        assert!(one_object(&tool, &turned));
    }
}
