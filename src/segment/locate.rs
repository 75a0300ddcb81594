//! Finding the object in a real camera frame before the paper's pipeline runs on it.
//!
//! The paper's frame (§VI.B) holds one object on a plain background, so one global gray level per channel
//! (§III.A) separates it. A camera frame over a workbench has a shadow band, vignetting, stains and clutter at the
//! border, and the object may be a small part of it. Four steps make the paper's thresholding hold there:
//!
//! 1. **Flattening**: the background is estimated per channel by a median at a scale larger than the object
//!    ([`Background`]); each channel becomes its absolute deviation from it, so uneven light drops out and an
//!    object darker *or* brighter than the bench (a black handle, a chrome shaft) stands out the same way.
//! 2. **The paper's thresholds on the flattened channels**: one Otsu level per channel, OR-combined, as in §III.A.
//! 3. **Choosing the object among the candidate regions** by the image edges along its boundary (a shadow or a
//!    stain has a soft or weak boundary, a tool a sharp one) times the root of its size, so that a large soft shadow
//!    band loses to a smaller sharp tool; regions touching the frame border (clutter cut by the frame) are
//!    discounted. Parts of the tool that threshold apart (a hammer's head and handle, joined by a chrome shaft the
//!    colour of the bench) are joined to the best region when they are near it, sharp and not specks; a fragment
//!    far softer than the region's main one (the residue of a shadow's edge touching a handle) is left out of it.
//! 4. **Outlines**: a chrome tool as pale as the bench deviates from it less than a dark stain does, so the
//!    flattened levels may find only the stain. The image's strong edges (its gradient magnitude above their
//!    Otsu level) outline such a tool whole: the best filled outline, joined by its other parts' outlines as
//!    regions are, replaces the chosen region when that region does not lie along it (a stain in the box of a
//!    diagonal wrench does not) and it scores higher, and the object's silhouette then keeps within that outline
//!    ([`Outline`]), so that a shadow fused to it is left out.
//!
//! The global (unflattened) thresholds are kept whenever they find the same object: a studio photo segments as it
//! always did. When the frame's border is one even colour and their object keeps clear of it, the flattening is not
//! even tried: it would find the same object, at a third of the cost of locating. [`locate`] returns where the object
//! is ([`Located`]), so that the working frame can be cut around it and resolution follows the object rather than
//! the frame.

use crate::error::{Error, Result};
use crate::image::{ColorPlanes, ImageView};
use crate::segment::field::{gap, grown, touches_border, union};
use crate::segment::silhouette::{fill_holes_in, run_components, Silhouette};
use crate::segment::threshold::{deviation_levels, object_side, otsu_level, Thresholds};
use std::sync::{Arc, Mutex};

/// Longest side at which an image is searched for its object.
const LOCATE_SIZE: usize = 256;
/// Longest side of the background grid; the median window below spans about a third of it, so an object up to
/// roughly a sixth of the frame across leaves the background estimate untouched.
const BACKGROUND_GRID: usize = 16;
/// Radius of the background median in grid cells (a 5 × 5 window).
const BACKGROUND_RADIUS: usize = 2;
/// A region touching the frame border scores this share of its plain score.
const BORDER_DISCOUNT: f64 = 0.1;
/// Regions smaller than this many pixels at [`LOCATE_SIZE`] are specks, never the object.
const MIN_REGION: usize = 12;
/// The global thresholds are trusted when their object's box overlaps the flattened one's by at least this IoU.
const AGREEMENT_IOU: f64 = 0.5;

/// The global thresholds' object is kept when it scores at least this share of the best flattened region: on a
/// clean background the two score alike (a partial region of a thin object can edge ahead), while a shadow band or
/// stain the global thresholds pick up in a camera frame scores a few per cent of the tool.
const GLOBAL_PREFERENCE: f64 = 0.5;

/// A per-channel background estimate on a coarse grid, sampled bilinearly in the input image's pixels.
#[derive(Clone, Debug)]
pub struct Background {
    grid: ColorPlanes,
    /// Input pixels per grid cell, x and y.
    cell: (f64, f64),
}

impl Background {
    /// Median of each channel over a window about a third of the frame, on a grid of area averages of `planes`
    /// (the image, or a smaller copy of it: positions are in the pixels of an image `size` = (width, height)).
    pub fn estimate(planes: &ColorPlanes, size: (usize, usize)) -> Self {
        let small = planes.resized_to_fit(BACKGROUND_GRID);
        let (w, h) = (small.width, small.height);
        let mut window = Vec::with_capacity((2 * BACKGROUND_RADIUS + 1).pow(2));
        let channels = small.channels.each_ref().map(|plane| {
            let mut out = vec![0f32; w * h];
            for y in 0..h {
                let (y0, y1) = (
                    y.saturating_sub(BACKGROUND_RADIUS),
                    (y + BACKGROUND_RADIUS).min(h - 1),
                );
                for x in 0..w {
                    let (x0, x1) = (
                        x.saturating_sub(BACKGROUND_RADIUS),
                        (x + BACKGROUND_RADIUS).min(w - 1),
                    );
                    window.clear();
                    for yy in y0..=y1 {
                        window.extend_from_slice(&plane[yy * w + x0..=yy * w + x1]);
                    }
                    let mid = window.len() / 2;
                    out[y * w + x] = *window.select_nth_unstable_by(mid, f32::total_cmp).1;
                }
            }
            out
        });
        Background {
            cell: (size.0 as f64 / w as f64, size.1 as f64 / h as f64),
            grid: ColorPlanes {
                width: w,
                height: h,
                channels,
            },
        }
    }

    /// Channel `c` of the background at input position (x, y) (pixel centres at i + 0.5), bilinear, clamped.
    pub fn sample(&self, c: usize, x: f64, y: f64) -> f32 {
        let (w, h) = (self.grid.width, self.grid.height);
        let gx = (x / self.cell.0 - 0.5).clamp(0.0, (w - 1) as f64);
        let gy = (y / self.cell.1 - 0.5).clamp(0.0, (h - 1) as f64);
        let (ix, iy) = (
            (gx as usize).min(w.saturating_sub(2)),
            (gy as usize).min(h.saturating_sub(2)),
        );
        let (ax, ay) = ((gx - ix as f64) as f32, (gy - iy as f64) as f32);
        let p = &self.grid.channels[c];
        let at = |x: usize, y: usize| p[y.min(h - 1) * w + x.min(w - 1)];
        let top = at(ix, iy) + ax * (at(ix + 1, iy) - at(ix, iy));
        let bottom = at(ix, iy + 1) + ax * (at(ix + 1, iy + 1) - at(ix, iy + 1));
        top + ay * (bottom - top)
    }

    /// The flattened planes of `region`, whose pixel (i, j) covers input pixels from `origin + (i, j) · step` on:
    /// each channel's absolute deviation from the background.
    pub fn flatten(
        &self,
        region: &ColorPlanes,
        origin: (f64, f64),
        step: (f64, f64),
    ) -> ColorPlanes {
        let (w, h) = (region.width, region.height);
        let (gw, gh) = (self.grid.width, self.grid.height);
        // The bilinear taps of each column and row, found once.
        let taps = |n: usize, o: f64, st: f64, cell: f64, g: usize| -> Vec<(usize, usize, f32)> {
            (0..n)
                .map(|i| {
                    let t = ((o + (i as f64 + 0.5) * st) / cell - 0.5).clamp(0.0, (g - 1) as f64);
                    let i0 = t as usize;
                    let i1 = (i0 + 1).min(g - 1);
                    (i0, i1, (t - i0 as f64) as f32)
                })
                .collect()
        };
        let cols = taps(w, origin.0, step.0, self.cell.0, gw);
        let rows = taps(h, origin.1, step.1, self.cell.1, gh);
        // Columns come in runs between the same two grid columns: within a run the background is a line in the
        // fraction, which vectorises.
        let fractions: Vec<f32> = cols.iter().map(|c| c.2).collect();
        let mut runs: Vec<(usize, usize, usize, usize)> = Vec::new();
        for (x, &(c0, c1, _)) in cols.iter().enumerate() {
            match runs.last_mut() {
                Some(r) if (r.2, r.3) == (c0, c1) => r.1 = x + 1,
                _ => runs.push((x, x + 1, c0, c1)),
            }
        }
        let channels = [0, 1, 2].map(|c| {
            let grid = &self.grid.channels[c];
            let plane = &region.channels[c];
            // The runs cover each row in order, so the output is made by extension (no need to zero it first).
            let mut out = Vec::with_capacity(w * h);
            let mut line = vec![0f32; gw];
            for (y, &(r0, r1, ay)) in rows.iter().enumerate() {
                for (gx, l) in line.iter_mut().enumerate() {
                    let (top, bottom) = (grid[r0 * gw + gx], grid[r1 * gw + gx]);
                    *l = top + ay * (bottom - top);
                }
                let src = &plane[y * w..(y + 1) * w];
                for &(x0, x1, c0, c1) in &runs {
                    let (base, slope) = (line[c0], line[c1] - line[c0]);
                    let run = src[x0..x1].iter().zip(&fractions[x0..x1]);
                    out.extend(run.map(|(&v, &ax)| (v - (base + ax * slope)).abs()));
                }
            }
            out
        });
        ColorPlanes {
            width: w,
            height: h,
            channels,
        }
    }
}

/// Where an image's object is, in the image's own pixels.
#[derive(Clone, Debug)]
pub struct Located {
    /// Centroid (x, y).
    pub centroid: (f64, f64),
    /// Bounding box: x0, y0, x1, y1 (exclusive ends).
    pub bbox: (f64, f64, f64, f64),
    /// Largest distance of an object pixel from the centroid: a square of side 2 × radius about the centroid holds
    /// the object at any turn.
    pub radius: f64,
    /// Area in input pixels.
    pub area: f64,
    /// The background the object was found against, when the flattened channels found it (None: the global
    /// thresholds did, as in the paper).
    pub background: Option<Background>,
    /// The global thresholds' silhouette when it was kept and made from the image at its own size: the same one
    /// a segmentation of the whole image would make again.
    pub silhouette: Option<Silhouette>,
    /// The view's planes when it was located at its own size: the same ones `ImageView::to_planes` would make.
    pub planes: Option<ColorPlanes>,
    /// When the object was found by its outline (`edge_regions`): that outline, filled, which its silhouette
    /// keeps within.
    pub outline: Option<Arc<Outline>>,
}

/// A filled outline on the grid the object was located on: the pixels an object found by its edges may cover.
#[derive(Debug)]
pub struct Outline {
    mask: Vec<bool>,
    width: usize,
    height: usize,
    /// Input pixels per grid pixel, x and y.
    step: (f64, f64),
}

/// Grid pixels an outline is grown by: the silhouette's own edge lies just outside the strongest gradient.
const OUTLINE_MARGIN: usize = 2;

impl Outline {
    /// The outline of `pixels` (of a `w` × `h` grid of `step` input pixels), grown by [`OUTLINE_MARGIN`].
    fn of(pixels: &[usize], w: usize, h: usize, step: (f64, f64)) -> Self {
        let mut mask = vec![false; w * h];
        pixels.iter().for_each(|&i| mask[i] = true);
        for _ in 0..OUTLINE_MARGIN {
            mask = dilated(&mask, w, h);
        }
        Outline {
            mask,
            width: w,
            height: h,
            step,
        }
    }

    /// Whether most of `pixels` (indices of its grid) lie within the outline: a region found otherwise is then the
    /// same object. (An outline that does not close is its wall alone, which a filled region lies along.)
    fn holds_most(&self, pixels: &[usize]) -> bool {
        2 * pixels.iter().filter(|&&i| self.mask[i]).count() > pixels.len()
    }

    /// Whether input position (x, y) lies within the outline.
    pub fn holds(&self, x: f64, y: f64) -> bool {
        let (i, j) = (x / self.step.0, y / self.step.1);
        i >= 0.0
            && j >= 0.0
            && (i as usize) < self.width
            && (j as usize) < self.height
            && self.mask[j as usize * self.width + i as usize]
    }
}

/// A candidate region of the flattened binary image.
struct Region {
    score: f64,
    bbox: (usize, usize, usize, usize),
    pixels: Vec<usize>,
}

/// Finds the object of `planes` (see the module documentation). Errors when neither the global nor the flattened
/// thresholds find one; the message says what was tried.
pub fn locate(view: &ImageView, thresholds: Thresholds) -> Result<Located> {
    let coarse = view
        .block_shrunk_to_fit(LOCATE_SIZE)
        .unwrap_or_else(|| view.resized_to_fit(LOCATE_SIZE));
    let step = (
        view.width() as f64 / coarse.width as f64,
        view.height() as f64 / coarse.height as f64,
    );
    let mut at = locate_in(&coarse, step, (view.width(), view.height()), thresholds)?;
    if step == (1.0, 1.0) {
        at.planes = Some(coarse);
    }
    Ok(at)
}

/// [`locate`] on `coarse`, the view's copy at [`LOCATE_SIZE`] (`step` view pixels per pixel; the view is `size`).
fn locate_in(
    coarse: &ColorPlanes,
    step: (f64, f64),
    size: (usize, usize),
    thresholds: Thresholds,
) -> Result<Located> {
    let global = Silhouette::from_planes(coarse, thresholds).and_then(|g| {
        match crate::segment::field::bounding_box(g.mask(), coarse.width, |m| m) {
            // A band from one side to the other that does not fill the frame (an object may touch all four sides).
            Some(b) if !spans_frame(b, coarse.width, coarse.height) || fills_frame(b, coarse.width, coarse.height) => {
                Ok(g)
            }
            _ => Err(Error::NoObject(
                "the one region the gray levels find spans the whole frame (a band or an edge of the scene)".into(),
            )),
        }
    });
    if let Thresholds::Fixed(_) = thresholds {
        // Fixed levels are gray values of the image itself: they mean nothing on flattened channels.
        return global.map(|s| with_global(from_mask(s.mask(), coarse.width, step, None), s, step));
    }
    // A plain, evenly lit background (a studio photo, the paper's frame) has nothing for the flattening to take
    // out: the paper's thresholds stand as they are, when their object keeps clear of the frame border.
    if let Ok(g) = &global {
        let clear = crate::segment::field::bounding_box(g.mask(), coarse.width, |m| m)
            .is_some_and(|b| !touches_border(b, coarse.width, coarse.height));
        if clear && plain_border(coarse) {
            let at = from_mask(g.mask(), coarse.width, step, None);
            return global.map(|g| with_global(at, g, step));
        }
    }
    let background = Background::estimate(coarse, size);
    let flat = background.flatten(coarse, (0.0, 0.0), step);
    let edges = gradient_magnitude(coarse);
    let region = best_region(&flat, &edges);
    match (global, region) {
        (Ok(g), Some(r)) => {
            let gb = crate::segment::field::bounding_box(g.mask(), coarse.width, |m| m);
            let pixels: Vec<usize> = (0..g.mask().len()).filter(|&i| g.mask()[i]).collect();
            let global = scored(pixels, g.mask(), &edges, coarse.width, coarse.height);
            // The paper's thresholds stand when they find the same object, or an object nearly as clear.
            if gb.is_some_and(|gb| box_iou(gb, r.bbox) >= AGREEMENT_IOU)
                || global.score >= GLOBAL_PREFERENCE * r.score
            {
                Ok(with_global(
                    from_pixels(&global.pixels, coarse.width, step, None),
                    g,
                    step,
                ))
            } else {
                Ok(located_region(r, &edges, (coarse.width, coarse.height), step, background))
            }
        }
        (Ok(g), None) => Ok(with_global(
            from_mask(g.mask(), coarse.width, step, None),
            g,
            step,
        )),
        (Err(_), Some(r)) => Ok(located_region(r, &edges, (coarse.width, coarse.height), step, background)),
        (Err(e), None) => Err(Error::NoObject(format!(
            "tried one gray level per colour channel on the whole image ({}) and on the image with its uneven \
             light flattened (no region with sharp edges stands out): set a region of interest around the \
             object, or give fixed thresholds",
            match e {
                Error::NoObject(m) => m,
                other => other.to_string(),
            }
        ))),
    }
}

/// The best-scoring region of the flattened binary image (module documentation, step 3) with the parts of the
/// same tool beside it ([`joined_parts`]); `edges` is the image's gradient magnitude.
fn best_region(flat: &ColorPlanes, edges: &[f32]) -> Option<Region> {
    let (w, h) = (flat.width, flat.height);
    joined_parts(scored_regions(flat, edges), w, h, PART_REACH)
}

/// The location of the best flattened `region`, or of the best region outlined by the image's strong edges
/// ([`edge_regions`]) with its parts ([`joined_parts`]) when `region` does not lie along it
/// ([`Outline::holds_most`]) and it
/// scores higher: a chrome tool as pale as the bench deviates from it less than a dark stain, so the flattened
/// levels miss it, but its outline is long and sharp. `background`: what the flattened channels were found
/// against.
fn located_region(
    region: Region,
    edges: &[f32],
    (w, h): (usize, usize),
    step: (f64, f64),
    background: Background,
) -> Located {
    // An outline's parts are joined only when their boxes meet (a diagonal wrench's head and shaft, whose outlines
    // part at a reflection): the silhouette keeps within the outline, and the gap between parts further apart
    // would cut it.
    let outlined = joined_parts(
        edge_regions(edges, w, h, PART_SHARE * region.score),
        w,
        h,
        0.0,
    );
    if let Some(o) = outlined.filter(|o| o.score > region.score) {
        let outline = Outline::of(&o.pixels, w, h, step);
        if !outline.holds_most(&region.pixels) {
            let mut at = from_pixels(&o.pixels, w, step, Some(background));
            at.outline = Some(Arc::new(outline));
            return at;
        }
    }
    from_pixels(&region.pixels, w, step, Some(background))
}

/// Regions outlined by the strong edges of a `w` × `h` image (`edges`, its gradient magnitude): the pixels above
/// the magnitudes' Otsu level, joined across a one-pixel gap, each connected outline filled. Outlines at the
/// frame border (clutter) or across the frame are left out, as are specks. Scored as the flattened regions are,
/// the sharpness being the mean magnitude of the outline's own strong pixels; only those that can score above
/// `beat` (filling their whole box) are filled and returned.
fn edge_regions(edges: &[f32], w: usize, h: usize, beat: f64) -> Vec<Region> {
    let mut hist = [0u64; 256];
    edges.iter().for_each(|&e| hist[e as u8 as usize] += 1);
    let t = otsu_level(&hist).0 as f32 + 0.5;
    let strong: Vec<bool> = edges.iter().map(|&e| e > t).collect();
    let (runs, component) =
        run_components(&dilated(&strong, w, h), w, (0, 0, w - 1, h - 1), true, true);
    // Per component (indexed by its first run): box, size, and the strong pixels' count and summed magnitude.
    let n = runs.len();
    let (mut boxes, mut size) = (vec![(w, h, 0, 0); n], vec![0usize; n]);
    let (mut support, mut count) = (vec![0f64; n], vec![0usize; n]);
    for (r, &c) in runs.iter().zip(&component) {
        let b = &mut boxes[c];
        *b = (b.0.min(r.x0), b.1.min(r.y), b.2.max(r.x1), b.3.max(r.y));
        size[c] += r.x1 + 1 - r.x0;
        for i in r.y * w + r.x0..=r.y * w + r.x1 {
            if strong[i] {
                support[c] += edges[i] as f64;
                count[c] += 1;
            }
        }
    }
    let mut out = Vec::new();
    for c in 0..n {
        let b = boxes[c];
        if size[c] < MIN_REGION || touches_border(b, w, h) || spans_frame(b, w, h) {
            continue;
        }
        let sharpness = support[c] / count[c].max(1) as f64;
        let most = ((b.2 + 1 - b.0) * (b.3 + 1 - b.1)) as f64;
        if region_score(sharpness, most) <= beat {
            continue;
        }
        // The outline in its box with a pixel to spare, filled.
        let (lw, lh) = (b.2 - b.0 + 3, b.3 - b.1 + 3);
        let mut wall = vec![false; lw * lh];
        for (r, _) in runs.iter().zip(&component).filter(|(_, &k)| k == c) {
            let row = (r.y - b.1 + 1) * lw + 1 - b.0;
            wall[row + r.x0..=row + r.x1].fill(true);
        }
        let filled = fill_holes_in(&wall, lw, (0, 0, lw - 1, lh - 1));
        let pixels: Vec<usize> = (0..lw * lh)
            .filter(|&i| filled[i])
            .map(|i| (b.1 + i / lw - 1) * w + b.0 + i % lw - 1)
            .collect();
        out.push(Region {
            score: region_score(sharpness, pixels.len() as f64),
            bbox: b,
            pixels,
        });
    }
    out
}

/// A region scoring at least this share of the best one, beside it and at least [`PART_SIZE`] of its size, is
/// another part of the same tool.
const PART_SHARE: f64 = 0.25;
/// The least size of a part, as a share of the best region's (a silhouette's fragments are held to the same).
const PART_SIZE: f64 = 0.12;
/// The farthest a part lies from the best region: the gap between their boxes, as a share of the best box's diagonal.
const PART_REACH: f64 = 0.5;

/// The best of `regions` (of a `w` × `h` frame) joined by the other parts of its tool. A tool is often made of
/// parts that threshold apart: a hammer's dark head and handle on a chrome shaft that matches the bench, a
/// screwdriver's handle and blade. A part has edges nearly as sharp as the best region's and lies within its
/// reach (the gap between their boxes at most `reach` × the best box's diagonal); a stain or a speck is small or
/// scores a few per cent of a tool, and clutter cut by the frame border is not a part. The joined region keeps the
/// best's score.
fn joined_parts(mut regions: Vec<Region>, w: usize, h: usize, reach: f64) -> Option<Region> {
    let best = (0..regions.len()).max_by(|&a, &b| regions[a].score.total_cmp(&regions[b].score))?;
    let mut joined = regions.swap_remove(best);
    let (b, size) = (joined.bbox, joined.pixels.len() as f64);
    let (bw, bh) = ((b.2 - b.0 + 1) as f64, (b.3 - b.1 + 1) as f64);
    let reach = reach * (bw * bw + bh * bh).sqrt();
    for r in regions {
        if r.score >= PART_SHARE * joined.score
            && r.pixels.len() as f64 >= PART_SIZE * size
            && !touches_border(r.bbox, w, h)
            && gap(r.bbox, b) <= reach
        {
            joined.bbox = union(joined.bbox, r.bbox);
            joined.pixels.extend(r.pixels);
        }
    }
    Some(joined)
}

/// The regions of the flattened binary image, scored, in raster order of their first pixel.
fn scored_regions(flat: &ColorPlanes, edges: &[f32]) -> Vec<Region> {
    let (w, h) = (flat.width, flat.height);
    let Ok(levels) = deviation_levels(flat) else {
        return Vec::new();
    };
    let raw = object_side(flat, &levels);
    // Fragments of one tool (a chrome shaft between a dark head and handle) are joined across a one-pixel gap.
    let joined = dilated(&raw, w, h);
    let (runs, component) = run_components(&joined, w, (0, 0, w - 1, h - 1), true, true);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); runs.len()];
    for (r, &c) in runs.iter().zip(&component) {
        let row = r.y * w;
        members[c].extend((r.x0..=r.x1).map(|x| row + x).filter(|&i| raw[i]));
    }
    let fragment = fragments(&raw, edges, w, h);
    members
        .into_iter()
        .filter(|p| p.len() >= MIN_REGION)
        .map(|pixels| without_soft_fragments(pixels, &fragment))
        .filter(|p| p.len() >= MIN_REGION)
        .map(|pixels| scored(pixels, &raw, edges, w, h))
        .filter(|r| !spans_frame(r.bbox, w, h))
        .collect()
}

/// A fragment joined to a region across the one-pixel gap is a part of the tool only when its boundary is at least
/// this share as sharp as the region's main fragment's: the residual edge of a shadow band or a soft stain that
/// touches a handle is several times softer than the handle (3 against 33 on a screwdriver's reference), a chrome
/// shaft between a head and a handle nearly as sharp as they are.
const SOFT_FRAGMENT: f64 = 0.25;

/// The 8-connected fragments of a raw binary image.
struct Fragments {
    /// Each set pixel's fragment (the index of its first run).
    of: Vec<usize>,
    /// Each fragment's boundary sharpness: the mean of the gradient magnitude over its boundary, as [`scored`]
    /// takes a region's.
    sharpness: Vec<f64>,
    /// Each fragment's score as a region's ([`region_score`] of its sharpness and size).
    score: Vec<f64>,
}

/// The fragments of `raw` (`w` × `h`), `edges` its image's gradient magnitude.
fn fragments(raw: &[bool], edges: &[f32], w: usize, h: usize) -> Fragments {
    let (runs, component) = run_components(raw, w, (0, 0, w - 1, h - 1), true, true);
    let n = runs.len();
    let mut of = vec![usize::MAX; w * h];
    let (mut size, mut boundary, mut support) = (vec![0usize; n], vec![0usize; n], vec![0f64; n]);
    for (r, &c) in runs.iter().zip(&component) {
        for x in r.x0..=r.x1 {
            let i = r.y * w + x;
            of[i] = c;
            size[c] += 1;
            if on_boundary(i, raw, w, h) {
                boundary[c] += 1;
                support[c] += edges[i] as f64;
            }
        }
    }
    let sharpness: Vec<f64> = support
        .iter()
        .zip(&boundary)
        .map(|(&s, &b)| s / b.max(1) as f64)
        .collect();
    let score = sharpness
        .iter()
        .zip(&size)
        .map(|(&s, &n)| region_score(s, n as f64))
        .collect();
    Fragments {
        of,
        sharpness,
        score,
    }
}

/// A region's `pixels` without the fragments far softer than its main one (the fragment that scores highest,
/// sharpness² × √size, as regions score): [`SOFT_FRAGMENT`].
fn without_soft_fragments(pixels: Vec<usize>, f: &Fragments) -> Vec<usize> {
    let Some(main) = pixels
        .iter()
        .map(|&i| f.of[i])
        .max_by(|&a, &b| f.score[a].total_cmp(&f.score[b]))
    else {
        return pixels;
    };
    let least = SOFT_FRAGMENT * f.sharpness[main];
    pixels
        .into_iter()
        .filter(|&i| f.sharpness[f.of[i]] >= least)
        .collect()
}

/// A region's score from the mean gradient along its boundary and its size (pixels): sharpness² × √size.
fn region_score(sharpness: f64, size: f64) -> f64 {
    sharpness * sharpness * size.sqrt()
}

/// Scores a region (its `pixels`, all set in `inside`): the mean gradient along its boundary, squared, times the
/// root of its size, discounted when it touches the frame border.
fn scored(pixels: Vec<usize>, inside: &[bool], edges: &[f32], w: usize, h: usize) -> Region {
    let (mut boundary, mut support) = (0usize, 0f64);
    let mut bbox = (w, h, 0, 0);
    for &i in &pixels {
        let (x, y) = (i % w, i / w);
        bbox = (bbox.0.min(x), bbox.1.min(y), bbox.2.max(x), bbox.3.max(y));
        if on_boundary(i, inside, w, h) {
            boundary += 1;
            support += edges[i] as f64;
        }
    }
    let sharpness = support / boundary.max(1) as f64;
    let touches = bbox.0 == 0 || bbox.1 == 0 || bbox.2 == w - 1 || bbox.3 == h - 1;
    let score =
        region_score(sharpness, pixels.len() as f64) * if touches { BORDER_DISCOUNT } else { 1.0 };
    Region {
        score,
        bbox,
        pixels,
    }
}

/// Whether pixel `i` of a `w` × `h` mask `inside` (set there) is on its boundary: at the frame border, or beside an
/// unset pixel (4-neighbours).
fn on_boundary(i: usize, inside: &[bool], w: usize, h: usize) -> bool {
    let (x, y) = (i % w, i / w);
    let out = |j: usize| !inside[j];
    x == 0
        || y == 0
        || x + 1 == w
        || y + 1 == h
        || out(i - 1)
        || out(i + 1)
        || out(i - w)
        || out(i + w)
}

/// Whether a region's inclusive box runs from one side of a `w` × `h` frame to the other: a band across the
/// whole frame (a bench edge, tape, a shadow band) is background, not an object.
fn spans_frame(b: (usize, usize, usize, usize), w: usize, h: usize) -> bool {
    (b.0 == 0 && b.2 + 1 == w) || (b.1 == 0 && b.3 + 1 == h)
}

/// A border pixel differs from the border's median by more than this many gray levels in some channel …
const PLAIN_TOLERANCE: f32 = 10.0;
/// … in at most this share of the border, for the background to count as plain.
const PLAIN_SHARE: f64 = 0.02;

/// Whether the frame's border is one even colour: in every channel, all but [`PLAIN_SHARE`] of the border pixels
/// are within [`PLAIN_TOLERANCE`] of the border's median.
fn plain_border(p: &ColorPlanes) -> bool {
    let (w, h) = (p.width, p.height);
    if w < 3 || h < 3 {
        return false;
    }
    let mut values: Vec<f32> = Vec::with_capacity(2 * (w + h));
    p.channels.iter().all(|plane| {
        values.clear();
        values.extend(crate::image::border_indices(w, h).map(|i| plane[i]));
        let mid = values.len() / 2;
        let median = *values.select_nth_unstable_by(mid, f32::total_cmp).1;
        let off = values
            .iter()
            .filter(|&&v| (v - median).abs() > PLAIN_TOLERANCE)
            .count();
        off as f64 <= PLAIN_SHARE * values.len() as f64
    })
}

/// Whether a region's inclusive box touches all four sides of a `w` × `h` frame.
fn fills_frame(b: (usize, usize, usize, usize), w: usize, h: usize) -> bool {
    b.0 == 0 && b.1 == 0 && b.2 + 1 == w && b.3 + 1 == h
}

/// Largest channel gradient magnitude (central differences; one-sided at the border) at each pixel.
fn gradient_magnitude(p: &ColorPlanes) -> Vec<f32> {
    let (w, h) = (p.width, p.height);
    let mut out = vec![0f32; w * h];
    for plane in &p.channels {
        for y in 0..h {
            let (up, row, down) = (
                &plane[y.saturating_sub(1) * w..][..w],
                &plane[y * w..][..w],
                &plane[(y + 1).min(h - 1) * w..][..w],
            );
            let line = &mut out[y * w..][..w];
            let magnitude = |gx: f32, gy: f32| 0.5 * (gx * gx + gy * gy).sqrt();
            // The inner pixels as slices, which the compiler vectorises; the two border columns clamp.
            if w > 2 {
                let gxs = row[2..].iter().zip(&row[..w - 2]).map(|(r, l)| r - l);
                let gys = down[1..w - 1].iter().zip(&up[1..w - 1]).map(|(d, u)| d - u);
                // A magnitude is never NaN nor −0, so `pmax` is its maximum (and one wasm instruction a lane).
                for ((o, gx), gy) in line[1..w - 1].iter_mut().zip(gxs).zip(gys) {
                    *o = crate::lanes::pmax(*o, magnitude(gx, gy));
                }
            }
            for x in [0, w - 1] {
                let (xl, xr) = (x.saturating_sub(1), (x + 1).min(w - 1));
                let m = magnitude(row[xr] - row[xl], down[x] - up[x]);
                line[x] = line[x].max(m);
            }
        }
    }
    out
}

/// The mask dilated by one pixel (3 × 3).
fn dilated(mask: &[bool], w: usize, h: usize) -> Vec<bool> {
    // Separable: each row's pixels OR their left and right neighbours, then each of those its upper and lower.
    let mut rows = vec![false; w * h];
    for (src, dst) in mask.chunks_exact(w).zip(rows.chunks_exact_mut(w)) {
        // The inner pixels as three shifted slices (which vectorises); the two border columns clamp.
        if w > 2 {
            let (l, c, r) = (&src[..w - 2], &src[1..w - 1], &src[2..]);
            for (((o, &a), &b), &d) in dst[1..w - 1].iter_mut().zip(l).zip(c).zip(r) {
                *o = a | b | d;
            }
        }
        for x in [0, w - 1] {
            dst[x] = src[x.saturating_sub(1)] || src[x] || src[(x + 1).min(w - 1)];
        }
    }
    let mut out = vec![false; w * h];
    for (y, line) in out.chunks_exact_mut(w).enumerate() {
        let (up, row, down) = (
            &rows[y.saturating_sub(1) * w..][..w],
            &rows[y * w..][..w],
            &rows[(y + 1).min(h - 1) * w..][..w],
        );
        for (((o, &u), &r), &d) in line.iter_mut().zip(up).zip(row).zip(down) {
            *o = u | r | d;
        }
    }
    out
}

fn box_iou(a: (usize, usize, usize, usize), b: (usize, usize, usize, usize)) -> f64 {
    let ix = (a.2.min(b.2) + 1).saturating_sub(a.0.max(b.0));
    let iy = (a.3.min(b.3) + 1).saturating_sub(a.1.max(b.1));
    let area = |r: (usize, usize, usize, usize)| (r.2 + 1 - r.0) * (r.3 + 1 - r.1);
    let inter = ix * iy;
    inter as f64 / (area(a) + area(b) - inter) as f64
}

/// Keeps the global silhouette in the location when it was made at the image's own size (`step` 1).
fn with_global(mut at: Located, s: Silhouette, step: (f64, f64)) -> Located {
    if step == (1.0, 1.0) {
        at.silhouette = Some(s);
    }
    at
}

fn from_mask(mask: &[bool], w: usize, step: (f64, f64), bg: Option<Background>) -> Located {
    let pixels: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    from_pixels(&pixels, w, step, bg)
}

/// The location of a set of coarse pixels, in input pixels.
fn from_pixels(
    pixels: &[usize],
    w: usize,
    step: (f64, f64),
    background: Option<Background>,
) -> Located {
    let n = pixels.len().max(1) as f64;
    let (mut sx, mut sy) = (0f64, 0f64);
    let mut bbox = (f64::INFINITY, f64::INFINITY, 0f64, 0f64);
    for &i in pixels {
        let (x, y) = ((i % w) as f64, (i / w) as f64);
        sx += x + 0.5;
        sy += y + 0.5;
        bbox = (
            bbox.0.min(x),
            bbox.1.min(y),
            bbox.2.max(x + 1.0),
            bbox.3.max(y + 1.0),
        );
    }
    let c = (sx / n, sy / n);
    let radius = pixels
        .iter()
        .map(|&i| {
            // The far corner of the pixel, so that the square about the centroid holds it whole.
            let dx = ((i % w) as f64 + 0.5 - c.0).abs() + 0.5;
            let dy = ((i / w) as f64 + 0.5 - c.1).abs() + 0.5;
            ((dx * step.0).powi(2) + (dy * step.1).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    Located {
        centroid: (c.0 * step.0, c.1 * step.1),
        bbox: (
            bbox.0 * step.0,
            bbox.1 * step.1,
            bbox.2 * step.0,
            bbox.3 * step.1,
        ),
        radius,
        area: pixels.len() as f64 * step.0 * step.1,
        background,
        silhouette: None,
        planes: None,
        outline: None,
    }
}

/// A rectangle of an input image, in its pixels: only this part of the image is looked at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Roi {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl Roi {
    /// Checks that the region lies inside a `width` × `height` image and is at least the minimum image side;
    /// `field` names the option in the error.
    pub fn check(&self, width: u32, height: u32, field: &'static str) -> Result<()> {
        let min = crate::image::MIN_SIDE;
        if self.width < min || self.height < min {
            return Err(Error::option(
                field,
                format!(
                    "must be at least {min} x {min} pixels, got {} x {}",
                    self.width, self.height
                ),
            ));
        }
        let (x1, y1) = (
            u64::from(self.x) + u64::from(self.width),
            u64::from(self.y) + u64::from(self.height),
        );
        if x1 > u64::from(width) || y1 > u64::from(height) {
            return Err(Error::option(
                field,
                format!(
                    "{} x {} at ({}, {}) reaches outside the {width} x {height} image",
                    self.width, self.height, self.x, self.y
                ),
            ));
        }
        Ok(())
    }

    /// The region as (x, y, width, height).
    pub fn rect(&self) -> (usize, usize, usize, usize) {
        (
            self.x as usize,
            self.y as usize,
            self.width as usize,
            self.height as usize,
        )
    }
}

/// Where the object was found, in the input image's pixels (the whole image, not the region of interest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// Centroid (x, y) of the object's silhouette.
    pub centroid: (f64, f64),
    /// Bounding box (x, y, width, height) of the silhouette.
    pub bbox: (f64, f64, f64, f64),
}

/// How working-frame pixels map to input pixels: input = origin + working × step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Framing {
    /// Input position of the working frame's corner.
    pub origin: (f64, f64),
    /// Input pixels per working pixel, x and y.
    pub step: (f64, f64),
}

impl Framing {
    /// The silhouette's location in input pixels.
    pub fn locate(&self, s: &Silhouette) -> Location {
        let (cx, cy) = s.centroid();
        let b =
            crate::segment::field::bounding_box(s.mask(), s.width(), |m| m).unwrap_or((0, 0, 0, 0));
        let (x0, y0) = (
            self.origin.0 + b.0 as f64 * self.step.0,
            self.origin.1 + b.1 as f64 * self.step.1,
        );
        Location {
            centroid: (
                self.origin.0 + cx * self.step.0,
                self.origin.1 + cy * self.step.1,
            ),
            bbox: (
                x0,
                y0,
                (b.2 + 1 - b.0) as f64 * self.step.0,
                (b.3 + 1 - b.1) as f64 * self.step.1,
            ),
        }
    }
}

/// Side of the square cut around a found object, in units of its radius: 2 would just hold it at any turn.
pub const CROP_SIDE: f64 = 2.3;

/// A square cut around a found object, at input resolution: the working frame follows the object, not the frame.
#[derive(Clone, Debug)]
pub struct Framed {
    /// The square's planes (parts outside the image filled with the background).
    pub planes: ColorPlanes,
    /// Input position of the square's corner (the region of interest's offset included).
    pub origin: (f64, f64),
    background: Option<Background>,
    /// The located object's outline, when it was found by its edges.
    outline: Option<Arc<Outline>>,
    /// Where `planes` sits in the planes the object was located in (for the background).
    local: (f64, f64),
    /// The located object's box in the square's pixels: x0, y0, x1, y1 (exclusive ends).
    object: (f64, f64, f64, f64),
    /// The square resized, by side: an estimate thresholds it and takes its edge directions at one side.
    resized: Arc<Resized>,
}

/// Resized copies of a square, by side.
type Resized = Mutex<Vec<(usize, Arc<ColorPlanes>)>>;

impl Framed {
    /// Cuts the square of side [`CROP_SIDE`] × radius about the object's centroid out of `planes` (the image, or
    /// its region of interest, which starts at `offset` in the input).
    pub fn around(view: &ImageView, at: &Located, offset: (f64, f64)) -> Self {
        let side =
            ((CROP_SIDE * at.radius).ceil() as usize).max(2 * crate::image::MIN_SIDE as usize);
        let x0 = (at.centroid.0 - 0.5 * side as f64).round() as i64;
        let y0 = (at.centroid.1 - 0.5 * side as f64).round() as i64;
        let (w, h) = (view.width() as i64, view.height() as i64);
        // Beyond the image: the background estimate of a camera frame, else the border's colour.
        let fill = match at.background {
            Some(_) => [0.0; 3],
            None => view.border_medians(),
        };
        // Each row is zeroed just before it is filled, while it is in cache, not the whole square ahead.
        let mut channels = [0, 1, 2].map(|_| Vec::with_capacity(side * side));
        let outside = |c: usize, x: i64, y: i64| match &at.background {
            Some(b) => b.sample(c, x as f64 + 0.5, y as f64 + 0.5),
            None => fill[c],
        };
        // The part of each row inside the image (i in inside.0..inside.1) is read as a run.
        let inside = (
            (-x0).clamp(0, side as i64) as usize,
            (w - x0).clamp(0, side as i64) as usize,
        );
        for j in 0..side {
            let y = y0 + j as i64;
            let run = if y >= 0 && y < h && inside.0 < inside.1 {
                inside
            } else {
                (side, side)
            };
            for (c, out) in channels.iter_mut().enumerate() {
                out.resize((j + 1) * side, 0f32);
                let row = &mut out[j * side..(j + 1) * side];
                let (before, rest) = row.split_at_mut(run.0);
                for (i, v) in before.iter_mut().enumerate() {
                    *v = outside(c, x0 + i as i64, y);
                }
                for (i, v) in rest[run.1 - run.0..].iter_mut().enumerate() {
                    *v = outside(c, x0 + (run.1 + i) as i64, y);
                }
            }
            if run.0 < run.1 {
                let [r, g, b] = channels
                    .each_mut()
                    .map(|p| &mut p[j * side + run.0..j * side + run.1]);
                view.row_into(y as usize, (x0 + run.0 as i64) as usize, [r, g, b]);
            }
        }
        Framed {
            planes: ColorPlanes {
                width: side,
                height: side,
                channels,
            },
            origin: (offset.0 + x0 as f64, offset.1 + y0 as f64),
            background: at.background.clone(),
            outline: at.outline.clone(),
            local: (x0 as f64, y0 as f64),
            object: (
                at.bbox.0 - x0 as f64,
                at.bbox.1 - y0 as f64,
                at.bbox.2 - x0 as f64,
                at.bbox.3 - y0 as f64,
            ),
            resized: Arc::default(),
        }
    }

    /// Whether the object was found on flattened channels (a camera frame) rather than by the global thresholds.
    pub fn flattened(&self) -> bool {
        self.background.is_some()
    }

    /// Side of the square in input pixels.
    pub fn side(&self) -> usize {
        self.planes.width
    }

    /// The framing of the square at `n` × `n` working pixels.
    pub fn framing(&self, n: usize) -> Framing {
        let step = self.side() as f64 / n as f64;
        Framing {
            origin: self.origin,
            step: (step, step),
        }
    }

    /// The object's silhouette at `n` × `n` pixels: the paper's thresholds on the square as it is when they found
    /// the object, else on its flattened channels, keeping the region at the centre.
    pub fn silhouette(&self, n: usize, thresholds: Thresholds) -> Result<Silhouette> {
        let (square, deviations) = self.views(n);
        self.silhouette_of(&square, deviations.as_ref(), thresholds)
    }

    /// [`Framed::silhouette`] from views already made by [`Framed::views`].
    pub fn silhouette_of(
        &self,
        square: &ColorPlanes,
        deviations: Option<&ColorPlanes>,
        thresholds: Thresholds,
    ) -> Result<Silhouette> {
        match deviations {
            None => Silhouette::from_planes(square, thresholds),
            Some(flat) => {
                // The located box at the square's `n` pixels, one pixel to spare.
                let (n, k) = (flat.width, flat.width as f64 / self.side() as f64);
                let o = self.object;
                let at = |v: f64| ((v * k) as usize).min(n - 1);
                let object = grown((at(o.0), at(o.1), at(o.2 - 1.0), at(o.3 - 1.0)), 1, n, n);
                let step = self.side() as f64 / n as f64;
                let within = self.outline.as_deref().map(|outline| {
                    move |x: usize, y: usize| {
                        let at = |i: usize, o: f64| o + (i as f64 + 0.5) * step;
                        outline.holds(at(x, self.local.0), at(y, self.local.1))
                    }
                });
                let within = within.as_ref().map(|f| f as &dyn Fn(usize, usize) -> bool);
                Silhouette::from_planes_centred(flat, n as f64 / CROP_SIDE, object, within)
            }
        }
    }

    /// The square at `n` × `n` pixels (area averaging), made once per side.
    pub fn resized(&self, n: usize) -> Arc<ColorPlanes> {
        // The guard is not held while resizing; the lists only ever gain whole entries.
        let lock = || self.resized.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, p)) = lock().iter().find(|(side, _)| *side == n) {
            return Arc::clone(p);
        }
        let p = Arc::new(self.planes.resized(n, n));
        lock().push((n, Arc::clone(&p)));
        p
    }

    /// The square at `n` × `n` pixels, and its deviations from the background when the object was found on
    /// flattened channels: what [`Framed::silhouette`] thresholds.
    pub fn views(&self, n: usize) -> (Arc<ColorPlanes>, Option<ColorPlanes>) {
        let p = self.resized(n);
        let flat = self.background.as_ref().map(|b| {
            let step = self.side() as f64 / n as f64;
            b.flatten(&p, self.local, (step, step))
        });
        (p, flat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w` × `h` bench: light, with a soft dark band across it (a shadow) and light falling off to the right.
    fn bench(w: usize, h: usize) -> ColorPlanes {
        let mut p = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let band = 110.0 * (-((y as f32 - 0.25 * h as f32) / 6.0).powi(2)).exp();
                p[y * w + x] = 215.0 - band - 30.0 * x as f32 / w as f32;
            }
        }
        ColorPlanes {
            width: w,
            height: h,
            channels: [p.clone(), p.clone(), p],
        }
    }

    /// Asserts that the located box is `want` (x0, y0, x1, y1) within `tolerance` pixels on each side.
    fn assert_box(l: &Located, want: (f64, f64, f64, f64), tolerance: f64, what: &str) {
        let (b, w) = (l.bbox, want);
        assert!(
            [(b.0, w.0), (b.1, w.1), (b.2, w.2), (b.3, w.3)]
                .iter()
                .all(|(v, want)| (v - want).abs() <= tolerance),
            "{what}: box {b:?}"
        );
    }

    fn paint(p: &mut ColorPlanes, x0: usize, y0: usize, x1: usize, y1: usize, v: f32) {
        for y in y0..y1 {
            for x in x0..x1 {
                for c in &mut p.channels {
                    c[y * p.width + x] = v;
                }
            }
        }
    }

    #[test]
    fn a_dark_tool_on_a_shadowed_bench_is_found_and_the_band_is_not() {
        let mut p = bench(240, 140);
        // An L-shaped tool below the band, and a faint stain.
        paint(&mut p, 120, 70, 190, 80, 40.0);
        paint(&mut p, 120, 80, 130, 110, 40.0);
        paint(&mut p, 40, 100, 44, 104, 170.0);
        let l = locate(&ImageView::Planes(p.clone()), Thresholds::Otsu).expect("found");
        assert!(
            l.background.is_some(),
            "a frame like this needs the flattened channels"
        );
        let (x0, y0, x1, y1) = l.bbox;
        assert!(
            (x0 - 120.0).abs() <= 2.0 && (y0 - 70.0).abs() <= 2.0,
            "box {:?}",
            l.bbox
        );
        assert!(
            (x1 - 190.0).abs() <= 2.0 && (y1 - 110.0).abs() <= 2.0,
            "box {:?}",
            l.bbox
        );
        let far = (70.0f64.powi(2) + 40.0f64.powi(2)).sqrt();
        assert!(l.radius < far, "radius {} of an object 70 × 40", l.radius);
    }

    #[test]
    fn a_pale_tool_is_found_by_its_outline_over_a_dark_stain_and_keeps_within_it() {
        let mut p = bench(240, 140);
        // A chrome bar as pale as the bench, seen by its thin dark outline, below the band; a small dark stain,
        // which deviates from the bench far more.
        paint(&mut p, 90, 100, 170, 110, 150.0);
        paint(&mut p, 91, 101, 169, 109, 212.0);
        paint(&mut p, 205, 120, 209, 124, 100.0);
        // A broad soft smudge fused to its lower edge, darker than the outline there and fading into the bench.
        for y in 110..140 {
            for x in 100..160 {
                let fade = (x as f32 - 130.0).abs().max(10.0) - 10.0 + (y - 110) as f32;
                for c in &mut p.channels {
                    let v = &mut c[y * 240 + x];
                    *v = v.min(130.0 + 2.5 * fade);
                }
            }
        }
        let view = ImageView::Planes(p.clone());
        let l = locate(&view, Thresholds::Otsu).expect("found");
        let (x0, y0, x1, y1) = l.bbox;
        // (The smudge's darkest rows are sharp enough to join the outline.)
        assert!(
            [(x0, 90.0), (x1, 170.0), (y0, 100.0)]
                .iter()
                .all(|(v, want)| (v - want).abs() <= 2.0)
                && (108.0..=116.0).contains(&y1),
            "box {:?}",
            l.bbox
        );
        assert!(l.outline.is_some(), "found by its outline");
        // Its silhouette in the square cut about it keeps within the outline: nothing of the smudge.
        let framed = Framed::around(&view, &l, (0.0, 0.0));
        let s = framed.silhouette(100, Thresholds::Otsu).expect("segments");
        let k = framed.side() as f64 / 100.0;
        let cover = s.mask().iter().filter(|&&m| m).count() as f64 * k * k;
        assert!(
            cover > 0.5 * 80.0 * 10.0,
            "the bar is covered: {cover:.0} px"
        );
        for (i, _) in s.mask().iter().enumerate().filter(|(_, &m)| m) {
            let (x, y) = (
                framed.origin.0 + ((i % 100) as f64 + 0.5) * k,
                framed.origin.1 + ((i / 100) as f64 + 0.5) * k,
            );
            assert!(
                (84.0..176.0).contains(&x) && (94.0..120.0).contains(&y),
                "({x:.0}, {y:.0})"
            );
        }
        // With the stain alone on the bench, the stain is the object, found as before.
        let mut q = bench(240, 140);
        paint(&mut q, 205, 120, 209, 124, 100.0);
        let l = locate(&ImageView::Planes(q), Thresholds::Otsu).expect("found");
        assert!(
            l.outline.is_none() && (l.bbox.0 - 205.0).abs() <= 2.0,
            "{:?}",
            l.bbox
        );
    }

    #[test]
    fn a_pale_tool_in_two_outlined_parts_is_found_whole_about_a_stain_in_its_box() {
        let mut p = bench(240, 140);
        // A chrome tool as pale as the bench, seen by the thin dark outlines of its two parts: an L-shaped body,
        // and a bar lying in the L's corner 20 px from it (their boxes meet, their outlines do not); a small dark
        // stain in the L's box but on neither part, which deviates from the bench far more.
        let (body, bar) = ([(60, 110, 170, 120), (60, 60, 70, 120)], (90, 80, 160, 90));
        for (x0, y0, x1, y1) in body.into_iter().chain([bar]) {
            paint(&mut p, x0, y0, x1, y1, 150.0);
        }
        for (x0, y0, x1, y1) in body.into_iter().chain([bar]) {
            paint(&mut p, x0 + 1, y0 + 1, x1 - 1, y1 - 1, 212.0);
        }
        paint(&mut p, 140, 62, 144, 66, 100.0);
        let l = locate(&ImageView::Planes(p), Thresholds::Otsu).expect("found");
        assert!(l.outline.is_some(), "found by its outline");
        assert_box(
            &l,
            (60.0, 60.0, 170.0, 120.0),
            3.0,
            "the tool, not the stain",
        );
        // The L's filled outline, its walls' strong band included, is at most 114 × 14 + 14 × 50 px; the bar adds
        // 70 × 10 inside its own.
        let (body_area, bar_area) = (114.0 * 14.0 + 14.0 * 50.0, 70.0 * 10.0);
        assert!(
            l.area > body_area + 0.5 * bar_area,
            "both parts: area {}",
            l.area
        );
    }

    #[test]
    fn a_tools_parts_that_threshold_apart_are_found_together_and_a_sharp_speck_is_not_a_part() {
        let mut p = bench(240, 140);
        // A hammer whose shaft matches the bench: a dark handle and, 14 px further on, a dark head, both below the
        // band; a dark speck beside the handle, as sharp and a tenth its size; a dark strip cut by the right border.
        paint(&mut p, 80, 90, 150, 100, 40.0);
        paint(&mut p, 164, 78, 176, 112, 40.0);
        paint(&mut p, 60, 112, 68, 120, 40.0);
        paint(&mut p, 222, 60, 240, 64, 40.0);
        let l = locate(&ImageView::Planes(p), Thresholds::Otsu).expect("found");
        let (x0, y0, x1, y1) = l.bbox;
        assert!(
            (x0 - 80.0).abs() <= 2.0 && (x1 - 176.0).abs() <= 2.0,
            "handle and head: box {:?}",
            l.bbox
        );
        assert!(
            (y0 - 78.0).abs() <= 2.0 && (y1 - 112.0).abs() <= 2.0,
            "neither the speck nor the strip: box {:?}",
            l.bbox
        );
    }

    #[test]
    fn a_soft_ridge_across_a_gap_from_a_tool_is_not_a_part_of_it_and_a_sharp_blade_is() {
        let mut p = bench(240, 140);
        // A dark handle with a pointed top and, across a one-pixel gap below it, a grey blade; above the tip, a
        // broad soft ridge (what flattening leaves of a shadow's edge), whose lower edge comes within the gap.
        for y in 40..140 {
            for x in 0..240 {
                let (dx, dy) = ((x as f32 - 110.0) / 25.0, (y as f32 - 55.0) / 6.0);
                let ridge = 120.0 * (-0.5 * (dx * dx + dy * dy)).exp();
                let v = if (104..116).contains(&x)
                    && y as f32 >= 62.0 + 1.2 * (x as f32 - 110.0).abs()
                    && y < 112
                {
                    40.0
                } else if (108..112).contains(&x) && (113..130).contains(&y) {
                    120.0
                } else {
                    p.channels[0][y * 240 + x] - ridge
                };
                p.channels.iter_mut().for_each(|c| c[y * 240 + x] = v);
            }
        }
        let l = locate(&ImageView::Planes(p), Thresholds::Otsu).expect("found");
        assert!(l.background.is_some(), "found on the flattened channels");
        assert_box(
            &l,
            (104.0, 62.0, 116.0, 130.0),
            2.0,
            "the handle and its blade, not the ridge",
        );
    }

    #[test]
    fn flattening_removes_uneven_light_but_keeps_the_object() {
        let mut p = bench(240, 140);
        paint(&mut p, 100, 90, 140, 100, 40.0);
        let b = Background::estimate(&p, (p.width, p.height));
        let flat = b.flatten(&p, (0.0, 0.0), (1.0, 1.0));
        // Away from the band and the object the deviation is a few gray levels; on the object it is large.
        let at = |x: usize, y: usize| flat.channels[0][y * 240 + x];
        assert!(
            at(20, 120) < 8.0 && at(220, 120) < 8.0,
            "{} {}",
            at(20, 120),
            at(220, 120)
        );
        assert!(at(120, 95) > 120.0, "{}", at(120, 95));
    }

    #[test]
    fn a_studio_photo_keeps_the_global_thresholds() {
        let mut p = ColorPlanes {
            width: 100,
            height: 100,
            channels: [
                vec![230.0; 10_000],
                vec![230.0; 10_000],
                vec![230.0; 10_000],
            ],
        };
        paint(&mut p, 15, 30, 85, 70, 30.0);
        let l = locate(&ImageView::Planes(p.clone()), Thresholds::Otsu).expect("found");
        assert!(l.background.is_none());
        assert_eq!(l.bbox, (15.0, 30.0, 85.0, 70.0));
    }

    #[test]
    fn only_an_even_border_counts_as_plain() {
        let mut p = ColorPlanes {
            width: 60,
            height: 40,
            channels: [vec![200.0; 2400], vec![180.0; 2400], vec![160.0; 2400]],
        };
        paint(&mut p, 10, 10, 50, 30, 20.0);
        assert!(plain_border(&p), "a studio frame");
        // Sensor noise of a few gray levels, and one stray pixel in fifty, are still plain.
        for (i, v) in p.channels[1].iter_mut().enumerate() {
            *v += (i % 7) as f32 - 3.0;
        }
        p.channels[2][0] = 90.0;
        assert!(plain_border(&p), "noise and a speck");
        // Light falling off across the frame, or a shadow band reaching the border, is not.
        assert!(!plain_border(&bench(240, 140)), "a camera bench");
        paint(&mut p, 0, 0, 60, 4, 150.0);
        assert!(!plain_border(&p), "a band along the top");
    }

    #[test]
    fn a_blank_bench_or_a_band_across_the_frame_is_no_object() {
        let p = bench(240, 140);
        let e = locate(&ImageView::Planes(p.clone()), Thresholds::Otsu).expect_err("nothing on it");
        assert!(e.to_string().contains("set a region of interest"), "{e}");
    }

    #[test]
    fn regions_of_interest_are_checked_and_cut() {
        let r = Roi {
            x: 10,
            y: 5,
            width: 20,
            height: 8,
        };
        assert!(r.check(30, 13, "roi").is_ok());
        assert!(matches!(
            r.check(29, 13, "roi"),
            Err(Error::InvalidOption { .. })
        ));
        assert!(Roi { width: 4, ..r }.check(100, 100, "roi").is_err());
        let mut p = bench(40, 20);
        paint(&mut p, 10, 5, 11, 6, 7.0);
        let (x, y, w, h) = r.rect();
        let c = p.window(x, y, w, h);
        assert_eq!((c.width, c.height, c.channels[1][0]), (20, 8, 7.0));
    }

    #[test]
    fn a_framed_square_is_filled_with_background_beyond_the_image() {
        let mut p = bench(240, 140);
        paint(&mut p, 200, 110, 236, 136, 40.0);
        let l = locate(&ImageView::Planes(p.clone()), Thresholds::Otsu).expect("found");
        let f = Framed::around(&ImageView::Planes(p.clone()), &l, (5.0, 7.0));
        assert!(f.flattened());
        let side = f.side();
        assert!(
            f.origin.0 + side as f64 > 245.0,
            "the square reaches past the right edge"
        );
        // Past the image the square holds the background estimate: light, never the tool's 40.
        let last = f.planes.channels[0][side * side / 2 + side - 1];
        assert!(last > 100.0, "{last}");
        let s = f.silhouette(64, Thresholds::Otsu).expect("segments");
        let loc = f.framing(64).locate(&s);
        assert!((loc.centroid.0 - 5.0 - 218.0).abs() < 3.0, "{:?}", loc);
        assert!((loc.centroid.1 - 7.0 - 123.0).abs() < 3.0, "{:?}", loc);
    }
}
