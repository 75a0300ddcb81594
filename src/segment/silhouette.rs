//! From thresholded channels to a clean object: the paper marks object boundaries by hand to "take out any shadows
//! and noise" (§VI.A); we do it automatically — keep the largest connected component, fill its holes — and return
//! a [`Silhouette`] (binary mask plus an anti-aliased soft mask for sub-pixel work) and its [`EdgeMap`] (Fig. 1b).

use crate::error::{Error, Result};
use crate::image::{ColorPlanes, RgbaImage};
use crate::segment::field::{gap, touches_border, union};
use crate::segment::threshold::{
    binarize_opaque, channel_levels, deviation_levels, object_side, ChannelLevel, Thresholds,
};

/// Smallest object we accept, in pixels of the working frame.
const MIN_OBJECT_PIXELS: usize = 12;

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

    /// The silhouette of flattened planes ([`crate::segment::locate::Background::flatten`]) of a frame cut around an
    /// object found by [`crate::segment::locate`], thresholded per channel ([`deviation_levels`]): the object is the
    /// component with the most pixels near the frame centre (not the largest: a shadow band or a stain cut by the
    /// frame may be larger), plus fragments of at least 12 % of it that overlap `object`, the box where locating
    /// found the object (`radius` pixels about the centre at most): a fragment beyond it is what locating, which saw
    /// the whole frame, left out (a shadow band the cut frame shows apart from the frame border). With `within`,
    /// only the pixels (x, y) it holds can be object: an object found by its outline keeps within it.
    pub fn from_planes_centred(
        planes: &ColorPlanes,
        radius: f64,
        object: BBox,
        within: Option<&dyn Fn(usize, usize) -> bool>,
    ) -> Result<Self> {
        let levels = deviation_levels(planes)?;
        let mut raw = object_side(planes, &levels);
        if let Some(within) = within {
            let w = planes.width;
            for (i, r) in raw.iter_mut().enumerate() {
                *r &= within(i % w, i / w);
            }
        }
        let focus = Focus {
            centre: (0.5 * planes.width as f64, 0.5 * planes.height as f64),
            core: 0.35 * radius,
            object,
        };
        Self::from_raw_focused(planes, levels, raw, Some(focus))
    }

    /// [`Silhouette::from_planes`] for planes made from an opaque `image` unchanged: the levels and the raw binary
    /// image come from its bytes ([`crate::segment::threshold::binarize`], the same values), which is cheaper than from
    /// the planes; other images take the planes path.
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
        Self::from_raw_focused(planes, levels, raw, None)
    }

    fn from_raw_focused(
        planes: &ColorPlanes,
        levels: [ChannelLevel; 3],
        raw: Vec<bool>,
        focus: Option<Focus>,
    ) -> Result<Self> {
        let (w, h) = (planes.width, planes.height);
        let used: Vec<(&ChannelLevel, &[f32])> = levels
            .iter()
            .zip(&planes.channels)
            .filter(|(l, _)| l.used)
            .map(|(l, p)| (l, p.as_slice()))
            .collect();
        // Every stage after labelling works inside the object's box, grown by one pixel.
        let (kept, bbox) = kept_components(&raw, w, h, FRAGMENT_SHARE, focus);
        // On flattened channels, reflections on chrome leave one-pixel cracks and bays in the object: a 3 × 3
        // closing bridges them.
        // (A closing stays inside the object's box, so the box holds.)
        let kept = match (focus, bbox) {
            (Some(_), Some(b)) => closed_in(&kept, w, h, b),
            _ => kept,
        };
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
    let side = crate::image::MIN_SIDE;
    RgbaImage::from_rgba(side, side, vec![0; (side * side * 4) as usize])
        .unwrap_or_else(|_| unreachable!())
}

/// A component at least this share of the largest one is kept as a fragment of the object: an object cut in two
/// by an occluder, or pliers whose thin metal joint falls below the threshold, stays whole; specks are dropped.
const FRAGMENT_SHARE: f64 = 0.12;

/// An inclusive pixel box (x0, y0, x1, y1).
type BBox = crate::segment::field::PixelBox;

/// Bounding box of the true pixels of a row-major mask; None when there are none.
fn bounding_box(mask: &[bool], w: usize) -> Option<BBox> {
    crate::segment::field::bounding_box(mask, w, |m| m)
}

/// The box grown by one pixel on every side, clipped to the frame.
fn grow(b: BBox, w: usize, h: usize) -> BBox {
    crate::segment::field::grown(b, 1, w, h)
}

/// Calls `f` with every pixel that has a 4-neighbour on the other side of the mask boundary (both sides of it).
/// Such pixels lie within one pixel of the object, so only `grown` (its box grown by one) is visited.
fn for_each_band_pixel(mask: &[bool], w: usize, h: usize, grown: BBox, mut f: impl FnMut(usize)) {
    let (x0, y0, x1, y1) = grown;
    for y in y0..=y1 {
        // A missing neighbour (frame edge) stands in as the pixel itself, which never differs; the four tests are
        // combined without short-circuits, so the scan does not branch per neighbour.
        let row = &mask[y * w..(y + 1) * w];
        let up = if y > 0 {
            &mask[(y - 1) * w..y * w]
        } else {
            row
        };
        let down = if y + 1 < h {
            &mask[(y + 1) * w..(y + 2) * w]
        } else {
            row
        };
        for x in x0..=x1 {
            let m = row[x];
            let (l, r) = (row[x.saturating_sub(1)], row[(x + 1).min(w - 1)]);
            if (l != m) | (r != m) | (up[x] != m) | (down[x] != m) {
                f(y * w + x);
            }
        }
    }
}

/// Keeps only the largest 8-connected component of `mask` (drops specks and stray texture).
#[cfg(test)]
fn largest_component(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    main_components(mask, w, h, 1.0)
}

/// Keeps the largest 8-connected component and every component at least `share` of its size.
#[cfg(test)]
fn main_components(mask: &[bool], w: usize, h: usize, share: f64) -> Vec<bool> {
    kept_components(mask, w, h, share, None).0
}

/// Where the object of a frame cut around it lies: the main component is the one with the most pixels within
/// `core` of `centre`; fragments count only when their box overlaps `object`'s.
#[derive(Clone, Copy, Debug)]
struct Focus {
    centre: (f64, f64),
    core: f64,
    object: BBox,
}

/// [`main_components`] (or, with a focus, the main component near its centre and its fragments), and the
/// bounding box of what it keeps.
fn kept_components(
    mask: &[bool],
    w: usize,
    h: usize,
    share: f64,
    focus: Option<Focus>,
) -> (Vec<bool>, Option<BBox>) {
    if w == 0 || h == 0 {
        return (Vec::new(), None);
    }
    let (runs, component) = run_components(mask, w, (0, 0, w - 1, h - 1), true, true);
    // Per component (indexed by its first run): size and box.
    let mut size = vec![0usize; runs.len()];
    let mut boxes: Vec<BBox> = runs.iter().map(|r| (r.x0, r.y, r.x1, r.y)).collect();
    for (r, &c) in runs.iter().zip(&component) {
        size[c] += r.x1 - r.x0 + 1;
        let b = &mut boxes[c];
        *b = (b.0.min(r.x0), b.1.min(r.y), b.2.max(r.x1), b.3.max(r.y));
    }
    // With a focus: pixels of each component within its core.
    let mut near = vec![0usize; runs.len()];
    if let Some(f) = focus {
        // Squared distances: `hypot` is the platform's libm (see `crate::math`); products and sums round alike
        // everywhere.
        let core2 = f.core * f.core;
        for (r, &c) in runs.iter().zip(&component) {
            let dy = r.y as f64 + 0.5 - f.centre.1;
            for x in r.x0..=r.x1 {
                let dx = x as f64 + 0.5 - f.centre.0;
                near[c] += usize::from(dx * dx + dy * dy <= core2);
            }
        }
    }
    let main = match focus {
        // Ties keep the first-found component (components are numbered in raster order of their first pixel).
        None => {
            let largest = size.iter().copied().max().unwrap_or(0);
            size.iter().position(|&s| s == largest && s > 0)
        }
        Some(_) => {
            let most = near.iter().copied().max().unwrap_or(0);
            near.iter().position(|&n| n == most && most > 0)
        }
    };
    let main_size = main.map_or(0, |c| size[c]);
    // A frame cut about an object holds it with room to spare (2.3 radii across): a fragment that reaches the
    // frame's border is the scene cut by the frame (a shadow band, a bench edge), not a part of the object.
    let keep: Vec<bool> = size
        .iter()
        .enumerate()
        .map(|(c, &s)| {
            s > 0
                && (Some(c) == main
                    || (share < 1.0
                        && s as f64 >= share * main_size as f64
                        && focus.is_none_or(|f| {
                            gap(boxes[c], f.object) == 0.0 && !touches_border(boxes[c], w, h)
                        })))
        })
        .collect();
    let bbox = boxes
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(b, _)| *b)
        .reduce(union);
    let mut out = vec![false; w * h];
    for (r, &c) in runs.iter().zip(&component) {
        if keep[c] {
            out[r.y * w + r.x0..=r.y * w + r.x1].fill(true);
        }
    }
    (out, bbox)
}

/// A horizontal run of equal pixels: row `y`, columns `x0..=x1`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Run {
    pub(crate) y: usize,
    pub(crate) x0: usize,
    pub(crate) x1: usize,
}

/// The runs of `value` pixels inside `bbox` of a row-major mask `w` wide, in raster order, and their connected
/// components (8-connected if `eight`, else 4-connected): `component[i]` is the index of the first run of run
/// i's component. Labelling runs instead of pixels (union–find over the runs of consecutive rows) touches each
/// pixel once, in a scan, instead of flooding it from eight neighbours.
pub(crate) fn run_components(
    mask: &[bool],
    w: usize,
    (bx0, by0, bx1, by1): BBox,
    value: bool,
    eight: bool,
) -> (Vec<Run>, Vec<usize>) {
    let mut runs: Vec<Run> = Vec::new();
    // Union–find over run indices; a root is always the smallest index of its set (the larger root is linked
    // under the smaller), so parent[i] ≤ i throughout.
    let mut parent: Vec<usize> = Vec::new();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let slack = usize::from(eight);
    let mut previous = 0..0;
    for y in by0..=by1 {
        let row = &mask[y * w + bx0..=y * w + bx1];
        let start = runs.len();
        let mut x = 0;
        while let Some(skip) = row[x..].iter().position(|&m| m == value) {
            let s = x + skip;
            let len = row[s..]
                .iter()
                .position(|&m| m != value)
                .unwrap_or(row.len() - s);
            parent.push(runs.len());
            runs.push(Run {
                y,
                x0: bx0 + s,
                x1: bx0 + s + len - 1,
            });
            x = s + len;
        }
        // Runs of the row above that touch (overlap, or meet at a corner when 8-connected): both rows are sorted,
        // so one pointer walks the row above once.
        let mut j = previous.start;
        for i in start..runs.len() {
            let r = runs[i];
            while j < previous.end && runs[j].x1 + slack < r.x0 {
                j += 1;
            }
            let mut k = j;
            while k < previous.end && runs[k].x0 <= r.x1 + slack {
                let (a, b) = (root(&mut parent, i), root(&mut parent, k));
                parent[a.max(b)] = a.min(b);
                k += 1;
            }
        }
        previous = start..runs.len();
    }
    // parent[i] ≤ i, so in increasing order every parent already points at its root.
    for i in 0..parent.len() {
        parent[i] = parent[parent[i]];
    }
    (runs, parent)
}

/// [`closed`] of a mask whose object lies in `bbox`: only the box, grown by one pixel, is worked on (the same
/// result: a closing adds pixels only inside the object's box).
fn closed_in(m: &[bool], w: usize, h: usize, bbox: BBox) -> Vec<bool> {
    let (x0, y0, x1, y1) = grow(bbox, w, h);
    let sw = x1 + 1 - x0;
    let sub: Vec<bool> = (y0..=y1)
        .flat_map(|y| m[y * w + x0..=y * w + x1].iter().copied())
        .collect();
    let c = closed(&sub, sw, y1 + 1 - y0);
    let mut out = m.to_vec();
    for (row, y) in c.chunks_exact(sw).zip(y0..=y1) {
        out[y * w + x0..=y * w + x1].copy_from_slice(row);
    }
    out
}

/// Morphological closing by a 3 × 3 square: dilation, then erosion, on the frame grown by one pixel of
/// background, so that the dilation has room and the closing only ever adds pixels.
fn closed(m: &[bool], w: usize, h: usize) -> Vec<bool> {
    let (pw, ph) = (w + 2, h + 2);
    let mut padded = vec![false; pw * ph];
    for (y, row) in m.chunks_exact(w).enumerate() {
        padded[(y + 1) * pw + 1..(y + 1) * pw + 1 + w].copy_from_slice(row);
    }
    // Separable: a 3 × 3 square is a row of three, then a column of three. Dilation ORs the neighbours, erosion
    // ANDs them; past the padded frame is background.
    let rows = |m: &[bool], dilate: bool| -> Vec<bool> {
        let mut out = vec![false; pw * ph];
        for (src, dst) in m.chunks_exact(pw).zip(out.chunks_exact_mut(pw)) {
            for x in 0..pw {
                let left = x > 0 && src[x - 1];
                let right = x + 1 < pw && src[x + 1];
                dst[x] = if dilate {
                    left || src[x] || right
                } else {
                    left && src[x] && right
                };
            }
        }
        out
    };
    let columns = |m: &[bool], dilate: bool| -> Vec<bool> {
        let mut out = vec![false; pw * ph];
        for y in 0..ph {
            for x in 0..pw {
                let i = y * pw + x;
                let up = y > 0 && m[i - pw];
                let down = y + 1 < ph && m[i + pw];
                out[i] = if dilate {
                    up || m[i] || down
                } else {
                    up && m[i] && down
                };
            }
        }
        out
    };
    let dilated = columns(&rows(&padded, true), true);
    let closed = columns(&rows(&dilated, false), false);
    (0..h)
        .flat_map(|y| {
            closed[(y + 1) * pw + 1..(y + 1) * pw + 1 + w]
                .iter()
                .copied()
        })
        .collect()
}

/// Fills holes: background pixels not 4-connected to the frame border become object.
#[cfg(test)]
fn fill_holes(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    match bounding_box(mask, w) {
        Some(b) => fill_holes_in(mask, w, grow(b, w, h)),
        None => mask.to_vec(),
    }
}

/// [`fill_holes`] given the object's bounding box grown by one pixel (clipped to the frame). Every pixel outside
/// the object's box reaches the frame border in a straight line, so the flood only has to run inside `grown`,
/// from its border.
pub(crate) fn fill_holes_in(mask: &[bool], w: usize, grown: BBox) -> Vec<bool> {
    let (x0, y0, x1, y1) = grown;
    let (runs, component) = run_components(mask, w, grown, false, false);
    // A background component that reaches the box's border is outside the object; the rest are holes.
    let mut outside = vec![false; runs.len()];
    for (r, &c) in runs.iter().zip(&component) {
        if r.y == y0 || r.y == y1 || r.x0 == x0 || r.x1 == x1 {
            outside[c] = true;
        }
    }
    let mut filled = vec![false; mask.len()];
    for y in y0..=y1 {
        filled[y * w + x0..=y * w + x1].fill(true);
    }
    for (r, &c) in runs.iter().zip(&component) {
        if outside[c] {
            filled[r.y * w + r.x0..=r.y * w + r.x1].fill(false);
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
        assert!(largest_component(&[], 0, 0).is_empty());
    }

    #[test]
    fn fragments_of_the_object_are_kept_specks_are_not() {
        let (w, h, m) = parse(&["###.##..", "###.##..", "###.....", "###....#"]);
        let (_, _, want) = parse(&["###.##..", "###.##..", "###.....", "###....."]);
        assert_eq!(main_components(&m, w, h, 0.3), want);
    }

    /// Flattened planes of a `w` × `h` cut: deviation 120 in every channel on the rectangles (x0, y0, x1, y1),
    /// ends exclusive, 0 elsewhere.
    fn deviations(w: usize, h: usize, rects: &[(usize, usize, usize, usize)]) -> ColorPlanes {
        let mut dev = vec![0f32; w * h];
        for &(x0, y0, x1, y1) in rects {
            for y in y0..y1 {
                dev[y * w + x0..y * w + x1].fill(120.0);
            }
        }
        ColorPlanes {
            width: w,
            height: h,
            channels: [dev.clone(), dev.clone(), dev],
        }
    }

    #[test]
    fn in_a_frame_cut_about_an_object_what_reaches_its_border_is_not_a_fragment() {
        // Deviations from the background: a 20 × 20 object at the centre of a 64 × 64 cut, a shadow band along the
        // top from side to side, a bench edge along the bottom that stops short of the left side, and a short
        // fragment beside the object; all reach into the object's circle.
        let (w, h) = (64, 64);
        let planes = deviations(
            w,
            h,
            &[
                (22, 22, 42, 42),
                (0, 0, 64, 8),
                (45, 25, 55, 35),
                (6, 58, 64, 62),
            ],
        );
        let s =
            Silhouette::from_planes_centred(&planes, w as f64 / 2.3, (0, 0, w - 1, h - 1), None)
                .expect("segments");
        let at = |x: usize, y: usize| s.mask()[y * w + x];
        assert!(at(32, 32) && at(50, 30), "the object and its fragment");
        assert!((0..w).all(|x| !at(x, 3)), "the band is background");
        assert!((0..w).all(|x| !at(x, 60)), "the bench edge is background");
    }

    #[test]
    fn in_a_frame_cut_about_an_object_a_fragment_beyond_the_located_box_is_not_kept() {
        // A 20 × 20 object, a fragment beside it that locating joined to it (inside the located box), and a piece
        // of a shadow band above it, within the object's circle but outside the box.
        let (w, h) = (64, 64);
        let planes = deviations(
            w,
            h,
            &[(22, 22, 42, 42), (45, 25, 55, 35), (24, 12, 40, 17)],
        );
        let located = (21, 21, 55, 42);
        let s = Silhouette::from_planes_centred(&planes, w as f64 / 2.3, located, None)
            .expect("segments");
        let at = |x: usize, y: usize| s.mask()[y * w + x];
        assert!(
            at(32, 32) && at(50, 30),
            "the object and its joined fragment"
        );
        assert!(!at(32, 14), "the piece of the band is not a fragment");
        // Had locating taken the piece in, it would be kept.
        let s = Silhouette::from_planes_centred(&planes, w as f64 / 2.3, (21, 11, 55, 42), None)
            .expect("segments");
        assert!(s.mask()[14 * w + 32]);
    }

    #[test]
    fn closing_bridges_one_pixel_cracks_and_keeps_the_outline() {
        let (w, h, m) = parse(&[
            "..........",
            ".####.###.",
            ".####.###.",
            ".########.",
            "..........",
        ]);
        let (_, _, want) = parse(&[
            "..........",
            ".########.",
            ".########.",
            ".########.",
            "..........",
        ]);
        assert_eq!(closed(&m, w, h), want);
        // Worked on the object's box alone, the same.
        assert_eq!(closed_in(&m, w, h, bounding_box(&m, w).unwrap()), want);
        // An object with no crack is unchanged, at the frame border too.
        let (w, h, solid) = parse(&["###...", "###...", "......"]);
        assert_eq!(closed(&solid, w, h), solid);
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

/// The run-based component labelling against the plain per-pixel definition, on random masks (proptest, fixed
/// seed).
#[cfg(all(test, not(target_arch = "wasm32")))]
mod properties {
    use super::{fill_holes, main_components};
    use proptest::prelude::*;

    /// Pixel-by-pixel flood fill, the plain definition the run-based labelling must reproduce: the components of
    /// `value` pixels (8- or 4-connected) as lists of pixel indices, in raster order of their first pixel.
    fn flood_components(
        mask: &[bool],
        w: usize,
        h: usize,
        value: bool,
        eight: bool,
    ) -> Vec<Vec<usize>> {
        let mut seen = vec![false; w * h];
        let mut out = Vec::new();
        for start in 0..w * h {
            if mask[start] != value || seen[start] {
                continue;
            }
            let (mut comp, mut stack) = (Vec::new(), vec![start]);
            seen[start] = true;
            while let Some(p) = stack.pop() {
                comp.push(p);
                let (x, y) = ((p % w) as i64, (p / w) as i64);
                for (dx, dy) in [
                    (-1, -1),
                    (0, -1),
                    (1, -1),
                    (-1, 0),
                    (1, 0),
                    (-1, 1),
                    (0, 1),
                    (1, 1),
                ] {
                    if !eight && dx != 0 && dy != 0 {
                        continue;
                    }
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask[j] == value && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
            out.push(comp);
        }
        out
    }

    /// Random masks from sparse specks to nearly full, with enough structure (blobs, rings, diagonals) to exercise
    /// corner-only contacts and holes.
    fn random_mask() -> impl Strategy<Value = (usize, usize, Vec<bool>)> {
        (1usize..30, 1usize..30, 0u32..100).prop_flat_map(|(w, h, density)| {
            proptest::collection::vec(0u32..100, w * h)
                .prop_map(move |v| (w, h, v.into_iter().map(|r| r < density).collect()))
        })
    }

    #[test]
    fn component_clean_up_equals_the_pixel_flood_fill() {
        proptest::test_runner::TestRunner::new_with_rng(
            proptest::test_runner::Config {
                cases: 300,
                ..Default::default()
            },
            proptest::test_runner::TestRng::from_seed(
                proptest::test_runner::RngAlgorithm::ChaCha,
                &[7; 32],
            ),
        )
        .run(&(random_mask(), 0.0f64..1.0), |((w, h, mask), share)| {
            // Largest component and fragments of at least `share` of it (8-connected).
            let comps = flood_components(&mask, w, h, true, true);
            let largest = comps.iter().map(Vec::len).max().unwrap_or(0);
            let first = comps.iter().position(|c| c.len() == largest);
            for share in [1.0, share] {
                let mut want = vec![false; w * h];
                for (k, c) in comps.iter().enumerate() {
                    if Some(k) == first || (share < 1.0 && c.len() as f64 >= share * largest as f64)
                    {
                        c.iter().for_each(|&p| want[p] = true);
                    }
                }
                prop_assert_eq!(main_components(&mask, w, h, share), want);
            }
            // Holes: background not 4-connected to the frame border becomes object.
            let mut filled = vec![true; w * h];
            for c in flood_components(&mask, w, h, false, false) {
                let on_border =
                    |p: usize| p % w == 0 || p % w == w - 1 || p / w == 0 || p / w == h - 1;
                if c.iter().any(|&p| on_border(p)) {
                    c.iter().for_each(|&p| filled[p] = false);
                }
            }
            prop_assert_eq!(fill_holes(&mask, w, h), filled);
            Ok(())
        })
        .expect("property holds");
    }
}
