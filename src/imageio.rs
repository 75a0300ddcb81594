//! Image input: decoding (PNG, JPEG, BMP), raw RGBA, size limits, and area-averaging resize to the working frame.

use crate::error::{Error, Result};

/// Default pixel limit: 40 megapixels. Anything larger is refused before a pixel buffer is allocated.
pub const DEFAULT_MAX_PIXELS: u64 = 40_000_000;
/// Smallest side we accept: below this there is no room for an object and a background border.
pub const MIN_SIDE: u32 = 8;

/// An 8-bit RGBA image, row-major, 4 bytes per pixel — the layout of a browser `ImageData`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbaImage {
    width: u32,
    height: u32,
    data: Vec<u8>,
}

impl RgbaImage {
    /// Wraps raw RGBA bytes after checking that `data.len() == 4 * width * height` and the pixel limit.
    pub fn from_rgba(width: u32, height: u32, data: Vec<u8>) -> Result<Self> {
        check_dimensions(width, height, DEFAULT_MAX_PIXELS)?;
        // u64 cannot overflow: both factors are below 2^32 and the area is already bounded by the limit.
        let expected = u64::from(width)
            .saturating_mul(u64::from(height))
            .saturating_mul(4);
        if data.len() as u64 != expected {
            return Err(Error::BadPixels(format!(
                "RGBA data has {} bytes, but {width} x {height} x 4 = {expected} were expected",
                data.len()
            )));
        }
        Ok(RgbaImage {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGBA bytes.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// Consumes the image, returning its RGBA bytes.
    pub fn into_data(self) -> Vec<u8> {
        self.data
    }

    /// RGBA of pixel (x, y); the caller guarantees bounds.
    pub(crate) fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.data[i],
            self.data[i + 1],
            self.data[i + 2],
            self.data[i + 3],
        ]
    }
}

/// Refuses images outside `[MIN_SIDE, …]` per side or above `max_pixels` in area.
pub fn check_dimensions(width: u32, height: u32, max_pixels: u64) -> Result<()> {
    let area = u64::from(width).saturating_mul(u64::from(height));
    if area > max_pixels {
        return Err(Error::TooLarge {
            width: width as u64,
            height: height as u64,
            limit: max_pixels,
        });
    }
    if width < MIN_SIDE || height < MIN_SIDE {
        return Err(Error::TooSmall { width, height });
    }
    Ok(())
}

/// Decodes PNG, JPEG, BMP or TIFF bytes into RGBA with the default pixel limit.
pub fn decode(bytes: &[u8]) -> Result<RgbaImage> {
    decode_with_limit(bytes, DEFAULT_MAX_PIXELS)
}

/// Decodes PNG, JPEG, BMP or TIFF bytes into RGBA (16-bit samples to 8), refusing images above `max_pixels`
/// before decoding them.
#[cfg(feature = "decode")]
pub fn decode_with_limit(bytes: &[u8], max_pixels: u64) -> Result<RgbaImage> {
    use image::ImageFormat;
    use std::io::Cursor;
    if bytes.is_empty() {
        return Err(Error::Decode("the file is empty".into()));
    }
    // The header alone tells the size: a too large or too small PNG or BMP is refused here, before the decoder
    // reserves its row buffers (a 2^31-pixel-wide PNG would otherwise fail with an opaque memory error).
    if let Some((w, h)) = header_dimensions(bytes) {
        check_dimensions(w, h, max_pixels)?;
    }
    let reader = || -> Result<image::ImageReader<Cursor<&[u8]>>> {
        let r = image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(decode_error)?;
        match r.format() {
            Some(ImageFormat::Png | ImageFormat::Jpeg | ImageFormat::Bmp | ImageFormat::Tiff) => {
                Ok(r)
            }
            Some(f) => Err(Error::Decode(format!(
                "unsupported format {f:?} (PNG, JPEG, BMP or TIFF expected)"
            ))),
            None => Err(Error::Decode(
                "not a PNG, JPEG, BMP or TIFF image (unrecognised signature)".into(),
            )),
        }
    };
    let format = reader()?.format();
    if format == Some(ImageFormat::Png) {
        png_palette_check(bytes)?;
    }
    let (w, h) = reader()?.into_dimensions().map_err(decode_error)?;
    check_dimensions(w, h, max_pixels)?;
    if format == Some(ImageFormat::Jpeg) && !jpeg_is_complete(bytes) {
        // The JPEG decoder pads a truncated scan with gray and succeeds; a half-gray image is not what was sent.
        return Err(Error::Decode(
            "the JPEG is truncated (no end-of-image marker after the last scan)".into(),
        ));
    }
    let mut r = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(w);
    limits.max_image_height = Some(h);
    // Room for the decoded buffer at 16 bits per channel plus the RGBA8 copy.
    limits.max_alloc = Some(max_pixels.saturating_mul(16).max(64 << 20));
    r.limits(limits);
    let rgba = r.decode().map_err(decode_error)?.into_rgba8();
    let (w, h) = rgba.dimensions();
    RgbaImage::from_rgba(w, h, rgba.into_raw())
}

/// Without the `decode` feature (the module browsers load, which decode images themselves) there is no decoder;
/// a PNG or BMP header that declares a too large image still gets the clearer "too large".
#[cfg(not(feature = "decode"))]
pub fn decode_with_limit(bytes: &[u8], max_pixels: u64) -> Result<RgbaImage> {
    if let Some((w, h)) = header_dimensions(bytes) {
        check_dimensions(w, h, max_pixels)?;
    }
    Err(Error::NoDecoder)
}

/// A decoder's error as one line (some decoders end their messages with a newline; the CLI prints one line).
#[cfg(feature = "decode")]
fn decode_error(e: impl std::fmt::Display) -> Error {
    Error::Decode(
        e.to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" "),
    )
}

/// Refuses a PNG whose palette (PLTE) is not 1 to 256 entries of three bytes: the `png` crate (0.18) indexes
/// such a palette out of bounds and panics, and bad input must be an error.
#[cfg(feature = "decode")]
fn png_palette_check(bytes: &[u8]) -> Result<()> {
    let mut i = 8;
    while let Some(head) = bytes.get(i..i + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        match &head[4..8] {
            b"PLTE" if len == 0 || len % 3 != 0 || len > 3 * 256 => {
                return Err(Error::Decode(format!(
                    "the PNG palette (PLTE) has {len} bytes: it must be 1 to 256 RGB entries of 3 bytes"
                )))
            }
            // The palette comes before the image data; the decoder checks the rest.
            b"IDAT" | b"IEND" => return Ok(()),
            _ => {}
        }
        i = i.saturating_add(12).saturating_add(len);
    }
    Ok(())
}

/// Width and height declared by a PNG (IHDR) or BMP (BITMAPINFOHEADER or later) header, if the bytes start with one.
/// The values are only used to refuse early; the decoder still validates the header.
pub fn header_dimensions(bytes: &[u8]) -> Option<(u32, u32)> {
    let be = |i: usize| {
        bytes
            .get(i..i + 4)
            .and_then(|b| b.try_into().ok())
            .map(u32::from_be_bytes)
    };
    let le = |i: usize| {
        bytes
            .get(i..i + 4)
            .and_then(|b| b.try_into().ok())
            .map(i32::from_le_bytes)
    };
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.get(12..16) == Some(b"IHDR") {
        return Some((be(16)?, be(20)?));
    }
    // BMP: the info header starts at 14 with its own size; 40 and up carry signed 32-bit width and height
    // (negative height = top-down rows).
    if bytes.starts_with(b"BM") && le(14).is_some_and(|size| size >= 40) {
        return Some((le(18)?.unsigned_abs(), le(22)?.unsigned_abs()));
    }
    None
}

/// Whether a JPEG's last scan is followed by an end-of-image marker: walks the marker segments (lengths) and the
/// entropy-coded data (where 0xFF is always stuffed as 0xFF00 or followed by a restart marker), so a thumbnail's
/// EOI inside an APP segment does not count.
pub fn jpeg_is_complete(bytes: &[u8]) -> bool {
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return false;
    }
    let mut i = 2;
    loop {
        // Skip fill bytes before a marker.
        while bytes.get(i) == Some(&0xFF) && bytes.get(i + 1) == Some(&0xFF) {
            i += 1;
        }
        let (Some(&0xFF), Some(&marker)) = (bytes.get(i), bytes.get(i + 1)) else {
            return false;
        };
        i += 2;
        match marker {
            0xD9 => return true,
            // Stand-alone markers: TEM and RST0–7 have no length.
            0x01 | 0xD0..=0xD7 => continue,
            _ => {}
        }
        let Some(len) = bytes
            .get(i..i + 2)
            .map(|b| usize::from(u16::from_be_bytes([b[0], b[1]])))
        else {
            return false;
        };
        if len < 2 {
            return false;
        }
        i += len;
        if marker == 0xDA {
            // Entropy-coded data runs until a 0xFF that is neither stuffing (0x00) nor a restart marker.
            loop {
                match (bytes.get(i), bytes.get(i + 1)) {
                    (Some(&0xFF), Some(&(0x00 | 0xD0..=0xD7))) => i += 2,
                    (Some(&0xFF), Some(_)) => break,
                    (Some(_), _) => i += 1,
                    (None, _) => return false,
                }
            }
        }
    }
}

/// Encodes an RGBA image as PNG bytes (for the CLI's outputs and the page's downloads).
pub fn encode_png(img: &RgbaImage) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| Error::Decode(format!("cannot encode PNG: {e}"));
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, img.width(), img.height());
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    let mut writer = encoder.write_header().map_err(err)?;
    writer.write_image_data(img.data()).map_err(err)?;
    writer.finish().map_err(err)?;
    Ok(out)
}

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
        if img.data.chunks_exact(4).all(|px| px[3] == 255) {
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
        let w = self.width;
        area_resize((w, self.height), (nw, nh), |y, rows| {
            for (row, plane) in rows.iter_mut().zip(&self.channels) {
                row[..w].copy_from_slice(&plane[y * w..(y + 1) * w]);
            }
        })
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

/// For each output sample, the input samples it covers with their fractional weights (summing to 1).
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
        if image.data.chunks_exact(4).all(|px| px[3] == 255) {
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

    /// The view as planes (a copy).
    pub fn to_planes(&self) -> ColorPlanes {
        match self {
            ImageView::Opaque { image, rect } => {
                let (x0, y0, w, h) = *rect;
                let stride = image.width as usize;
                let mut channels = [0, 1, 2].map(|_| Vec::with_capacity(w * h));
                for y in y0..y0 + h {
                    let row = &image.data[(y * stride + x0) * 4..(y * stride + x0 + w) * 4];
                    for px in row.chunks_exact(4) {
                        for (plane, &v) in channels.iter_mut().zip(px) {
                            plane.push(f32::from(v));
                        }
                    }
                }
                ColorPlanes {
                    width: w,
                    height: h,
                    channels,
                }
            }
            ImageView::Planes(p) => p.clone(),
        }
    }

    /// [`ColorPlanes::resized`] of the view, without making its full-size planes.
    pub fn resized(&self, nw: usize, nh: usize) -> ColorPlanes {
        match self {
            ImageView::Planes(p) => p.resized(nw, nh),
            ImageView::Opaque { .. } if (nw, nh) == (self.width(), self.height()) => {
                self.to_planes()
            }
            ImageView::Opaque { image, rect } => {
                let stride = image.width as usize;
                let data = &image.data;
                area_resize((rect.2, rect.3), (nw, nh), |y, rows| {
                    let start = ((rect.1 + y) * stride + rect.0) * 4;
                    let bytes = &data[start..start + rect.2 * 4];
                    let [r, g, b] = rows;
                    for (((px, r), g), b) in bytes.chunks_exact(4).zip(r).zip(g).zip(b) {
                        (*r, *g, *b) = (f32::from(px[0]), f32::from(px[1]), f32::from(px[2]));
                    }
                })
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

    /// Each channel's median over the view's border pixels.
    pub fn border_medians(&self) -> [f32; 3] {
        let (w, h) = (self.width(), self.height());
        [0, 1, 2].map(|c| {
            let mut v: Vec<f32> = crate::threshold::border_indices(w, h)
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

/// Area-averaging resize of three planes of `size` to `out`; `fill_row(y, rows)` writes input row `y` of each
/// channel into `rows`. Horizontal pass, then vertical pass, each output the weighted sum of the inputs it covers
/// in ascending order (so every caller gets the same bits for the same values).
fn area_resize(
    size: (usize, usize),
    out: (usize, usize),
    fill_row: impl Fn(usize, &mut [Vec<f32>; 3]),
) -> ColorPlanes {
    let ((w, h), (nw, nh)) = (size, out);
    let xs = Taps::new(w, nw);
    let ys = Taps::new(h, nh);
    let mut rows = [vec![0f32; w], vec![0f32; w], vec![0f32; w]];
    let mut tmp = [vec![0f32; nw * h], vec![0f32; nw * h], vec![0f32; nw * h]];
    // Up to FIXED taps an output (any shrink by less than 5×), each output's taps are padded with zero weights to
    // a fixed count, which unrolls; a zero-weight term adds +0 to a non-negative sum, so the bits are the same.
    let padded = xs.padded::<FIXED>();
    if padded.is_some() {
        for row in &mut rows {
            row.resize(w + FIXED, 0.0);
        }
    }
    for y in 0..h {
        fill_row(y, &mut rows);
        for (row, tmp) in rows.iter().zip(tmp.iter_mut()) {
            let out = &mut tmp[y * nw..(y + 1) * nw];
            match &padded {
                Some(padded) => {
                    for (o, (first, weights)) in out.iter_mut().zip(padded) {
                        let seg = &row[*first..*first + FIXED];
                        let mut sum = 0f32;
                        for k in 0..FIXED {
                            sum += seg[k] * weights[k];
                        }
                        *o = sum;
                    }
                }
                None => {
                    for (ox, o) in out.iter_mut().enumerate() {
                        let (first, weights) = xs.of(ox);
                        let mut sum = 0f32;
                        for (&v, &wgt) in row[first..first + weights.len()].iter().zip(weights) {
                            sum += v * wgt;
                        }
                        *o = sum;
                    }
                }
            }
        }
    }
    // Row by row: each output row accumulates its input rows in ascending order, which vectorises.
    let channels = tmp.each_ref().map(|tmp| {
        let mut plane = vec![0f32; nw * nh];
        for (oy, row) in plane.chunks_exact_mut(nw).enumerate() {
            let (first, weights) = ys.of(oy);
            for (k, &wgt) in weights.iter().enumerate() {
                let src = &tmp[(first + k) * nw..(first + k + 1) * nw];
                for (o, &v) in row.iter_mut().zip(src) {
                    *o += v * wgt;
                }
            }
        }
        plane
    });
    ColorPlanes {
        width: nw,
        height: nh,
        channels,
    }
}

/// Taps of the unrolled horizontal pass of [`area_resize`].
const FIXED: usize = 6;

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

    /// Every output's taps padded with zero weights to `N`, when none has more.
    fn padded<const N: usize>(&self) -> Option<Vec<(usize, [f32; N])>> {
        (0..self.first.len())
            .map(|o| {
                let (first, weights) = self.of(o);
                (weights.len() <= N).then(|| {
                    let mut w = [0f32; N];
                    w[..weights.len()].copy_from_slice(weights);
                    (first, w)
                })
            })
            .collect()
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgba_length_is_checked() {
        assert!(matches!(
            RgbaImage::from_rgba(10, 10, vec![0; 399]),
            Err(Error::BadPixels(_))
        ));
        assert!(RgbaImage::from_rgba(10, 10, vec![0; 400]).is_ok());
    }

    #[test]
    fn too_small_and_too_large_are_refused() {
        assert!(matches!(
            check_dimensions(1, 1, DEFAULT_MAX_PIXELS),
            Err(Error::TooSmall { .. })
        ));
        assert!(matches!(
            check_dimensions(60_000, 60_000, DEFAULT_MAX_PIXELS),
            Err(Error::TooLarge { .. })
        ));
    }

    #[test]
    fn area_average_halving_is_the_block_mean() {
        let img = RgbaImage::from_rgba(
            8,
            8,
            (0..64)
                .flat_map(|i| {
                    if (i % 8) < 4 {
                        [0, 0, 0, 255]
                    } else {
                        [200, 100, 50, 255]
                    }
                })
                .collect(),
        )
        .unwrap();
        let p = ColorPlanes::from_rgba(&img).resized(4, 4);
        assert_eq!(p.channels[0][0], 0.0);
        assert_eq!(p.channels[0][3], 200.0);
        let p = ColorPlanes::from_rgba(&img).resized(3, 3);
        // The middle column straddles the edge: 1/3 of 8/3 columns are dark... mean lies strictly between.
        assert!(p.channels[0][1] > 0.0 && p.channels[0][1] < 200.0);
        let total: f32 = p.channels[1].iter().sum::<f32>() / 9.0;
        assert!((total - 50.0).abs() < 1e-3, "mean is preserved: {total}");
    }

    #[test]
    fn garbage_bytes_are_a_decode_error() {
        assert!(matches!(decode(b""), Err(Error::Decode(_))));
        assert!(matches!(
            decode(b"hello, this is not an image"),
            Err(Error::Decode(_))
        ));
        let png = encode_png(&RgbaImage::from_rgba(16, 16, vec![128; 1024]).unwrap()).unwrap();
        assert_eq!(decode(&png).unwrap().width(), 16);
        assert!(matches!(
            decode(&png[..png.len() / 2]),
            Err(Error::Decode(_))
        ));
    }
}
