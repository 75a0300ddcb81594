//! From thresholded channels to a clean object: the paper marks object boundaries by hand to "take out any shadows
//! and noise" (§VI.A); we do it automatically — keep the largest connected component, fill its holes — and return
//! a [`Silhouette`] (binary mask plus an anti-aliased soft mask for sub-pixel work) and its [`EdgeMap`] (Fig. 1b).

use crate::error::{Error, Result};
use crate::imageio::{ColorPlanes, RgbaImage};
use crate::threshold::{binarize_opaque, channel_levels, object_side, ChannelLevel, Thresholds};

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
        let raw = object_side(planes, &levels);
        Self::from_raw(planes, levels, raw)
    }

    /// [`Silhouette::from_planes`] for planes made from an opaque `image` unchanged: the levels and the raw binary
    /// image come from its bytes ([`crate::threshold::binarize`], the same values), which is cheaper than from the
    /// planes; other images take the planes path.
    pub(crate) fn from_image_and_planes(
        image: &RgbaImage,
        planes: &ColorPlanes,
        thresholds: Thresholds,
    ) -> Result<Self> {
        match binarize_opaque(image, thresholds) {
            Some(b) => {
                let b = b?;
                Self::from_raw(planes, b.levels, b.mask.iter().map(|&m| m == 1).collect())
            }
            None => Self::from_planes(planes, thresholds),
        }
    }

    /// The clean-up from the raw binary image (`raw`, made by `levels` from `planes`).
    fn from_raw(planes: &ColorPlanes, levels: [ChannelLevel; 3], raw: Vec<bool>) -> Result<Self> {
        let (w, h) = (planes.width, planes.height);
        let used: Vec<(&ChannelLevel, &[f32])> = levels
            .iter()
            .zip(&planes.channels)
            .filter(|(l, _)| l.used)
            .map(|(l, p)| (l, p.as_slice()))
            .collect();
        // Every stage after labelling works inside the object's box, grown by one pixel.
        let (kept, bbox) = kept_components(&raw, w, h, FRAGMENT_SHARE);
        let grown = bbox.map(|b| grow(b, w, h));
        let mask = match grown {
            Some(g) => fill_holes_in(&kept, w, g),
            None => kept,
        };
        let mut s = Self::build(w, h, mask, Some(levels), bbox)?;
        let Some(grown) = grown else {
            return Ok(s); // unreachable: `build` refuses an empty mask
        };
        // Anti-aliased edge: in the one-pixel band either side of the boundary, the strongest channel vote.
        for_each_band_pixel(&s.mask, w, h, grown, |i| {
            let objectness = used
                .iter()
                .map(|&(l, plane)| l.objectness(plane[i]))
                .fold(f32::NEG_INFINITY, f32::max);
            let v = (0.5 + objectness).clamp(0.0, 1.0);
            // Keep the band consistent with the binary decision (clean-up may have flipped a pixel).
            s.soft[i] = if s.mask[i] { v.max(0.5) } else { v.min(0.5) };
        });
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
        let bbox = bounding_box(&mask, width);
        Self::build(width, height, mask, None, bbox)
    }

    /// A silhouette from a mask whose object pixels all lie in `bbox` (None: there are none).
    fn build(
        width: usize,
        height: usize,
        mask: Vec<bool>,
        levels: Option<[ChannelLevel; 3]>,
        bbox: Option<BBox>,
    ) -> Result<Self> {
        let n = width * height;
        // Area and centroid over the box: the same object pixels, summed in the same (row-major) order.
        let (mut area, mut sx, mut sy) = (0usize, 0f64, 0f64);
        let mut soft = vec![0f32; n];
        if let Some((x0, y0, x1, y1)) = bbox {
            for y in y0..=y1 {
                let row = &mask[y * width + x0..=y * width + x1];
                let out = &mut soft[y * width + x0..=y * width + x1];
                let mut count = 0usize;
                for (x, (&m, o)) in row.iter().zip(out.iter_mut()).enumerate() {
                    if m {
                        sx += (x0 + x) as f64 + 0.5;
                        count += 1;
                        *o = 1.0;
                    }
                }
                area += count;
                if count > 0 {
                    sy += count as f64 * (y as f64 + 0.5);
                }
            }
        }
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
        let m = &self.mask;
        // Outside the frame is background, so object pixels on the frame border are edges.
        let mut edges = m.clone();
        for y in 1..h.saturating_sub(1) {
            let row = y * w;
            let (up, mid, down) = (&m[row - w..row], &m[row..row + w], &m[row + w..row + 2 * w]);
            let out = &mut edges[row + 1..row + w - 1];
            for (x, e) in out.iter_mut().enumerate() {
                let interior = mid[x] & mid[x + 2] & up[x + 1] & down[x + 1];
                *e = mid[x + 1] & !interior;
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
    let mut data = vec![255u8; 4 * m.len()];
    for (px, &b) in data.chunks_exact_mut(4).zip(m) {
        let v = if b { 255 } else { 0 };
        px[..3].copy_from_slice(&[v, v, v]);
    }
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

/// An inclusive pixel box (x0, y0, x1, y1).
type BBox = crate::field::PixelBox;

/// Bounding box of the true pixels of a row-major mask; None when there are none.
fn bounding_box(mask: &[bool], w: usize) -> Option<BBox> {
    crate::field::bounding_box(mask, w, |m| m)
}

/// The box grown by one pixel on every side, clipped to the frame.
fn grow(b: BBox, w: usize, h: usize) -> BBox {
    crate::field::grown(b, 1, w, h)
}

/// Calls `f` with every pixel that has a 4-neighbour on the other side of the mask boundary (both sides of it).
/// Such pixels lie within one pixel of the object, so only `grown` (its box grown by one) is visited.
fn for_each_band_pixel(mask: &[bool], w: usize, h: usize, grown: BBox, mut f: impl FnMut(usize)) {
    let (x0, y0, x1, y1) = grown;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * w + x;
            let m = mask[i];
            let differs = (x > 0 && mask[i - 1] != m)
                || (x + 1 < w && mask[i + 1] != m)
                || (y > 0 && mask[i - w] != m)
                || (y + 1 < h && mask[i + w] != m);
            if differs {
                f(i);
            }
        }
    }
}

/// Keeps only the largest 8-connected component of `mask` (drops specks and stray texture).
pub fn largest_component(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    main_components(mask, w, h, 1.0)
}

/// Keeps the largest 8-connected component and every component at least `share` of its size.
pub fn main_components(mask: &[bool], w: usize, h: usize, share: f64) -> Vec<bool> {
    kept_components(mask, w, h, share).0
}

/// [`main_components`], and the bounding box of what it keeps.
fn kept_components(mask: &[bool], w: usize, h: usize, share: f64) -> (Vec<bool>, Option<BBox>) {
    // Labels live on a grid padded by one pixel, so the flood fill needs no bounds checks: an object pixel not yet
    // labelled holds UNSEEN, background and padding hold 0.
    const UNSEEN: u32 = u32::MAX;
    let pw = w + 2;
    let mut label = vec![0u32; pw * (h + 2)];
    for (y, row) in mask.chunks_exact(w).enumerate() {
        let out = &mut label[(y + 1) * pw + 1..(y + 1) * pw + 1 + w];
        for (o, &m) in out.iter_mut().zip(row) {
            *o = if m { UNSEEN } else { 0 };
        }
    }
    // (offset in the padded grid, dx, dy) of the eight neighbours.
    let pwi = pw as isize;
    let neighbours = [
        (-pwi - 1, -1, -1),
        (-pwi, 0, -1),
        (-pwi + 1, 1, -1),
        (-1, -1, 0),
        (1, 1, 0),
        (pwi - 1, -1, 1),
        (pwi, 0, 1),
        (pwi + 1, 1, 1),
    ];
    // The stack holds the padded index and the padded coordinates (no division per visited pixel).
    let mut stack: Vec<(usize, usize, usize)> = Vec::new();
    let mut sizes = vec![0usize]; // sizes[label]
    let mut boxes: Vec<BBox> = vec![(0, 0, 0, 0)]; // boxes[label], in frame coordinates
    let mut next = 1u32;
    for (y, row) in mask.chunks_exact(w).enumerate() {
        let py = y + 1;
        // Jump over background runs in the byte mask; only object pixels look at their label.
        let mut x = 0;
        while let Some(skip) = row[x..].iter().position(|&m| m) {
            x += skip;
            let px = x + 1;
            x += 1;
            let start = py * pw + px;
            if label[start] != UNSEEN {
                continue;
            }
            let mut size = 0;
            let mut b = (px, py, px, py);
            label[start] = next;
            stack.push((start, px, py));
            while let Some((p, x, y)) = stack.pop() {
                size += 1;
                b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
                for &(d, dx, dy) in &neighbours {
                    // In range: p is an interior cell of the padded grid, so p + d is a cell of it.
                    let j = p.wrapping_add_signed(d);
                    if label[j] == UNSEEN {
                        label[j] = next;
                        stack.push((j, x.wrapping_add_signed(dx), y.wrapping_add_signed(dy)));
                    }
                }
            }
            sizes.push(size);
            boxes.push((b.0 - 1, b.1 - 1, b.2 - 1, b.3 - 1));
            next += 1;
        }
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
    let bbox = boxes
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(b, _)| *b)
        .reduce(|a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3)));
    let mut out = vec![false; w * h];
    if let Some((x0, y0, x1, y1)) = bbox {
        for y in y0..=y1 {
            let labels = &label[(y + 1) * pw + 1 + x0..=(y + 1) * pw + 1 + x1];
            for (o, &l) in out[y * w + x0..=y * w + x1].iter_mut().zip(labels) {
                *o = keep[l as usize];
            }
        }
    }
    (out, bbox)
}

/// Fills holes: background pixels not 4-connected to the frame border become object.
pub fn fill_holes(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    match bounding_box(mask, w) {
        Some(b) => fill_holes_in(mask, w, grow(b, w, h)),
        None => mask.to_vec(),
    }
}

/// [`fill_holes`] given the object's bounding box grown by one pixel (clipped to the frame). Every pixel outside
/// the object's box reaches the frame border in a straight line, so the flood only has to run inside `grown`,
/// from its border.
fn fill_holes_in(mask: &[bool], w: usize, grown: BBox) -> Vec<bool> {
    let (x0, y0, x1, y1) = grown;
    let bw = x1 - x0 + 1;
    let bh = y1 - y0 + 1;
    let mut outside = vec![false; bw * bh];
    let mut stack: Vec<(usize, usize)> = Vec::new();
    let is_bg = |x: usize, y: usize| !mask[(y0 + y) * w + x0 + x];
    let box_border = (0..bw)
        .flat_map(|x| [(x, 0), (x, bh - 1)])
        .chain((1..bh.saturating_sub(1)).flat_map(|y| [(0, y), (bw - 1, y)]));
    for (x, y) in box_border {
        if is_bg(x, y) && !outside[y * bw + x] {
            outside[y * bw + x] = true;
            stack.push((x, y));
        }
    }
    while let Some((x, y)) = stack.pop() {
        let mut visit = |x: usize, y: usize| {
            let j = y * bw + x;
            if !outside[j] && is_bg(x, y) {
                outside[j] = true;
                stack.push((x, y));
            }
        };
        if x > 0 {
            visit(x - 1, y);
        }
        if x + 1 < bw {
            visit(x + 1, y);
        }
        if y > 0 {
            visit(x, y - 1);
        }
        if y + 1 < bh {
            visit(x, y + 1);
        }
    }
    let mut filled = vec![false; mask.len()];
    for y in 0..bh {
        let row = &mut filled[(y0 + y) * w + x0..(y0 + y) * w + x0 + bw];
        for (x, o) in row.iter_mut().enumerate() {
            *o = !outside[y * bw + x];
        }
    }
    filled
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
    fn edge_map_matches_its_definition_on_a_ragged_object() {
        // Touches the left and top borders, has a hole and a one-pixel spur.
        let (w, h, m) = parse(&[
            "####....", "#..##...", "#..###..", "######.#", "..####.#", "...#####", "........",
            "........",
        ]);
        let s = Silhouette::from_mask(w, h, m.clone()).unwrap();
        let at = |x: i64, y: i64| {
            x >= 0 && y >= 0 && x < w as i64 && y < h as i64 && m[y as usize * w + x as usize]
        };
        let want: Vec<bool> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                m[i] && !(at(x - 1, y) && at(x + 1, y) && at(x, y - 1) && at(x, y + 1))
            })
            .collect();
        assert_eq!(s.edge_map().edges(), want.as_slice());
        let rgba = s.edge_map().to_rgba();
        assert_eq!(&rgba.data()[..8], &[255, 255, 255, 255, 255, 255, 255, 255]);
        assert_eq!(&rgba.data()[4 * 9..4 * 10], &[0, 0, 0, 255]);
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
