//! Search: the engines that look for the pose mapping the reference silhouette onto the test one — the paper's GA
//! (§IV–V), the robust GA, and two baselines. Each implements [`Search`], so one driver
//! ([`crate::estimate::Estimator`]) steps, reports and concludes them all alike.

pub mod edges;
pub mod exhaustive;
pub mod fitness;
pub mod moments;
pub mod paper;
mod refine;
mod rng;
pub mod robust;
pub mod scan;
pub mod symmetry;

pub use exhaustive::Exhaustive;
pub use fitness::{Genes, Problem, ReferenceFit};
pub use moments::Moments;
pub use paper::{Chromosome, OverlapFitness, PaperGa};
pub use robust::RobustGa;
pub use symmetry::Symmetry;

use crate::segment::Silhouette;
use rand_pcg::Pcg64Mcg;

/// One pose and its fitness: an individual of a population, or a search's answer.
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

/// How a search ends: its answer after any refinement, and how sure the population is of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conclusion {
    /// The answer.
    pub best: Candidate,
    /// The best fitness of an answer that is not the same angle up to the symmetry (0 when none).
    pub rival: f64,
    /// Fitness evaluations in all, the refinement's included.
    pub evaluations: usize,
}

/// A steppable search, in the manner of `argmin`'s solvers: construction evaluates the first generation, each
/// [`Search::step`] one more, and [`Search::conclude`] refines the answer once the driver stops.
pub trait Search {
    /// Runs one more generation.
    fn step(&mut self, rng: &mut Pcg64Mcg);
    /// True when a further generation would not run (the generation limit, convergence, or nothing left).
    fn done(&self) -> bool;
    /// The best individual so far.
    fn best(&self) -> Candidate;
    /// Every individual's angle (degrees, unwrapped) and fitness, in population order.
    fn population(&self) -> Vec<(f64, f64)>;
    /// Fitness evaluations so far.
    fn evaluations(&self) -> usize;
    /// The reference's rotational symmetry, seen through this search's fitness.
    fn symmetry(&self, reference: &Silhouette) -> Symmetry;
    /// The answer after refinement, its rival and the evaluations in all.
    fn conclude(&self, symmetry: &Symmetry) -> Conclusion;
}

/// The candidate of robust genes.
pub(crate) fn candidate(g: &Genes, fitness: f64) -> Candidate {
    Candidate {
        angle_deg: crate::geometry::wrap_deg(g[0]),
        fitness,
        scale: crate::math::exp(g[1]),
        shift: (g[2], g[3]),
    }
}

/// The candidate of an angle about the centroids (paper and moments modes: no scale, shift from the centroids).
pub(crate) fn about_centroids(angle_deg: f64, fitness: f64, fit: &OverlapFitness) -> Candidate {
    let (r, t) = (fit.reference().centroid(), fit.test().centroid());
    Candidate {
        angle_deg,
        fitness,
        scale: 1.0,
        shift: (t.0 - r.0, t.1 - r.1),
    }
}
