//! The robust GA: real-coded over the full in-plane pose (angle, log-scale, shift), niching by deterministic
//! crowding so that every plausible angle keeps its own sub-population, and a self-adapting mutation step.

// Small fixed-size genes read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::fitness::{Genes, Problem, LN_SCALE_RANGE};
use super::refine::refine_leaders;
use super::rng::{below, normal, uniform};
use super::symmetry::symmetry_from_sdf;
use super::{candidate, Candidate, Conclusion, Search, Symmetry};
use crate::geometry::{angle_error, wrap_deg};
use crate::segment::Silhouette;
use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// A member of the robust population.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Member {
    /// Genes in the working frame.
    pub genes: Genes,
    /// Coarse-level fitness.
    pub fitness: f64,
}

/// The robust GA (niching by deterministic crowding) over a [`Problem`], stopped after `limit` generations or when
/// it has converged.
pub struct RobustGa {
    problem: Box<Problem>,
    limit: usize,
    niches: Niches,
}

/// The robust GA's population and its adaptive state.
pub struct Niches {
    population: Vec<Member>,
    sigma: Genes,
    generation: usize,
    evaluations: usize,
    best_history: Vec<f64>,
}

/// Stop when the best coarse fitness gained less than `STALL_GAIN` over `STALL_WINDOW` generations (and at
/// least `STALL_MIN_GENERATIONS` have run): the refinement, not the GA, supplies the last decimals. 8 is the
/// shortest least run that keeps `occlude` clear of its bound: 7 or 6 take it to 95.2 % within 5° on seed 2
/// (docs/ACCURACY.md).
const STALL_GAIN: f64 = 2e-4;
const STALL_WINDOW: usize = 5;
const STALL_MIN_GENERATIONS: usize = 8;

const SIGMA_MIN: Genes = [0.02, 2e-4, 0.01, 0.01];
const SIGMA_MAX: Genes = [30.0, 0.08, 3.0, 3.0];

impl Niches {
    /// Stratified initialisation: angles evenly spread over the circle with a random offset inside each stratum,
    /// scale and shift from the moments with a little noise.
    pub fn new(problem: &Problem, size: usize, rng: &mut impl Rng) -> Self {
        let population = (0..size)
            .map(|i| {
                let mut g = problem.init;
                g[0] = 360.0 * (i as f64 + uniform(rng)) / size as f64;
                g[1] += 0.02 * normal(rng);
                g[2] += 0.7 * normal(rng);
                g[3] += 0.7 * normal(rng);
                clamp_genes(&mut g, problem);
                Member {
                    genes: g,
                    fitness: problem.coarse.score(&g),
                }
            })
            .collect();
        let sigma = [180.0 / size as f64, 0.02, 0.8, 0.8];
        let mut ga = Niches {
            population,
            sigma,
            generation: 1,
            evaluations: size,
            best_history: Vec::new(),
        };
        ga.best_history.push(ga.best().fitness);
        ga
    }

    /// One generation: random pairing, crossover (blend within a niche; across niches only the pose genes are
    /// exchanged, the angles stay), Gaussian mutation with the adaptive step, and deterministic crowding — each
    /// child competes with the parent it resembles most and replaces it only when fitter, so every niche keeps
    /// its best member (elitism per niche) and no single basin takes over the population.
    pub fn step(&mut self, problem: &Problem, rng: &mut impl Rng) {
        let n = self.population.len();
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, below(rng, i + 1));
        }
        let mut replaced = 0usize;
        for pair in order.chunks_exact(2) {
            let (p1, p2) = (self.population[pair[0]], self.population[pair[1]]);
            let (mut c1, mut c2) = (p1.genes, p2.genes);
            let near = angle_error(p1.genes[0], p2.genes[0], 360.0) < 30.0;
            let u = -0.25 + 1.5 * uniform(rng);
            for k in 0..4 {
                if k == 0 && !near {
                    continue;
                }
                let d = if k == 0 {
                    signed_diff(p2.genes[0], p1.genes[0])
                } else {
                    p2.genes[k] - p1.genes[k]
                };
                c1[k] = p1.genes[k] + u * d;
                c2[k] = p2.genes[k] - u * d;
            }
            for c in [&mut c1, &mut c2] {
                for k in 0..4 {
                    c[k] += self.sigma[k] * normal(rng);
                }
                clamp_genes(c, problem);
            }
            let d = |a: &Genes, b: &Genes| angle_error(a[0], b[0], 360.0);
            let slots =
                if d(&p1.genes, &c1) + d(&p2.genes, &c2) <= d(&p1.genes, &c2) + d(&p2.genes, &c1) {
                    [(pair[0], c1), (pair[1], c2)]
                } else {
                    [(pair[0], c2), (pair[1], c1)]
                };
            self.evaluations += 2;
            // A child only matters when it beats the parent it competes with (the slots differ, so neither
            // replacement changes the other's bound).
            for (slot, genes) in slots {
                let bound = self.population[slot].fitness;
                let fitness = problem.coarse.score_above(&genes, bound);
                if fitness > bound {
                    self.population[slot] = Member { genes, fitness };
                    replaced += 1;
                }
            }
        }
        // Rechenberg's 1/5 success rule, per generation.
        let rate = replaced as f64 / n as f64;
        let factor = if rate > 0.2 { 1.15 } else { 0.8 };
        for k in 0..4 {
            self.sigma[k] = (self.sigma[k] * factor).clamp(SIGMA_MIN[k], SIGMA_MAX[k]);
        }
        self.generation += 1;
        self.best_history.push(self.best().fitness);
    }

    /// True once the best fitness has stalled and the angle step has become small.
    pub fn converged(&self) -> bool {
        let h = &self.best_history;
        h.len() >= STALL_MIN_GENERATIONS
            && h[h.len() - 1] - h[h.len() - 1 - STALL_WINDOW] < STALL_GAIN
    }

    /// The members.
    pub fn population(&self) -> &[Member] {
        &self.population
    }
    /// The fittest member.
    pub fn best(&self) -> Member {
        *self
            .population
            .iter()
            .max_by(|a, b| a.fitness.total_cmp(&b.fitness))
            .unwrap_or(&self.population[0])
    }
    /// Generation number (1 after initialisation).
    pub fn generation(&self) -> usize {
        self.generation
    }
    /// Fitness evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// Up to `k` niche leaders: the best members whose angles are more than `apart` degrees from each other.
    pub fn leaders(&self, k: usize, apart: f64) -> Vec<Member> {
        let mut sorted = self.population.clone();
        crate::order::sort_by_f64(&mut sorted, |m| -m.fitness);
        let mut out: Vec<Member> = Vec::new();
        for m in sorted {
            if out
                .iter()
                .all(|o| angle_error(o.genes[0], m.genes[0], 360.0) > apart)
            {
                out.push(m);
                if out.len() == k {
                    break;
                }
            }
        }
        out
    }
}

fn clamp_genes(g: &mut Genes, problem: &Problem) {
    g[0] = wrap_deg(g[0]);
    g[1] = g[1].clamp(LN_SCALE_RANGE.0, LN_SCALE_RANGE.1);
    let lim = 0.25 * problem.frame;
    g[2] = g[2].clamp(problem.init[2] - lim, problem.init[2] + lim);
    g[3] = g[3].clamp(problem.init[3] - lim, problem.init[3] + lim);
}

/// b − a as the short way round the circle, in (−180, 180].
fn signed_diff(b: f64, a: f64) -> f64 {
    let d = (b - a).rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

impl RobustGa {
    /// The initial population over `problem` (see [`Niches::new`]).
    pub fn new(problem: Box<Problem>, size: usize, limit: usize, rng: &mut impl Rng) -> Self {
        let niches = Niches::new(&problem, size, rng);
        RobustGa {
            problem,
            limit,
            niches,
        }
    }
    /// The population.
    pub fn niches(&self) -> &Niches {
        &self.niches
    }
}

impl Search for RobustGa {
    fn step(&mut self, rng: &mut Pcg64Mcg) {
        self.niches.step(&self.problem, rng);
    }
    fn done(&self) -> bool {
        self.niches.generation() >= self.limit || self.niches.converged()
    }
    fn best(&self) -> Candidate {
        let b = self.niches.best();
        candidate(&b.genes, b.fitness)
    }
    fn population(&self) -> Vec<(f64, f64)> {
        self.niches
            .population()
            .iter()
            .map(|m| (m.genes[0], m.fitness))
            .collect()
    }
    fn evaluations(&self) -> usize {
        self.niches.evaluations()
    }
    fn symmetry(&self, reference: &Silhouette) -> Symmetry {
        symmetry_from_sdf(&self.problem.reference_sdf, reference)
    }
    /// The leaders of the four best niches, 15° apart at least, refined (polished on the signed distance or the edge
    /// directions).
    fn conclude(&self, symmetry: &Symmetry) -> Conclusion {
        let leaders: Vec<Genes> = self
            .niches
            .leaders(4, 15.0)
            .iter()
            .map(|m| m.genes)
            .collect();
        let (best, rival, evaluations) = refine_leaders(&self.problem, &leaders, symmetry);
        Conclusion {
            best,
            rival,
            evaluations: self.niches.evaluations() + evaluations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_diff_takes_the_short_way() {
        assert_eq!(signed_diff(10.0, 350.0), 20.0);
        assert_eq!(signed_diff(350.0, 10.0), -20.0);
    }
}
