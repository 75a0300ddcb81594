//! Baseline: an exhaustive 1° angle grid with the robust fitness, on the same silhouettes as the GAs so that
//! comparisons are made on identical inputs, then the same refinement.

use super::fitness::{Genes, Problem};
use super::refine::refine_leaders;
use super::symmetry::symmetry_from_sdf;
use super::{candidate, Candidate, Conclusion, Search, Symmetry};
use crate::segment::Silhouette;
use rand_pcg::Pcg64Mcg;

/// Angle step of the exhaustive grid, degrees.
const GRID_STEP_DEG: f64 = 1.0;

/// Exhaustive search state: the grid is evaluated in chunks so that it can be animated like a GA.
pub struct Exhaustive {
    problem: Box<Problem>,
    /// (genes, fitness) for each grid angle evaluated so far.
    grid: Vec<(Genes, f64)>,
    next: usize,
}

/// Grid angles evaluated per generation (so that a grid animates in ten generations).
const CHUNK: usize = 36;

impl Exhaustive {
    /// Number of grid angles.
    pub fn len() -> usize {
        (360.0 / GRID_STEP_DEG).round() as usize
    }

    /// The search over `problem`, its first chunk of the grid evaluated.
    pub fn new(problem: Box<Problem>) -> Self {
        let mut e = Exhaustive {
            problem,
            grid: Vec::with_capacity(Self::len()),
            next: 0,
        };
        e.advance();
        e
    }

    /// Evaluates the next [`CHUNK`] grid angles at the working level (scale and shift from the moments).
    fn advance(&mut self) {
        let end = (self.next + CHUNK).min(Self::len());
        for i in self.next..end {
            let mut g = self.problem.init;
            g[0] = i as f64 * GRID_STEP_DEG;
            self.grid.push((g, self.problem.work.score(&g)));
        }
        self.next = end;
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
        crate::order::sort_by_f64(&mut peaks, |p| -p.1);
        peaks.truncate(k);
        peaks
    }
}

impl Search for Exhaustive {
    fn step(&mut self, _rng: &mut Pcg64Mcg) {
        self.advance();
    }
    fn done(&self) -> bool {
        self.next >= Self::len()
    }
    fn best(&self) -> Candidate {
        let (g, f) = self
            .grid
            .iter()
            .copied()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((self.problem.init, 0.0));
        candidate(&g, f)
    }
    fn population(&self) -> Vec<(f64, f64)> {
        self.grid.iter().map(|(g, f)| (g[0], *f)).collect()
    }
    fn evaluations(&self) -> usize {
        self.grid.len()
    }
    fn symmetry(&self, reference: &Silhouette) -> Symmetry {
        symmetry_from_sdf(&self.problem.reference_sdf, reference)
    }
    /// The three best peaks of the grid, refined (polished on the signed distance or the edge directions).
    fn conclude(&self, symmetry: &Symmetry) -> Conclusion {
        let leaders: Vec<Genes> = self.peaks(3).iter().map(|p| p.0).collect();
        let (best, rival, evaluations) = refine_leaders(&self.problem, &leaders, symmetry);
        Conclusion {
            best,
            rival,
            evaluations: self.grid.len() + evaluations,
        }
    }
}
