//! Decoding image files into RGBA (by the `image` crate) and encoding PNG.

use super::{check_dimensions, RgbaImage, DEFAULT_MAX_PIXELS};
use crate::error::{Error, Result};

/// Decodes PNG, JPEG, BMP or TIFF bytes into RGBA with the default pixel limit.
pub fn decode(bytes: &[u8]) -> Result<RgbaImage> {
    decode_with_limit(bytes, DEFAULT_MAX_PIXELS)
}

/// Decodes PNG, JPEG, BMP or TIFF bytes into RGBA (16-bit samples to 8), refusing images above `max_pixels`
/// before decoding them.
#[cfg(feature = "decode")]
pub fn decode_with_limit(bytes: &[u8], max_pixels: u64) -> Result<RgbaImage> {
    use ::image::ImageFormat;
    use std::io::Cursor;
    if bytes.is_empty() {
        return Err(Error::Decode("the file is empty".into()));
    }
    // The header alone tells the size: a too large or too small PNG or BMP is refused here, before the decoder
    // reserves its row buffers (a 2^31-pixel-wide PNG would otherwise fail with an opaque memory error).
    if let Some((w, h)) = header_dimensions(bytes) {
        check_dimensions(w, h, max_pixels)?;
    }
    let reader = || -> Result<::image::ImageReader<Cursor<&[u8]>>> {
        let r = ::image::ImageReader::new(Cursor::new(bytes))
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
    let mut limits = ::image::Limits::default();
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
