//! Per-channel gray-level thresholding, paper §III.A: the RGB image is resolved into three gray images (R, G, B),
//! each gets one global threshold, and a pixel is object when any usable channel puts it on the object side.
//! Polarity (object darker or brighter than the background) is read off the image border.

use crate::error::{Error, Result};
use crate::image::{border_indices, ColorPlanes, RgbaImage};

/// How the three gray-level thresholds are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Thresholds {
    /// Otsu's level per channel (N. Otsu, "A threshold selection method from gray-level histograms", 1979):
    /// the level maximising the between-class variance of the channel's 256-bin histogram.
    #[default]
    Otsu,
    /// Fixed levels for R, G and B: a value `v` is on the upper side when `v > level`.
    Fixed([u8; 3]),
}

/// The decision taken for one channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelLevel {
    /// The gray level: values `> level` are on the upper side.
    pub level: u8,
    /// True when the object is the upper side (brighter than the background in this channel).
    pub object_above: bool,
    /// Whether this channel separates object from background well enough to be used.
    pub used: bool,
    /// Mean of the background class minus mean of the object class, as a positive number (gray levels).
    pub contrast: f32,
    /// Otsu's separability σ²_between / σ²_total in [0, 1].
    pub separability: f32,
}

impl ChannelLevel {
    /// Signed "objectness" of value `v` in this channel: > 0 on the object side, 0.5 units per half contrast.
    #[inline]
    pub(crate) fn objectness(&self, v: f32) -> f32 {
        let t = self.level as f32 + 0.5;
        let d = if self.object_above { v - t } else { t - v };
        d / self.contrast.max(1.0)
    }
}

/// Otsu's threshold of a 256-bin histogram: returns (level, separability) where class 0 is `bin <= level`.
pub(crate) fn otsu_level(hist: &[u64; 256]) -> (u8, f32) {
    let h = hist.map(|h| h as f64);
    otsu_levels3(&[h, h, h])[0]
}

/// Otsu's levels of three histograms (counts as `f64`, exact below 2^53; in wasm a `u64` → `f64` conversion is a
/// branchy sequence, so the counts are converted once, not in every pass), with each one's separability. The three
/// channels advance together, so that their serial f64 sums overlap instead of each waiting on its own previous
/// addition (those latency chains, not the arithmetic, were the cost). Empty bins are not skipped: they add exact
/// zeros and repeat the previous variance, which never beats it, and an empty class gives NaN, which never wins.
// Bins and channels in lock-step read best with explicit indices.
#[allow(clippy::needless_range_loop)]
fn otsu_levels3(hists: &[[f64; 256]; 3]) -> [(u8, f32); 3] {
    let (mut total, mut sum) = ([0f64; 3], [0f64; 3]);
    for k in 0..256 {
        for c in 0..3 {
            total[c] += hists[c][k];
            sum[c] += k as f64 * hists[c][k];
        }
    }
    let mean: [f64; 3] = std::array::from_fn(|c| sum[c] / total[c]);
    let mut var = [0f64; 3];
    for k in 0..256 {
        for c in 0..3 {
            let d = k as f64 - mean[c];
            var[c] += d * d * hists[c][k];
        }
    }
    let (mut w0, mut s0) = ([0f64; 3], [0f64; 3]);
    let (mut best, mut best_k) = ([-1f64; 3], [127usize; 3]);
    for k in 0..255 {
        for c in 0..3 {
            w0[c] += hists[c][k];
            s0[c] += k as f64 * hists[c][k];
            let w1 = total[c] - w0[c];
            let d = s0[c] / w0[c] - (sum[c] - s0[c]) / w1;
            let between = w0[c] * w1 * d * d;
            if between > best[c] {
                best[c] = between;
                best_k[c] = k;
            }
        }
    }
    std::array::from_fn(|c| {
        if total[c] == 0.0 {
            return (127, 0.0);
        }
        let var_t = var[c] / total[c];
        let sep = if var_t > 0.0 {
            (best[c] / (total[c] * total[c]) / var_t) as f32
        } else {
            0.0
        };
        (best_k[c] as u8, sep.clamp(0.0, 1.0))
    })
}

/// Bin of a plane value: values are in 0..=255 by construction; anything else saturates into range (NaN → 0).
#[inline(always)]
fn bin(v: f32) -> usize {
    v as u8 as usize
}

/// [`bin`] of four values: in wasm in one 128-bit lane group, since its scalar float-to-integer conversion is
/// several instructions (the histograms were 2.9× their native time; 2.6× the whole frame pair's 1.6×).
#[cfg(target_arch = "wasm32")]
#[inline(always)]
fn bins4(v: &[f32]) -> [usize; 4] {
    use crate::lanes::F4;
    let v = F4::new([v[0], v[1], v[2], v[3]]);
    // NaN and negatives to 0 (`0 < NaN` is false), then at most 255: the saturation of `as u8`, then truncation.
    let clamped = F4::splat(255.0).pmin(F4::splat(0.0).pmax(v));
    clamped.grid_index().to_array().map(|i| i as usize)
}

/// [`bin`] of four values (natively the scalar conversion is one instruction and the clamps two).
#[cfg(not(target_arch = "wasm32"))]
#[inline(always)]
fn bins4(v: &[f32]) -> [usize; 4] {
    [bin(v[0]), bin(v[1]), bin(v[2]), bin(v[3])]
}

/// The three channels' histograms in one pass: three independent counters per pixel, and two sub-histograms per
/// channel (even and odd pixels), because a flat background hits one bin and a single counter would serialise
/// every increment on the previous one.
fn histograms(planes: [&[f32]; 3]) -> [[u64; 256]; 3] {
    let n = planes.iter().map(|p| p.len()).min().unwrap_or(0);
    let [r, g, b] = planes.map(|p| &p[..n]);
    let mut sub = [[0u32; 256]; 6];
    // Four pixels' bins at a time in lanes (wasm's scalar float-to-integer conversion is several instructions).
    let quads = n / 4;
    for q in 0..quads {
        let [r4, g4, b4] = [r, g, b].map(|p| bins4(&p[4 * q..4 * q + 4]));
        // Even pixels in the first three tables, odd ones in the other three.
        for lane in 0..4 {
            let t = 3 * (lane % 2);
            sub[t][r4[lane]] += 1;
            sub[t + 1][g4[lane]] += 1;
            sub[t + 2][b4[lane]] += 1;
        }
    }
    for i in 4 * quads..n {
        sub[0][bin(r[i])] += 1;
        sub[1][bin(g[i])] += 1;
        sub[2][bin(b[i])] += 1;
    }
    let mut h = [[0u64; 256]; 3];
    for (c, hc) in h.iter_mut().enumerate() {
        for (i, o) in hc.iter_mut().enumerate() {
            *o = sub[c][i] as u64 + sub[c + 3][i] as u64;
        }
    }
    h
}

/// A channel is used only when its Otsu separability is at least this share of the best channel's: a channel
/// that is much less bimodal than the best one adds background texture (wood grain, highlights), not object.
const SEPARABILITY_SHARE: f32 = 0.85;

/// Chooses each channel's level and polarity. Errors when no channel separates anything from the border.
pub fn channel_levels(planes: &ColorPlanes, mode: Thresholds) -> Result<[ChannelLevel; 3]> {
    let (w, h) = (planes.width, planes.height);
    let hists =
        histograms(planes.channels.each_ref().map(|p| p.as_slice())).map(|h| h.map(|n| n as f64));
    levels_from(&hists, mode, w, h, |levels| {
        [0, 1, 2].map(|c| {
            let (plane, t) = (&planes.channels[c], levels[c] as f32 + 0.5);
            border_indices(w, h).filter(|&i| plane[i] > t).count()
        })
    })
}

/// Levels for flattened channels (absolute deviations from the background, [`crate::segment::locate`]): the object is
/// always above its level, so the polarity is not read off the border, which in a camera frame may be clutter.
pub fn deviation_levels(planes: &ColorPlanes) -> Result<[ChannelLevel; 3]> {
    let hists =
        histograms(planes.channels.each_ref().map(|p| p.as_slice())).map(|h| h.map(|n| n as f64));
    levels_from(
        &hists,
        Thresholds::Otsu,
        planes.width,
        planes.height,
        |_| [0; 3],
    )
}

/// The levels from the three histograms (counts as `f64`, exact below 2^53). `border_above(levels)` counts, per
/// channel, the border pixels above its level (the polarity test), so that planes and raw RGBA bytes share one
/// decision.
fn levels_from(
    hists: &[[f64; 256]; 3],
    mode: Thresholds,
    w: usize,
    h: usize,
    border_above: impl FnOnce([u8; 3]) -> [usize; 3],
) -> Result<[ChannelLevel; 3]> {
    let n_border = 2 * w + 2 * h - 4;
    let chosen = match mode {
        Thresholds::Otsu => otsu_levels3(hists),
        Thresholds::Fixed(l) => l.map(|l| (l, 1.0)),
    };
    let above = border_above(chosen.map(|(level, _)| level));
    let mut out = [ChannelLevel {
        level: 0,
        object_above: false,
        used: false,
        contrast: 0.0,
        separability: 0.0,
    }; 3];
    for (c, hist) in hists.iter().enumerate() {
        let (level, sep) = chosen[c];
        let t = level as f32 + 0.5;
        // Polarity: the background is whatever side most of the border is on.
        let above = above[c];
        let border_above = above * 2 > n_border;
        let object_above = !border_above;
        let border_on_bg = if border_above {
            above
        } else {
            n_border - above
        } as f32
            / n_border as f32;
        // Class means of object and background sides.
        let (mut so, mut no, mut sb, mut nb) = (0f64, 0f64, 0f64, 0f64);
        for (k, &cnt) in hist.iter().enumerate() {
            if ((k as f32) > t) == object_above {
                so += k as f64 * cnt;
                no += cnt;
            } else {
                sb += k as f64 * cnt;
                nb += cnt;
            }
        }
        let contrast = if no > 0.0 && nb > 0.0 {
            ((so / no) - (sb / nb)).abs() as f32
        } else {
            0.0
        };
        let used = no > 0.0 && border_on_bg >= 0.8 && contrast >= 12.0;
        out[c] = ChannelLevel {
            level,
            object_above,
            used,
            contrast,
            separability: sep,
        };
    }
    if matches!(mode, Thresholds::Otsu) {
        // A channel much less bimodal than the best one adds texture, not object (e.g. wood grain under blue light).
        let best = out
            .iter()
            .filter(|l| l.used)
            .map(|l| l.separability)
            .fold(0.0, f32::max);
        for l in out.iter_mut() {
            l.used &= l.separability >= SEPARABILITY_SHARE * best;
        }
    }
    if !out.iter().any(|l| l.used) {
        return Err(Error::NoObject(
            "no colour channel separates an object from the background (is the image blank or all one colour?)".into(),
        ));
    }
    Ok(out)
}

/// The paper's binary image (§III.A): "any used channel puts the pixel on the object side", before any clean-up.
/// `true` = object, row-major.
pub fn object_side(planes: &ColorPlanes, levels: &[ChannelLevel; 3]) -> Vec<bool> {
    let mut raw = vec![false; planes.width * planes.height];
    for (l, plane) in levels.iter().zip(&planes.channels).filter(|(l, _)| l.used) {
        // Objectness > 0 is a plain comparison with the level (the contrast only scales it).
        crate::lanes::mark_beyond(&mut raw, plane, l.level as f32 + 0.5, l.object_above);
    }
    raw
}

/// The paper's thresholding step on its own (§III.A): three gray-level thresholds and the binary image they make,
/// at full size, with no clean-up — what OpenCV's `threshold(…, THRESH_OTSU)` is to its grey image.
#[derive(Clone, Debug, PartialEq)]
pub struct Binarization {
    /// Width in pixels (the image's).
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The decision for R, G and B.
    pub levels: [ChannelLevel; 3],
    /// 1 where some used channel puts the pixel on the object side, 0 elsewhere; row-major.
    pub mask: Vec<u8>,
}

/// Thresholds each channel of `image` (paper §III.A) into one binary image. Opaque images are read straight from
/// their RGBA bytes (a byte `v` is above `level` exactly when the plane value `v` is above `level + 0.5`); images
/// with transparency go through the same matte as [`ColorPlanes::from_rgba`]. Both give the levels of
/// [`channel_levels`] and the raw mask the clean-up of [`crate::Silhouette::from_planes`] starts from.
pub fn binarize(image: &RgbaImage, mode: Thresholds) -> Result<Binarization> {
    if let Some(b) = binarize_opaque(image, mode) {
        return b;
    }
    let planes = ColorPlanes::from_rgba(image);
    let levels = channel_levels(&planes, mode)?;
    let mask = object_side(&planes, &levels)
        .into_iter()
        .map(u8::from)
        .collect();
    Ok(Binarization {
        width: planes.width,
        height: planes.height,
        levels,
        mask,
    })
}

/// [`binarize`] for an opaque image, straight from its bytes; `None` when some pixel is not opaque.
pub(crate) fn binarize_opaque(image: &RgbaImage, mode: Thresholds) -> Option<Result<Binarization>> {
    let data = image.data();
    // Opacity is learnt on the way: the binary image's pass reads every alpha byte anyway. An image with
    // transparency then takes the matte path, and its bytes-path work is wasted; that is the price of not reading
    // the bytes once more for the common, opaque image.
    match binarize_bytes(data, image.width() as usize, image.height() as usize, mode) {
        Ok((b, true)) => Some(Ok(b)),
        Ok((_, false)) => None,
        Err(e) => opaque(data).then_some(Err(e)),
    }
}

/// The bytes path of [`binarize_opaque`], and whether every alpha byte was 255 (if not, the result is void).
fn binarize_bytes(
    data: &[u8],
    w: usize,
    h: usize,
    mode: Thresholds,
) -> Result<(Binarization, bool)> {
    let hists = rgba_histograms(data);
    let levels = levels_from(&hists, mode, w, h, |levels| {
        // The same border pixels as `border_indices`: top and bottom rows, then both ends of the rows between.
        let row = 4 * w;
        let mut above = [0usize; 3];
        let mut count = |px: &[u8]| {
            for (n, (&v, &l)) in above.iter_mut().zip(px.iter().zip(&levels)) {
                *n += usize::from(v > l);
            }
        };
        let (top, bottom) = (&data[..row], &data[(h - 1) * row..]);
        top.chunks_exact(4)
            .chain(bottom.chunks_exact(4))
            .for_each(&mut count);
        for r in data[row..(h - 1) * row].chunks_exact(row) {
            count(&r[..4]);
            count(&r[row - 4..]);
        }
        above
    })?;
    // A byte is on the object side when it is above the level (object above) or at most the level (object
    // below); flipping the byte (255 − v) turns the second test into the first with level 254 − level, and level
    // 255 switches an unused channel off. So each channel is one xor and one comparison, which vectorise.
    let (mut flip, mut over) = ([0u8; 3], [255u8; 3]);
    for (c, l) in levels.iter().enumerate().filter(|(_, l)| l.used) {
        (flip[c], over[c]) = if l.object_above {
            (0, l.level)
        } else {
            // Level 255 never has the object below (no border pixel can be above it), so 254 − level ≥ 0.
            (255, 254 - l.level.min(254))
        };
    }
    let (mask, alpha) = object_bytes(data, flip, over);
    let b = Binarization {
        width: w,
        height: h,
        levels,
        mask,
    };
    Ok((b, alpha == 255))
}

/// The raw binary image of opaque RGBA bytes: 1 where some channel `c` has `(byte ^ flip[c]) > over[c]`, else 0;
/// and the AND of all alpha bytes.
fn object_bytes(data: &[u8], flip: [u8; 3], over: [u8; 3]) -> (Vec<u8>, u8) {
    let mut alpha = 255u8;
    let mut one = |px: &[u8]| {
        alpha &= px[3];
        let side = |c: usize| (px[c] ^ flip[c]) > over[c];
        u8::from(side(0) | side(1) | side(2))
    };
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    {
        let mut mask = Vec::with_capacity(data.len() / 4);
        let mut blocks = data.chunks_exact(64);
        let (flip, over) = simd::pixel_constants(flip, over);
        let mut all = core::arch::wasm32::u8x16_splat(255);
        for b in &mut blocks {
            mask.extend_from_slice(&simd::object_bytes16(b, flip, over, &mut all));
        }
        mask.extend(blocks.remainder().chunks_exact(4).map(&mut one));
        (mask, alpha & simd::alpha_of(all))
    }
    #[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
    {
        let mask = data.chunks_exact(4).map(&mut one).collect();
        (mask, alpha)
    }
}

/// [`object_bytes`] sixteen pixels at a time with wasm SIMD: the compiler vectorised the per-pixel form only two
/// pixels at a time. Integer operations only, so the bytes are those of the per-pixel form.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod simd {
    use core::arch::wasm32::*;

    /// The flip and level bytes repeated for four RGBA pixels; alpha is never flipped and never above 255.
    #[inline(always)]
    pub(super) fn pixel_constants(flip: [u8; 3], over: [u8; 3]) -> (v128, v128) {
        let (f, o) = (flip, over);
        (
            u8x16(
                f[0], f[1], f[2], 0, f[0], f[1], f[2], 0, f[0], f[1], f[2], 0, f[0], f[1], f[2], 0,
            ),
            u8x16(
                o[0], o[1], o[2], 255, o[0], o[1], o[2], 255, o[0], o[1], o[2], 255, o[0], o[1],
                o[2], 255,
            ),
        )
    }

    /// The AND of the alpha bytes of the pixels ANDed into `all`.
    #[inline(always)]
    pub(super) fn alpha_of(all: v128) -> u8 {
        u8x16_extract_lane::<3>(all)
            & u8x16_extract_lane::<7>(all)
            & u8x16_extract_lane::<11>(all)
            & u8x16_extract_lane::<15>(all)
    }

    /// The 0/1 bytes of sixteen RGBA pixels (64 bytes); their bytes are ANDed into `all`.
    #[inline(always)]
    pub(super) fn object_bytes16(b: &[u8], flip: v128, over: v128, all: &mut v128) -> [u8; 16] {
        let mut quad = |k: usize| {
            let q = &b[16 * k..16 * k + 16];
            let px = u8x16(
                q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], q[9], q[10], q[11], q[12],
                q[13], q[14], q[15],
            );
            *all = v128_and(*all, px);
            // A byte per channel that is 0xFF on the object side (alpha never is); OR the three into the
            // pixel's low byte.
            let side = u8x16_gt(v128_xor(px, flip), over);
            v128_or(side, v128_or(u32x4_shr(side, 8), u32x4_shr(side, 16)))
        };
        // The low byte of each of the sixteen pixels, in order, then 0xFF → 1.
        let (a, b) = (
            i8x16_shuffle::<0, 4, 8, 12, 16, 20, 24, 28, 0, 0, 0, 0, 0, 0, 0, 0>(quad(0), quad(1)),
            i8x16_shuffle::<0, 4, 8, 12, 16, 20, 24, 28, 0, 0, 0, 0, 0, 0, 0, 0>(quad(2), quad(3)),
        );
        let r = v128_and(i64x2_shuffle::<0, 2>(a, b), u8x16_splat(1));
        // Two 64-bit lanes out (eight bytes each): extracting sixteen byte lanes did not fold into one store.
        let (lo, hi) = (u64x2_extract_lane::<0>(r), u64x2_extract_lane::<1>(r));
        let mut out = [0u8; 16];
        out[..8].copy_from_slice(&lo.to_le_bytes());
        out[8..].copy_from_slice(&hi.to_le_bytes());
        out
    }
}

/// Whether every alpha byte is 255: an AND over the pixels as 32-bit words (alpha is the top byte), which
/// vectorises, unlike a per-pixel test that stops early.
fn opaque(data: &[u8]) -> bool {
    let all = data.chunks_exact(4).fold(!0u32, |a, px| {
        a & u32::from_le_bytes([px[0], px[1], px[2], px[3]])
    });
    all >> 24 == 255
}

/// The R, G and B histograms of RGBA bytes in one pass. Four sub-histograms per channel (pixels 4k, 4k+1, …),
/// because a flat background hits one bin and a single counter would serialise every increment on the previous one.
fn rgba_histograms(data: &[u8]) -> [[f64; 256]; 3] {
    // A sub-table counts at most a quarter of the pixels (plus the remainder's three): u16 counters while that
    // fits, which halves the tables to zero and to sum.
    if data.len() / 4 <= 4 * usize::from(u16::MAX) - 3 {
        sub_histograms::<u16>(data)
    } else {
        sub_histograms::<u32>(data)
    }
}

/// [`rgba_histograms`] with counters of type `T`, which the caller has checked cannot overflow.
fn sub_histograms<T>(data: &[u8]) -> [[f64; 256]; 3]
where
    T: Copy + Default + std::ops::AddAssign + From<u8> + Into<u32>,
{
    let one = T::from(1u8);
    let mut sub = [[[T::default(); 256]; 4]; 3];
    let mut quads = data.chunks_exact(16);
    for q in &mut quads {
        for k in 0..4 {
            sub[0][k][q[4 * k] as usize] += one;
            sub[1][k][q[4 * k + 1] as usize] += one;
            sub[2][k][q[4 * k + 2] as usize] += one;
        }
    }
    for px in quads.remainder().chunks_exact(4) {
        sub[0][0][px[0] as usize] += one;
        sub[1][0][px[1] as usize] += one;
        sub[2][0][px[2] as usize] += one;
    }
    // The four sub-counts of a bin count disjoint pixels, so their sum is at most the image's pixel count, which
    // `RgbaImage` bounds far below 2^32: summed as u32 (vectorised), then converted once (u32 → f64 is one
    // instruction in wasm, unlike u64 → f64).
    let mut h = [[0f64; 256]; 3];
    for (hc, [a, b, c, d]) in h.iter_mut().zip(&sub) {
        for (i, o) in hc.iter_mut().enumerate() {
            *o = f64::from(a[i].into() + b[i].into() + c[i].into() + d[i].into());
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planes(w: usize, h: usize, f: impl Fn(usize, usize) -> [u8; 3]) -> ColorPlanes {
        let data = (0..w * h)
            .flat_map(|i| {
                let p = f(i % w, i / w);
                [p[0], p[1], p[2], 255]
            })
            .collect();
        ColorPlanes::from_rgba(&RgbaImage::from_rgba(w as u32, h as u32, data).unwrap())
    }

    #[test]
    fn otsu_separates_two_levels() {
        let mut h = [0u64; 256];
        h[40] = 700;
        h[200] = 300;
        let (l, sep) = otsu_level(&h);
        assert!((40..200).contains(&l), "level {l}");
        assert!(sep > 0.99);
    }

    #[test]
    fn polarity_comes_from_the_border() {
        // Dark square on a bright background: the object is below the level in every channel.
        let p = planes(20, 20, |x, y| {
            if (5..15).contains(&x) && (5..15).contains(&y) {
                [30; 3]
            } else {
                [220; 3]
            }
        });
        let l = channel_levels(&p, Thresholds::Otsu).unwrap();
        assert!(l
            .iter()
            .all(|c| c.used && !c.object_above && (30..220).contains(&c.level)));
        // Bright object on dark: polarity flips.
        let p = planes(20, 20, |x, y| {
            if (5..15).contains(&x) && (5..15).contains(&y) {
                [220; 3]
            } else {
                [30; 3]
            }
        });
        assert!(channel_levels(&p, Thresholds::Otsu)
            .unwrap()
            .iter()
            .all(|c| c.object_above));
    }

    #[test]
    fn a_channel_without_contrast_is_not_used() {
        // Object differs from the background in red only.
        let p = planes(20, 20, |x, y| {
            if (5..15).contains(&x) && (5..15).contains(&y) {
                [250, 100, 100]
            } else {
                [20, 100, 100]
            }
        });
        let l = channel_levels(&p, Thresholds::Otsu).unwrap();
        assert!(l[0].used && !l[1].used && !l[2].used);
    }

    #[test]
    fn blank_image_has_no_object() {
        let p = planes(20, 20, |_, _| [255; 3]);
        assert!(matches!(
            channel_levels(&p, Thresholds::Otsu),
            Err(Error::NoObject(_))
        ));
    }

    /// One channel at a time, skipping empty bins: the plain form `otsu_levels3` must reproduce bit for bit.
    fn otsu_level_f64(hist: &[f64; 256]) -> (u8, f32) {
        let total: f64 = hist.iter().sum();
        if total == 0.0 {
            return (127, 0.0);
        }
        let sum: f64 = hist.iter().enumerate().map(|(i, &h)| i as f64 * h).sum();
        let mean = sum / total;
        let var_t: f64 = hist
            .iter()
            .enumerate()
            .map(|(i, &h)| (i as f64 - mean).powi(2) * h)
            .sum::<f64>()
            / total;
        let (mut w0, mut s0) = (0f64, 0f64);
        let (mut best, mut best_k) = (-1f64, 127usize);
        for (k, &h) in hist.iter().enumerate().take(255) {
            if h == 0.0 {
                // Same classes as at k − 1, so the same between-class variance, which cannot beat `best` (≥ it).
                continue;
            }
            w0 += h;
            s0 += k as f64 * h;
            let w1 = total - w0;
            if w0 == 0.0 || w1 == 0.0 {
                continue;
            }
            let d = s0 / w0 - (sum - s0) / w1;
            let between = w0 * w1 * d * d;
            if between > best {
                best = between;
                best_k = k;
            }
        }
        let sep = if var_t > 0.0 {
            (best / (total * total) / var_t) as f32
        } else {
            0.0
        };
        (best_k as u8, sep.clamp(0.0, 1.0))
    }

    #[test]
    fn three_otsu_levels_at_once_equal_one_at_a_time() {
        // Sparse, dense, single-bin, empty and two-spike histograms from a fixed LCG, bit for bit.
        let mut x = 12345u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) as u32
        };
        let mut make = |kind: u32| -> [f64; 256] {
            let mut h = [0f64; 256];
            match kind % 5 {
                0 => h.iter_mut().for_each(|v| *v = f64::from(next() % 50)),
                1 => (0..40).for_each(|_| h[(next() % 256) as usize] += f64::from(next() % 1000)),
                2 => h[(next() % 256) as usize] = 77.0,
                3 => {}
                _ => {
                    h[(next() % 128) as usize] = 500.0;
                    h[128 + (next() % 128) as usize] = 300.0;
                }
            }
            h
        };
        for round in 0..200 {
            let third = round * 7 + 3;
            let hists = [make(round), make(round / 5), make(third)];
            let one = hists.each_ref().map(otsu_level_f64);
            let three = otsu_levels3(&hists);
            for c in 0..3 {
                assert_eq!(three[c].0, one[c].0, "round {round} channel {c}");
                assert_eq!(
                    three[c].1.to_bits(),
                    one[c].1.to_bits(),
                    "round {round} channel {c}"
                );
            }
        }
    }

    #[test]
    fn four_bins_at_once_saturate_as_one_bin_does() {
        let values = [
            f32::NAN,
            -3.0,
            -0.5,
            0.0,
            0.99,
            127.5,
            254.999,
            255.0,
            300.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
        ];
        for v in values.chunks_exact(4) {
            let expected = [0, 1, 2, 3].map(|k| bin(v[k]));
            assert_eq!(bins4(v), expected, "{v:?}");
        }
        assert_eq!(bins4(&values[4..8]), [0, 127, 254, 255]);
    }

    #[test]
    fn histograms_count_exactly_at_the_narrow_counters_limit() {
        // One value everywhere, so a single sub-count per table takes a quarter of the pixels: the largest image
        // on 16-bit counters fills them exactly, the next one takes the 32-bit path.
        let limit = 4 * usize::from(u16::MAX) - 3;
        for n in [limit, limit + 1] {
            let data = [7u8, 9, 11, 255].repeat(n);
            let h = rgba_histograms(&data);
            assert_eq!([h[0][7], h[1][9], h[2][11]], [n as f64; 3], "{n} pixels");
        }
    }

    #[test]
    fn rgba_histograms_count_every_pixel_and_opacity_sees_any_alpha() {
        // 7 pixels: an odd count exercises the remainder.
        let mut data: Vec<u8> = (0..7u8).flat_map(|i| [i, 2 * i, 3 * i, 255]).collect();
        let h = rgba_histograms(&data);
        assert!(opaque(&data));
        for (c, hc) in h.iter().enumerate() {
            assert_eq!(hc.iter().sum::<f64>(), 7.0);
            assert!((0..7).all(|i| hc[(c + 1) * i] == 1.0), "channel {c}");
        }
        data[4 * 6 + 3] = 254;
        assert!(!opaque(&data), "the last pixel's alpha counts");
        data[4 * 6 + 3] = 255;
        data[4 * 3 + 3] = 0;
        assert!(!opaque(&data));
    }

    #[test]
    fn binarize_matches_the_planes_path_with_and_without_transparency() {
        // A dark disc on a bright, slightly graded background.
        let make = |alpha: fn(usize, usize) -> u8| {
            let (w, h) = (31usize, 23usize);
            let data = (0..w * h)
                .flat_map(|i| {
                    let (x, y) = (i % w, i / w);
                    let inside = (x as i32 - 15).pow(2) + (y as i32 - 11).pow(2) < 49;
                    let v = if inside {
                        40 + (x % 5) as u8
                    } else {
                        200 + (y % 7) as u8
                    };
                    [v, v / 2 + 60, 255 - v, alpha(x, y)]
                })
                .collect();
            RgbaImage::from_rgba(w as u32, h as u32, data).unwrap()
        };
        for img in [make(|_, _| 255), make(|x, _| if x < 3 { 0 } else { 255 })] {
            let planes = ColorPlanes::from_rgba(&img);
            let levels = channel_levels(&planes, Thresholds::Otsu).unwrap();
            let b = binarize(&img, Thresholds::Otsu).unwrap();
            assert_eq!(b.levels, levels);
            let raw: Vec<u8> = object_side(&planes, &levels)
                .into_iter()
                .map(u8::from)
                .collect();
            assert_eq!(b.mask, raw);
            assert!((1..200).contains(&b.mask.iter().filter(|&&m| m == 1).count()));
        }
        // White everywhere, the object only in the alpha: the bytes alone separate nothing, yet the image is not
        // opaque, so the matte path must decide (the object, a transparent square, composites to black).
        let (w, h) = (12usize, 10usize);
        let data: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let inside = (3..8).contains(&(i % w)) && (2..7).contains(&(i / w));
                [255, 255, 255, if inside { 0 } else { 255 }]
            })
            .collect();
        let img = RgbaImage::from_rgba(w as u32, h as u32, data).unwrap();
        let b = binarize(&img, Thresholds::Otsu).unwrap();
        assert_eq!(b.mask.iter().filter(|&&m| m == 1).count(), 25);
    }
}
