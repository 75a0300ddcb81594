//! Per-channel gray-level thresholding, paper §III.A: the RGB image is resolved into three gray images (R, G, B),
//! each gets one global threshold, and a pixel is object when any usable channel puts it on the object side.
//! Polarity (object darker or brighter than the background) is read off the image border.

use crate::error::{Error, Result};
use crate::imageio::ColorPlanes;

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
pub fn otsu_level(hist: &[u64; 256]) -> (u8, f32) {
    let total: u64 = hist.iter().sum();
    if total == 0 {
        return (127, 0.0);
    }
    let sum: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &h)| i as f64 * h as f64)
        .sum();
    let mean = sum / total as f64;
    let var_t: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &h)| (i as f64 - mean).powi(2) * h as f64)
        .sum::<f64>()
        / total as f64;
    let (mut w0, mut s0) = (0f64, 0f64);
    let (mut best, mut best_k) = (-1f64, 127usize);
    for (k, &h) in hist.iter().enumerate().take(255) {
        w0 += h as f64;
        s0 += k as f64 * h as f64;
        let w1 = total as f64 - w0;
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
        (best / (total as f64 * total as f64) / var_t) as f32
    } else {
        0.0
    };
    (best_k as u8, sep.clamp(0.0, 1.0))
}

/// Bin of a plane value: values are in 0..=255 by construction; anything else saturates into range (NaN → 0).
#[inline(always)]
fn bin(v: f32) -> usize {
    v as u8 as usize
}

/// 256-bin histogram of a plane whose values are in 0..=255.
pub fn histogram(plane: &[f32]) -> [u64; 256] {
    let mut h = [0u64; 256];
    for &v in plane {
        h[bin(v)] += 1;
    }
    h
}

/// The three channels' histograms in one pass: three independent counters per pixel, and two sub-histograms per
/// channel (even and odd pixels), because a flat background hits one bin and a single counter would serialise
/// every increment on the previous one.
pub fn histograms(planes: [&[f32]; 3]) -> [[u64; 256]; 3] {
    let n = planes.iter().map(|p| p.len()).min().unwrap_or(0);
    let [r, g, b] = planes.map(|p| &p[..n]);
    let mut sub = [[0u32; 256]; 6];
    let pairs = n / 2;
    for k in 0..pairs {
        let (i, j) = (2 * k, 2 * k + 1);
        sub[0][bin(r[i])] += 1;
        sub[1][bin(g[i])] += 1;
        sub[2][bin(b[i])] += 1;
        sub[3][bin(r[j])] += 1;
        sub[4][bin(g[j])] += 1;
        sub[5][bin(b[j])] += 1;
    }
    if n % 2 == 1 {
        sub[0][bin(r[n - 1])] += 1;
        sub[1][bin(g[n - 1])] += 1;
        sub[2][bin(b[n - 1])] += 1;
    }
    let mut h = [[0u64; 256]; 3];
    for (c, hc) in h.iter_mut().enumerate() {
        for (i, o) in hc.iter_mut().enumerate() {
            *o = sub[c][i] as u64 + sub[c + 3][i] as u64;
        }
    }
    h
}

/// Indices of the pixels on the image border (top and bottom rows, left and right columns).
pub(crate) fn border_indices(w: usize, h: usize) -> impl Iterator<Item = usize> {
    let top = 0..w;
    let bottom = (h - 1) * w..h * w;
    let sides = (1..h - 1).flat_map(move |y| [y * w, y * w + w - 1]);
    top.chain(bottom).chain(sides)
}

/// A channel is used only when its Otsu separability is at least this share of the best channel's: a channel
/// that is much less bimodal than the best one adds background texture (wood grain, highlights), not object.
pub const SEPARABILITY_SHARE: f32 = 0.85;

/// Chooses each channel's level and polarity. Errors when no channel separates anything from the border.
pub fn channel_levels(planes: &ColorPlanes, mode: Thresholds) -> Result<[ChannelLevel; 3]> {
    let (w, h) = (planes.width, planes.height);
    let n_border = 2 * w + 2 * h - 4;
    let mut out = [ChannelLevel {
        level: 0,
        object_above: false,
        used: false,
        contrast: 0.0,
        separability: 0.0,
    }; 3];
    let hists = histograms(planes.channels.each_ref().map(|p| p.as_slice()));
    for (c, (plane, hist)) in planes.channels.iter().zip(&hists).enumerate() {
        let (level, sep) = match mode {
            Thresholds::Otsu => otsu_level(hist),
            Thresholds::Fixed(l) => (l[c], 1.0),
        };
        let t = level as f32 + 0.5;
        // Polarity: the background is whatever side most of the border is on.
        let above = border_indices(w, h).filter(|&i| plane[i] > t).count();
        let border_above = above * 2 > n_border;
        let object_above = !border_above;
        let border_on_bg = if border_above {
            above
        } else {
            n_border - above
        } as f32
            / n_border as f32;
        // Class means of object and background sides.
        let (mut so, mut no, mut sb, mut nb) = (0f64, 0u64, 0f64, 0u64);
        for (k, &cnt) in hist.iter().enumerate() {
            if ((k as f32) > t) == object_above {
                so += k as f64 * cnt as f64;
                no += cnt;
            } else {
                sb += k as f64 * cnt as f64;
                nb += cnt;
            }
        }
        let contrast = if no > 0 && nb > 0 {
            ((so / no as f64) - (sb / nb as f64)).abs() as f32
        } else {
            0.0
        };
        let used = no > 0 && border_on_bg >= 0.8 && contrast >= 12.0;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imageio::RgbaImage;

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
}
