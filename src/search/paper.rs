//! The paper's genetic algorithm (§IV–V), operator by operator.
//!
//! The paper gives each chromosome "nine genes such as orientation, intensity, scale etc." without saying how they
//! are coded. We code the one thing the GA estimates — the angle — as **9 binary genes**, an unsigned integer
//! 0..=511 read modulo 360, so that single-point crossover (§IV.E) exchanges high and low bits of two angles and
//! a one-bit mutation (§IV.F) moves the angle by a power of two. Integer degrees are the paper's resolution.

use super::rng::below;
use super::symmetry::detect_symmetry;
use super::{about_centroids, Candidate, Conclusion, Search, Symmetry};
use crate::geometry::rotate_offset;
use crate::math;
use crate::segment::Silhouette;
use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// Number of genes (bits) per chromosome (§IV.A).
pub const GENES: u32 = 9;

/// A chromosome of [`GENES`] binary genes; the most significant gene is locus 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chromosome(pub u16);

impl Chromosome {
    /// The angle it codes, in whole degrees: the 9-bit value modulo 360.
    pub fn angle_deg(self) -> f64 {
        (self.0 as u32 % 360) as f64
    }

    /// Single-point crossover (§IV.E): genes before `locus` come from one parent, the rest from the other;
    /// returns both children. `locus` is in 1..GENES.
    pub fn crossover(self, other: Chromosome, locus: u32) -> (Chromosome, Chromosome) {
        let low = (1u16 << (GENES - locus)) - 1; // genes at loci >= `locus` are the low bits
        let high = !low & ((1 << GENES) - 1);
        (
            Chromosome((self.0 & high) | (other.0 & low)),
            Chromosome((other.0 & high) | (self.0 & low)),
        )
    }

    /// Mutation (§IV.F): flips the gene at `locus`.
    pub fn mutate(self, locus: u32) -> Chromosome {
        Chromosome(self.0 ^ (1 << (GENES - 1 - locus)))
    }
}

/// The paper's fitness (§IV.B): agreement (intersection over union) between the reference silhouette rotated by
/// the candidate angle about its centroid and placed on the test centroid, and the test silhouette.
#[derive(Clone, Debug)]
pub struct OverlapFitness {
    reference: Silhouette,
    test: Silhouette,
    /// Largest distance of a reference object pixel from the reference centroid: bounds the rotated footprint.
    radius: f64,
}

impl OverlapFitness {
    /// Prepares the fitness for a reference/test pair.
    pub fn new(reference: Silhouette, test: Silhouette) -> Self {
        let (cx, cy) = reference.centroid();
        let radius = reference
            .mask()
            .iter()
            .enumerate()
            .filter(|(_, &m)| m)
            .map(|(i, _)| {
                let (x, y) = (
                    (i % reference.width()) as f64 + 0.5 - cx,
                    (i / reference.width()) as f64 + 0.5 - cy,
                );
                (x * x + y * y).sqrt()
            })
            .fold(0.0, f64::max)
            + 1.0;
        OverlapFitness {
            reference,
            test,
            radius,
        }
    }

    /// IoU in [0, 1] at `angle_deg` (nearest-neighbour sampling of the binary reference, as a binary image would).
    pub fn evaluate(&self, angle_deg: f64) -> f64 {
        let (rc, tc) = (self.reference.centroid(), self.test.centroid());
        let (s, c) = math::sin_cos(angle_deg.to_radians());
        let (w, h) = (self.test.width() as i64, self.test.height() as i64);
        let x0 = ((tc.0 - self.radius).floor() as i64).max(0);
        let x1 = ((tc.0 + self.radius).ceil() as i64).min(w - 1);
        let y0 = ((tc.1 - self.radius).floor() as i64).max(0);
        let y1 = ((tc.1 + self.radius).ceil() as i64).min(h - 1);
        let (mut inter, mut rotated) = (0usize, 0usize);
        for y in y0..=y1 {
            for x in x0..=x1 {
                // Inverse map: the test offset rotated back by −θ lands on the reference pixel to read.
                let (u, v) = rotate_offset(c, -s, x as f64 + 0.5 - tc.0, y as f64 + 0.5 - tc.1);
                // Offsetting before truncation is floor() for every coordinate that can be in the frame.
                let a = self.reference.get(
                    (rc.0 + u + 4096.0) as i64 - 4096,
                    (rc.1 + v + 4096.0) as i64 - 4096,
                );
                if a {
                    rotated += 1;
                    if self.test.get(x, y) {
                        inter += 1;
                    }
                }
            }
        }
        let union = rotated + self.test.area() - inter;
        if union == 0 {
            0.0
        } else {
            inter as f64 / union as f64
        }
    }

    /// The reference silhouette.
    pub fn reference(&self) -> &Silhouette {
        &self.reference
    }
    /// The test silhouette.
    pub fn test(&self) -> &Silhouette {
        &self.test
    }
}

/// One member of the population with its (cached) fitness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Individual {
    /// Its genes.
    pub chromosome: Chromosome,
    /// Its fitness (IoU).
    pub fitness: f64,
}

/// The paper's GA state: a population kept in ascending order of fitness (§V step 3.2), best last.
pub struct PaperGa {
    fitness: OverlapFitness,
    limit: usize,
    population: Vec<Individual>,
    generation: usize,
    evaluations: usize,
}

impl PaperGa {
    /// Initialization (§IV.A, §V step 1): `size` random chromosomes, evaluated (§IV.B) and sorted (§V step 3.2).
    /// The search stops after `limit` generations (§V step 2: the paper's 100).
    pub fn new(fitness: OverlapFitness, size: usize, limit: usize, rng: &mut impl Rng) -> Self {
        let population = (0..size)
            .map(|_| {
                let chromosome = Chromosome((rng.next_u32() & ((1 << GENES) - 1)) as u16);
                Individual {
                    chromosome,
                    fitness: fitness.evaluate(chromosome.angle_deg()),
                }
            })
            .collect();
        let mut ga = PaperGa {
            fitness,
            limit,
            population,
            generation: 1,
            evaluations: size,
        };
        ga.sort();
        ga
    }

    fn sort(&mut self) {
        // Stable sort keeps the order of equal-fitness members deterministic.
        crate::order::sort_by_f64(&mut self.population, |m| m.fitness);
    }

    /// One generation (§V steps 3.4–3.5, then 3.1–3.2 for the next): selection of the fittest and one random other
    /// (§IV.C), single-point crossover at a random locus (§IV.E), the two least fit replaced by the children
    /// (§V 3.4c), one of the two children mutated (§IV.F, §V 3.5: every generation after the first, and this is
    /// the second or a later one), then the children are evaluated and the population is sorted again.
    pub fn breed(&mut self, rng: &mut impl Rng) {
        let fitness = &self.fitness;
        let n = self.population.len();
        let best = self.population[n - 1].chromosome;
        let other = self.population[below(rng, n - 1)].chromosome;
        let locus = 1 + below(rng, GENES as usize - 1) as u32;
        let (mut a, mut b) = best.crossover(other, locus);
        self.generation += 1;
        let gene = below(rng, GENES as usize) as u32;
        if rng.next_u32() & 1 == 0 {
            a = a.mutate(gene);
        } else {
            b = b.mutate(gene);
        }
        self.population[0] = Individual {
            chromosome: a,
            fitness: fitness.evaluate(a.angle_deg()),
        };
        self.population[1] = Individual {
            chromosome: b,
            fitness: fitness.evaluate(b.angle_deg()),
        };
        self.evaluations += 2;
        self.sort();
    }

    /// The population, ascending fitness (best last).
    pub fn population(&self) -> &[Individual] {
        &self.population
    }
    /// The current best individual.
    pub fn best(&self) -> Individual {
        self.population[self.population.len() - 1]
    }
    /// The generation number (1 after initialisation).
    pub fn generation(&self) -> usize {
        self.generation
    }
    /// Fitness evaluations so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }
    /// The fitness it searches.
    pub fn fitness(&self) -> &OverlapFitness {
        &self.fitness
    }
}

impl Search for PaperGa {
    fn step(&mut self, rng: &mut Pcg64Mcg) {
        self.breed(rng);
    }
    fn done(&self) -> bool {
        self.generation >= self.limit
    }
    fn best(&self) -> Candidate {
        let b = PaperGa::best(self);
        about_centroids(b.chromosome.angle_deg(), b.fitness, &self.fitness)
    }
    fn population(&self) -> Vec<(f64, f64)> {
        self.population
            .iter()
            .map(|i| (i.chromosome.angle_deg(), i.fitness))
            .collect()
    }
    fn evaluations(&self) -> usize {
        self.evaluations
    }
    fn symmetry(&self, reference: &Silhouette) -> Symmetry {
        detect_symmetry(reference)
    }
    /// The fittest chromosome as it is (the paper refines nothing); its rival is the fittest member at another
    /// angle up to the symmetry.
    fn conclude(&self, symmetry: &Symmetry) -> Conclusion {
        let best = Search::best(self);
        let rival = self
            .population
            .iter()
            .filter(|i| !symmetry.equivalent(i.chromosome.angle_deg(), best.angle_deg, 10.0))
            .map(|i| i.fitness)
            .fold(0.0, f64::max);
        Conclusion {
            best,
            rival,
            evaluations: self.evaluations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn crossover_swaps_tails_and_mutation_flips_one_gene() {
        let a = Chromosome(0b111_111_111);
        let b = Chromosome(0b000_000_000);
        assert_eq!(
            a.crossover(b, 3),
            (Chromosome(0b111_000_000), Chromosome(0b000_111_111))
        );
        assert_eq!(b.mutate(0), Chromosome(0b100_000_000));
        assert_eq!(b.mutate(8), Chromosome(1));
        assert_eq!(Chromosome(400).angle_deg(), 40.0);
    }

    fn bar(w: usize, h: usize) -> Silhouette {
        let m = (0..w * h)
            .map(|i| {
                (i % w) >= 6 && (i % w) < 34 && (i / w) >= 16 && (i / w) < 24
                    || (i % w >= 6 && i % w < 10 && (i / w) >= 10 && (i / w) < 30)
            })
            .collect();
        Silhouette::from_mask(w, h, m).unwrap()
    }

    #[test]
    fn population_size_is_kept_and_the_two_worst_are_replaced() {
        let s = bar(40, 40);
        let f = OverlapFitness::new(s.clone(), s);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let mut ga = PaperGa::new(f.clone(), 10, 100, &mut rng);
        for _ in 0..50 {
            let before: Vec<_> = ga.population()[2..].to_vec();
            ga.breed(&mut rng);
            assert_eq!(ga.population().len(), 10);
            // The eight best of the previous generation all survive.
            for ind in &before {
                assert!(ga.population().contains(ind));
            }
            assert!(ga
                .population()
                .windows(2)
                .all(|p| p[0].fitness <= p[1].fitness));
        }
        assert_eq!(ga.evaluations(), 10 + 2 * 50);
        assert!((f.evaluate(0.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_same_seed_gives_the_same_run() {
        let s = bar(40, 40);
        let f = OverlapFitness::new(s.clone(), s);
        let run = |seed| {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
            let mut ga = PaperGa::new(f.clone(), 10, 100, &mut rng);
            (0..30).for_each(|_| ga.breed(&mut rng));
            ga.population().to_vec()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }
}
