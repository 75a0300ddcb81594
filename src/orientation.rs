//! The public entry point: segment both images, run the chosen search step by step, and finish with an
//! [`Estimate`]. Every mode streams [`GenerationReport`]s, which is what the CLI prints and the page animates.

use crate::baselines::{moments_angle, Exhaustive};
use crate::edges::EdgePair;
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geometry::{angle_error, wrap_deg};
use crate::imageio::{check_dimensions, ColorPlanes, ImageView, RgbaImage, DEFAULT_MAX_PIXELS};
use crate::locate::{locate, Framed, Framing, Located, Location, Roi, CROP_SIDE};
use crate::math;
use crate::paper::{OverlapFitness, PaperGa};
use crate::robust::{Genes, Level, Problem, RobustGa};
use crate::silhouette::Silhouette;
use crate::threshold::Thresholds;
use rand_core::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::fmt;
use std::str::FromStr;

/// The search method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Niching real-coded GA over angle, scale and shift, then Gauss–Newton refinement (the default).
    #[default]
    Robust,
    /// The paper's GA, faithfully: 10 chromosomes of 9 binary genes, IoU fitness about the centroids.
    Paper,
    /// Baseline: 1° grid with the robust fitness, then the same refinement.
    Exhaustive,
    /// Baseline: principal axis plus third-moment sign.
    Moments,
}

impl Mode {
    /// The mode's name as used on the command line and in JS.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Robust => "robust",
            Mode::Paper => "paper",
            Mode::Exhaustive => "exhaustive",
            Mode::Moments => "moments",
        }
    }
    /// All modes.
    pub const ALL: [Mode; 4] = [Mode::Robust, Mode::Paper, Mode::Exhaustive, Mode::Moments];
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Mode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Mode> {
        Mode::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                Error::option(
                    "mode",
                    format!("`{s}` is not one of robust, paper, exhaustive, moments"),
                )
            })
    }
}

/// Options for an estimate. Construct with `Options::default()` and change fields; [`Options::validate`] is
/// called by every entry point.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Search method.
    pub mode: Mode,
    /// Seed of the PCG random generator (`Pcg64Mcg`): the same seed gives the same run on every target.
    pub seed: u64,
    /// Longest side of the working frame in pixels (the paper's 100 × 100). 0 = full size.
    pub working_size: usize,
    /// Longest side for the final sub-pixel refinement in robust and exhaustive modes (never above full size).
    pub refine_size: usize,
    /// How the per-channel gray levels are chosen.
    pub thresholds: Thresholds,
    /// Population size; default 10 in paper mode, 24 in robust mode.
    pub population_size: Option<usize>,
    /// Maximum number of generations; default 100 in paper mode, 60 in robust mode (which may stop earlier).
    pub generations: Option<usize>,
    /// Pixel limit for each input image.
    pub max_pixels: u64,
    /// Return the angle in [0, 360/k) when the reference has k-fold rotational symmetry.
    pub fold_symmetry: bool,
    /// Only this region of the reference image is looked at (None: all of it).
    pub reference_roi: Option<Roi>,
    /// Only this region of the test image is looked at (None: all of it).
    pub test_roi: Option<Roi>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            mode: Mode::Robust,
            seed: 0,
            working_size: 100,
            refine_size: 400,
            thresholds: Thresholds::Otsu,
            population_size: None,
            generations: None,
            max_pixels: DEFAULT_MAX_PIXELS,
            fold_symmetry: false,
            reference_roi: None,
            test_roi: None,
        }
    }
}

/// Where the working silhouettes come from, for the finer refinement level.
#[derive(Clone, Copy)]
enum Sources<'a> {
    /// Only the silhouettes (no finer level).
    None,
    /// Whole planes, resized.
    Planes(&'a ColorPlanes, &'a ColorPlanes),
    /// Squares cut around the objects.
    Framed(&'a Framed, &'a Framed),
}

/// The edge-direction levels for a pair cut from camera frames (either found on flattened channels), at the
/// resolution of `silhouettes` (the refinement level's when it has one, else the working level's).
fn edge_level(
    sources: Sources,
    (reference, test): (&Silhouette, &Silhouette),
    pivots: ((f64, f64), (f64, f64)),
    options: &Options,
) -> Option<EdgePair> {
    let Sources::Framed(fr, ft) = sources else {
        return None;
    };
    if !(fr.flattened() || ft.flattened()) {
        return None;
    }
    let n = reference.width();
    let work = options.working_size.max(1);
    let factor = if options.working_size == 0 {
        1.0
    } else {
        n as f64 / work as f64
    };
    let pair = EdgePair::new(
        (&fr.planes.resized(n, n), &ft.planes.resized(n, n)),
        (reference, test),
        pivots,
        factor,
    );
    (!pair.is_empty()).then_some(pair)
}

/// An object whose square ([`CROP_SIDE`] × its radius) spans less than this share of its image's longer side is
/// cut out before the working-size resize.
const LARGE_OBJECT: f64 = 0.75;

/// The image, or only its region of interest, and the region's offset.
fn region<'a>(
    image: &'a RgbaImage,
    roi: Option<Roi>,
    field: &'static str,
) -> Result<(ImageView<'a>, (f64, f64))> {
    match roi {
        None => Ok((ImageView::new(image, None), (0.0, 0.0))),
        Some(r) => {
            r.check(image.width(), image.height(), field)?;
            Ok((
                ImageView::new(image, Some(r.rect())),
                (f64::from(r.x), f64::from(r.y)),
            ))
        }
    }
}

/// Whether an object is cut out of its image before the working-size resize: when it was found on flattened
/// channels (a camera frame), or when it is small in its frame.
fn needs_cut(view: &ImageView, at: &Located) -> bool {
    at.background.is_some()
        || CROP_SIDE * at.radius < LARGE_OBJECT * view.width().max(view.height()) as f64
}

/// The silhouette of a whole frame (`planes`, made from `image` unchanged if given) at the working size: the one
/// locating it made when that was at this size already, else a segmentation of its own.
fn whole_frame_silhouette(
    at: &mut Located,
    planes: &ColorPlanes,
    image: Option<&RgbaImage>,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<Silhouette> {
    match at.silhouette.take() {
        Some(s) if planes.fits_within(working_size) => Ok(s),
        _ => at_working_size(planes, image, working_size, thresholds),
    }
}

/// The framing of silhouette `s` made from the whole of `planes`, which start at `offset` in the input.
fn whole(planes: &ColorPlanes, s: &Silhouette, offset: (f64, f64)) -> Framing {
    Framing {
        origin: offset,
        step: (
            planes.width as f64 / s.width() as f64,
            planes.height as f64 / s.height() as f64,
        ),
    }
}

/// One image's object, found and segmented as an estimate does it when the other image frames its object the
/// same way ([`Evolution::new`]): what the thresholding step made of the image.
#[derive(Clone, Debug)]
pub struct FoundObject {
    /// The silhouette at the working size.
    pub silhouette: Silhouette,
    /// Where it is in the input image.
    pub location: Location,
    /// What was thresholded, at the silhouette's size: the image, or the square cut about its object.
    pub view: ColorPlanes,
    /// When the object was found on flattened channels: the view's deviations from the background, which the
    /// per-channel levels split.
    pub deviations: Option<ColorPlanes>,
}

/// Finds and segments the object of one image (or of its region of interest) at `working_size` (0: full size).
pub fn find_object(
    image: &RgbaImage,
    roi: Option<Roi>,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<FoundObject> {
    check_dimensions(image.width(), image.height(), DEFAULT_MAX_PIXELS)?;
    let (view, offset) = region(image, roi, "roi")?;
    let mut at = locate(&view, thresholds)?;
    if !needs_cut(&view, &at) {
        let planes = view.to_planes();
        let silhouette = whole_frame_silhouette(
            &mut at,
            &planes,
            roi.is_none().then_some(image),
            working_size,
            thresholds,
        );
        // As in an estimate: when the whole frame does not segment at the working size, the square cut about
        // the object still may.
        if let Ok(silhouette) = silhouette {
            let view = planes.resized(silhouette.width(), silhouette.height());
            let location = whole(&planes, &silhouette, offset).locate(&silhouette);
            return Ok(FoundObject {
                silhouette,
                location,
                view,
                deviations: None,
            });
        }
    }
    let framed = Framed::around(&view, &at, offset);
    let n = match working_size {
        0 => framed.side(),
        w => w,
    };
    let (view, deviations) = framed.views(n);
    let silhouette = Framed::silhouette_of(&view, deviations.as_ref(), thresholds)?;
    Ok(FoundObject {
        location: framed.framing(n).locate(&silhouette),
        silhouette,
        view,
        deviations,
    })
}

/// Names the image in a "no object" error.
fn in_image(which: &str, e: Error) -> Error {
    match e {
        Error::NoObject(m) => Error::NoObject(format!("in the {which} image: {m}")),
        other => other,
    }
}

/// The identity framing, for silhouettes given as they are.
const IDENTITY: Framing = Framing {
    origin: (0.0, 0.0),
    step: (1.0, 1.0),
};

/// Upper bounds on options, so that a typo cannot make a run take hours.
const MAX_POPULATION: usize = 1000;
const MAX_GENERATIONS: usize = 100_000;
const MAX_WORKING: usize = 4096;

impl Options {
    /// Checks every field; the error names the field.
    pub fn validate(&self) -> Result<()> {
        if self.working_size != 0 && !(16..=MAX_WORKING).contains(&self.working_size) {
            return Err(Error::option(
                "workingSize",
                format!("must be 0 (full size) or 16..={MAX_WORKING}"),
            ));
        }
        if !(16..=MAX_WORKING).contains(&self.refine_size) {
            return Err(Error::option(
                "refineSize",
                format!("must be in 16..={MAX_WORKING}"),
            ));
        }
        if let Some(p) = self.population_size {
            if !(2..=MAX_POPULATION).contains(&p) {
                return Err(Error::option(
                    "populationSize",
                    format!("must be in 2..={MAX_POPULATION}, got {p}"),
                ));
            }
            if self.mode == Mode::Paper && p < 3 {
                // The two least fit are replaced every generation: with two, the fittest would be lost too.
                return Err(Error::option(
                    "populationSize",
                    "must be at least 3 in paper mode (two are replaced)",
                ));
            }
            if self.mode == Mode::Robust && p % 2 != 0 {
                return Err(Error::option(
                    "populationSize",
                    "must be even in robust mode (parents are paired)",
                ));
            }
        }
        if let Some(g) = self.generations {
            if !(1..=MAX_GENERATIONS).contains(&g) {
                return Err(Error::option(
                    "generations",
                    format!("must be in 1..={MAX_GENERATIONS}, got {g}"),
                ));
            }
        }
        if self.max_pixels == 0 {
            return Err(Error::option("maxPixels", "must be positive"));
        }
        Ok(())
    }

    fn population(&self) -> usize {
        self.population_size
            .unwrap_or(if self.mode == Mode::Paper { 10 } else { 24 })
    }

    fn generation_limit(&self) -> usize {
        self.generations
            .unwrap_or(if self.mode == Mode::Paper { 100 } else { 60 })
    }
}

/// Segments an RGBA image at the working resolution: resize (area averaging), threshold per channel, clean up.
pub fn segment(
    image: &RgbaImage,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<Silhouette> {
    let planes = ColorPlanes::from_rgba(image);
    at_working_size(&planes, Some(image), working_size, thresholds)
}

/// Segments planes after shrinking them to `working_size` if they are larger (without a copy if they are not).
/// `source` is the image the planes were made from unchanged, if they were: at full size its bytes give the
/// levels and the raw binary image more cheaply.
fn at_working_size(
    planes: &ColorPlanes,
    source: Option<&RgbaImage>,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<Silhouette> {
    if planes.fits_within(working_size) {
        match source {
            Some(image) => Silhouette::from_image_and_planes(image, planes, thresholds),
            None => Silhouette::from_planes(planes, thresholds),
        }
    } else {
        Silhouette::from_planes(&planes.resized_to_fit(working_size), thresholds)
    }
}

/// One individual in a report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// CCW angle in [0, 360).
    pub angle_deg: f64,
    /// Its fitness in [0, 1] (mode-specific: IoU in paper and moments modes, signed-distance agreement in robust
    /// and exhaustive modes — two-way in the final estimate).
    pub fitness: f64,
    /// Scale test / reference.
    pub scale: f64,
    /// Shift of the reference centroid in working pixels.
    pub shift: (f64, f64),
}

/// What one generation looked like.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationReport {
    /// 1 for the initial population.
    pub generation: usize,
    /// The best individual so far.
    pub best: Candidate,
    /// Mean fitness of the population.
    pub mean_fitness: f64,
    /// Every individual's angle, in population order.
    pub angles_deg: Vec<f64>,
    /// Every individual's fitness, same order.
    pub fitnesses: Vec<f64>,
    /// Fitness evaluations so far.
    pub evaluations: usize,
}

/// The compact per-generation record kept in an [`Estimate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenerationSummary {
    /// Generation number.
    pub generation: usize,
    /// Best angle.
    pub best_angle_deg: f64,
    /// Best fitness.
    pub best_fitness: f64,
    /// Mean fitness.
    pub mean_fitness: f64,
}

/// The result.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// CCW angle of the test object relative to the reference, in [0, 360) (or [0, 360/k) when folding).
    pub angle_deg: f64,
    /// Final fitness in [0, 1].
    pub fitness: f64,
    /// How sure the method is that this angle (up to symmetry) is right, in [0, 1].
    pub confidence: f64,
    /// Rotational symmetry order of the reference: 1 none, k k-fold, 0 circular.
    pub symmetry_order: u32,
    /// Every angle that fits equally well (the estimate plus its symmetric copies), ascending.
    pub equivalent_angles_deg: Vec<f64>,
    /// True when more than one angle fits (symmetry, or a second distinct angle nearly as fit).
    pub ambiguous: bool,
    /// Scale test / reference.
    pub scale: f64,
    /// Shift of the reference centroid in working pixels (x, y).
    pub shift: (f64, f64),
    /// Generations run.
    pub generations: usize,
    /// Fitness evaluations (including refinement iterations).
    pub evaluations: usize,
    /// The mode that produced it.
    pub mode: Mode,
    /// Best and mean fitness per generation.
    pub history: Vec<GenerationSummary>,
    /// Where the object was found in the test image, in its pixels.
    pub location: Location,
    /// Where the object was found in the reference image, in its pixels.
    pub reference_location: Location,
}

enum Engine {
    Paper {
        fitness: OverlapFitness,
        ga: PaperGa,
    },
    Robust {
        problem: Box<Problem>,
        ga: RobustGa,
    },
    Exhaustive {
        problem: Box<Problem>,
        search: Exhaustive,
    },
    Moments {
        angle: f64,
        fitness: OverlapFitness,
        done: bool,
    },
}

/// A steppable estimate: each [`Evolution::step`] runs one generation and reports it; [`Evolution::finish`]
/// runs what is left, refines and returns the [`Estimate`].
pub struct Evolution {
    engine: Engine,
    rng: Pcg64Mcg,
    options: Options,
    reference: Silhouette,
    test: Silhouette,
    /// Silhouettes at the refinement resolution when it is finer than the working one.
    history: Vec<GenerationSummary>,
    generations: usize,
    started: bool,
    limit: usize,
    extra_evaluations: usize,
    /// Working → input pixels, reference and test.
    framings: (Framing, Framing),
}

impl Evolution {
    /// Finds the object in both images, segments them and prepares the search.
    pub fn new(reference: &RgbaImage, test: &RgbaImage, options: &Options) -> Result<Self> {
        options.validate()?;
        for img in [reference, test] {
            check_dimensions(img.width(), img.height(), options.max_pixels)?;
        }
        let (rv, r_off) = region(reference, options.reference_roi, "referenceRoi")?;
        let (tv, t_off) = region(test, options.test_roi, "testRoi")?;
        let mut lr = locate(&rv, options.thresholds).map_err(|e| in_image("reference", e))?;
        let mut lt = locate(&tv, options.thresholds).map_err(|e| in_image("test", e))?;
        let crop = needs_cut(&rv, &lr)
            || needs_cut(&tv, &lt)
            || (rv.width(), rv.height()) != (tv.width(), tv.height());
        if !crop {
            let (rp, tp) = (rv.to_planes(), tv.to_planes());
            // The paper's frame: one object filling two frames of one size, segmented as they are.
            let roi_free = (options.reference_roi.is_none(), options.test_roi.is_none());
            let segmented = |l: &mut Located, p: &ColorPlanes, image: Option<&RgbaImage>| {
                whole_frame_silhouette(l, p, image, options.working_size, options.thresholds)
            };
            let r = segmented(&mut lr, &rp, roi_free.0.then_some(reference));
            let t = segmented(&mut lt, &tp, roi_free.1.then_some(test));
            // If the whole frame does not segment at the working size (the gray levels found the object in the
            // 256-px copy, but not once it is shrunk further), the square cut about it below still may.
            if let (Ok(r), Ok(t)) = (r, t) {
                let framings = (whole(&rp, &r, r_off), whole(&tp, &t, t_off));
                return Self::prepare(r, t, Sources::Planes(&rp, &tp), framings, options);
            }
        }
        // Resolution follows the object: each image is cut to a square about its object, and both squares are
        // brought to the same working size, so the two objects are about the same size in working pixels however
        // differently the images frame them.
        let (fr, ft) = (
            Framed::around(&rv, &lr, r_off),
            Framed::around(&tv, &lt, t_off),
        );
        let n = match options.working_size {
            0 => fr.side().max(ft.side()),
            w => w,
        };
        let r = fr
            .silhouette(n, options.thresholds)
            .map_err(|e| in_image("reference", e))?;
        let t = ft
            .silhouette(n, options.thresholds)
            .map_err(|e| in_image("test", e))?;
        let framings = (fr.framing(n), ft.framing(n));
        Self::prepare(r, t, Sources::Framed(&fr, &ft), framings, options)
    }

    /// Prepares the search from silhouettes that are already segmented (same frame size).
    pub fn from_silhouettes(
        reference: Silhouette,
        test: Silhouette,
        options: &Options,
    ) -> Result<Self> {
        options.validate()?;
        if (reference.width(), reference.height()) != (test.width(), test.height()) {
            return Err(Error::BadPixels(format!(
                "reference is {} x {} but test is {} x {}: silhouettes must share a frame",
                reference.width(),
                reference.height(),
                test.width(),
                test.height()
            )));
        }
        let framings = (IDENTITY, IDENTITY);
        Self::prepare(reference, test, Sources::None, framings, options)
    }

    fn prepare(
        reference: Silhouette,
        test: Silhouette,
        sources: Sources,
        framings: (Framing, Framing),
        options: &Options,
    ) -> Result<Self> {
        let mut rng = Pcg64Mcg::seed_from_u64(options.seed);
        let limit = options.generation_limit();
        let work = reference.width().max(reference.height());
        // A finer level that fails to segment is not fatal: refine at the working level instead.
        let fine = |sources: Sources| -> Result<Option<(Silhouette, Silhouette)>> {
            match sources {
                Sources::None => Ok(None),
                Sources::Planes(rp, tp) => {
                    if rp.width.max(rp.height) <= work {
                        return Ok(None);
                    }
                    let rf = rp.resized_to_fit(options.refine_size);
                    let tf = tp.resized(rf.width, rf.height);
                    Ok(Silhouette::from_planes(&rf, options.thresholds)
                        .and_then(|a| Ok((a, Silhouette::from_planes(&tf, options.thresholds)?)))
                        .ok())
                }
                Sources::Framed(fr, ft) => {
                    let n = options.refine_size.min(fr.side().max(ft.side()));
                    if n <= work {
                        return Ok(None);
                    }
                    Ok(fr
                        .silhouette(n, options.thresholds)
                        .and_then(|a| Ok((a, ft.silhouette(n, options.thresholds)?)))
                        .ok())
                }
            }
        };
        let problem = |fine: Option<(Silhouette, Silhouette)>| {
            let mut p = Box::new(Problem::new(
                &reference,
                &test,
                fine.as_ref().map(|(a, b)| (a, b)),
            ));
            let silhouettes = match &fine {
                Some((a, b)) => (a, b),
                None => (&reference, &test),
            };
            p.edges = edge_level(sources, silhouettes, p.pivots, options);
            p
        };
        let engine = match options.mode {
            Mode::Paper => {
                let fitness = OverlapFitness::new(reference.clone(), test.clone());
                let ga = PaperGa::new(&fitness, options.population(), &mut rng);
                Engine::Paper { fitness, ga }
            }
            Mode::Robust => {
                let problem = problem(fine(sources)?);
                let ga = RobustGa::new(&problem, options.population(), &mut rng);
                Engine::Robust { problem, ga }
            }
            Mode::Exhaustive => Engine::Exhaustive {
                problem: problem(fine(sources)?),
                search: Exhaustive::new(),
            },
            Mode::Moments => Engine::Moments {
                angle: moments_angle(&reference, &test),
                fitness: OverlapFitness::new(reference.clone(), test.clone()),
                done: false,
            },
        };
        Ok(Evolution {
            engine,
            rng,
            options: options.clone(),
            reference,
            test,
            history: Vec::new(),
            generations: 0,
            started: false,
            limit,
            extra_evaluations: 0,
            framings,
        })
    }

    /// The working-frame reference silhouette.
    pub fn reference(&self) -> &Silhouette {
        &self.reference
    }
    /// The working-frame test silhouette.
    pub fn test(&self) -> &Silhouette {
        &self.test
    }
    /// Generations reported so far.
    pub fn generation(&self) -> usize {
        self.generations
    }

    /// True when no further generation will run.
    pub fn is_done(&self) -> bool {
        if !self.started {
            return false;
        }
        match &self.engine {
            Engine::Paper { .. } => self.generations >= self.limit,
            Engine::Robust { ga, .. } => self.generations >= self.limit || ga.converged(),
            Engine::Exhaustive { search, .. } => search.done(),
            Engine::Moments { done, .. } => *done,
        }
    }

    /// Runs one generation and reports it; `None` once the search is done.
    pub fn step(&mut self) -> Option<GenerationReport> {
        if self.is_done() {
            return None;
        }
        let first = !self.started;
        self.started = true;
        let report = match &mut self.engine {
            Engine::Paper { fitness, ga } => {
                if !first {
                    ga.breed(fitness, &mut self.rng);
                }
                let pop = ga.population();
                let best = ga.best();
                report(
                    ga.generation(),
                    Candidate {
                        angle_deg: best.chromosome.angle_deg(),
                        fitness: best.fitness,
                        scale: 1.0,
                        shift: centroid_shift(fitness.reference(), fitness.test()),
                    },
                    pop.iter().map(|i| (i.chromosome.angle_deg(), i.fitness)),
                    ga.evaluations(),
                )
            }
            Engine::Robust { problem, ga } => {
                if !first {
                    ga.step(problem, &mut self.rng);
                }
                let best = ga.best();
                report(
                    ga.generation(),
                    candidate(&best.genes, best.fitness),
                    ga.population().iter().map(|m| (m.genes[0], m.fitness)),
                    ga.evaluations(),
                )
            }
            Engine::Exhaustive { problem, search } => {
                search.step(problem, 36);
                let (g, f) = search
                    .grid
                    .iter()
                    .copied()
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((problem.init, 0.0));
                report(
                    self.generations + 1,
                    candidate(&g, f),
                    search.grid.iter().map(|(g, f)| (g[0], *f)),
                    search.grid.len(),
                )
            }
            Engine::Moments {
                angle,
                fitness,
                done,
            } => {
                *done = true;
                let f = fitness.evaluate(*angle);
                let c = Candidate {
                    angle_deg: *angle,
                    fitness: f,
                    scale: 1.0,
                    shift: centroid_shift(fitness.reference(), fitness.test()),
                };
                report(1, c, std::iter::once((*angle, f)), 1)
            }
        };
        self.generations += 1;
        self.history.push(GenerationSummary {
            generation: report.generation,
            best_angle_deg: report.best.angle_deg,
            best_fitness: report.best.fitness,
            mean_fitness: report.mean_fitness,
        });
        Some(report)
    }

    /// Runs the remaining generations, refines (robust and exhaustive modes) and returns the estimate.
    pub fn finish(mut self) -> Estimate {
        while self.step().is_some() {}
        let symmetry = match &self.engine {
            Engine::Robust { problem, .. } | Engine::Exhaustive { problem, .. } => {
                symmetry_from_sdf(&problem.reference_sdf, &self.reference)
            }
            _ => detect_symmetry(&self.reference),
        };
        let (best, second, evaluations) = match &self.engine {
            Engine::Paper { ga, fitness } => {
                let best = ga.best();
                let c = Candidate {
                    angle_deg: best.chromosome.angle_deg(),
                    fitness: best.fitness,
                    scale: 1.0,
                    shift: centroid_shift(fitness.reference(), fitness.test()),
                };
                let second = ga
                    .population()
                    .iter()
                    .filter(|i| !symmetry.equivalent(i.chromosome.angle_deg(), c.angle_deg, 10.0))
                    .map(|i| i.fitness)
                    .fold(0.0, f64::max);
                (c, second, ga.evaluations())
            }
            Engine::Robust { problem, ga } => {
                let leaders: Vec<Genes> = ga.leaders(4, 15.0).iter().map(|m| m.genes).collect();
                let (c, second, ev) = refine_leaders(problem, &leaders, &symmetry);
                (c, second, ga.evaluations() + ev)
            }
            Engine::Exhaustive { problem, search } => {
                let leaders: Vec<Genes> = search.peaks(3).iter().map(|p| p.0).collect();
                let (c, second, ev) = refine_leaders(problem, &leaders, &symmetry);
                (c, second, search.grid.len() + ev)
            }
            Engine::Moments { angle, fitness, .. } => {
                let f = fitness.evaluate(*angle);
                let flipped = fitness.evaluate(wrap_deg(angle + 180.0));
                let c = Candidate {
                    angle_deg: *angle,
                    fitness: f,
                    scale: 1.0,
                    shift: centroid_shift(fitness.reference(), fitness.test()),
                };
                (c, if symmetry.order == 1 { flipped } else { 0.0 }, 2)
            }
        };
        let confidence = (best.fitness.clamp(0.0, 1.0)
            * ((best.fitness - second) / 0.1).clamp(0.0, 1.0))
        .clamp(0.0, 1.0);
        let equivalent = symmetry.equivalents(best.angle_deg);
        let ambiguous = symmetry.order != 1 || best.fitness - second < 0.02;
        let mut angle = best.angle_deg;
        if self.options.fold_symmetry && symmetry.order >= 2 {
            angle = angle.rem_euclid(360.0 / symmetry.order as f64);
        }
        let (fr, ft) = self.framings;
        Estimate {
            angle_deg: angle,
            fitness: best.fitness,
            confidence,
            symmetry_order: symmetry.order,
            equivalent_angles_deg: equivalent,
            ambiguous,
            // Working pixels of the two frames may differ in size (each frame is cut around its object).
            scale: best.scale * ft.step.0 / fr.step.0,
            location: ft.locate(&self.test),
            reference_location: fr.locate(&self.reference),
            shift: best.shift,
            generations: self.generations,
            evaluations: evaluations + self.extra_evaluations,
            mode: self.options.mode,
            history: self.history,
        }
    }
}

impl Iterator for Evolution {
    type Item = GenerationReport;
    fn next(&mut self) -> Option<GenerationReport> {
        self.step()
    }
}

fn report(
    generation: usize,
    best: Candidate,
    members: impl Iterator<Item = (f64, f64)>,
    evaluations: usize,
) -> GenerationReport {
    let (angles_deg, fitnesses): (Vec<f64>, Vec<f64>) =
        members.map(|(a, f)| (wrap_deg(a), f)).unzip();
    let mean_fitness = fitnesses.iter().sum::<f64>() / fitnesses.len().max(1) as f64;
    GenerationReport {
        generation,
        best,
        mean_fitness,
        angles_deg,
        fitnesses,
        evaluations,
    }
}

fn candidate(g: &Genes, fitness: f64) -> Candidate {
    Candidate {
        angle_deg: wrap_deg(g[0]),
        fitness,
        scale: math::exp(g[1]),
        shift: (g[2], g[3]),
    }
}

fn centroid_shift(r: &Silhouette, t: &Silhouette) -> (f64, f64) {
    (
        t.centroid().0 - r.centroid().0,
        t.centroid().1 - r.centroid().1,
    )
}

/// Leaders that get the working-level polish, best two-way agreement first.
const WORK_POLISHED: usize = 2;

/// Polishes each leader on the signed distance (at the GA level, then the best [`WORK_POLISHED`] at the working
/// level), keeps the best by two-way agreement, refines it on the soft masks at the refinement level. Returns the best candidate, the best non-equivalent rival's score, and the
/// number of evaluations spent.
fn refine_leaders(
    problem: &Problem,
    leaders: &[Genes],
    symmetry: &Symmetry,
) -> (Candidate, f64, usize) {
    if let Some(edges) = &problem.edges {
        return refine_leaders_on_edges(problem, edges, leaders, symmetry);
    }
    // Every leader is polished at the GA level and ranked by its two-way agreement at the working level, which a
    // partly hidden or near-symmetric object needs to tell its ends apart; the best WORK_POLISHED are polished at
    // the working level too and ranked again.
    let mut polished: Vec<(Genes, f64)> = leaders
        .iter()
        .map(|g| {
            let g = problem.polish_coarse(g).0;
            (g, problem.two_way_score(&g))
        })
        .collect();
    polished.sort_by(|a, b| b.1.total_cmp(&a.1));
    for p in polished.iter_mut().take(WORK_POLISHED) {
        let (g, forward) = problem.polish(&p.0);
        *p = (g, problem.two_way_score_with(&g, forward));
    }
    polished.sort_by(|a, b| b.1.total_cmp(&a.1));
    let Some(&(g, s_g)) = polished.first() else {
        return (candidate(&problem.init, 0.0), 0.0, 0);
    };
    let fine = problem.fine.refine(&g, 8);
    let s_fine = problem.two_way_score(&fine);
    // The soft refinement is trusted unless it clearly made the working-level agreement worse.
    let (g, score) = if s_fine >= s_g - 0.02 {
        (fine, s_fine)
    } else {
        (g, s_g)
    };
    let second = rival(&polished, &g, symmetry);
    // Per leader: 4 + 1 linearisations at the GA level and a two-way score; 5 + 2 at the working level for the
    // best ones; then the soft refinement.
    let evaluations = leaders.len() * (5 + 2) + leaders.len().min(WORK_POLISHED) * (5 + 2) + 9;
    (candidate(&g, score), second, evaluations)
}

/// [`refine_leaders`] for camera frames: each leader, polished on the silhouettes at the GA level, is polished
/// again on the edge-direction similarity of the images, which ranks them and gives the fitness.
fn refine_leaders_on_edges(
    problem: &Problem,
    edges: &EdgePair,
    leaders: &[Genes],
    symmetry: &Symmetry,
) -> (Candidate, f64, usize) {
    let mut evaluations = 0;
    let mut polished: Vec<(Genes, f64)> = leaders
        .iter()
        .map(|g| {
            let (g, s, n) = edges.refine(&problem.polish_coarse(g).0);
            evaluations += n + 5;
            (g, s)
        })
        .collect();
    polished.sort_by(|a, b| b.1.total_cmp(&a.1));
    let Some(&(g, score)) = polished.first() else {
        return (candidate(&problem.init, 0.0), 0.0, 0);
    };
    (
        candidate(&g, score),
        rival(&polished, &g, symmetry),
        evaluations,
    )
}

/// The best score among the polished leaders after the first (best first) that are not `best` up to symmetry.
fn rival(polished: &[(Genes, f64)], best: &Genes, symmetry: &Symmetry) -> f64 {
    polished
        .iter()
        .skip(1)
        .filter(|(o, _)| !symmetry.equivalent(o[0], best[0], 10.0))
        .map(|p| p.1)
        .fold(0.0, f64::max)
}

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
        v.sort_by(f64::total_cmp);
        v
    }
}

/// Self-similarity score above which a rotation of the reference counts as "fits equally well".
const SYMMETRY_SCORE: f64 = 0.90;

/// Detects k-fold symmetry (k ≤ 12) or circularity: the reference is matched against itself rotated by 360/k
/// (with a small local search, since real objects are only nearly symmetric) using the robust fitness.
pub fn detect_symmetry(reference: &Silhouette) -> Symmetry {
    let sdf = crate::robust::sdf_of(reference);
    let sdf = if sdf.width.max(sdf.height) >= 64 {
        crate::robust::halved_sdf(&sdf)
    } else {
        sdf
    };
    symmetry_from_sdf(&sdf, reference)
}

/// [`detect_symmetry`] from the reference's signed distance field (at any level of the pyramid).
fn symmetry_from_sdf(sdf: &Field, reference: &Silhouette) -> Symmetry {
    let factor = sdf.width as f64 / reference.width() as f64;
    let level = Level::new(
        sdf,
        sdf.clone(),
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

/// Convenience: estimate in one call.
pub fn estimate(reference: &RgbaImage, test: &RgbaImage, options: &Options) -> Result<Estimate> {
    Ok(Evolution::new(reference, test, options)?.finish())
}
