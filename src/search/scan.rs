//! Shape-based scan (Steger, "Similarity measures for occlusion, clutter, and illumination invariant object
//! recognition", DAGM 2001, in its sliding form): the reference's edge model, turned in steps, laid at every
//! position of a coarse copy of a scene, scored by the mean absolute cosine between its directions and the scene's
//! gradient directions. Its peaks are where copies of the object may lie, and at what turn: unlike a region of the
//! thresholded scene, a peak needs no clean silhouette, so a copy touching another tool, or broken up by chrome,
//! still gives one.

use super::edges::{gradient, model_points, Model};
use crate::image::ColorPlanes;
use crate::segment::Silhouette;

/// The reference's edge model at the scan's resolution.
#[derive(Clone, Debug)]
pub struct ScanModel {
    /// Offset from the pivot (x, y) and unit gradient direction (x, y).
    points: Vec<[f32; 4]>,
    /// Median gradient magnitude of the model's points: the contrast a scene edge needs to count fully.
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
            mags.select_nth_unstable_by(mid, f32::total_cmp).1.max(1.0)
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
/// `min_score` that are the best within `apart` pixels, best first.
pub fn scan(
    model: &ScanModel,
    scene: &ColorPlanes,
    step_deg: f64,
    min_score: f64,
    apart: f64,
) -> Vec<Peak> {
    let (w, h) = (scene.width, scene.height);
    if model.is_empty() || w == 0 || h == 0 {
        return Vec::new();
    }
    let g = gradient(scene);
    // Directions, about unit length where an edge is as strong as the model's typical one, small on the bench's
    // texture and soft shadows; zero beyond the border.
    let pad = model.reach().ceil() as usize + 1;
    let (pw, ph) = (w + 2 * pad, h + 2 * pad);
    let t2 = model.contrast * model.contrast;
    let (mut ex, mut ey) = (vec![0f32; pw * ph], vec![0f32; pw * ph]);
    for y in 0..h {
        for x in 0..w {
            let (gx, gy) = (g.x[y * w + x], g.y[y * w + x]);
            let d = (gx * gx + gy * gy + t2).sqrt();
            let j = (y + pad) * pw + x + pad;
            ex[j] = gx / d;
            ey[j] = gy / d;
        }
    }
    let n = model.points.len() as f32;
    let (mut best, mut best_angle) = (vec![0f32; w * h], vec![0f32; w * h]);
    let mut acc = vec![0f32; w * h];
    let steps = (360.0 / step_deg).round().max(1.0) as usize;
    for k in 0..steps {
        let angle = k as f64 * 360.0 / steps as f64;
        let (s, c) = crate::math::sin_cos(angle.to_radians());
        let (s, c) = (s as f32, c as f32);
        acc.fill(0.0);
        for &[u, v, dx, dy] in &model.points {
            // Counter-clockwise on screen (y down): (u, v) → (u cos + v sin, −u sin + v cos).
            let ox = (c * u + s * v).round() as isize;
            let oy = (-s * u + c * v).round() as isize;
            let (rx, ry) = (c * dx + s * dy, -s * dx + c * dy);
            for y in 0..h {
                let start = ((y + pad) as isize + oy) as usize * pw + (pad as isize + ox) as usize;
                let (fx, fy) = (&ex[start..start + w], &ey[start..start + w]);
                for ((a, &gx), &gy) in acc[y * w..(y + 1) * w].iter_mut().zip(fx).zip(fy) {
                    *a += (rx * gx + ry * gy).abs();
                }
            }
        }
        for ((b, ba), &a) in best.iter_mut().zip(best_angle.iter_mut()).zip(&acc) {
            if a > *b {
                *b = a;
                *ba = angle as f32;
            }
        }
    }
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

/// The maximum of `v` (`w` × `h`) over the square of radius `r` about each pixel (rows, then columns).
fn running_max(v: &[f32], w: usize, h: usize, r: usize) -> Vec<f32> {
    let mut rows = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (x.saturating_sub(r), (x + r).min(w - 1));
            rows[y * w + x] = v[y * w + a..=y * w + b]
                .iter()
                .copied()
                .fold(f32::MIN, f32::max);
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        let (a, b) = (y.saturating_sub(r), (y + r).min(h - 1));
        for x in 0..w {
            out[y * w + x] = (a..=b).map(|yy| rows[yy * w + x]).fold(f32::MIN, f32::max);
        }
    }
    out
}
