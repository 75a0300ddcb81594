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
        ((j as usize) * self.width + i as usize, fx - i as f32, fy - j as f32)
    }

    /// Separable blur with the binomial kernel [1 4 6 4 1] / 16 (σ ≈ 1 px), applied `passes` times.
    pub fn blurred(&self, passes: usize) -> Field {
        let (w, h) = (self.width, self.height);
        let mut cur = self.data.clone();
        let mut tmp = vec![0f32; w * h];
        let k = [1.0f32, 4.0, 6.0, 4.0, 1.0];
        for _ in 0..passes {
            for y in 0..h {
                for x in 0..w {
                    let mut s = 0.0;
                    for (t, kk) in k.iter().enumerate() {
                        let xx = (x as i64 + t as i64 - 2).clamp(0, w as i64 - 1) as usize;
                        s += kk * cur[y * w + xx];
                    }
                    tmp[y * w + x] = s / 16.0;
                }
            }
            for y in 0..h {
                for x in 0..w {
                    let mut s = 0.0;
                    for (t, kk) in k.iter().enumerate() {
                        let yy = (y as i64 + t as i64 - 2).clamp(0, h as i64 - 1) as usize;
                        s += kk * tmp[yy * w + x];
                    }
                    cur[y * w + x] = s / 16.0;
                }
            }
        }
        Field { width: w, height: h, data: cur }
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
        Field { width: w, height: h, data }
    }
}

/// Exact squared Euclidean distance transform of a 1-D function (Felzenszwalb & Huttenlocher, 2012).
fn edt_1d(f: &[f64], out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let inter = |q: usize, p: usize| ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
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
    let (mut f, mut out, mut v, mut z) = (vec![0f64; n], vec![0f64; n], vec![0usize; n], vec![0f64; n + 1]);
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

/// Signed distance (pixels; negative inside) to the 0.5 level of a soft mask, capped at ±`cap`. Away from the
/// boundary it is the exact distance between pixel centres, minus half a pixel; on the one-pixel band it is
/// refined by the soft value, which carries the sub-pixel position of the edge.
pub fn signed_distance(soft: &[f32], w: usize, h: usize, cap: f32) -> Field {
    let inside: Vec<bool> = soft.iter().map(|&s| s >= 0.5).collect();
    let outside: Vec<bool> = inside.iter().map(|&b| !b).collect();
    let d_in = distance_to(&inside, w, h);
    let d_out = distance_to(&outside, w, h);
    let data = (0..w * h)
        .map(|i| {
            let d = if inside[i] { -(d_out[i] - 0.5) } else { d_in[i] - 0.5 };
            let d = if d.abs() <= 0.5 { 0.5 - soft[i] } else { d };
            d.clamp(-cap, cap)
        })
        .collect();
    Field { width: w, height: h, data }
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
                assert!((d[y * w + x] - e).abs() < 1e-5, "({x},{y}) {} vs {e}", d[y * w + x]);
            }
        }
    }

    #[test]
    fn signed_distance_of_a_half_plane_is_linear() {
        let (w, h) = (12, 5);
        let soft: Vec<f32> = (0..w * h).map(|i| if i % w < 6 { 1.0 } else { 0.0 }).collect();
        let f = signed_distance(&soft, w, h, 10.0);
        // The edge is at x = 6; the field at pixel centre x + 0.5 is (x + 0.5 − 6).
        for x in 0..w {
            let want = x as f32 + 0.5 - 6.0;
            assert!((f.data[2 * w + x] - want).abs() < 1e-5, "x={x}: {} vs {want}", f.data[2 * w + x]);
        }
        assert!((f.sample(6.0, 2.5)).abs() < 1e-5);
        let (_, gx, gy) = f.sample_grad(7.3, 2.5);
        assert!((gx - 1.0).abs() < 1e-5 && gy.abs() < 1e-5);
    }

    #[test]
    fn blur_and_halving_preserve_constants() {
        let f = Field { width: 7, height: 5, data: vec![3.0; 35] };
        assert!(f.blurred(2).data.iter().all(|&v| (v - 3.0).abs() < 1e-6));
        let g = f.halved();
        assert_eq!((g.width, g.height), (4, 3));
        assert!(g.data.iter().all(|&v| (v - 3.0).abs() < 1e-6));
    }
}
