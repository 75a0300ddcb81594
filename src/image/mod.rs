//! Image in: RGBA images and their limits, decoding, colour planes and views, resize to the working frame, and
//! the paper's rotation protocol for making test images.

mod decode;
mod planes;
mod rotate;

pub use decode::{decode, decode_with_limit, encode_png, header_dimensions, jpeg_is_complete};
pub use planes::{ColorPlanes, ImageView};
pub use rotate::{border_median, rotate_image};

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
            image: None,
        });
    }
    if width < MIN_SIDE || height < MIN_SIDE {
        return Err(Error::TooSmall {
            width,
            height,
            min_side: MIN_SIDE,
            image: None,
        });
    }
    Ok(())
}

/// Indices of the pixels on the image border (top and bottom rows, left and right columns).
pub(crate) fn border_indices(w: usize, h: usize) -> impl Iterator<Item = usize> {
    let top = 0..w;
    let bottom = (h - 1) * w..h * w;
    let sides = (1..h - 1).flat_map(move |y| [y * w, y * w + w - 1]);
    top.chain(bottom).chain(sides)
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
    fn area_average_is_the_exact_mean_of_the_covered_area_for_every_factor() {
        // A 23 × 17 ramp with a hash, each output checked against the area integral in f64: shrinks with up to
        // 6 taps (padded), a 16-tap shrink (unpadded), an enlargement, and rows and columns resized unevenly.
        let (w, h) = (23usize, 17usize);
        let value = |x: usize, y: usize, c: usize| ((x * 7 + y * 13 + c * 5) % 31) as f64 * 8.0;
        let img = RgbaImage::from_rgba(
            w as u32,
            h as u32,
            (0..w * h)
                .flat_map(|i| {
                    let (x, y) = (i % w, i / w);
                    [0, 1, 2]
                        .map(|c| value(x, y, c) as u8)
                        .into_iter()
                        .chain([255])
                })
                .collect(),
        )
        .unwrap();
        let planes = ColorPlanes::from_rgba(&img);
        // The length of [a, b) inside pixel i.
        let overlap = |i: usize, a: f64, b: f64| (b.min(i as f64 + 1.0) - a.max(i as f64)).max(0.0);
        for (nw, nh) in [(10, 8), (4, 3), (1, 1), (30, 20), (23, 5), (7, 17)] {
            let p = planes.resized(nw, nh);
            let (rx, ry) = (w as f64 / nw as f64, h as f64 / nh as f64);
            for (oy, ox, c) in
                (0..nh).flat_map(|oy| (0..nw).flat_map(move |ox| (0..3).map(move |c| (oy, ox, c))))
            {
                let (x0, y0) = (ox as f64 * rx, oy as f64 * ry);
                let mut sum = 0.0;
                for y in 0..h {
                    for x in 0..w {
                        sum += value(x, y, c) * overlap(x, x0, x0 + rx) * overlap(y, y0, y0 + ry);
                    }
                }
                let got = f64::from(p.channels[c][oy * nw + ox]);
                assert!(
                    (got - sum / (rx * ry)).abs() < 1e-3,
                    "{nw}x{nh} at ({ox}, {oy}) channel {c}: {got}"
                );
            }
        }
    }

    #[test]
    fn block_shrink_is_block_means_then_the_area_average() {
        // 13 × 8, each pixel's red its column, green its row: 3 × 3 blocks, the last column and row narrower.
        let img = RgbaImage::from_rgba(
            13,
            8,
            (0..104u8).flat_map(|i| [i % 13, i / 13, 9, 255]).collect(),
        )
        .unwrap();
        let blocks = |red: &[f32], green: &[f32]| ColorPlanes {
            width: red.len(),
            height: green.len(),
            channels: [
                red.repeat(green.len()),
                green.iter().flat_map(|&g| vec![g; red.len()]).collect(),
                vec![9.0; red.len() * green.len()],
            ],
        };
        let view = ImageView::new(&img, None);
        // Fitting 4: 13 × 8 shrinks to 4 × 2 (3.25 and 4 times), so 3 × 3 block means are area-averaged to 4 × 2.
        let coarse = view.block_shrunk_to_fit(4).unwrap();
        assert_eq!((coarse.width, coarse.height), (4, 2));
        let expected = blocks(&[1.0, 4.0, 7.0, 10.0, 12.0], &[1.0, 4.0, 6.5]).resized(4, 2);
        assert_eq!(coarse.channels, expected.channels);
        // A region of interest is cut before the blocks.
        let roi = ImageView::new(&img, Some((1, 1, 12, 7)))
            .block_shrunk_to_fit(4)
            .unwrap();
        let expected = blocks(&[2.0, 5.0, 8.0, 11.0], &[2.0, 5.0, 7.0]).resized(4, 2);
        assert_eq!(roi.channels, expected.channels);
        // Not for a shrink of less than 2, nor for none.
        assert!(view.block_shrunk_to_fit(8).is_none());
        assert!(view.block_shrunk_to_fit(13).is_none());
    }

    #[test]
    fn a_grey_image_stored_as_rgb_is_monochrome_and_one_coloured_pixel_is_not() {
        // Grey levels with JPEG's rounding (a channel a level or two off), in an opaque and a transparent image.
        let grey = |alpha: u8| -> Vec<u8> {
            (0..64u8)
                .flat_map(|i| [i * 3, i * 3 + (i % 2), (i * 3).saturating_sub(i % 2), alpha])
                .collect()
        };
        for alpha in [255, 128] {
            let img = RgbaImage::from_rgba(8, 8, grey(alpha)).unwrap();
            assert!(ImageView::new(&img, None).is_monochrome(), "alpha {alpha}");
            let mut data = grey(alpha);
            data[4 * 37..4 * 37 + 3].copy_from_slice(&[200, 40, 30]);
            let img = RgbaImage::from_rgba(8, 8, data).unwrap();
            assert!(!ImageView::new(&img, None).is_monochrome(), "alpha {alpha}");
            // Outside a region of interest the red pixel does not count.
            assert!(ImageView::new(&img, Some((0, 0, 8, 4))).is_monochrome());
        }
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
