//! Colour planes and views of an image, and area-averaging resize to the working frame.

use super::RgbaImage;

/// Three gray images (R, G, B) as `f32` in 0..=255, the form the paper thresholds (§III.A).
/// Transparent pixels are composited over a matte (see [`ColorPlanes::from_rgba`]), so a cut-out on a transparent
/// canvas still has a background.
#[derive(Clone, Debug)]
pub struct ColorPlanes {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// R, G and B planes, row-major.
    pub channels: [Vec<f32>; 3],
}

impl ColorPlanes {
    /// Splits RGBA into planes at full size. Transparent pixels are composited over white — or over black when
    /// the visible content is light on average, so that a light cut-out on a transparent canvas stays visible.
    pub fn from_rgba(img: &RgbaImage) -> Self {
        let (w, h) = (img.width as usize, img.height as usize);
        if is_opaque(img) {
            // Opaque (the common case): the composite below reduces to the channel value itself.
            let channels = [0, 1, 2].map(|c| {
                img.data
                    .chunks_exact(4)
                    .map(|px| f32::from(px[c]))
                    .collect()
            });
            return ColorPlanes {
                width: w,
                height: h,
                channels,
            };
        }
        let matte = transparency_matte(&img.data);
        let mut channels = [vec![0f32; w * h], vec![0f32; w * h], vec![0f32; w * h]];
        for (i, px) in img.data.chunks_exact(4).enumerate() {
            let a = px[3] as f32 / 255.0;
            for (c, plane) in channels.iter_mut().enumerate() {
                plane[i] = px[c] as f32 * a + matte * (1.0 - a);
            }
        }
        ColorPlanes {
            width: w,
            height: h,
            channels,
        }
    }

    /// Whether the planes already fit `max_side` (0: no limit), so that [`ColorPlanes::resized_to_fit`] would only
    /// copy them.
    pub fn fits_within(&self, max_side: usize) -> bool {
        max_side == 0 || self.width.max(self.height) <= max_side
    }

    /// Area-averaging downscale so that the longest side is at most `max_side` (never upscales).
    pub fn resized_to_fit(&self, max_side: usize) -> Self {
        match fitted((self.width, self.height), max_side) {
            Some((nw, nh)) => self.resized(nw, nh),
            None => self.clone(),
        }
    }

    /// The `w` × `h` window at (x, y) (inside the planes).
    pub fn window(&self, x: usize, y: usize, w: usize, h: usize) -> Self {
        let channels = self.channels.each_ref().map(|p| {
            (y..y + h)
                .flat_map(|row| {
                    p[row * self.width + x..row * self.width + x + w]
                        .iter()
                        .copied()
                })
                .collect()
        });
        ColorPlanes {
            width: w,
            height: h,
            channels,
        }
    }

    /// Area-averaging resize to exactly `nw × nh` (each output pixel is the mean of the input area it covers).
    pub fn resized(&self, nw: usize, nh: usize) -> Self {
        if (nw, nh) == (self.width, self.height) {
            return self.clone();
        }
        area_resize(self, (nw, nh))
    }

    /// Back to RGBA (rounded), e.g. to show the working image.
    pub fn to_rgba(&self) -> RgbaImage {
        let mut data = Vec::with_capacity(self.width * self.height * 4);
        for i in 0..self.width * self.height {
            for c in 0..3 {
                data.push(self.channels[c][i].round().clamp(0.0, 255.0) as u8);
            }
            data.push(255);
        }
        RgbaImage {
            width: self.width as u32,
            height: self.height as u32,
            data,
        }
    }
}

/// True when every pixel's alpha is 255: the AND of every pixel's four bytes, whose alpha byte is 255 only then.
/// Without `all`'s early exit the scan vectorises (an opaque frame, the common case, is read whole anyway).
fn is_opaque(img: &RgbaImage) -> bool {
    let and = img
        .data
        .chunks_exact(4)
        .map(|px| u32::from_le_bytes([px[0], px[1], px[2], px[3]]))
        .fold(u32::MAX, |a, v| a & v);
    and >> 24 == 0xFF
}

/// The value transparent pixels are composited over: white, unless the visible (alpha-weighted) content is light.
fn transparency_matte(rgba: &[u8]) -> f32 {
    let (mut sum, mut weight, mut transparent) = (0f64, 0f64, false);
    for px in rgba.chunks_exact(4) {
        let a = f64::from(px[3]) / 255.0;
        transparent |= px[3] < 255;
        sum += a * (f64::from(px[0]) + f64::from(px[1]) + f64::from(px[2])) / 3.0;
        weight += a;
    }
    if transparent && weight > 0.0 && sum / weight > 127.5 {
        0.0
    } else {
        255.0
    }
}

/// The most two channels of a pixel of a monochrome image differ by ([`ImageView::is_monochrome`]).
pub const MONOCHROME_TOLERANCE: f32 = 2.0;

/// An image, or a rectangle of it, as the pipeline reads it: straight from the RGBA bytes when the image is
/// opaque, so that a camera frame is not first copied whole into float planes only to be shrunk and cut; as
/// [`ColorPlanes`] otherwise (transparency is composited over a matte chosen from the whole image). Both read the
/// same values.
#[derive(Clone, Debug)]
pub enum ImageView<'a> {
    /// An opaque image's rectangle at (x, y) of size width × height.
    Opaque {
        /// The image.
        image: &'a RgbaImage,
        /// The rectangle: x, y, width, height.
        rect: (usize, usize, usize, usize),
    },
    /// Planes made already.
    Planes(ColorPlanes),
}

impl<'a> ImageView<'a> {
    /// The image, or its rectangle `rect` (x, y, width, height; the caller has checked it lies inside).
    pub fn new(image: &'a RgbaImage, rect: Option<(usize, usize, usize, usize)>) -> Self {
        let whole = (0, 0, image.width as usize, image.height as usize);
        if is_opaque(image) {
            return ImageView::Opaque {
                image,
                rect: rect.unwrap_or(whole),
            };
        }
        let planes = ColorPlanes::from_rgba(image);
        ImageView::Planes(match rect {
            Some((x, y, w, h)) if (x, y, w, h) != whole => planes.window(x, y, w, h),
            _ => planes,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        match self {
            ImageView::Opaque { rect, .. } => rect.2,
            ImageView::Planes(p) => p.width,
        }
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        match self {
            ImageView::Opaque { rect, .. } => rect.3,
            ImageView::Planes(p) => p.height,
        }
    }

    /// Whether the view holds no colour: every pixel's three channels within `MONOCHROME_TOLERANCE` of each
    /// other. A monochrome camera's frame, or a grey image stored as RGB (JPEG's rounding leaves a level or two);
    /// one coloured pixel makes the view a colour one.
    pub fn is_monochrome(&self) -> bool {
        let near = |r: f32, g: f32, b: f32| {
            (r - g).abs() <= MONOCHROME_TOLERANCE && (g - b).abs() <= MONOCHROME_TOLERANCE
        };
        match self {
            ImageView::Opaque { image, rect } => {
                let (x0, y0, w, h) = *rect;
                let stride = image.width as usize;
                (y0..y0 + h).all(|y| {
                    let row = &image.data[(y * stride + x0) * 4..(y * stride + x0 + w) * 4];
                    row.chunks_exact(4)
                        .all(|px| near(f32::from(px[0]), f32::from(px[1]), f32::from(px[2])))
                })
            }
            ImageView::Planes(p) => {
                let [r, g, b] = &p.channels;
                r.iter().zip(g).zip(b).all(|((&r, &g), &b)| near(r, g, b))
            }
        }
    }

    /// Channel `c` at (x, y) of the view.
    #[inline]
    pub fn value(&self, c: usize, x: usize, y: usize) -> f32 {
        match self {
            ImageView::Opaque { image, rect } => {
                f32::from(image.data[((rect.1 + y) * image.width as usize + rect.0 + x) * 4 + c])
            }
            ImageView::Planes(p) => p.channels[c][y * p.width + x],
        }
    }

    /// Pixels `x0..x0 + len` of row `y` (inside the view), one channel into each of `out` (each `len` long).
    pub fn row_into(&self, y: usize, x0: usize, out: [&mut [f32]; 3]) {
        match self {
            ImageView::Opaque { image, rect } => {
                let len = out[0].len();
                let start = ((rect.1 + y) * image.width as usize + rect.0 + x0) * 4;
                let [r, g, b] = out;
                let px = image.data[start..start + 4 * len].chunks_exact(4);
                for (((px, r), g), b) in px.zip(r).zip(g).zip(b) {
                    (*r, *g, *b) = (f32::from(px[0]), f32::from(px[1]), f32::from(px[2]));
                }
            }
            ImageView::Planes(p) => {
                for (plane, o) in p.channels.iter().zip(out) {
                    let start = y * p.width + x0;
                    o.copy_from_slice(&plane[start..start + o.len()]);
                }
            }
        }
    }

    /// The view as planes (a copy).
    pub fn to_planes(&self) -> ColorPlanes {
        match self {
            ImageView::Opaque { image, rect } => {
                let (x0, y0, w, h) = *rect;
                let stride = image.width as usize;
                // A channel at a time, a row at a time: extending by a sized iterator checks capacity once a
                // row, where a push per sample checked it three times a pixel.
                let channels = [0, 1, 2].map(|c| {
                    let mut plane = Vec::with_capacity(w * h);
                    for y in y0..y0 + h {
                        let row = &image.data[(y * stride + x0) * 4..(y * stride + x0 + w) * 4];
                        plane.extend(row.chunks_exact(4).map(|px| f32::from(px[c])));
                    }
                    plane
                });
                ColorPlanes {
                    width: w,
                    height: h,
                    channels,
                }
            }
            ImageView::Planes(p) => p.clone(),
        }
    }

    /// [`ColorPlanes::resized`] of the view. (Through its full-size planes: one copy of the resize's code in the
    /// module, where reading the image's bytes directly would be a second.)
    pub fn resized(&self, nw: usize, nh: usize) -> ColorPlanes {
        match self {
            ImageView::Planes(p) => p.resized(nw, nh),
            ImageView::Opaque { .. } => {
                let planes = self.to_planes();
                if (nw, nh) == (planes.width, planes.height) {
                    planes
                } else {
                    planes.resized(nw, nh)
                }
            }
        }
    }

    /// [`ColorPlanes::resized_to_fit`] of the view.
    pub fn resized_to_fit(&self, max_side: usize) -> ColorPlanes {
        let (w, h) = (self.width(), self.height());
        match fitted((w, h), max_side) {
            Some((nw, nh)) => self.resized(nw, nh),
            None => self.to_planes(),
        }
    }

    /// [`ImageView::resized_to_fit`] for finding where the object is, when that shrinks an opaque image k ≥ 2
    /// times, made cheap: k × k blocks summed in integers first, then area-averaged to the fitted size. Locating
    /// needs no exact area weights, and the integer pass reads each input byte once where the weighted one
    /// multiplies it up to 6 times. None when the shrink is less than 2 (or the view holds planes).
    pub fn block_shrunk_to_fit(&self, max_side: usize) -> Option<ColorPlanes> {
        let (w, h) = (self.width(), self.height());
        let (nw, nh) = fitted((w, h), max_side)?;
        let k = (w / nw).min(h / nh);
        match self {
            ImageView::Opaque { image, rect } if (2..=257).contains(&k) => {
                Some(block_means(image, *rect, k).resized(nw, nh))
            }
            _ => None,
        }
    }

    /// Each channel's median over the view's border pixels.
    pub fn border_medians(&self) -> [f32; 3] {
        let (w, h) = (self.width(), self.height());
        [0, 1, 2].map(|c| {
            let mut v: Vec<f32> = super::border_indices(w, h)
                .map(|i| self.value(c, i % w, i / w))
                .collect();
            if v.is_empty() {
                return 255.0;
            }
            let mid = v.len() / 2;
            *v.select_nth_unstable_by(mid, f32::total_cmp).1
        })
    }
}

/// The means of the `k` × `k` blocks of `rect` (x, y, width, height) of an opaque image; the blocks of the last
/// column and row hold what is left (fewer pixels).
fn block_means(image: &RgbaImage, rect: (usize, usize, usize, usize), k: usize) -> ColorPlanes {
    let (x0, y0, w, h) = rect;
    let (bw, bh) = (w.div_ceil(k), h.div_ceil(k));
    let stride = image.width as usize;
    let mut channels = [0, 1, 2].map(|_| Vec::with_capacity(bw * bh));
    // Each block row's column sums, RGBA interleaved as the bytes: one add per byte, which vectorises. (16 bits
    // hold k ≤ 257 rows of 255.)
    let mut sums = vec![0u16; 4 * w];
    // A block row's sums per channel, then divided a channel at a time: the divisions vectorise.
    let mut totals = [0, 1, 2].map(|_| vec![0u32; bw]);
    // Every block but the last of a row spans k columns.
    let last_columns = w - (bw - 1) * k;
    for by in 0..bh {
        let rows = by * k..((by + 1) * k).min(h);
        sums.fill(0);
        for y in rows.clone() {
            let start = ((y0 + y) * stride + x0) * 4;
            crate::lanes::add_bytes(&mut sums, &image.data[start..start + 4 * w]);
        }
        for (b, block) in sums.chunks(4 * k).enumerate() {
            let mut total = [0u32; 3];
            for px in block.chunks_exact(4) {
                (0..3).for_each(|c| total[c] += u32::from(px[c]));
            }
            (0..3).for_each(|c| totals[c][b] = total[c]);
        }
        let (full, last) = ((k * rows.len()) as f32, (last_columns * rows.len()) as f32);
        for (plane, t) in channels.iter_mut().zip(&totals) {
            plane.extend(t[..bw - 1].iter().map(|&t| t as f32 / full));
            plane.push(t[bw - 1] as f32 / last);
        }
    }
    ColorPlanes {
        width: bw,
        height: bh,
        channels,
    }
}

/// The size that fits `max_side` (0: no limit) keeping the aspect ratio, or None when `size` already fits.
fn fitted(size: (usize, usize), max_side: usize) -> Option<(usize, usize)> {
    let long = size.0.max(size.1);
    if max_side == 0 || long <= max_side {
        return None;
    }
    let scale = max_side as f64 / long as f64;
    Some((
        ((size.0 as f64 * scale).round() as usize).max(1),
        ((size.1 as f64 * scale).round() as usize).max(1),
    ))
}

/// Area-averaging resize of `planes` to `out`. Vertical pass, then horizontal pass, each output the weighted sum of
/// the inputs it covers in ascending order (so every caller gets the same bits for the same values).
fn area_resize(planes: &ColorPlanes, out: (usize, usize)) -> ColorPlanes {
    let ((w, h), (nw, nh)) = ((planes.width, planes.height), out);
    let xs = Taps::new(w, nw);
    let ys = Taps::new(h, nh);
    // Vertical pass first, an output row at a time: its input rows summed into one row of sums (whole rows, which
    // vectorises; zeros beyond it for the padded taps), which then goes through the horizontal pass (a gather per
    // tap). A shrink thus gathers on its output rows only, not on every input row.
    let mut sums = [0, 1, 2].map(|_| vec![0f32; w + xs.most().clamp(2, 6)]);
    let mut channels = [0, 1, 2].map(|_| Vec::with_capacity(nw * nh));
    let horizontal = Horizontal::new(&xs);
    for oy in 0..nh {
        let (first, weights) = ys.of(oy);
        for ((sums, plane), out) in sums
            .iter_mut()
            .zip(&planes.channels)
            .zip(channels.iter_mut())
        {
            let acc = &mut sums[..w];
            acc.fill(0.0);
            for (k, &wgt) in weights.iter().enumerate() {
                let y = first + k;
                for (o, &v) in acc.iter_mut().zip(&plane[y * w..(y + 1) * w]) {
                    *o += v * wgt;
                }
            }
            horizontal.apply(&xs, sums, out);
        }
    }
    ColorPlanes {
        width: nw,
        height: nh,
        channels,
    }
}

/// The horizontal pass of [`area_resize`]. Each output's taps are padded with zero weights to the most any output
/// has, up to 6 (any shrink by less than 5×): a count known at compile time, which unrolls. A zero-weight term adds
/// +0 to a sum that is never −0, so the bits are those of the plain taps.
enum Horizontal {
    P2(Vec<(usize, [f32; 2])>),
    P3(Vec<(usize, [f32; 3])>),
    P4(Vec<(usize, [f32; 4])>),
    P5(Vec<(usize, [f32; 5])>),
    P6(Vec<(usize, [f32; 6])>),
    Plain,
}

impl Horizontal {
    fn new(xs: &Taps) -> Self {
        match xs.most() {
            0..=2 => Horizontal::P2(xs.padded()),
            3 => Horizontal::P3(xs.padded()),
            4 => Horizontal::P4(xs.padded()),
            5 => Horizontal::P5(xs.padded()),
            6 => Horizontal::P6(xs.padded()),
            _ => Horizontal::Plain,
        }
    }

    /// Appends the outputs of `row` (its inputs, then at least as many zeros as the padding) to `out`.
    fn apply(&self, xs: &Taps, row: &[f32], out: &mut Vec<f32>) {
        fn padded<const N: usize>(taps: &[(usize, [f32; N])], row: &[f32], out: &mut Vec<f32>) {
            out.extend(taps.iter().map(|(first, weights)| {
                let seg = &row[*first..*first + N];
                let mut sum = 0f32;
                for k in 0..N {
                    sum += seg[k] * weights[k];
                }
                sum
            }));
        }
        match self {
            Horizontal::P2(t) => padded(t, row, out),
            Horizontal::P3(t) => padded(t, row, out),
            Horizontal::P4(t) => padded(t, row, out),
            Horizontal::P5(t) => padded(t, row, out),
            Horizontal::P6(t) => padded(t, row, out),
            Horizontal::Plain => out.extend((0..xs.first.len()).map(|ox| {
                let (first, weights) = xs.of(ox);
                let mut sum = 0f32;
                for (&v, &wgt) in row[first..first + weights.len()].iter().zip(weights) {
                    sum += v * wgt;
                }
                sum
            })),
        }
    }
}

/// The area-averaging weights of one axis, flat: output `o` covers inputs `first[o]..` with `weights[span[o]]`.
struct Taps {
    first: Vec<usize>,
    span: Vec<(usize, usize)>,
    weights: Vec<f32>,
}

impl Taps {
    fn new(n_in: usize, n_out: usize) -> Self {
        let mut t = Taps {
            first: Vec::with_capacity(n_out),
            span: Vec::with_capacity(n_out),
            weights: Vec::new(),
        };
        for taps in box_weights(n_in, n_out) {
            let start = t.weights.len();
            t.first.push(taps.first().map_or(0, |&(i, _)| i));
            t.weights.extend(taps.iter().map(|&(_, w)| w));
            t.span.push((start, t.weights.len()));
        }
        t
    }

    /// Every output's taps padded with zero weights to `N` (at least [`Taps::most`]).
    fn padded<const N: usize>(&self) -> Vec<(usize, [f32; N])> {
        (0..self.first.len())
            .map(|o| {
                let (first, weights) = self.of(o);
                let mut w = [0f32; N];
                w[..weights.len()].copy_from_slice(weights);
                (first, w)
            })
            .collect()
    }

    /// The most taps any output has.
    fn most(&self) -> usize {
        self.span.iter().map(|(a, b)| b - a).max().unwrap_or(0)
    }

    fn of(&self, o: usize) -> (usize, &[f32]) {
        let (a, b) = self.span[o];
        (self.first[o], &self.weights[a..b])
    }
}

fn box_weights(n_in: usize, n_out: usize) -> Vec<Vec<(usize, f32)>> {
    let ratio = n_in as f64 / n_out as f64;
    (0..n_out)
        .map(|o| {
            let (a, b) = (o as f64 * ratio, (o + 1) as f64 * ratio);
            let mut taps = Vec::new();
            let mut i = a.floor() as usize;
            while (i as f64) < b && i < n_in {
                let lo = a.max(i as f64);
                let hi = b.min((i + 1) as f64);
                if hi > lo {
                    taps.push((i, ((hi - lo) / ratio) as f32));
                }
                i += 1;
            }
            taps
        })
        .collect()
}
