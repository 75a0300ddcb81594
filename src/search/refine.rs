//! The end of the robust and exhaustive searches: the leaders of the population (or the grid's peaks) are polished
//! by Gauss–Newton on the signed distance — or on the edge directions for camera frames — and the best one wins.

use super::edges::EdgePair;
use super::fitness::{Genes, Problem};
use super::{candidate, Candidate, Symmetry};

/// Leaders that get the working-level polish, best two-way agreement first.
const WORK_POLISHED: usize = 2;

/// Polishes each leader on the signed distance (at the GA level, then the best [`WORK_POLISHED`] at the working
/// level), keeps the best by two-way agreement, refines it on the soft masks at the refinement level. Returns the best candidate, the best non-equivalent rival's score, and the
/// number of evaluations spent.
pub(crate) fn refine_leaders(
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
    // (A problem without edges has its soft level.)
    let fine = problem.fine.as_ref().map_or(g, |f| f.refine(&g, 8));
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
/// again on the edge-direction similarity of the images to a quarter of a degree, which ranks them; the best one's
/// angle is then the turn the edge orientations agree on near it, its shift polished again at that angle (or, when
/// they do not say, its polish is finished), which gives the fitness.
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
            let (g, s, n) = edges.refine_coarse(&problem.polish_coarse(g).0);
            evaluations += n + 5;
            (g, s)
        })
        .collect();
    polished.sort_by(|a, b| b.1.total_cmp(&a.1));
    let Some(&(g, _)) = polished.first() else {
        return (candidate(&problem.init, 0.0), 0.0, 0);
    };
    let (g, score, n) = match edges.aligned_turn(g[0]) {
        Some(turn) => edges.refine_shift(&[turn, g[1], g[2], g[3]]),
        None => edges.refine_finish(&g),
    };
    evaluations += n;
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
