//! The paper's test-image protocol (§VI.B): a reference turned digitally, its corners filled with the background.

use super::{border_indices, RgbaImage};
use crate::geometry::rotate_offset;
use crate::math;

/// Median colour of the image border, per channel: the "background colour" of the paper's protocol.
pub fn border_median(img: &RgbaImage) -> [u8; 3] {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut out = [0u8; 3];
    for (c, o) in out.iter_mut().enumerate() {
        // The value of rank n / 2 from a histogram: a byte needs no sort.
        let mut counts = [0usize; 256];
        let mut n = 0;
        for i in border_indices(w, h) {
            counts[img.data()[4 * i + c] as usize] += 1;
            n += 1;
        }
        let mut below = 0;
        for (v, &k) in counts.iter().enumerate() {
            below += k;
            if below > n / 2 {
                *o = v as u8;
                break;
            }
        }
    }
    out
}

/// The paper's test-image protocol (§VI.B): rotate the reference CCW by `angle_deg` about the image centre
/// (bilinear) and fill the exposed corners with `fill` (default: the border median colour).
pub fn rotate_image(img: &RgbaImage, angle_deg: f64, fill: Option<[u8; 3]>) -> RgbaImage {
    let fill = fill.unwrap_or_else(|| border_median(img));
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (cx, cy) = (w as f64 / 2.0, h as f64 / 2.0);
    let (s, c) = math::sin_cos(angle_deg.to_radians());
    let mut data = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        for x in 0..w {
            // Inverse map: a test offset rotated by −θ is the reference offset.
            let (u, v) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            let (rx, ry) = rotate_offset(c, -s, u, v);
            let (fx, fy) = (cx + rx - 0.5, cy + ry - 0.5);
            let (x0, y0) = (fx.floor(), fy.floor());
            let (ax, ay) = (fx - x0, fy - y0);
            let mut px = [0f64; 4];
            for (dy, wy) in [(0i64, 1.0 - ay), (1, ay)] {
                for (dx, wx) in [(0i64, 1.0 - ax), (1, ax)] {
                    let (sx, sy) = (x0 as i64 + dx, y0 as i64 + dy);
                    let src = if sx >= 0 && sy >= 0 && (sx as usize) < w && (sy as usize) < h {
                        img.pixel(sx as u32, sy as u32)
                    } else {
                        [fill[0], fill[1], fill[2], 255]
                    };
                    for k in 0..4 {
                        px[k] += wx * wy * src[k] as f64;
                    }
                }
            }
            data.extend(px.iter().map(|v| v.round().clamp(0.0, 255.0) as u8));
        }
    }
    RgbaImage::from_rgba(w as u32, h as u32, data).unwrap_or_else(|_| img.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_border_median_is_the_middle_value_of_the_sorted_border() {
        let (w, h) = (11u32, 9u32);
        let data: Vec<u8> = (0..w * h)
            .flat_map(|i| [(i * 37 % 251) as u8, (i % 5) as u8, 200, 255])
            .collect();
        let img = RgbaImage::from_rgba(w, h, data).unwrap();
        let want = [0, 1, 2].map(|c| {
            let mut v: Vec<u8> = border_indices(w as usize, h as usize)
                .map(|i| img.data()[4 * i + c])
                .collect();
            v.sort_unstable();
            v[v.len() / 2]
        });
        assert_eq!(border_median(&img), want);
        assert_eq!(want[2], 200);
    }

    #[test]
    fn rotating_by_90_is_exact() {
        let (w, h) = (10u32, 10u32);
        let data: Vec<u8> = (0..w * h)
            .flat_map(|i| [(i * 2) as u8, (i * 3) as u8, 7, 255])
            .collect();
        let img = RgbaImage::from_rgba(w, h, data).unwrap();
        let r = rotate_image(&img, 90.0, Some([0, 0, 0]));
        // CCW 90°: the pixel at (x, y) goes to (y, w - 1 - x).
        for y in 0..h {
            for x in 0..w {
                assert_eq!(r.pixel(y, w - 1 - x), img.pixel(x, y));
            }
        }
        let back = rotate_image(&rotate_image(&r, 90.0, None), 180.0, None);
        assert_eq!(back, img);
    }
}
