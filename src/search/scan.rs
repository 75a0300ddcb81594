//! Shape-based scan (Steger, "Similarity measures for occlusion, clutter, and illumination invariant object
//! recognition", DAGM 2001, in its sliding form): the reference's edge model, turned in steps, laid at every
//! position of a coarse copy of a scene, scored by the mean absolute cosine between its directions and the scene's
//! gradient directions. Its peaks are where copies of the object may lie, and at what turn: unlike a region of the
//! thresholded scene, a peak needs no clean silhouette, so a copy touching another tool, or broken up by chrome,
//! still gives one.

use std::ops::Range;

use super::edges::{gradient, model_points, Gradient, Model};
use crate::image::ColorPlanes;
use crate::lanes::pmax;
use crate::segment::Silhouette;

/// The reference's edge model at the scan's resolution.
#[derive(Clone, Debug)]
pub struct ScanModel {
    /// Offset from the pivot (x, y) and unit gradient direction (x, y).
    points: Vec<[f32; 4]>,
    /// [`CONTRAST_SHARE`] of the median gradient magnitude of the model's points: weaker scene edges (the bench's
    /// texture, soft shadows) count for less.
    contrast: f32,
}

impl ScanModel {
    /// Up to `n` points of the strongest gradients of `planes` about the outline of `silhouette` (same
    /// resolution), as offsets from `pivot`.
    pub fn new(planes: &ColorPlanes, silhouette: &Silhouette, pivot: (f64, f64), n: usize) -> Self {
        let g = gradient(planes);
        let points = model_points(&g, silhouette, pivot, n, Model::Outline);
        let mut mags: Vec<f32> = points
            .iter()
            .map(|p| {
                let (x, y) = (p[0] as f64 + pivot.0, p[1] as f64 + pivot.1);
                let i = (y as usize).min(g.height - 1) * g.width + (x as usize).min(g.width - 1);
                (g.x[i] * g.x[i] + g.y[i] * g.y[i]).sqrt()
            })
            .collect();
        let contrast = if mags.is_empty() {
            1.0
        } else {
            let mid = mags.len() / 2;
            (*mags.select_nth_unstable_by(mid, f32::total_cmp).1 * CONTRAST_SHARE).max(1.0)
        };
        ScanModel { points, contrast }
    }

    /// True when the reference gave no edge points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Largest distance of a point from the pivot.
    fn reach(&self) -> f32 {
        self.points
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt())
            .fold(0.0, f32::max)
    }
}

/// The share of the reference's typical edge contrast from which a scene's edge counts about fully. A copy may
/// have weaker edges than the reference: another colour of the same model (a yellow grip where the reference's is
/// red) or a copy in a shadow band. At the whole contrast the scan gave such copies no peak. At a quarter, 98.1 and
/// 88.1 % of the copies on the shared and the unseen tool types' scenes have a verified candidate within 5°
/// (96.0 and 85.5 % at the whole; docs/ACCURACY.md).
const CONTRAST_SHARE: f32 = 0.25;

/// A place and turn where the model fits the scene better than anywhere near it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// Where the model's pivot lies, in the scanned planes' pixels (pixel centres at i + 0.5).
    pub position: (f64, f64),
    /// Counter-clockwise turn of the model, degrees.
    pub angle_deg: f64,
    /// Mean absolute cosine in [0, 1).
    pub score: f64,
}

/// Scans `scene` with `model` turned by every multiple of `step_deg`; returns the peaks scoring at least
/// `min_score` that are the best within `apart` pixels, best first. With `within` (columns, rows), the model's
/// pivot is laid only there; the rest of the scene still gives the gradients its points read.
pub fn scan(
    model: &ScanModel,
    scene: &ColorPlanes,
    step_deg: f64,
    min_score: f64,
    apart: f64,
    within: Option<(Range<usize>, Range<usize>)>,
) -> Vec<Peak> {
    let (w, h) = (scene.width, scene.height);
    let (cols, rows) = within.map_or((0..w, 0..h), |(c, r)| {
        (c.start.min(w)..c.end.min(w), r.start.min(h)..r.end.min(h))
    });
    if model.is_empty() || cols.is_empty() || rows.is_empty() {
        return Vec::new();
    }
    let directions = Directions::of(&gradient(scene), model);
    let n = model.points.len() as f32;
    let steps = (360.0 / step_deg).round().max(1.0) as usize;
    let (mut best, best_angle) =
        best_turns(&model.points, &directions, (w, h), (cols, rows), steps);
    best.iter_mut().for_each(|b| *b /= n);
    let r = apart.round().max(1.0) as usize;
    let local = running_max(&best, w, h, r);
    let mut peaks: Vec<Peak> = (0..w * h)
        .filter(|&i| best[i] >= min_score as f32 && best[i] >= local[i])
        .map(|i| Peak {
            position: ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5),
            angle_deg: best_angle[i] as f64,
            score: best[i] as f64,
        })
        .collect();
    crate::order::sort_by_f64(&mut peaks, |p| -p.score);
    // Plateaus give several equal maxima: the first of them stands.
    let mut kept: Vec<Peak> = Vec::new();
    for p in peaks {
        let near = |k: &Peak| {
            (k.position.0 - p.position.0).abs() <= r as f64
                && (k.position.1 - p.position.1).abs() <= r as f64
        };
        if !kept.iter().any(near) {
            kept.push(p);
        }
    }
    kept
}

/// Pixels of a row whose sums [`best_turns`] holds at once: sixteen lanes fill four SIMD registers (two with
/// AVX2), and a scene row holds few more.
const CHUNK: usize = 16;

/// A scene's gradient directions, padded by `pad` zeros on every side to `width` columns, and by [`CHUNK`] more
/// values after the last row (where the last chunk of a row reads on).
struct Directions {
    x: Vec<f32>,
    y: Vec<f32>,
    width: usize,
    pad: usize,
}

impl Directions {
    /// The directions of `g`, about unit length where an edge is well above `model`'s contrast, small on the
    /// bench's texture and soft shadows, padded by the model's reach.
    fn of(g: &Gradient, model: &ScanModel) -> Self {
        let (w, h) = (g.width, g.height);
        let pad = model.reach().ceil() as usize + 1;
        let pw = w + 2 * pad;
        let len = pw * (h + 2 * pad) + CHUNK;
        let t2 = model.contrast * model.contrast;
        let (mut x, mut y) = (vec![0f32; len], vec![0f32; len]);
        for (row, (gx, gy)) in g.x.chunks_exact(w).zip(g.y.chunks_exact(w)).enumerate() {
            let start = (row + pad) * pw + pad;
            for (i, (&gx, &gy)) in gx.iter().zip(gy).enumerate() {
                let d = (gx * gx + gy * gy + t2).sqrt();
                x[start + i] = gx / d;
                y[start + i] = gy / d;
            }
        }
        Directions {
            x,
            y,
            width: pw,
            pad,
        }
    }
}

/// For each pixel of a `size` scene in `within` (columns, rows), the largest sum of the model's absolute cosines
/// over the `steps` turns, and that turn; 0 elsewhere. Natively on a processor with AVX2, the same loops in eight
/// lanes instead of four: the same operations on each pixel in the same order, so the same bits, in about half the
/// time (the scan is most of a `find`).
fn best_turns(
    points: &[[f32; 4]],
    directions: &Directions,
    size: (usize, usize),
    within: (Range<usize>, Range<usize>),
    steps: usize,
) -> (Vec<f32>, Vec<f32>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { best_turns_avx2(points, directions, size, within, steps) };
    }
    best_turns_in(points, directions, size, within, steps)
}

/// [`best_turns_in`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn best_turns_avx2(
    points: &[[f32; 4]],
    directions: &Directions,
    size: (usize, usize),
    within: (Range<usize>, Range<usize>),
    steps: usize,
) -> (Vec<f32>, Vec<f32>) {
    best_turns_in(points, directions, size, within, steps)
}

/// [`best_turns`]' loops.
#[inline(always)]
fn best_turns_in(
    points: &[[f32; 4]],
    directions: &Directions,
    (w, h): (usize, usize),
    (cols, rows): (Range<usize>, Range<usize>),
    steps: usize,
) -> (Vec<f32>, Vec<f32>) {
    let Directions {
        x: ex,
        y: ey,
        width: pw,
        pad,
    } = directions;
    let (pw, pad) = (*pw, *pad);
    let (mut best, mut best_angle) = (vec![0f32; w * h], vec![0f32; w * h]);
    // CHUNK pixels of a row at a time, their sums held in registers while every point is added: a pass of each
    // point over the whole frame streamed the sums and the direction rows from memory, and the scan was bound by
    // that, not by its arithmetic. Each pixel still sums its points in their order. The last chunk of a row runs
    // on into the padding (the planes end CHUNK values beyond it), and only the pixels of `within` are kept.
    let mut turned = Vec::with_capacity(points.len());
    for k in 0..steps {
        let angle = k as f64 * 360.0 / steps as f64;
        let (s, c) = crate::math::sin_cos(angle.to_radians());
        let (s, c) = (s as f32, c as f32);
        turned.clear();
        for &[u, v, dx, dy] in points {
            // Counter-clockwise on screen (y down): (u, v) → (u cos + v sin, −u sin + v cos).
            let ox = (c * u + s * v).round() as isize;
            let oy = (-s * u + c * v).round() as isize;
            let start = (pad as isize + oy) as usize * pw + (pad as isize + ox) as usize;
            turned.push((start, c * dx + s * dy, -s * dx + c * dy));
        }
        for y in rows.clone() {
            for x0 in cols.clone().step_by(CHUNK) {
                let mut sums = [0f32; CHUNK];
                for &(start, rx, ry) in &turned {
                    let i = start + y * pw + x0;
                    let (fx, fy) = (&ex[i..i + CHUNK], &ey[i..i + CHUNK]);
                    for ((a, &gx), &gy) in sums.iter_mut().zip(fx).zip(fy) {
                        *a += (rx * gx + ry * gy).abs();
                    }
                }
                let row = y * w + x0..y * w + (x0 + CHUNK).min(cols.end);
                for ((b, ba), &a) in best[row.clone()]
                    .iter_mut()
                    .zip(&mut best_angle[row])
                    .zip(&sums)
                {
                    if a > *b {
                        *b = a;
                        *ba = angle as f32;
                    }
                }
            }
        }
    }
    (best, best_angle)
}

/// The maximum of `v` (`w` × `h`) over the square of radius `r` about each pixel (rows, then columns); scores are
/// never NaN nor −0, so [`pmax`] is their maximum.
fn running_max(v: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let mut rows = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = v[y * w + a..=y * w + b]
                .iter()
                .copied()
                .fold(f32::MIN, pmax);
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        let (a, b) = (y.saturating_sub(r), (y + r).min(h - 1));
        for x in 0..w {
            out[y * w + x] = (a..=b).map(|yy| rows[yy * w + x]).fold(f32::MIN, pmax);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::edges::tests::drawn_tool;

    /// [`best_turns`] as it was written first: each point's cosines added over the whole frame before the next
    /// point's, in the baseline's four lanes.
    fn frame_at_a_time(
        points: &[[f32; 4]],
        d: &Directions,
        (w, h): (usize, usize),
        steps: usize,
    ) -> (Vec<f32>, Vec<f32>) {
        let (mut best, mut best_angle) = (vec![0f32; w * h], vec![0f32; w * h]);
        let mut acc = vec![0f32; w * h];
        for k in 0..steps {
            let angle = k as f64 * 360.0 / steps as f64;
            let (s, c) = crate::math::sin_cos(angle.to_radians());
            let (s, c) = (s as f32, c as f32);
            acc.fill(0.0);
            for &[u, v, dx, dy] in points {
                let ox = (c * u + s * v).round() as isize;
                let oy = (-s * u + c * v).round() as isize;
                let (rx, ry) = (c * dx + s * dy, -s * dx + c * dy);
                for y in 0..h {
                    for x in 0..w {
                        let j = ((y + d.pad) as isize + oy) as usize * d.width
                            + (x as isize + d.pad as isize + ox) as usize;
                        acc[y * w + x] += (rx * d.x[j] + ry * d.y[j]).abs();
                    }
                }
            }
            for i in 0..w * h {
                if acc[i] > best[i] {
                    best[i] = acc[i];
                    best_angle[i] = angle as f32;
                }
            }
        }
        (best, best_angle)
    }

    #[test]
    fn the_row_at_a_time_sums_and_their_wide_lanes_give_the_frame_at_a_time_bits() {
        // Directions of no pattern, points reaching up to the padding, a width that is no multiple of 8 or 16.
        let (w, h, pad) = (37usize, 11usize, 6usize);
        let pw = w + 2 * pad;
        let n = pw * (h + 2 * pad) + CHUNK;
        let noise = |i: usize, m: usize| ((i * m) % 97) as f32 / 48.5 - 1.0;
        let (x, y): (Vec<f32>, Vec<f32>) = (0..n).map(|i| (noise(i, 31), noise(i, 57))).unzip();
        let points: Vec<[f32; 4]> = (0..9)
            .map(|i| {
                let a = i as f32 * 0.7;
                [5.0 * a.cos(), 4.0 * a.sin(), a.sin(), -a.cos()]
            })
            .collect();
        let d = Directions {
            x,
            y,
            width: pw,
            pad,
        };
        let want = frame_at_a_time(&points, &d, (w, h), 40);
        let bits = |(b, a): &(Vec<f32>, Vec<f32>)| {
            let f = |v: &Vec<f32>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (f(b), f(a))
        };
        // The dispatch (AVX2 where the processor has it) and the baseline loops alike.
        let all = (0..w, 0..h);
        assert_eq!(
            bits(&best_turns(&points, &d, (w, h), all.clone(), 40)),
            bits(&want)
        );
        assert_eq!(
            bits(&best_turns_in(&points, &d, (w, h), all, 40)),
            bits(&want)
        );
        // Within a part: its pixels' bits, whatever their place in a chunk, and 0 elsewhere.
        let (cols, rows) = (3..22, 2..9);
        let part = best_turns(&points, &d, (w, h), (cols.clone(), rows.clone()), 40);
        for i in 0..w * h {
            let inside = cols.contains(&(i % w)) && rows.contains(&(i / w));
            let (b, a) = if inside {
                (want.0[i], want.1[i])
            } else {
                (0.0, 0.0)
            };
            assert_eq!(
                (part.0[i].to_bits(), part.1[i].to_bits()),
                (b.to_bits(), a.to_bits()),
                "pixel {i}"
            );
        }
    }

    #[test]
    fn a_drawn_tool_peaks_where_its_turned_copy_lies_at_its_turn() {
        let ((pa, sa), (pb, sb)) = (drawn_tool(20.0), drawn_tool(62.0));
        let model = ScanModel::new(&pa, &sa, sa.centroid(), 60);
        let peaks = scan(&model, &pb, 3.0, 0.35, 10.0, None);
        let best = peaks[0];
        let c = sb.centroid();
        assert!(
            (best.position.0 - c.0).abs() <= 1.5 && (best.position.1 - c.1).abs() <= 1.5,
            "{best:?} against {c:?}"
        );
        // 42° is a multiple of the step.
        assert_eq!(best.angle_deg, 42.0, "{best:?}");
        assert!(best.score > 0.6, "{best:?}");
        assert!(peaks.windows(2).all(|p| p[0].score >= p[1].score));
        // Laid only about the copy, the model peaks there alike; laid only away from it, nowhere near it.
        let (x, y) = (c.0 as usize, c.1 as usize);
        let about = scan(
            &model,
            &pb,
            3.0,
            0.35,
            10.0,
            Some((x - 4..x + 5, y - 4..y + 5)),
        );
        assert_eq!(about[0], best);
        let away = scan(&model, &pb, 3.0, 0.35, 10.0, Some((0..x / 3, 0..y / 3)));
        assert!(away.iter().all(|p| p.position.0 < (x / 3) as f64
            && p.position.1 < (y / 3) as f64
            && p.score < best.score));
    }
}
