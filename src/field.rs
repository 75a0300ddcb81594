//! Scalar fields on the pixel grid — signed distance, blurred soft masks — sampled bilinearly at sub-pixel
//! positions. Pixel centres sit at `i + 0.5`, the convention shared with the rest of the crate.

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

impl Field {
    /// Value at continuous position (x, y).
    #[inline(always)]
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let (idx, ax, ay) = self.cell(x, y);
        let w = self.width;
        let d = &self.data;
        let (v00, v10, v01, v11) = (d[idx], d[idx + 1], d[idx + w], d[idx + w + 1]);
        let top = v00 + ax * (v10 - v00);
        let bot = v01 + ax * (v11 - v01);
        top + ay * (bot - top)
    }

    /// Value and gradient (d/dx, d/dy) of the bilinear interpolant at (x, y).
    #[inline(always)]
    pub fn sample_grad(&self, x: f32, y: f32) -> (f32, f32, f32) {
        let (idx, ax, ay) = self.cell(x, y);
        let w = self.width;
        let d = &self.data;
        let (v00, v10, v01, v11) = (d[idx], d[idx + 1], d[idx + w], d[idx + w + 1]);
        let top = v00 + ax * (v10 - v00);
        let bot = v01 + ax * (v11 - v01);
        let gx = (v10 - v00) + ay * ((v11 - v01) - (v10 - v00));
        (top + ay * (bot - top), gx, bot - top)
    }

    /// Index of the top-left sample of the bilinear cell and the fractions, clamped to the frame so that the
    /// cell's right and lower neighbours exist. (Plain comparisons, not `clamp`, keep this branch-free.)
    #[inline(always)]
    fn cell(&self, x: f32, y: f32) -> (usize, f32, f32) {
        let xmax = (self.width - 1) as f32 - 1e-3;
        let ymax = (self.height - 1) as f32 - 1e-3;
        let mut fx = x - 0.5;
        let mut fy = y - 0.5;
        fx = if fx > 0.0 { fx } else { 0.0 };
        fx = if fx < xmax { fx } else { xmax };
        fy = if fy > 0.0 { fy } else { 0.0 };
        fy = if fy < ymax { fy } else { ymax };
        let (i, j) = (fx as i32, fy as i32);
        (
            (j as usize) * self.width + i as usize,
            fx - i as f32,
            fy - j as f32,
        )
    }

    /// Separable blur with the binomial kernel [1 4 6 4 1] / 16 (σ ≈ 1 px), applied `passes` times; the border
    /// is extended by replication.
    pub fn blurred(&self, passes: usize) -> Field {
        let (w, h) = (self.width, self.height);
        let mut cur = self.data.clone();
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
        Field {
            width: w,
            height: h,
            data: cur,
        }
    }

    /// Area-averaging 2× downscale (odd edges averaged over what exists).
    pub fn halved(&self) -> Field {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut data = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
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
pub fn distance_to(seed: &[bool], w: usize, h: usize) -> Vec<f32> {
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
pub fn distance_to_fast(seed: &[bool], w: usize, h: usize) -> Vec<f32> {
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

/// Signed distance (pixels; negative inside) to the 0.5 level of a soft mask, capped at ±`cap`. Away from the
/// boundary it is the distance between pixel centres, minus half a pixel; on the one-pixel band it is refined by
/// the soft value, which carries the sub-pixel position of the edge.
pub fn signed_distance(soft: &[f32], w: usize, h: usize, cap: f32) -> Field {
    let inside: Vec<bool> = soft.iter().map(|&s| s >= 0.5).collect();
    // Only a box around the object can be closer than `cap` to it: transform that box, cap the rest.
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if inside[y * w + x] {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
        }
    }
    if x0 > x1 {
        return Field {
            width: w,
            height: h,
            data: vec![cap; w * h],
        };
    }
    let m = cap.ceil() as usize + 2;
    let (bx0, by0) = (x0.saturating_sub(m), y0.saturating_sub(m));
    let (bx1, by1) = ((x1 + m).min(w - 1), (y1 + m).min(h - 1));
    let (bw, bh) = (bx1 - bx0 + 1, by1 - by0 + 1);
    let sub: Vec<bool> = (0..bw * bh)
        .map(|i| inside[(by0 + i / bw) * w + bx0 + i % bw])
        .collect();
    let sub_out: Vec<bool> = sub.iter().map(|&b| !b).collect();
    let d_in_sub = distance_to_fast(&sub, bw, bh);
    let d_out_sub = distance_to_fast(&sub_out, bw, bh);
    let mut d_in = vec![cap + 1.0; w * h];
    let mut d_out = vec![0f32; w * h];
    for y in 0..bh {
        for x in 0..bw {
            d_in[(by0 + y) * w + bx0 + x] = d_in_sub[y * bw + x];
            d_out[(by0 + y) * w + bx0 + x] = d_out_sub[y * bw + x];
        }
    }
    let data = (0..w * h)
        .map(|i| {
            let d = if inside[i] {
                -(d_out[i] - 0.5)
            } else {
                d_in[i] - 0.5
            };
            let d = if d.abs() <= 0.5 { 0.5 - soft[i] } else { d };
            d.clamp(-cap, cap)
        })
        .collect();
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
