//! Scalar fields on the pixel grid — signed distance, blurred soft masks — sampled bilinearly at sub-pixel
//! positions. Pixel centres sit at `i + 0.5`, the convention shared with the rest of the crate.

use crate::lanes::F4;

/// A row-major `f32` field with bilinear sampling; outside the frame it takes the value of the nearest border pixel.
#[derive(Clone, Debug)]
pub struct Field {
    /// Width in samples.
    pub width: usize,
    /// Height in samples.
    pub height: usize,
    /// Row-major values.
    pub data: Vec<f32>,
}

/// An inclusive pixel box (x0, y0, x1, y1).
pub type PixelBox = (usize, usize, usize, usize);

/// Bounding box of the samples of a row-major grid `w` wide for which `inside` holds; None when there are none.
pub fn bounding_box<T: Copy>(data: &[T], w: usize, inside: impl Fn(T) -> bool) -> Option<PixelBox> {
    let mut b: Option<PixelBox> = None;
    for (y, row) in data.chunks_exact(w.max(1)).enumerate() {
        let Some(first) = row.iter().position(|&v| inside(v)) else {
            continue;
        };
        let last = row.iter().rposition(|&v| inside(v)).unwrap_or(first);
        b = Some(match b {
            None => (first, y, last, y),
            Some((x0, y0, x1, _)) => (x0.min(first), y0, x1.max(last), y),
        });
    }
    b
}

/// The smallest box holding both.
pub fn union(a: PixelBox, b: PixelBox) -> PixelBox {
    (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))
}

/// The distance between two boxes (0 when they overlap).
pub fn gap(a: PixelBox, b: PixelBox) -> f64 {
    let apart = |a0: usize, a1: usize, b0: usize, b1: usize| {
        a0.saturating_sub(b1).max(b0.saturating_sub(a1))
    };
    let (gx, gy) = (
        apart(a.0, a.2, b.0, b.2) as f64,
        apart(a.1, a.3, b.1, b.3) as f64,
    );
    (gx * gx + gy * gy).sqrt()
}

/// Whether the box touches any side of a `w` × `h` frame.
pub fn touches_border((x0, y0, x1, y1): PixelBox, w: usize, h: usize) -> bool {
    x0 == 0 || y0 == 0 || x1 + 1 == w || y1 + 1 == h
}

/// The box grown by `m` pixels on every side, clipped to a `w` × `h` frame.
pub fn grown((x0, y0, x1, y1): PixelBox, m: usize, w: usize, h: usize) -> PixelBox {
    (
        x0.saturating_sub(m),
        y0.saturating_sub(m),
        (x1 + m).min(w - 1),
        (y1 + m).min(h - 1),
    )
}

impl Field {
    /// Value at continuous position (x, y).
    #[inline(always)]
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let (idx, ax, ay) = self.cell(x, y);
        self.bilinear(idx, ax, ay)
    }

    /// The bilinear interpolant in the cell whose top-left sample is `idx`, at fractions (ax, ay).
    #[inline(always)]
    pub(crate) fn bilinear(&self, idx: usize, ax: f32, ay: f32) -> f32 {
        let w = self.width;
        let d = &self.data;
        let (v00, v10, v01, v11) = (d[idx], d[idx + 1], d[idx + w], d[idx + w + 1]);
        let top = v00 + ax * (v10 - v00);
        let bot = v01 + ax * (v11 - v01);
        top + ay * (bot - top)
    }

    /// Value and gradient (d/dx, d/dy) of the bilinear interpolant at (x, y).
    #[cfg(test)]
    #[inline(always)]
    fn sample_grad(&self, x: f32, y: f32) -> (f32, f32, f32) {
        let (idx, ax, ay) = self.cell(x, y);
        let w = self.width;
        let d = &self.data;
        let (v00, v10, v01, v11) = (d[idx], d[idx + 1], d[idx + w], d[idx + w + 1]);
        let top = v00 + ax * (v10 - v00);
        let bot = v01 + ax * (v11 - v01);
        let gx = (v10 - v00) + ay * ((v11 - v01) - (v10 - v00));
        (top + ay * (bot - top), gx, bot - top)
    }

    /// [`Field::sample`] on each lane of a group, bit for bit.
    #[inline(always)]
    pub(crate) fn sample_lanes(&self, x: F4, y: F4) -> F4 {
        let ([v00, v10, v01, v11], ax, ay) = self.corners(x, y);
        let top = v00 + ax * (v10 - v00);
        let bot = v01 + ax * (v11 - v01);
        top + ay * (bot - top)
    }

    /// [`Field::sample_grad`] on each lane of a group, bit for bit: value, d/dx, d/dy.
    #[inline(always)]
    pub(crate) fn sample_grad_lanes(&self, x: F4, y: F4) -> (F4, F4, F4) {
        let ([v00, v10, v01, v11], ax, ay) = self.corners(x, y);
        let top = v00 + ax * (v10 - v00);
        let bot = v01 + ax * (v11 - v01);
        let gx = (v10 - v00) + ay * ((v11 - v01) - (v10 - v00));
        (top + ay * (bot - top), gx, bot - top)
    }

    /// The four corner values of each lane's bilinear cell (top-left, top-right, bottom-left, bottom-right) and
    /// the fractions: [`Field::cell`] on lane groups.
    #[inline(always)]
    fn corners(&self, x: F4, y: F4) -> ([F4; 4], F4, F4) {
        let w = self.width;
        let half = F4::splat(0.5);
        let zero = F4::splat(0.0);
        let fx = F4::splat((w - 1) as f32 - 1e-3).pmin(zero.pmax(x - half));
        let fy = F4::splat((self.height - 1) as f32 - 1e-3).pmin(zero.pmax(y - half));
        let (i, j) = (fx.grid_index(), fy.grid_index());
        let idx = j.mul_add(w as i32, i).to_array();
        (
            crate::lanes::cells(&self.data, idx.map(|k| k as usize), w),
            fx - i.to_f4(),
            fy - j.to_f4(),
        )
    }

    /// Index of the top-left sample of the bilinear cell and the fractions, clamped to the frame so that the
    /// cell's right and lower neighbours exist. (Plain comparisons, not `clamp`, keep this branch-free.)
    #[inline(always)]
    pub(crate) fn cell(&self, x: f32, y: f32) -> (usize, f32, f32) {
        Field::cell_of(self.width, self.height, x, y)
    }

    /// [`Field::cell`] of a `width` × `height` grid.
    #[inline(always)]
    pub(crate) fn cell_of(width: usize, height: usize, x: f32, y: f32) -> (usize, f32, f32) {
        let xmax = (width - 1) as f32 - 1e-3;
        let ymax = (height - 1) as f32 - 1e-3;
        let mut fx = x - 0.5;
        let mut fy = y - 0.5;
        fx = if fx > 0.0 { fx } else { 0.0 };
        fx = if fx < xmax { fx } else { xmax };
        fy = if fy > 0.0 { fy } else { 0.0 };
        fy = if fy < ymax { fy } else { ymax };
        let (i, j) = (fx as i32, fy as i32);
        (
            (j as usize) * width + i as usize,
            fx - i as f32,
            fy - j as f32,
        )
    }

    /// [`Field::blur_of`] of this field.
    #[cfg(test)]
    fn blurred(&self, passes: usize) -> Field {
        Field::blur_of(&self.data, self.width, self.height, passes)
    }

    /// Separable blur with the binomial kernel [1 4 6 4 1] / 16 (σ ≈ 1 px), applied `passes` times, of `data`, a
    /// `width` × `height` row-major field borrowed (a silhouette's soft mask, say); the border is extended by
    /// replication.
    pub fn blur_of(data: &[f32], width: usize, height: usize, passes: usize) -> Field {
        // Each pass spreads a value by two samples, so only the box around the non-zero samples, grown by more than
        // that, can change; zeros beyond it stay exactly zero. Blur that box alone (where the box meets the frame,
        // the replication is the frame's own).
        let whole = |data: Vec<f32>| Field {
            width,
            height,
            data,
        };
        let Some(bbox) = bounding_box(data, width, |v: f32| v.to_bits() != 0) else {
            return whole(data.to_vec());
        };
        let (bx0, by0, bx1, by1) = grown(bbox, 2 * passes + 2, width, height);
        if (bx0, by0, bx1, by1) == (0, 0, width - 1, height - 1) {
            let mut data = data.to_vec();
            blur_in_place(&mut data, width, height, passes);
            return whole(data);
        }
        let (bw, bh) = (bx1 - bx0 + 1, by1 - by0 + 1);
        let mut sub = Vec::with_capacity(bw * bh);
        for y in by0..=by1 {
            sub.extend_from_slice(&data[y * width + bx0..=y * width + bx1]);
        }
        blur_in_place(&mut sub, bw, bh, passes);
        let mut out = vec![0f32; width * height];
        for (y, row) in sub.chunks_exact(bw).enumerate() {
            let start = (by0 + y) * width + bx0;
            out[start..start + bw].copy_from_slice(row);
        }
        whole(out)
    }

    /// [`Field::blur_of`] over the whole frame.
    #[cfg(test)]
    fn blurred_whole(&self, passes: usize) -> Field {
        let mut data = self.data.clone();
        blur_in_place(&mut data, self.width, self.height, passes);
        Field {
            width: self.width,
            height: self.height,
            data,
        }
    }

    /// Area-averaging 2× downscale (odd edges averaged over what exists).
    pub fn halved(&self) -> Field {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut data = vec![0f32; w * h];
        // Rows and columns with both neighbours present: the same sums in the same order, without the checks.
        let (fw, fh) = (self.width / 2, self.height / 2);
        for y in 0..fh {
            let (r0, r1) = (
                &self.data[2 * y * self.width..(2 * y + 1) * self.width],
                &self.data[(2 * y + 1) * self.width..(2 * y + 2) * self.width],
            );
            for (x, o) in data[y * w..y * w + fw].iter_mut().enumerate() {
                *o = (0.0 + r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1]) / 4.0;
            }
        }
        for y in 0..h {
            for x in 0..w {
                if y < fh && x < fw {
                    continue;
                }
                let (mut s, mut n) = (0.0, 0.0);
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (sx, sy) = (2 * x + dx, 2 * y + dy);
                    if sx < self.width && sy < self.height {
                        s += self.data[sy * self.width + sx];
                        n += 1.0;
                    }
                }
                data[y * w + x] = s / n;
            }
        }
        Field {
            width: w,
            height: h,
            data,
        }
    }
}

/// [`Field::blur_of`] of a whole `w` × `h` field, in place.
fn blur_in_place(cur: &mut [f32], w: usize, h: usize, passes: usize) {
    let mut padded = vec![0f32; w.max(h) + 4];
    let mut line = vec![0f32; w.max(h)];
    let blur_line = |padded: &mut [f32], line: &mut [f32], n: usize| {
        padded[0] = padded[2];
        padded[1] = padded[2];
        padded[n + 2] = padded[n + 1];
        padded[n + 3] = padded[n + 1];
        for (o, win) in line[..n].iter_mut().zip(padded[..n + 4].windows(5)) {
            *o = (win[0] + win[4] + 4.0 * (win[1] + win[3]) + 6.0 * win[2]) * (1.0 / 16.0);
        }
    };
    for _ in 0..passes {
        for row in cur.chunks_exact_mut(w) {
            padded[2..w + 2].copy_from_slice(row);
            blur_line(&mut padded, &mut line, w);
            row.copy_from_slice(&line[..w]);
        }
        for x in 0..w {
            for y in 0..h {
                padded[y + 2] = cur[y * w + x];
            }
            blur_line(&mut padded, &mut line, h);
            for y in 0..h {
                cur[y * w + x] = line[y];
            }
        }
    }
}

#[cfg(test)]
/// Exact squared Euclidean distance transform of a 1-D function (Felzenszwalb & Huttenlocher, 2012).
fn edt_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let inter = |q: usize, p: usize| {
        ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64)
    };
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    for q in 1..n {
        let mut s = inter(q, v[k]);
        while s <= z[k] {
            k -= 1; // z[0] = -inf stops this at k = 0
            s = inter(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = d * d + f[v[k]];
    }
}

/// Distance from every pixel centre to the nearest pixel centre where `seed` is true (capped far away).
#[cfg(test)]
fn distance_to(seed: &[bool], w: usize, h: usize) -> Vec<f32> {
    const FAR: f64 = 1e12;
    let mut g: Vec<f64> = seed.iter().map(|&s| if s { 0.0 } else { FAR }).collect();
    let n = w.max(h);
    let (mut f, mut out, mut v, mut z) = (
        vec![0f64; n],
        vec![0f64; n],
        vec![0usize; n],
        vec![0f64; n + 1],
    );
    for x in 0..w {
        for y in 0..h {
            f[y] = g[y * w + x];
        }
        edt_1d(&f[..h], &mut out[..h], &mut v, &mut z);
        for y in 0..h {
            g[y * w + x] = out[y];
        }
    }
    for y in 0..h {
        f[..w].copy_from_slice(&g[y * w..(y + 1) * w]);
        edt_1d(&f[..w], &mut out[..w], &mut v, &mut z);
        g[y * w..(y + 1) * w].copy_from_slice(&out[..w]);
    }
    g.iter().map(|&d| d.min(FAR).sqrt() as f32).collect()
}

/// Approximate Euclidean distance to the nearest seed by the 5×5 chamfer transform (weights 5, 7, 11 for the
/// axial, diagonal and knight's-move steps; G. Borgefors, "Distance transformations in digital images", 1986):
/// two raster sweeps over a padded grid, within 2 % of the Euclidean distance, and several times cheaper than the
/// exact transform — every estimate computes two of these per image.
#[cfg(test)]
fn distance_to_fast(seed: &[bool], w: usize, h: usize) -> Vec<f32> {
    const FAR: u32 = u32::MAX / 4;
    const PAD: usize = 2;
    let pw = w + 2 * PAD;
    let ph = h + 2 * PAD;
    let mut d = vec![FAR; pw * ph];
    for y in 0..h {
        for x in 0..w {
            if seed[y * w + x] {
                d[(y + PAD) * pw + x + PAD] = 0;
            }
        }
    }
    // Forward sweep: the causal half of the 5×5 mask (rows above, and the left neighbour).
    for y in PAD..PAD + h {
        let (above, rest) = d.split_at_mut(y * pw);
        let r2 = &above[(y - 2) * pw..(y - 1) * pw];
        let r1 = &above[(y - 1) * pw..y * pw];
        let row = &mut rest[..pw];
        for x in PAD..PAD + w {
            let up = (r1[x] + 5)
                .min(r1[x - 1] + 7)
                .min(r1[x + 1] + 7)
                .min(r1[x - 2] + 11)
                .min(r1[x + 2] + 11);
            let up2 = (r2[x - 1] + 11).min(r2[x + 1] + 11);
            row[x] = row[x].min(up).min(up2).min(row[x - 1] + 5);
        }
    }
    // Backward sweep: the mirrored half.
    for y in (PAD..PAD + h).rev() {
        let (head, below) = d.split_at_mut((y + 1) * pw);
        let row = &mut head[y * pw..];
        let r1 = &below[..pw];
        let r2 = &below[pw..2 * pw];
        for x in (PAD..PAD + w).rev() {
            let dn = (r1[x] + 5)
                .min(r1[x - 1] + 7)
                .min(r1[x + 1] + 7)
                .min(r1[x - 2] + 11)
                .min(r1[x + 2] + 11);
            let dn2 = (r2[x - 1] + 11).min(r2[x + 1] + 11);
            row[x] = row[x].min(dn).min(dn2).min(row[x + 1] + 5);
        }
    }
    let mut out = Vec::with_capacity(w * h);
    for y in PAD..PAD + h {
        out.extend(
            d[y * pw + PAD..y * pw + PAD + w]
                .iter()
                .map(|&v| v.min(1 << 24) as f32 / 5.0),
        );
    }
    out
}

/// Chamfer steps (5-7-11) saturate at 255 in [`chamfer_saturated`]: distances up to 51 px are exact.
const CHAMFER_SATURATION: u8 = u8::MAX;

/// Largest cap of [`signed_distance`]: below the chamfer's saturation (51 px) minus the half-pixel offset.
const MAX_SDF_CAP: f32 = 50.0;

/// [`distance_to_fast`] in chamfer steps (5 per pixel), saturated at 255 (51 px): the same two sweeps, but on
/// bytes, so the causal rows of the mask are taken sixteen pixels at a time. Values below the saturation equal
/// the unsaturated transform's exactly (every step only adds), the rest are 255.
fn chamfer_saturated(seed: impl Fn(usize) -> bool, w: usize, h: usize) -> Vec<u8> {
    const PAD: usize = 2;
    let pw = w + 2 * PAD;
    let mut d = vec![CHAMFER_SATURATION; pw * (h + 2 * PAD)];
    for y in 0..h {
        let row = &mut d[(y + PAD) * pw + PAD..(y + PAD) * pw + PAD + w];
        for (x, o) in row.iter_mut().enumerate() {
            if seed(y * w + x) {
                *o = 0;
            }
        }
    }
    let step = |v: u8, k: u8| v.saturating_add(k);
    let mut vertical = vec![0u8; w];
    // One sweep: `far` is the row two away and `near` the adjacent one in the sweep direction; first the terms from
    // those rows (independent across x, so they vectorise), then the serial term along the row.
    let sweep = |row: &mut [u8], near: &[u8], far: &[u8], vertical: &mut [u8], forward: bool| {
        let n = vertical.len();
        let (c, l1, r1, l2, r2) = (
            &near[2..2 + n],
            &near[1..1 + n],
            &near[3..3 + n],
            &near[..n],
            &near[4..4 + n],
        );
        let (fl, fr) = (&far[1..1 + n], &far[3..3 + n]);
        let own = &row[2..2 + n];
        for i in 0..n {
            vertical[i] = own[i]
                .min(step(c[i], 5))
                .min(step(l1[i], 7).min(step(r1[i], 7)))
                .min(step(l2[i], 11).min(step(r2[i], 11)))
                .min(step(fl[i], 11).min(step(fr[i], 11)));
        }
        let start = if forward { row[1] } else { row[n + 2] };
        crate::lanes::chamfer_row(&mut row[2..2 + n], vertical, start, !forward);
    };
    // Forward sweep: the causal half of the 5×5 mask (rows above, and the left neighbour).
    for y in PAD..PAD + h {
        let (above, rest) = d.split_at_mut(y * pw);
        let far = &above[(y - 2) * pw..(y - 1) * pw];
        let near = &above[(y - 1) * pw..y * pw];
        sweep(&mut rest[..pw], near, far, &mut vertical, true);
    }
    // Backward sweep: the mirrored half.
    for y in (PAD..PAD + h).rev() {
        let (head, below) = d.split_at_mut((y + 1) * pw);
        sweep(
            &mut head[y * pw..],
            &below[..pw],
            &below[pw..2 * pw],
            &mut vertical,
            false,
        );
    }
    let mut out = Vec::with_capacity(w * h);
    for y in PAD..PAD + h {
        out.extend_from_slice(&d[y * pw + PAD..y * pw + PAD + w]);
    }
    out
}

/// Signed distance (pixels; negative inside) to the 0.5 level of a soft mask, capped at ±`cap` (at most
/// 50 px, below the chamfer saturation). Away from the boundary it is the distance between pixel centres, minus half a
/// pixel; on the one-pixel band it is refined by the soft value, which carries the sub-pixel position of the edge.
pub fn signed_distance(soft: &[f32], w: usize, h: usize, cap: f32) -> Field {
    let cap = cap.min(MAX_SDF_CAP);
    // Only a box around the object can be closer than `cap` to it: transform that box; the rest is `cap`.
    let bbox = bounding_box(soft, w, |s: f32| s >= 0.5);
    let mut data = vec![cap; w * h];
    let Some(bbox) = bbox else {
        return Field {
            width: w,
            height: h,
            data,
        };
    };
    let (bx0, by0, bx1, by1) = grown(bbox, cap.ceil() as usize + 2, w, h);
    let (bw, bh) = (bx1 - bx0 + 1, by1 - by0 + 1);
    let mut inside = Vec::with_capacity(bw * bh);
    for y in by0..=by1 {
        inside.extend(soft[y * w + bx0..=y * w + bx1].iter().map(|&s| s >= 0.5));
    }
    let d_in = chamfer_saturated(|i| inside[i], bw, bh);
    let d_out = chamfer_saturated(|i| !inside[i], bw, bh);
    // Chamfer steps to pixels: a table of the same quotients the division would give.
    let steps: [f32; 256] = std::array::from_fn(|v| v as f32 / 5.0);
    for y in 0..bh {
        let start = (by0 + y) * w + bx0;
        let (out, sv) = (&mut data[start..start + bw], &soft[start..start + bw]);
        let (din, dout) = (&d_in[y * bw..(y + 1) * bw], &d_out[y * bw..(y + 1) * bw]);
        for x in 0..bw {
            let s = sv[x];
            let d = if s >= 0.5 {
                -(steps[dout[x] as usize] - 0.5)
            } else {
                steps[din[x] as usize] - 0.5
            };
            let d = if d.abs() <= 0.5 { 0.5 - s } else { d };
            out[x] = d.clamp(-cap, cap);
        }
    }
    Field {
        width: w,
        height: h,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_is_euclidean() {
        let (w, h) = (9, 7);
        let mut seed = vec![false; w * h];
        seed[3 * w + 4] = true;
        let d = distance_to(&seed, w, h);
        for y in 0..h {
            for x in 0..w {
                let e = (((x as f32) - 4.0).powi(2) + ((y as f32) - 3.0).powi(2)).sqrt();
                assert!(
                    (d[y * w + x] - e).abs() < 1e-5,
                    "({x},{y}) {} vs {e}",
                    d[y * w + x]
                );
            }
        }
    }

    #[test]
    fn vector_propagation_matches_the_exact_transform() {
        let (w, h) = (41, 37);
        // A few seeds and a blob: the chamfer transform stays within 2 % (plus rounding) of the exact one.
        let seed: Vec<bool> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                (x - 12.0).hypot(y - 20.0) < 6.0 || i == 5 * w + 30 || i == 33 * w + 38
            })
            .collect();
        let (a, b) = (distance_to(&seed, w, h), distance_to_fast(&seed, w, h));
        let worst = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs() / p.max(1.0))
            .fold(0.0, f32::max);
        assert!(worst < 0.025, "worst relative difference {worst}");
        // Exact on the first ring, where the fitness band lives.
        for (p, q) in a.iter().zip(&b).filter(|(p, _)| **p <= 1.0) {
            assert!((p - q).abs() < 1e-6);
        }
    }

    #[test]
    fn saturated_chamfer_equals_the_plain_one_below_saturation() {
        let (w, h) = (150, 90);
        let seed: Vec<bool> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                (x - 30.0).hypot(y - 40.0) < 9.0
                    || i == 7 * w + 140
                    || (x > 80.0 && x < 84.0 && y > 60.0)
            })
            .collect();
        let plain = distance_to_fast(&seed, w, h);
        let fast = chamfer_saturated(|i| seed[i], w, h);
        let mut saturated = 0;
        for (p, &q) in plain.iter().zip(&fast) {
            if *p < 51.0 {
                assert_eq!(*p, q as f32 / 5.0);
            } else {
                assert_eq!(q, 255);
                saturated += 1;
            }
        }
        assert!(saturated > 100, "the test must reach the saturation");
    }

    #[test]
    fn signed_distance_of_a_half_plane_is_linear() {
        let (w, h) = (12, 5);
        let soft: Vec<f32> = (0..w * h)
            .map(|i| if i % w < 6 { 1.0 } else { 0.0 })
            .collect();
        let f = signed_distance(&soft, w, h, 10.0);
        // The edge is at x = 6; the field at pixel centre x + 0.5 is (x + 0.5 − 6).
        for x in 0..w {
            let want = x as f32 + 0.5 - 6.0;
            assert!(
                (f.data[2 * w + x] - want).abs() < 1e-5,
                "x={x}: {} vs {want}",
                f.data[2 * w + x]
            );
        }
        assert!((f.sample(6.0, 2.5)).abs() < 1e-5);
        let (_, gx, gy) = f.sample_grad(7.3, 2.5);
        assert!((gx - 1.0).abs() < 1e-5 && gy.abs() < 1e-5);
    }

    #[test]
    fn blur_spreads_an_impulse_binomially() {
        let mut f = Field {
            width: 9,
            height: 9,
            data: vec![0.0; 81],
        };
        f.data[4 * 9 + 4] = 256.0;
        let b = f.blurred(1);
        assert!((b.data[4 * 9 + 4] - 36.0).abs() < 1e-4);
        assert!((b.data[4 * 9 + 6] - 6.0).abs() < 1e-4);
        assert!((b.data[2 * 9 + 2] - 1.0).abs() < 1e-4);
        assert!((b.data.iter().sum::<f32>() - 256.0).abs() < 1e-3);
    }

    #[test]
    fn lane_samples_and_gradients_equal_single_ones() {
        let f = Field {
            width: 13,
            height: 9,
            data: (0..117).map(|i| ((i * 29) % 17) as f32 - 8.0).collect(),
        };
        // Inside, on the border and far outside (clamped).
        let xs = [[0.7f32, 5.25, 12.9, -3.0], [6.5, 20.0, 0.5, 3.3]];
        let ys = [[0.2f32, 4.75, 8.9, 11.0], [-7.0, 3.5, 8.5, 1.1]];
        for (x, y) in xs.iter().zip(&ys) {
            let (lx, ly) = (F4::new(*x), F4::new(*y));
            let v = f.sample_lanes(lx, ly).to_array();
            let (g, gx, gy) = f.sample_grad_lanes(lx, ly);
            let (g, gx, gy) = (g.to_array(), gx.to_array(), gy.to_array());
            for k in 0..4 {
                assert_eq!(v[k].to_bits(), f.sample(x[k], y[k]).to_bits());
                let one = f.sample_grad(x[k], y[k]);
                assert_eq!(
                    [g[k], gx[k], gy[k]].map(f32::to_bits),
                    [one.0, one.1, one.2].map(f32::to_bits)
                );
            }
        }
    }

    #[test]
    fn blurring_the_box_equals_blurring_the_frame() {
        // A soft blob away from the border, and one touching the right edge: both must match the whole-frame blur
        // bit for bit, for one and two passes.
        for (cx, w, h) in [(20.0f32, 60, 45), (57.0, 60, 45), (20.0, 31, 64)] {
            let data = (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f32, (i / w) as f32);
                    (6.0 - (x - cx).hypot(y - 22.0)).clamp(0.0, 1.0) * 0.9
                })
                .collect();
            let f = Field {
                width: w,
                height: h,
                data,
            };
            for passes in [1, 2] {
                let (a, b) = (f.blurred(passes), f.blurred_whole(passes));
                assert!(a
                    .data
                    .iter()
                    .zip(&b.data)
                    .all(|(p, q)| p.to_bits() == q.to_bits()));
            }
        }
    }

    #[test]
    fn halving_averages_each_two_by_two_block() {
        for (w, h) in [(6, 4), (7, 5), (9, 8)] {
            let f = Field {
                width: w,
                height: h,
                data: (0..w * h).map(|i| ((i * 37) % 11) as f32 * 0.25).collect(),
            };
            let g = f.halved();
            for y in 0..g.height {
                for x in 0..g.width {
                    let (mut s, mut n) = (0.0, 0.0);
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        if 2 * x + dx < w && 2 * y + dy < h {
                            s += f.data[(2 * y + dy) * w + 2 * x + dx];
                            n += 1.0;
                        }
                    }
                    assert_eq!(g.data[y * g.width + x], s / n);
                }
            }
        }
    }

    #[test]
    fn blur_and_halving_preserve_constants() {
        let f = Field {
            width: 7,
            height: 5,
            data: vec![3.0; 35],
        };
        assert!(f.blurred(2).data.iter().all(|&v| (v - 3.0).abs() < 1e-6));
        let g = f.halved();
        assert_eq!((g.width, g.height), (4, 3));
        assert!(g.data.iter().all(|&v| (v - 3.0).abs() < 1e-6));
    }
}
