//! A found copy's shade, part by part, against the reference's: find's check that what fits the outline is the
//! same object, not another tool's edge that happens to lie along it.
//!
//! Each third of the reference's object along its long axis (head, middle, end) has a colour relative to the
//! bench just outside its outline. A copy of the same tool under the same camera has the same relative colour in
//! each third; a handle of another tool lying along the outline, or bench inside it, does not. Dividing by the
//! local background makes the check indifferent to the light's level (a copy in a shadow band or under a lamp).
//! The difference counts the hues too (each ratio's share of their sum), which keep dark colours apart: a red grip
//! and a black bar differ in the ratios by little more than two copies of the grip do.
//!
//! When either image has no colour (a monochrome camera, or a reference taught from a grey photo), the thirds are
//! compared by brightness alone: a colour frame's luma is close to what a monochrome camera records of it.

use crate::image::ColorPlanes;
use crate::search::Genes;
use crate::segment::Silhouette;

/// The reference's sampled pixels (inside its object, and in a thin ring outside it) and each third's colour
/// relative to the ring.
#[derive(Clone, Debug)]
pub(crate) struct Shade {
    pivot: (f64, f64),
    /// Inner samples: offset from the pivot and the third they belong to.
    inner: Vec<(f64, f64, usize)>,
    /// Ring samples: offset from the pivot.
    ring: Vec<(f64, f64)>,
    /// Each third's mean colour over the ring's, per channel.
    relative: [[f64; 3]; PARTS],
    /// Each third's mean luma over the ring's.
    brightness: [f64; PARTS],
    /// Whether the reference image is monochrome.
    monochrome: bool,
}

/// Rec. 601 luma weights: a colour image's grey as the common conversions compute it, close to what a monochrome
/// sensor records.
const LUMA: [f64; 3] = [0.299, 0.587, 0.114];

/// Weight of the hue difference in a third's shade difference. Dark colours differ from each other in the ratios by
/// little: a red grip, relative to a white bench (0.64, 0.17, 0.20), lies 0.44 from a black bar (0.20, 0.18, 0.20)
/// and 0.1–0.3 from a copy of itself, yet the two differ in hue (each ratio's share of their sum) by 0.35 and by
/// under 0.1. The hue does not change in a shadow band either. At 0.5 (with the shade weighed 0.28 in the score,
/// where it was 0.3 without the hue), find's false detections fall from 0.043 to 0.039 a frame on the shared
/// scenes with 95.2 % of the copies found (94.4 % before), and from 0.160 to 0.125 on the unseen tool types'
/// with 75.5 % (75.9 % before; docs/ACCURACY.md).
const HUE_WEIGHT: f64 = 0.5;

/// Parts along the long axis (as find's edge score splits its outline).
const PARTS: usize = 3;
/// Samples are this many pixels apart.
const STRIDE: usize = 2;
/// Inner samples are at least this far (pixels, along rows and columns) inside the outline, so that a pose a
/// pixel off does not sample the bench.
const INSET: i64 = 2;
/// Ring samples are at most this far outside it.
const RING: i64 = 4;

impl Shade {
    /// Samples the reference's object `silhouette` in `planes` (the same size), about `pivot`; `axis` is its long
    /// axis (unit x, y); `monochrome`: whether the reference image has no colour. `None` when the object is too
    /// thin to sample inside, or has no ring.
    pub fn new(
        planes: &ColorPlanes,
        silhouette: &Silhouette,
        pivot: (f64, f64),
        axis: (f32, f32),
        monochrome: bool,
    ) -> Option<Self> {
        let (w, h) = (silhouette.width() as i64, silhouette.height() as i64);
        let on = |x: i64, y: i64| silhouette.get(x, y);
        let mut inner = Vec::new();
        let mut ring = Vec::new();
        for y in (0..h).step_by(STRIDE) {
            for x in (0..w).step_by(STRIDE) {
                let (dx, dy) = (x as f64 + 0.5 - pivot.0, y as f64 + 0.5 - pivot.1);
                if (-INSET..=INSET).all(|d| on(x + d, y) && on(x, y + d)) {
                    inner.push((dx, dy, 0));
                } else if !on(x, y) && (-RING..=RING).any(|d| on(x + d, y) || on(x, y + d)) {
                    ring.push((dx, dy));
                }
            }
        }
        if inner.len() < PARTS || ring.is_empty() {
            return None;
        }
        // Thirds by rank along the axis, so that each holds as many samples.
        let along = |p: &(f64, f64, usize)| p.0 * axis.0 as f64 + p.1 * axis.1 as f64;
        crate::order::sort_by_f64(&mut inner, along);
        let n = inner.len();
        for (i, p) in inner.iter_mut().enumerate() {
            p.2 = i * PARTS / n;
        }
        let mut shade = Shade {
            pivot,
            inner,
            ring,
            relative: [[0.0; 3]; PARTS],
            brightness: [0.0; PARTS],
            monochrome,
        };
        let identity = [0.0, 0.0, 0.0, 0.0];
        (shade.relative, shade.brightness) = shade.relative_colours(planes, &identity)?;
        Some(shade)
    }

    /// The largest difference, over the thirds, between the copy's relative colour in `planes` at pose `g` and
    /// the reference's (Euclidean over the three channels' ratios, plus [`HUE_WEIGHT`] × that of their hues: 0
    /// for the same shade; a copy in a real frame differs by about 0.3, a dark grip where the reference is bright
    /// by 1 or more). When either image is
    /// monochrome (`monochrome`: the scene's `planes` are), by luma: √3 × the difference, as a grey shift of every
    /// channel counts in colour. `None` when the pose puts the samples outside `planes`.
    pub fn mismatch(&self, planes: &ColorPlanes, g: &Genes, monochrome: bool) -> Option<f64> {
        let (copy, brightness) = self.relative_colours(planes, g)?;
        if self.monochrome || monochrome {
            let d = (0..PARTS)
                .map(|p| (brightness[p] - self.brightness[p]).abs())
                .fold(0.0, f64::max);
            return Some(d * 3f64.sqrt());
        }
        Some(
            (0..PARTS)
                .map(|p| {
                    distance(&copy[p], &self.relative[p])
                        + HUE_WEIGHT * distance(&hue(&copy[p]), &hue(&self.relative[p]))
                })
                .fold(0.0, f64::max),
        )
    }

    /// Each third's mean colour over the ring's, per channel and as luma, the samples mapped by pose `g` (turn CCW
    /// on screen, ln scale, shift) into `planes`.
    fn relative_colours(
        &self,
        planes: &ColorPlanes,
        g: &Genes,
    ) -> Option<([[f64; 3]; PARTS], [f64; PARTS])> {
        let (s, c) = crate::math::sin_cos(g[0].to_radians());
        let k = crate::math::exp(g[1]);
        let (a, b) = (c * k, s * k);
        let (tx, ty) = (self.pivot.0 + g[2], self.pivot.1 + g[3]);
        // The pixel a reference offset lands on (nearest), as the fitness maps points.
        let at = |dx: f64, dy: f64| -> Option<usize> {
            let (x, y) = (
                (tx + a * dx + b * dy).floor(),
                (ty - b * dx + a * dy).floor(),
            );
            (x >= 0.0 && y >= 0.0 && (x as usize) < planes.width && (y as usize) < planes.height)
                .then(|| y as usize * planes.width + x as usize)
        };
        let add = |sum: &mut [f64; 3], i: usize| {
            for (ch, s) in sum.iter_mut().enumerate() {
                *s += planes.channels[ch][i] as f64;
            }
        };
        let mut sums = [[0.0f64; 3]; PARTS];
        let mut counts = [0usize; PARTS];
        for &(dx, dy, part) in &self.inner {
            if let Some(i) = at(dx, dy) {
                add(&mut sums[part], i);
                counts[part] += 1;
            }
        }
        let mut ring = [0.0f64; 3];
        let mut ring_count = 0usize;
        for &(dx, dy) in &self.ring {
            if let Some(i) = at(dx, dy) {
                add(&mut ring, i);
                ring_count += 1;
            }
        }
        if ring_count == 0 || counts.contains(&0) {
            return None;
        }
        let mut out = [[0.0; 3]; PARTS];
        for p in 0..PARTS {
            for ch in 0..3 {
                let background = (ring[ch] / ring_count as f64).max(1.0);
                out[p][ch] = sums[p][ch] / counts[p] as f64 / background;
            }
        }
        let luma =
            |sum: &[f64; 3], n: usize| (0..3).map(|ch| LUMA[ch] * sum[ch]).sum::<f64>() / n as f64;
        let background = luma(&ring, ring_count).max(1.0);
        let brightness = std::array::from_fn(|p| luma(&sums[p], counts[p]) / background);
        Some((out, brightness))
    }
}

/// Euclidean distance of two colours (products, not powi: the same bits in wasm).
fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3)
        .map(|c| {
            let d = a[c] - b[c];
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

/// Each channel's share of the colour's sum (an even grey for black).
fn hue(c: &[f64; 3]) -> [f64; 3] {
    let sum = c[0] + c[1] + c[2];
    if sum > 0.0 {
        c.map(|v| v / sum)
    } else {
        [1.0 / 3.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `side`-px square image of background `bench` with a bar from x0 to x1 (rows 12..20) whose left half is
    /// `left` and right half `right`, grey.
    fn bar(side: usize, bench: f32, left: f32, right: f32) -> (ColorPlanes, Silhouette) {
        coloured_bar(side, [bench; 3], [left; 3], [right; 3])
    }

    /// [`bar`] in colour (R, G, B).
    fn coloured_bar(
        side: usize,
        bench: [f32; 3],
        left: [f32; 3],
        right: [f32; 3],
    ) -> (ColorPlanes, Silhouette) {
        let mut mask = vec![false; side * side];
        let mut channels = bench.map(|v| vec![v; side * side]);
        for y in 12..20 {
            for x in 4..side - 4 {
                mask[y * side + x] = true;
                let colour = if x < side / 2 { left } else { right };
                (0..3).for_each(|c| channels[c][y * side + x] = colour[c]);
            }
        }
        let planes = ColorPlanes {
            width: side,
            height: side,
            channels,
        };
        (planes, Silhouette::from_mask(side, side, mask).unwrap())
    }

    /// The Rec. 601 grey of a colour.
    fn grey(c: [f32; 3]) -> f32 {
        0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]
    }

    #[test]
    fn a_monochrome_frame_of_a_coloured_tool_matches_by_brightness_and_a_darker_grip_does_not() {
        // A red grip and a grey blade on a white bench, taught in colour.
        let (bench, red, steel) = ([200.0, 200.0, 190.0], [180.0, 40.0, 30.0], [120.0; 3]);
        let (planes, s) = coloured_bar(40, bench, red, steel);
        let shade = Shade::new(&planes, &s, s.centroid(), (1.0, 0.0), false).unwrap();
        let here = [0.0; 4];
        // The same tool seen by a monochrome camera: every third has the reference's brightness.
        let (mono, _) = bar(40, grey(bench), grey(red), grey(steel));
        assert!(shade.mismatch(&mono, &here, true).unwrap() < 1e-3);
        // Compared colour by colour, the grey frame would look like another tool.
        assert!(shade.mismatch(&mono, &here, false).unwrap() > 0.5);
        // A black grip in the monochrome frame is another tool.
        let (dark, _) = bar(40, grey(bench), 20.0, grey(steel));
        assert!(shade.mismatch(&dark, &here, true).unwrap() > 0.5);
        // A reference taught from a grey photo compares a colour frame by its brightness too.
        let (taught, t) = bar(40, grey(bench), grey(red), grey(steel));
        let shade = Shade::new(&taught, &t, t.centroid(), (1.0, 0.0), true).unwrap();
        assert!(shade.mismatch(&planes, &here, false).unwrap() < 1e-3);
    }

    #[test]
    fn the_same_tool_under_dimmer_light_matches_and_another_grip_does_not() {
        let (planes, s) = bar(40, 200.0, 60.0, 150.0);
        let shade =
            Shade::new(&planes, &s, s.centroid(), (1.0, 0.0), false).expect("a bar samples");
        let here = [0.0; 4];
        assert!(shade.mismatch(&planes, &here, false).unwrap() < 1e-9);
        // Half the light everywhere: the same relative colours.
        let (dim, _) = bar(40, 100.0, 30.0, 75.0);
        assert!(shade.mismatch(&dim, &here, false).unwrap() < 1e-9);
        // The same outline, but one end dark: its third's shade differs.
        let (other, _) = bar(40, 200.0, 60.0, 60.0);
        assert!(shade.mismatch(&other, &here, false).unwrap() > 0.5);
    }

    #[test]
    fn a_black_bar_where_the_grip_is_red_differs_by_its_hue_as_well() {
        // A red grip and a grey blade on a white bench; the same outline with the grip black, and the red grip in
        // a shadow (every channel at 70 %).
        let (bench, red, steel) = ([230.0; 3], [147.0, 39.0, 46.0], [150.0; 3]);
        let (planes, s) = coloured_bar(40, bench, red, steel);
        let shade = Shade::new(&planes, &s, s.centroid(), (1.0, 0.0), false).unwrap();
        let here = [0.0; 4];
        let (black, _) = coloured_bar(40, bench, [46.0, 41.0, 46.0], steel);
        let ratios = distance(
            &[147.0 / 230.0, 39.0 / 230.0, 46.0 / 230.0],
            &[46.0 / 230.0, 41.0 / 230.0, 46.0 / 230.0],
        );
        let mismatch = shade.mismatch(&black, &here, false).unwrap();
        // The ratios alone differ by 0.44, as a copy in a real frame may; the hues, 0.35 apart, add half that.
        assert!((ratios - 0.44).abs() < 0.01, "{ratios}");
        assert!(mismatch > ratios + 0.13, "{mismatch}");
        // A shadow changes the ratios but not the hue.
        let dim = red.map(|v| v * 0.7);
        let (shadow, _) = coloured_bar(40, bench, dim, steel);
        let ratios = distance(
            &red.map(|v| f64::from(v) / 230.0),
            &dim.map(|v| f64::from(v) / 230.0),
        );
        assert!((shade.mismatch(&shadow, &here, false).unwrap() - ratios).abs() < 1e-6);
    }

    #[test]
    fn a_copy_turned_half_a_turn_matches_at_its_pose_and_not_at_the_unturned_one() {
        let (planes, s) = bar(40, 200.0, 60.0, 150.0);
        let shade = Shade::new(&planes, &s, s.centroid(), (1.0, 0.0), false).unwrap();
        // The bar turned by 180° about the centroid is the bar with its halves swapped.
        let (swapped, _) = bar(40, 200.0, 150.0, 60.0);
        assert!(
            shade
                .mismatch(&swapped, &[180.0, 0.0, 0.0, 0.0], false)
                .unwrap()
                < 0.05
        );
        assert!(shade.mismatch(&swapped, &[0.0; 4], false).unwrap() > 0.5);
    }

    #[test]
    fn a_pose_off_the_image_or_a_hairline_is_refused() {
        let (planes, s) = bar(40, 200.0, 60.0, 150.0);
        let shade = Shade::new(&planes, &s, s.centroid(), (1.0, 0.0), false).unwrap();
        assert!(shade
            .mismatch(&planes, &[0.0, 0.0, 500.0, 0.0], false)
            .is_none());
        let mut mask = vec![false; 40 * 40];
        (4..36).for_each(|x| mask[20 * 40 + x] = true);
        let line = Silhouette::from_mask(40, 40, mask).unwrap();
        assert!(Shade::new(&planes, &line, line.centroid(), (1.0, 0.0), false).is_none());
    }
}
