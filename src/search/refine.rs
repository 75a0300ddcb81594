//! The end of the robust and exhaustive searches: the leaders of the population (or the grid's peaks) are polished
//! by Gauss–Newton on the signed distance — or on the edge directions for camera frames — and the best one wins.

use super::edges::EdgePair;
use super::fitness::{Genes, Problem};
use super::{candidate, Candidate, Symmetry};
use crate::order::sort_by_f64;
use crate::parallel;

/// Leaders that get the working-level polish, best two-way agreement first.
const WORK_POLISHED: usize = 2;
/// On camera frames, leaders within this much of the best quarter-degree edge score are settled.
const SETTLE_MARGIN: f64 = 0.1;

/// Polishes each leader on the signed distance (at the GA level, then the best [`WORK_POLISHED`] at the working
/// level), keeps the best by two-way agreement, refines it on the soft masks at the refinement level. Returns the best
/// candidate, the best non-equivalent rival's score, and the number of evaluations spent.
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
    sort_by_f64(&mut polished, |p| -p.1);
    for p in polished.iter_mut().take(WORK_POLISHED) {
        let (g, forward) = problem.polish(&p.0);
        *p = (g, problem.two_way_score_with(&g, forward));
    }
    sort_by_f64(&mut polished, |p| -p.1);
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
/// again on the edge-direction similarity of the images to a quarter of a degree; then those near the best are
/// settled: the angle becomes the turn the edge orientations agree on near it and the shift is polished again at
/// that angle (or, when they do not say, the polish is finished). The best settled pose's half turn is settled too,
/// and the best of all by edge similarity wins.
fn refine_leaders_on_edges(
    problem: &Problem,
    edges: &EdgePair,
    leaders: &[Genes],
    symmetry: &Symmetry,
) -> (Candidate, f64, usize) {
    // Each leader's polish is its own, and so is each settling: natively they run side by side
    // ([`crate::parallel`]); a pattern search on the edges is long enough to be worth a thread.
    let polish = |g: &Genes| {
        let (g, s, n) = edges.refine_coarse(&problem.polish_coarse(g).0);
        ((g, s), n + 5)
    };
    let (mut polished, spent): (Vec<(Genes, f64)>, Vec<usize>) =
        parallel::map(true, leaders, &polish).into_iter().unzip();
    let mut evaluations: usize = spent.iter().sum();
    sort_by_f64(&mut polished, |p| -p.1);
    // The angle the orientations agree on near a pose's, its shift polished at it; or the pose's polish finished.
    let settle = |g: &Genes| match edges.aligned_turn(g[0]) {
        Some(turn) => edges.refine_shift(&[turn, g[1], g[2], g[3]]),
        None => edges.refine_finish(g),
    };
    // Settling moves a score by less than a tenth (0.07 at most on the real pairs): the leaders further behind
    // cannot overtake and keep their quarter-degree scores.
    let top = polished.first().map_or(0.0, |p| p.1);
    let (mut settled, behind): (Vec<_>, Vec<_>) = polished
        .into_iter()
        .partition(|p| p.1 >= top - SETTLE_MARGIN);
    let settled_now = parallel::map(true, &settled, &|p: &(Genes, f64)| settle(&p.0));
    for (p, (g, s, n)) in settled.iter_mut().zip(settled_now) {
        evaluations += n;
        *p = (g, s);
    }
    sort_by_f64(&mut settled, |p| -p.1);
    let Some(&(g, _)) = settled.first() else {
        return (candidate(&problem.init, 0.0), 0.0, 0);
    };
    // The orientations hold modulo 180°, and a long tool's outline nearly repeats half a turn away: the search
    // may have settled on the wrong end, with no leader at the other. That end is settled too.
    let half = [g[0] + 180.0, g[1], g[2], g[3]];
    if !symmetry.equivalent(half[0], g[0], 10.0) {
        let (h, s, n) = settle(&half);
        evaluations += n;
        settled.push((h, s));
        sort_by_f64(&mut settled, |p| -p.1);
    }
    let (g, score) = settled[0];
    settled.extend(behind);
    (
        candidate(&g, score),
        rival(&settled, &g, symmetry),
        evaluations,
    )
}

/// The best score among the polished poses after the first (best first) that are not `best` up to symmetry.
fn rival(polished: &[(Genes, f64)], best: &Genes, symmetry: &Symmetry) -> f64 {
    polished
        .iter()
        .skip(1)
        .filter(|(o, _)| !symmetry.equivalent(o[0], best[0], 10.0))
        .map(|p| p.1)
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::angle_error;
    use crate::search::edges::tests::drawn_tool;
    use crate::search::edges::{EdgeImage, EdgeModel};
    use crate::search::fitness::ReferenceFit;

    /// A drawn tool (a bar with a head) turned 7.5° between the images, the search's only leader on its wrong end.
    #[test]
    fn a_leader_on_the_wrong_end_is_turned_round_and_the_wrong_end_is_the_rival() {
        let ((pa, sa), (pb, sb)) = (drawn_tool(20.0), drawn_tool(27.5));
        let pivots = (sa.centroid(), sb.centroid());
        let model = EdgeModel::new(&pa, &sa, pivots.0, 1.0);
        let pair = model.pair((&EdgeImage::new(&pb), &sb), pivots, 1.0);
        let fit = ReferenceFit::new(&sa, None);
        let problem = Problem::with(&fit, &sa, &sb, None, Some(pair));
        let wrong_end = [187.0, 0.0, 0.0, 0.0];
        let (best, rival, _) = refine_leaders(&problem, &[wrong_end], &Symmetry { order: 1 });
        assert!(angle_error(best.angle_deg, 7.5, 360.0) < 0.5, "{best:?}");
        assert!(rival < best.fitness - 0.05, "{rival} vs {best:?}");
        // With a two-fold symmetry the half turn is the same pose: nothing is turned round.
        let (same, _, _) = refine_leaders(&problem, &[wrong_end], &Symmetry { order: 2 });
        assert!(angle_error(same.angle_deg, 187.5, 360.0) < 1.0, "{same:?}");
    }
}
