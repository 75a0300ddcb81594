//! The estimate: both images segmented ([`crate::segment`]), the chosen [`Search`] driven generation by
//! generation, and its conclusion turned into an [`Estimate`]. Every mode streams [`GenerationReport`]s, which is
//! what the CLI prints and the page animates.

mod find;
mod options;
mod reference;
pub mod render;
mod shade;

pub use find::{Detection, FindOptions, Findings, OrientedBox};
pub use options::{draw_seed, Mode, Options};
pub use reference::Reference;

use crate::error::Result;
use crate::geometry::wrap_deg;
use crate::image::{check_dimensions, RgbaImage};
use crate::parallel::join;
use crate::search::edges::{EdgeImage, EdgeModel, EdgePair};
use crate::search::{
    Candidate, Exhaustive, Moments, OverlapFitness, PaperGa, Problem, ReferenceFit, RobustGa,
    Search, Symmetry,
};
use crate::segment::locate::{Framed, Framing, Location};
use crate::segment::Silhouette;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::sync::Arc;

/// The squares of camera frames an estimate's silhouettes were cut from: the test's, and the reference's side
/// of the edge-direction level (made once by a prepared reference).
pub(crate) struct Cut<'a> {
    pub test: &'a Framed,
    /// Whether the reference's silhouette came from flattened channels.
    pub reference_flattened: bool,
    /// The reference's [`EdgeModel`] for its refinement silhouette (given) and its working centroid.
    pub reference_edges: &'a ReferenceEdges<'a>,
    /// Whether the reference's side is made now, beside the test's ([`crate::parallel`]).
    pub side_by_side: bool,
}

/// (The reference's silhouette at the level, its working centroid, the level's pixels per working pixel.)
pub(crate) type ReferenceEdges<'a> =
    dyn Fn(&Silhouette, (f64, f64), f64) -> Arc<EdgeModel> + Sync + 'a;

/// The edge-direction level of a pair cut from camera frames, at the size of the (refinement) silhouettes, when
/// either silhouette came from flattened channels.
fn edge_level(
    cut: &Cut,
    (reference, test): (&Silhouette, &Silhouette),
    pivots: ((f64, f64), (f64, f64)),
    options: &Options,
) -> Option<EdgePair> {
    if !(cut.reference_flattened || cut.test.flattened()) {
        return None;
    }
    let n = reference.width();
    let work = options.working_size.max(1);
    let factor = if options.working_size == 0 {
        1.0
    } else {
        n as f64 / work as f64
    };
    let (model, test_image) = join(
        cut.side_by_side,
        || (cut.reference_edges)(reference, pivots.0, factor),
        || EdgeImage::new(&cut.test.resized(n)),
    );
    let pair = model.pair((&test_image, test), pivots, factor);
    (!pair.is_empty()).then_some(pair)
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
    /// The seed of the run (given or drawn): the same seed and inputs give the same estimate.
    pub seed: u64,
    /// Best and mean fitness per generation.
    pub history: Vec<GenerationSummary>,
    /// Where the object was found in the test image, in its pixels.
    pub location: Location,
    /// Where the object was found in the reference image, in its pixels.
    pub reference_location: Location,
}

/// A steppable estimate: each [`Estimator::step`] runs one generation of its [`Search`] and reports it;
/// [`Estimator::finish`] runs what is left, concludes and returns the [`Estimate`].
pub struct Estimator {
    search: Box<dyn Search>,
    /// The reference's symmetry, as the search's fitness sees it.
    symmetry: Symmetry,
    rng: Pcg64Mcg,
    seed: u64,
    options: Options,
    reference: Silhouette,
    test: Silhouette,
    history: Vec<GenerationSummary>,
    /// Generations reported so far (the first is the initial population).
    generations: usize,
    /// Working → input pixels, reference and test.
    framings: (Framing, Framing),
}

impl Estimator {
    /// Finds the object in both images, segments them and prepares the search.
    pub fn new(reference: &RgbaImage, test: &RgbaImage, options: &Options) -> Result<Self> {
        options.validate()?;
        for (img, which) in [(reference, "reference"), (test, "test")] {
            check_dimensions(img.width(), img.height(), options.max_pixels)
                .map_err(|e| e.in_image(which))?;
        }
        // Both images' objects are found side by side when worth it: neither needs the other's.
        let (reference, located) = join(
            reference::side_by_side(reference, test),
            || Reference::of(reference, options),
            || reference::locate_test(test, options),
        );
        reference?.estimator_located(test, located?, options, true)
    }

    /// The search over working silhouettes `reference` and `test`; `fine` gives the pair at the refinement size
    /// (robust and exhaustive modes), `cut` the squares they were cut from when they come from camera frames, and
    /// `symmetry` the reference's symmetry as a search sees it and `fit` the reference's part of the robust
    /// fitness given its refinement silhouette (a prepared reference keeps both).
    #[allow(clippy::too_many_arguments)]
    fn prepare(
        reference: Silhouette,
        test: Silhouette,
        fine: impl FnOnce() -> Option<(Silhouette, Silhouette)>,
        cut: Option<Cut>,
        framings: (Framing, Framing),
        options: &Options,
        symmetry: impl FnOnce(&dyn Search, bool) -> Symmetry,
        fit: impl FnOnce(Option<&Silhouette>) -> Arc<ReferenceFit> + Send,
    ) -> Result<Self> {
        let seed = match options.seed {
            Some(s) => s,
            None => draw_seed()?,
        };
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let limit = options.generation_limit();
        let problem = || -> Box<Problem> {
            let fine = fine();
            let silhouettes = match &fine {
                Some((a, b)) => (a, b),
                None => (&reference, &test),
            };
            // The pivots of the problem's forward and reverse levels.
            let pivots = (reference.centroid(), test.centroid());
            let (fit, edges) = join(
                cut.as_ref().is_some_and(|c| c.side_by_side),
                || fit(fine.as_ref().map(|f| &f.0)),
                || {
                    cut.as_ref()
                        .and_then(|c| edge_level(c, silhouettes, pivots, options))
                },
            );
            Box::new(Problem::with(
                &fit,
                &reference,
                &test,
                fine.as_ref().map(|f| &f.1),
                edges,
            ))
        };
        let overlap = || OverlapFitness::new(reference.clone(), test.clone());
        let search: Box<dyn Search> = match options.mode {
            Mode::Paper => Box::new(PaperGa::new(
                overlap(),
                options.population(),
                limit,
                &mut rng,
            )),
            Mode::Robust => Box::new(RobustGa::new(
                problem(),
                options.population(),
                limit,
                &mut rng,
            )),
            Mode::Exhaustive => Box::new(Exhaustive::new(problem())),
            Mode::Moments => Box::new(Moments::new(overlap())),
        };
        let robust_fitness = matches!(options.mode, Mode::Robust | Mode::Exhaustive);
        let symmetry = symmetry(search.as_ref(), robust_fitness);
        Ok(Estimator {
            search,
            symmetry,
            rng,
            seed,
            options: options.clone(),
            reference,
            test,
            history: Vec::new(),
            generations: 0,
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
    /// The seed of the run: the one given in the options, or the one drawn.
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// Generations reported so far.
    pub fn generation(&self) -> usize {
        self.generations
    }

    /// True when no further generation will run.
    pub fn is_done(&self) -> bool {
        self.generations > 0 && self.search.done()
    }

    /// Runs one generation and reports it (the first report is the initial population); `None` once the search
    /// is done.
    pub fn step(&mut self) -> Option<GenerationReport> {
        if self.is_done() {
            return None;
        }
        if self.generations > 0 {
            self.search.step(&mut self.rng);
        }
        self.generations += 1;
        let (angles_deg, fitnesses): (Vec<f64>, Vec<f64>) = self
            .search
            .population()
            .into_iter()
            .map(|(a, f)| (wrap_deg(a), f))
            .unzip();
        let report = GenerationReport {
            generation: self.generations,
            best: self.search.best(),
            mean_fitness: fitnesses.iter().sum::<f64>() / fitnesses.len().max(1) as f64,
            angles_deg,
            fitnesses,
            evaluations: self.search.evaluations(),
        };
        self.history.push(GenerationSummary {
            generation: report.generation,
            best_angle_deg: report.best.angle_deg,
            best_fitness: report.best.fitness,
            mean_fitness: report.mean_fitness,
        });
        Some(report)
    }

    /// Runs the remaining generations, concludes the search (refining in robust and exhaustive modes) and returns
    /// the estimate.
    pub fn finish(mut self) -> Estimate {
        while self.step().is_some() {}
        let symmetry = self.symmetry;
        let conclusion = self.search.conclude(&symmetry);
        let best = conclusion.best;
        let second = conclusion.rival;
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
            evaluations: conclusion.evaluations,
            mode: self.options.mode,
            seed: self.seed,
            history: self.history,
        }
    }
}

impl Iterator for Estimator {
    type Item = GenerationReport;
    fn next(&mut self) -> Option<GenerationReport> {
        self.step()
    }
}

/// Convenience: estimate in one call.
pub fn estimate(reference: &RgbaImage, test: &RgbaImage, options: &Options) -> Result<Estimate> {
    Ok(Estimator::new(reference, test, options)?.finish())
}
