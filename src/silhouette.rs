//! From thresholded channels to a clean object: the paper marks object boundaries by hand to "take out any shadows
//! and noise" (§VI.A); we do it automatically — keep the largest connected component, fill its holes — and return
//! a [`Silhouette`] (binary mask plus an anti-aliased soft mask for sub-pixel work) and its [`EdgeMap`] (Fig. 1b).

use crate::error::{Error, Result};
use crate::imageio::{ColorPlanes, RgbaImage};
use crate::threshold::{channel_levels, ChannelLevel, Thresholds};

/// Smallest object we accept, in pixels of the working frame.
pub const MIN_OBJECT_PIXELS: usize = 12;

/// A binary object mask with its moments, and a soft (anti-aliased) version of it.
#[derive(Clone, Debug)]
pub struct Silhouette {
    width: usize,
    height: usize,
    mask: Vec<bool>,
    /// 1 inside, 0 outside, fractional on the boundary band, estimated from the channel values.
    soft: Vec<f32>,
    levels: Option<[ChannelLevel; 3]>,
    area: usize,
    centroid: (f64, f64),
}

impl Silhouette {
    /// Thresholds the three channels (paper §III.A) and cleans the result up into one solid object.
    pub fn from_planes(planes: &ColorPlanes, thresholds: Thresholds) -> Result<Self> {
        let levels = channel_levels(planes, thresholds)?;
        let (w, h) = (planes.width, planes.height);
        let n = w * h;
        // Objectness = the strongest vote of any usable channel ("any channel puts it on the object side").
        let mut objectness = vec![f32::NEG_INFINITY; n];
        for (l, plane) in levels.iter().zip(&planes.channels) {
            if l.used {
                for (o, &v) in objectness.iter_mut().zip(plane) {
                    *o = o.max(l.objectness(v));
                }
            }
        }
        let raw: Vec<bool> = objectness.iter().map(|&o| o > 0.0).collect();
        let mask = fill_holes(&main_components(&raw, w, h, FRAGMENT_SHARE), w, h);
        let mut s = Self::build(w, h, mask, Some(levels))?;
        // Anti-aliased edge: in the one-pixel band either side of the boundary, use the channel evidence.
        let band = boundary_band(&s.mask, w, h);
        for (i, _) in band.iter().enumerate().filter(|(_, &b)| b) {
            let v = (0.5 + objectness[i]).clamp(0.0, 1.0);
            // Keep the band consistent with the binary decision (clean-up may have flipped a pixel).
            s.soft[i] = if s.mask[i] { v.max(0.5) } else { v.min(0.5) };
        }
        Ok(s)
    }

    /// A silhouette from a ready-made binary mask (row-major, `true` = object); the soft mask equals the binary one.
    pub fn from_mask(width: usize, height: usize, mask: Vec<bool>) -> Result<Self> {
        if mask.len() != width * height {
            return Err(Error::BadPixels(format!(
                "mask has {} values for {width} x {height}",
                mask.len()
            )));
        }
        Self::build(width, height, mask, None)
    }

    fn build(
        width: usize,
        height: usize,
        mask: Vec<bool>,
        levels: Option<[ChannelLevel; 3]>,
    ) -> Result<Self> {
        let n = width * height;
        let area = mask.iter().filter(|&&m| m).count();
        if area < MIN_OBJECT_PIXELS {
            return Err(Error::NoObject(format!(
                "the largest object has {area} pixels (at least {MIN_OBJECT_PIXELS} are needed at {width} x {height})"
            )));
        }
        if area as f64 > 0.97 * n as f64 {
            return Err(Error::NoObject(
                "the object fills the whole frame: no background left to compare".into(),
            ));
        }
        let (mut sx, mut sy) = (0f64, 0f64);
        for (y, row) in mask.chunks_exact(width).enumerate() {
            let mut count = 0usize;
            for (x, _) in row.iter().enumerate().filter(|(_, &m)| m) {
                sx += x as f64 + 0.5;
                count += 1;
            }
            sy += count as f64 * (y as f64 + 0.5);
        }
        let soft = mask.iter().map(|&m| if m { 1.0 } else { 0.0 }).collect();
        Ok(Silhouette {
            width,
            height,
            mask,
            soft,
            levels,
            area,
            centroid: (sx / area as f64, sy / area as f64),
        })
    }

    /// Width of the frame in pixels.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Height of the frame in pixels.
    pub fn height(&self) -> usize {
        self.height
    }
    /// The binary mask, row-major.
    pub fn mask(&self) -> &[bool] {
        &self.mask
    }
    /// The anti-aliased mask in [0, 1], row-major.
    pub fn soft(&self) -> &[f32] {
        &self.soft
    }
    /// Whether pixel (x, y) is object; outside the frame is background.
    #[inline]
    pub fn get(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.mask[y as usize * self.width + x as usize]
    }
    /// The per-channel levels that produced this silhouette (None for one made from a mask).
    pub fn levels(&self) -> Option<&[ChannelLevel; 3]> {
        self.levels.as_ref()
    }
    /// Number of object pixels.
    pub fn area(&self) -> usize {
        self.area
    }
    /// Centroid in pixel coordinates (pixel centres at i + 0.5).
    pub fn centroid(&self) -> (f64, f64) {
        self.centroid
    }

    /// Central second moments (mu20, mu11, mu02) and third moments (mu30, mu21, mu12, mu03), per pixel.
    pub fn central_moments(&self) -> ([f64; 3], [f64; 4]) {
        let (cx, cy) = self.centroid;
        let (mut m2, mut m3) = ([0f64; 3], [0f64; 4]);
        for (i, _) in self.mask.iter().enumerate().filter(|(_, &m)| m) {
            let x = (i % self.width) as f64 + 0.5 - cx;
            let y = (i / self.width) as f64 + 0.5 - cy;
            m2[0] += x * x;
            m2[1] += x * y;
            m2[2] += y * y;
            m3[0] += x * x * x;
            m3[1] += x * x * y;
            m3[2] += x * y * y;
            m3[3] += y * y * y;
        }
        let a = self.area as f64;
        (m2.map(|v| v / a), m3.map(|v| v / a))
    }

    /// The boundary of the object: object pixels with a 4-neighbour outside it (paper Fig. 1b).
    pub fn edge_map(&self) -> EdgeMap {
        let (w, h) = (self.width, self.height);
        let mut edges = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let (xi, yi) = (x as i64, y as i64);
                edges[y * w + x] = self.mask[y * w + x]
                    && !(self.get(xi - 1, yi)
                        && self.get(xi + 1, yi)
                        && self.get(xi, yi - 1)
                        && self.get(xi, yi + 1));
            }
        }
        EdgeMap {
            width: w,
            height: h,
            edges,
        }
    }

    /// The mask as an RGBA image, object white on black.
    pub fn to_rgba(&self) -> RgbaImage {
        bool_to_rgba(self.width, self.height, &self.mask)
    }
}

/// The object's boundary as a binary image: white edges on black, as in the paper's Fig. 1b.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EdgeMap {
    width: usize,
    height: usize,
    edges: Vec<bool>,
}

impl EdgeMap {
    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }
    /// Row-major edge flags.
    pub fn edges(&self) -> &[bool] {
        &self.edges
    }
    /// Coordinates (x, y) of every edge pixel.
    pub fn points(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.edges
            .iter()
            .enumerate()
            .filter(|(_, &e)| e)
            .map(move |(i, _)| (i % self.width, i / self.width))
    }
    /// White on black RGBA, ready for an `ImageData`.
    pub fn to_rgba(&self) -> RgbaImage {
        bool_to_rgba(self.width, self.height, &self.edges)
    }
}

fn bool_to_rgba(w: usize, h: usize, m: &[bool]) -> RgbaImage {
    let data = m
        .iter()
        .flat_map(|&b| {
            if b {
                [255, 255, 255, 255]
            } else {
                [0, 0, 0, 255]
            }
        })
        .collect();
    // Sizes come from a validated silhouette, so this cannot fail; fall back to an empty frame regardless.
    RgbaImage::from_rgba(w as u32, h as u32, data).unwrap_or_else(|_| empty_rgba())
}

fn empty_rgba() -> RgbaImage {
    let side = crate::imageio::MIN_SIDE;
    RgbaImage::from_rgba(side, side, vec![0; (side * side * 4) as usize])
        .unwrap_or_else(|_| unreachable!())
}

/// A component at least this share of the largest one is kept as a fragment of the object: an object cut in two
/// by an occluder, or pliers whose thin metal joint falls below the threshold, stays whole; specks are dropped.
pub const FRAGMENT_SHARE: f64 = 0.12;

/// Pixels with a 4-neighbour on the other side of the mask boundary (both sides of it).
fn boundary_band(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut band = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if x + 1 < w && mask[i + 1] != mask[i] {
                band[i] = true;
                band[i + 1] = true;
            }
            if y + 1 < h && mask[i + w] != mask[i] {
                band[i] = true;
                band[i + w] = true;
            }
        }
    }
    band
}

/// Keeps only the largest 8-connected component of `mask` (drops specks and stray texture).
pub fn largest_component(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    main_components(mask, w, h, 1.0)
}

/// Keeps the largest 8-connected component and every component at least `share` of its size.
pub fn main_components(mask: &[bool], w: usize, h: usize, share: f64) -> Vec<bool> {
    let mut label = vec![0u32; w * h];
    // The stack holds coordinates, not indices: no division per visited pixel.
    let mut stack: Vec<(i64, i64)> = Vec::new();
    let mut sizes = vec![0usize]; // sizes[label]
    let mut next = 1u32;
    for start in 0..w * h {
        if !mask[start] || label[start] != 0 {
            continue;
        }
        let mut size = 0;
        label[start] = next;
        stack.push(((start % w) as i64, (start / w) as i64));
        while let Some((x, y)) = stack.pop() {
            size += 1;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask[j] && label[j] == 0 {
                        label[j] = next;
                        stack.push((nx, ny));
                    }
                }
            }
        }
        sizes.push(size);
        next += 1;
    }
    let largest = sizes.iter().copied().max().unwrap_or(0);
    // Ties in size keep the first-found component only when share = 1, as "the single largest".
    let first_largest = sizes.iter().position(|&s| s == largest).unwrap_or(0);
    let keep: Vec<bool> = sizes
        .iter()
        .enumerate()
        .map(|(l, &s)| {
            l != 0 && (l == first_largest || (share < 1.0 && s as f64 >= share * largest as f64))
        })
        .collect();
    label.iter().map(|&l| keep[l as usize]).collect()
}

/// Fills holes: background pixels not 4-connected to the frame border become object.
pub fn fill_holes(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut outside = vec![false; w * h];
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for i in crate::threshold::border_indices(w, h).filter(|&i| !mask[i]) {
        outside[i] = true;
        stack.push((i % w, i / w));
    }
    while let Some((x, y)) = stack.pop() {
        let mut visit = |x: usize, y: usize| {
            let j = y * w + x;
            if !mask[j] && !outside[j] {
                outside[j] = true;
                stack.push((x, y));
            }
        };
        if x > 0 {
            visit(x - 1, y);
        }
        if x + 1 < w {
            visit(x + 1, y);
        }
        if y > 0 {
            visit(x, y - 1);
        }
        if y + 1 < h {
            visit(x, y + 1);
        }
    }
    outside.iter().map(|&o| !o).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(rows: &[&str]) -> (usize, usize, Vec<bool>) {
        let w = rows[0].len();
        (
            w,
            rows.len(),
            rows.iter()
                .flat_map(|r| r.chars().map(|c| c == '#'))
                .collect(),
        )
    }

    #[test]
    fn largest_component_drops_specks() {
        let (w, h, m) = parse(&[
            "#.......", "........", "..###...", "..###...", "..###...", "......#.",
        ]);
        let (_, _, want) = parse(&[
            "........", "........", "..###...", "..###...", "..###...", "........",
        ]);
        assert_eq!(largest_component(&m, w, h), want);
    }

    #[test]
    fn fragments_of_the_object_are_kept_specks_are_not() {
        let (w, h, m) = parse(&["###.##..", "###.##..", "###.....", "###....#"]);
        let (_, _, want) = parse(&["###.##..", "###.##..", "###.....", "###....."]);
        assert_eq!(main_components(&m, w, h, 0.3), want);
    }

    #[test]
    fn holes_are_filled_but_open_bays_are_not() {
        let (w, h, m) = parse(&[
            "........", ".#####..", ".#...#..", ".#...#..", ".#####..", ".#...#..", "........",
        ]);
        let (_, _, want) = parse(&[
            "........", ".#####..", ".#####..", ".#####..", ".#####..", ".#...#..", "........",
        ]);
        assert_eq!(fill_holes(&m, w, h), want);
    }

    #[test]
    fn edge_map_is_the_boundary_and_moments_are_right() {
        let (w, h, m) = parse(&["......", ".####.", ".####.", ".####.", ".####.", "......"]);
        let s = Silhouette::from_mask(w, h, m).unwrap();
        assert_eq!(s.area(), 16);
        assert_eq!(s.centroid(), (3.0, 3.0));
        assert_eq!(s.edge_map().points().count(), 12);
        let (m2, m3) = s.central_moments();
        assert!((m2[0] - 1.25).abs() < 1e-12 && m2[1].abs() < 1e-12);
        assert!(m3.iter().all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn tiny_or_frame_filling_objects_are_refused() {
        let (w, h, m) = parse(&["......", "..#...", "......"]);
        assert!(matches!(
            Silhouette::from_mask(w, h, m),
            Err(Error::NoObject(_))
        ));
        assert!(matches!(
            Silhouette::from_mask(10, 10, vec![true; 100]),
            Err(Error::NoObject(_))
        ));
    }
}
