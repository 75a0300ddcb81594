//! PNG, JPEG and BMP to RGBA8, called by [`crate::imageio::decode_with_limit`]. This replaced the `image` crate
//! 0.25, whose generic decoding and colour-conversion machinery (and the `png` crate's 16 KB CRC table) were more
//! than half of the WebAssembly module; the decoded bytes are the same as `image`'s `decode().into_rgba8()`.
//!
//! - PNG is read here (chunks, filters, Adam7, palette and tRNS expansion) with `fdeflate` inflating, as `png` 0.18
//!   with `Transformations::EXPAND` read it for `image`; 16-bit samples become `(v + 128) / 257` as in `image`.
//! - JPEG goes through `zune-jpeg` with the options `image` set (lenient, RGB out for YCbCr, CMYK and YCCK).
//! - BMP is read here after `image`'s BMP decoder, variant for variant: core and V1–V5 info headers, 1/2/4/8-bit
//!   palettes, RLE4, RLE8, 16/24/32-bit, bit fields (with alpha from V3 on), top-down rows.
//!
//! Errors are `Error::Decode` with a one-line message; each decoder checks the size from its header with
//! [`check_dimensions`] before allocating pixels.

use crate::error::{Error, Result};
use crate::imageio::check_dimensions;

/// The formats we decode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Png,
    Jpeg,
    Bmp,
}

/// Signatures recognised (after `image`'s table), with a mask for the don't-care bytes of WebP and AVIF.
const SIGNATURES: [(&[u8], &[u8], &str); 22] = [
    (b"\x89PNG\r\n\x1a\n", b"", "Png"),
    (&[0xff, 0xd8, 0xff], b"", "Jpeg"),
    (b"GIF89a", b"", "Gif"),
    (b"GIF87a", b"", "Gif"),
    (b"RIFF\0\0\0\0WEBP", b"\xFF\xFF\xFF\xFF\0\0\0\0", "WebP"),
    (b"MM\x00*", b"", "Tiff"),
    (b"II*\x00", b"", "Tiff"),
    (b"DDS ", b"", "Dds"),
    (b"BM", b"", "Bmp"),
    (&[0, 0, 1, 0], b"", "Ico"),
    (b"#?RADIANCE", b"", "Hdr"),
    (b"\0\0\0\0ftypavif", b"\xFF\xFF\0\0", "Avif"),
    (&[0x76, 0x2f, 0x31, 0x01], b"", "OpenExr"),
    (b"qoif", b"", "Qoi"),
    (b"P1", b"", "Pnm"),
    (b"P2", b"", "Pnm"),
    (b"P3", b"", "Pnm"),
    (b"P4", b"", "Pnm"),
    (b"P5", b"", "Pnm"),
    (b"P6", b"", "Pnm"),
    (b"P7", b"", "Pnm"),
    (b"farbfeld", b"", "Farbfeld"),
];

/// The format named by the first bytes, or the one-line error for everything else.
pub(crate) fn sniff(bytes: &[u8]) -> Result<Format> {
    let found = SIGNATURES.iter().find(|(sig, mask, _)| {
        bytes.len() >= sig.len()
            && sig
                .iter()
                .enumerate()
                .all(|(i, &s)| bytes[i] & mask.get(i).copied().unwrap_or(0xFF) == s)
    });
    match found.map(|s| s.2) {
        Some("Png") => Ok(Format::Png),
        Some("Jpeg") => Ok(Format::Jpeg),
        Some("Bmp") => Ok(Format::Bmp),
        Some(name) => Err(Error::Decode(format!(
            "unsupported format {name} (PNG, JPEG or BMP expected)"
        ))),
        None => Err(Error::Decode(
            "not a PNG, JPEG or BMP image (unrecognised signature)".into(),
        )),
    }
}

/// A decoder's error as one line (some decoders end their messages with a newline; the CLI prints one line).
fn decode_error(format: &str, e: impl std::fmt::Display) -> Error {
    let text = e.to_string();
    Error::Decode(format!(
        "{format}: {}",
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    ))
}

/// A decoded image: width, height, RGBA8 bytes.
pub(crate) type Decoded = (u32, u32, Vec<u8>);

/// A zeroed buffer of `w × h × channels` bytes, or an error where that does not fit the address space (wasm32 with
/// a pixel limit raised far above the default).
fn zeroed(w: u32, h: u32, channels: usize) -> Result<Vec<u8>> {
    (w as usize)
        .checked_mul(h as usize)
        .and_then(|n| n.checked_mul(channels))
        .map(|n| vec![0u8; n])
        .ok_or_else(|| Error::Decode("the image is too large for this platform".into()))
}

/// 8-bit samples with `channels` per pixel (1 gray, 2 gray + alpha, 3 RGB, 4 RGBA) to RGBA8.
fn to_rgba8(samples: &[u8], channels: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(samples.len() / channels * 4);
    for px in samples.chunks_exact(channels) {
        let rgba = match channels {
            1 => [px[0], px[0], px[0], 255],
            2 => [px[0], px[0], px[0], px[1]],
            3 => [px[0], px[1], px[2], 255],
            _ => [px[0], px[1], px[2], px[3]],
        };
        out.extend_from_slice(&rgba);
    }
    out
}

/// A PNG error (the message is prefixed with "PNG: ").
fn png_error(message: impl std::fmt::Display) -> Error {
    Error::Decode(format!("PNG: {message}"))
}

/// PNG, read here as the `png` crate 0.18 reads it with `Transformations::EXPAND` (what `image` asked for), so that
/// no CRC table and no general-purpose chunk machinery lands in the module; inflating is `fdeflate`'s, as in `png`.
///
/// What `png` checks, this checks: every chunk's CRC (an ancillary chunk with a bad CRC is dropped, a critical one
/// is an error), IHDR first and valid, no unknown critical chunk, PLTE 3–768 bytes and only once, a palette before
/// the image data of an indexed image, consecutive IDAT chunks followed by at least the next chunk's header, and
/// enough image data. Like `png` it ignores the zlib checksum, data past the image's last row, chunks after the
/// IDAT sequence and a tRNS chunk that is malformed or comes after IDAT. APNG frames after the default image are
/// not read (neither did `image`). A PLTE whose length is not a multiple of 3 loses its incomplete entry here;
/// `png` 0.18 panicked on it.
pub(crate) fn png(bytes: &[u8], max_pixels: u64) -> Result<Decoded> {
    let table: [u32; 256] = std::array::from_fn(|n| {
        (0..8).fold(n as u32, |c, _| {
            if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            }
        })
    });
    let crc = |data: &[u8]| {
        !data.iter().fold(!0u32, |c, &b| {
            table[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8)
        })
    };
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    // One chunk at `pos`: (type, data, whether its CRC is right, position of the next chunk).
    let chunk = |pos: usize| -> Result<([u8; 4], &[u8], bool, usize)> {
        let eof = || png_error("unexpected end of file");
        let head = bytes.get(pos..pos + 8).ok_or_else(eof)?;
        let len = be(head) as usize;
        let kind = [head[4], head[5], head[6], head[7]];
        let end = len.checked_add(12).and_then(|n| n.checked_add(pos));
        let end = end.ok_or_else(eof)?;
        let all = bytes.get(pos + 4..end).ok_or_else(eof)?;
        let (body, sum) = all.split_at(len + 4);
        Ok((kind, &body[4..], crc(body) == be(sum), end))
    };

    // IHDR.
    let (kind, ihdr, crc_ok, mut pos) = chunk(8)?;
    if &kind != b"IHDR" {
        return Err(png_error("the first chunk is not IHDR"));
    }
    if ihdr.len() != 13 {
        return Err(png_error("IHDR has the wrong length"));
    }
    if !crc_ok {
        return Err(png_error("CRC error in the IHDR chunk"));
    }
    let (w, h) = (be(&ihdr[0..4]), be(&ihdr[4..8]));
    let (bits, color) = (ihdr[8], ihdr[9]);
    if w == 0 || h == 0 {
        return Err(png_error("invalid image dimensions"));
    }
    let channels = match color {
        0 | 3 => 1,
        2 => 3,
        4 => 2,
        6 => 4,
        _ => return Err(png_error(format!("invalid color type {color}"))),
    };
    let valid_depth = match bits {
        1 | 2 | 4 => color == 0 || color == 3,
        8 => true,
        16 => color != 3,
        _ => false,
    };
    if !valid_depth {
        return Err(png_error(format!(
            "invalid bit depth {bits} for color type {color}"
        )));
    }
    if ihdr[10] != 0 || ihdr[11] != 0 || ihdr[12] > 1 {
        return Err(png_error("unknown compression, filter or interlace method"));
    }
    let interlaced = ihdr[12] == 1;
    check_dimensions(w, h, max_pixels)?;

    // Chunks up to the image data.
    let mut palette: Option<&[u8]> = None;
    let mut trns: Option<&[u8]> = None;
    let mut idat = Vec::new();
    let mut frames = 0;
    loop {
        let (kind, data, crc_ok, next) = chunk(pos)?;
        let critical = kind[0] & 32 == 0;
        // APNG chunks `png` checks before their CRC: no frame data before the default image, fcTL 26 bytes.
        if &kind == b"fdAT" || (&kind == b"fcTL" && data.len() != 26) {
            return Err(png_error(format!(
                "unexpected {} chunk",
                String::from_utf8_lossy(&kind)
            )));
        }
        if !crc_ok {
            if critical {
                return Err(png_error(format!(
                    "CRC error in the {} chunk",
                    String::from_utf8_lossy(&kind)
                )));
            }
            pos = next;
            continue;
        }
        match &kind {
            b"IDAT" => {
                if color == 3 && palette.is_none() {
                    return Err(png_error("an indexed image without a PLTE chunk"));
                }
                idat.extend_from_slice(data);
                pos = next;
                // The rest of the sequence; the header of the chunk after it must be there.
                loop {
                    let head = bytes
                        .get(pos + 4..pos + 8)
                        .ok_or_else(|| png_error("unexpected end of file"))?;
                    if head != b"IDAT" {
                        break;
                    }
                    let (_, data, crc_ok, next) = chunk(pos)?;
                    if !crc_ok {
                        return Err(png_error("CRC error in the IDAT chunk"));
                    }
                    idat.extend_from_slice(data);
                    pos = next;
                }
                break;
            }
            b"PLTE" => {
                if !(3..=768).contains(&data.len()) {
                    return Err(png_error("PLTE has the wrong length"));
                }
                if palette.is_some() {
                    return Err(png_error("more than one PLTE chunk"));
                }
                palette = Some(data);
            }
            b"IHDR" => return Err(png_error("more than one IHDR chunk")),
            // A frame control before IDAT describes the default image: sequence 0, 1, …, the whole frame.
            b"fcTL" => {
                let field = |i: usize| be(&data[i..i + 4]);
                if field(0) != frames
                    || (field(4), field(8), field(12), field(16)) != (w, h, 0, 0)
                    || data[24] > 2
                    || data[25] > 1
                {
                    return Err(png_error("invalid fcTL chunk"));
                }
                frames += 1;
            }
            b"IEND" => return Err(png_error("no image data")),
            b"tRNS" if trns.is_none() && (1..=256).contains(&data.len()) => {
                trns = match color {
                    0 if data.len() >= 2 => Some(data),
                    2 if data.len() >= 6 => Some(data),
                    3 if palette.is_some() => Some(data),
                    _ => None,
                };
            }
            _ if critical => {
                return Err(png_error(format!(
                    "unknown critical chunk {}",
                    String::from_utf8_lossy(&kind)
                )))
            }
            _ => {}
        }
        pos = next;
    }

    // Inflate exactly the filtered rows of the image (or of its seven Adam7 passes).
    let (wu, hu) = (w as usize, h as usize);
    let bits_pp = channels * usize::from(bits);
    let passes: &[(usize, usize, usize, usize)] = if interlaced {
        &[
            (0, 0, 8, 8),
            (4, 0, 8, 8),
            (0, 4, 4, 8),
            (2, 0, 4, 4),
            (0, 2, 2, 4),
            (1, 0, 2, 2),
            (0, 1, 1, 2),
        ]
    } else {
        &[(0, 0, 1, 1)]
    };
    let too_large = || png_error("the image is too large for this platform");
    let mut raw_len = 0usize;
    for &(x0, y0, dx, dy) in passes {
        let (pw, ph) = (
            wu.saturating_sub(x0).div_ceil(dx),
            hu.saturating_sub(y0).div_ceil(dy),
        );
        if pw > 0 && ph > 0 {
            let row = pw.checked_mul(bits_pp).ok_or_else(too_large)?.div_ceil(8) + 1;
            raw_len = row
                .checked_mul(ph)
                .and_then(|n| n.checked_add(raw_len))
                .ok_or_else(too_large)?;
        }
    }
    let mut raw = vec![0u8; raw_len];
    let mut inflater = fdeflate::Decompressor::new();
    inflater.ignore_adler32();
    let (_, n) = inflater
        .read(&idat, &mut raw, 0, true)
        .map_err(|e| png_error(format!("corrupt deflate stream ({e:?})")))?;
    if n < raw_len {
        return Err(png_error("not enough image data"));
    }
    drop(idat);

    // Palette with alpha (as `png` builds it: missing entries black, a tRNS longer than the palette ignored).
    let mut rgba_palette = [[0u8, 0, 0, 255]; 256];
    if let Some(p) = palette {
        let alphas = trns.filter(|t| t.len() <= p.len() / 3).unwrap_or(&[]);
        for (i, (entry, rgb)) in rgba_palette.iter_mut().zip(p.chunks_exact(3)).enumerate() {
            *entry = [
                rgb[0],
                rgb[1],
                rgb[2],
                alphas.get(i).copied().unwrap_or(255),
            ];
        }
    }
    let to8 = |v: u16| ((u32::from(v) + 128) / 257) as u8;

    // Unfilter each pass in place and write its pixels to RGBA8.
    let bpp = bits_pp.div_ceil(8);
    let mut out = zeroed(w, h, 4)?;
    let mut start = 0;
    for &(x0, y0, dx, dy) in passes {
        let (pw, ph) = (
            wu.saturating_sub(x0).div_ceil(dx),
            hu.saturating_sub(y0).div_ceil(dy),
        );
        if pw == 0 || ph == 0 {
            continue;
        }
        let row_len = (pw * bits_pp).div_ceil(8);
        let pass = &mut raw[start..start + (row_len + 1) * ph];
        start += pass.len();
        let zeros = vec![0u8; row_len];
        for py in 0..ph {
            let (done, rest) = pass.split_at_mut(py * (row_len + 1));
            let prior = if py == 0 {
                &zeros[..]
            } else {
                &done[done.len() - row_len..]
            };
            let (filter, row) = rest[..row_len + 1].split_at_mut(1);
            unfilter(filter[0], row, prior, bpp)?;
            let row = &*row;
            let sample = |i: usize| -> u16 {
                match bits {
                    16 => u16::from_be_bytes([row[2 * i], row[2 * i + 1]]),
                    8 => u16::from(row[i]),
                    _ => {
                        let bit = i * usize::from(bits);
                        let shift = 8 - usize::from(bits) - bit % 8;
                        u16::from((row[bit / 8] >> shift) & ((1u16 << bits) - 1) as u8)
                    }
                }
            };
            let y = y0 + py * dy;
            // Whole rows of the common 8-bit layouts, straight; everything else through `sample` below.
            if dx == 1 {
                let dst = out[4 * y * wu..][..4 * wu].chunks_exact_mut(4);
                let done = match (color, bits, trns) {
                    (2, 8, None) => {
                        for (o, s) in dst.zip(row.chunks_exact(3)) {
                            o.copy_from_slice(&[s[0], s[1], s[2], 255]);
                        }
                        true
                    }
                    (6, 8, _) => {
                        for (o, s) in dst.zip(row.chunks_exact(4)) {
                            o.copy_from_slice(s);
                        }
                        true
                    }
                    (0, 8, None) => {
                        for (o, &v) in dst.zip(row.iter()) {
                            o.copy_from_slice(&[v, v, v, 255]);
                        }
                        true
                    }
                    (3, 8, _) => {
                        for (o, &v) in dst.zip(row.iter()) {
                            o.copy_from_slice(&rgba_palette[usize::from(v)]);
                        }
                        true
                    }
                    _ => false,
                };
                if done {
                    continue;
                }
            }
            for px in 0..pw {
                let i = px * channels;
                let rgba = match color {
                    3 => rgba_palette[usize::from(sample(i))],
                    0 => {
                        let v = sample(i);
                        let transparent = match trns {
                            Some(t) if bits == 16 => t == &row[2 * i..2 * i + 2],
                            Some(t) => u16::from(t[1]) == v,
                            None => false,
                        };
                        let l = match bits {
                            16 => to8(v),
                            8 => v as u8,
                            _ => v as u8 * (255 / ((1u16 << bits) - 1) as u8),
                        };
                        [l, l, l, if transparent { 0 } else { 255 }]
                    }
                    2 => {
                        let transparent = match trns {
                            Some(t) if bits == 16 => t == &row[2 * i..2 * i + 6],
                            Some(t) => [t[1], t[3], t[5]] == row[i..i + 3],
                            None => false,
                        };
                        let a = if transparent { 0 } else { 255 };
                        if bits == 16 {
                            [to8(sample(i)), to8(sample(i + 1)), to8(sample(i + 2)), a]
                        } else {
                            [row[i], row[i + 1], row[i + 2], a]
                        }
                    }
                    _ => {
                        let s = |c: usize| {
                            if bits == 16 {
                                to8(sample(i + c))
                            } else {
                                row[i + c]
                            }
                        };
                        if color == 4 {
                            [s(0), s(0), s(0), s(1)]
                        } else {
                            [s(0), s(1), s(2), s(3)]
                        }
                    }
                };
                let o = 4 * (y * wu + x0 + px * dx);
                out[o..o + 4].copy_from_slice(&rgba);
            }
        }
    }
    Ok((w, h, out))
}

/// Reverses one row's PNG filter in place (`prior`: the previous row of the same pass, already unfiltered, or
/// zeros for the first row).
fn unfilter(filter: u8, row: &mut [u8], prior: &[u8], bpp: usize) -> Result<()> {
    match filter {
        0 => {}
        1 => {
            for i in bpp..row.len() {
                row[i] = row[i].wrapping_add(row[i - bpp]);
            }
        }
        2 => {
            for (x, &b) in row.iter_mut().zip(prior) {
                *x = x.wrapping_add(b);
            }
        }
        3 => {
            for i in 0..row.len() {
                let left = if i >= bpp { row[i - bpp] } else { 0 };
                row[i] = row[i].wrapping_add(((u16::from(left) + u16::from(prior[i])) / 2) as u8);
            }
        }
        4 => {
            for i in 0..row.len() {
                let (a, b, c) = if i >= bpp {
                    (row[i - bpp], prior[i], prior[i - bpp])
                } else {
                    (0, prior[i], 0)
                };
                let p = i16::from(a) + i16::from(b) - i16::from(c);
                let (pa, pb, pc) = (
                    (p - i16::from(a)).abs(),
                    (p - i16::from(b)).abs(),
                    (p - i16::from(c)).abs(),
                );
                let predictor = if pa <= pb && pa <= pc {
                    a
                } else if pb <= pc {
                    b
                } else {
                    c
                };
                row[i] = row[i].wrapping_add(predictor);
            }
        }
        _ => return Err(png_error(format!("unknown filter type {filter}"))),
    }
    Ok(())
}

/// JPEG: `zune-jpeg`, lenient mode, RGB output for everything that is not gray or RGB(A) (YCbCr, CMYK, YCCK).
pub(crate) fn jpeg(bytes: &[u8], max_pixels: u64) -> Result<Decoded> {
    use zune_jpeg::zune_core::bytestream::ZCursor;
    use zune_jpeg::zune_core::colorspace::ColorSpace;
    use zune_jpeg::zune_core::options::DecoderOptions;
    let err = |e: zune_jpeg::errors::DecodeErrors| decode_error("JPEG", e);
    let options = DecoderOptions::default().set_strict_mode(false);
    let mut headers = zune_jpeg::JpegDecoder::new_with_options(
        ZCursor::new(bytes),
        options.set_max_width(usize::MAX).set_max_height(usize::MAX),
    );
    headers.decode_headers().map_err(err)?;
    let (info, input) = headers
        .info()
        .zip(headers.input_colorspace())
        .ok_or_else(|| Error::Decode("JPEG: no frame header".into()))?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    check_dimensions(w, h, max_pixels)?;
    if !crate::imageio::jpeg_is_complete(bytes) {
        // The JPEG decoder pads a truncated scan with gray and succeeds; a half-gray image is not what was sent.
        return Err(Error::Decode(
            "the JPEG is truncated (no end-of-image marker after the last scan)".into(),
        ));
    }
    let out = match input {
        ColorSpace::RGB | ColorSpace::RGBA | ColorSpace::Luma | ColorSpace::LumaA => input,
        _ => ColorSpace::RGB,
    };
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(
        ZCursor::new(bytes),
        options
            .jpeg_set_out_colorspace(out)
            .set_max_width(w as usize)
            .set_max_height(h as usize),
    );
    let mut buf = zeroed(w, h, out.num_components())?;
    decoder.decode_into(&mut buf).map_err(err)?;
    Ok((w, h, to_rgba8(&buf, out.num_components())))
}

/// Encodes RGBA8 as PNG (`png`'s fast compression, adaptive filtering: what `image`'s `PngEncoder` chose).
pub(crate) fn encode_png(width: u32, height: u32, rgba: &[u8]) -> Result<Vec<u8>> {
    let err = |e: png::EncodingError| Error::Decode(format!("cannot encode PNG: {e}"));
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    let mut writer = encoder.write_header().map_err(err)?;
    writer.write_image_data(rgba).map_err(err)?;
    writer.finish().map_err(err)?;
    Ok(out)
}

// ---------------------------------------------------------------------------------------------------------------
// BMP

/// A BMP error (the message is prefixed with "BMP: ").
fn bmp_error(message: impl std::fmt::Display) -> Error {
    Error::Decode(format!("BMP: {message}"))
}

/// Little-endian reads from a byte slice; reading past the end is the truncated-file error.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self.pos.checked_add(n);
        match end.and_then(|end| self.bytes.get(self.pos..end)) {
            Some(s) => {
                self.pos += n;
                Ok(s)
            }
            None => Err(bmp_error("the file is truncated")),
        }
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u16(&mut self) -> Result<u16> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self) -> Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// One channel of a bit-field pixel: `len` (≤ 8, the mask's top bits) bits at `shift`.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Bitfield {
    shift: u32,
    len: u32,
}

impl Bitfield {
    fn from_mask(mask: u32, max_len: u32) -> Result<Bitfield> {
        if mask == 0 {
            return Ok(Bitfield { shift: 0, len: 0 });
        }
        let mut shift = mask.trailing_zeros();
        let mut len = (!(mask >> shift)).trailing_zeros();
        if len != mask.count_ones() {
            return Err(bmp_error("non-contiguous bitfield mask"));
        }
        if len + shift > max_len {
            return Err(bmp_error("invalid bitfield mask"));
        }
        if len > 8 {
            shift += len - 8;
            len = 8;
        }
        Ok(Bitfield { shift, len })
    }

    /// The field scaled to 0..=255, rounded (`image`'s lookup tables are exactly this).
    fn read(self, data: u32) -> u8 {
        let max = (1u32 << self.len) - 1;
        let v = (data >> self.shift) & max;
        ((v * 255 + max / 2) / max) as u8
    }
}

/// The pixel layouts (after the header's bit count and compression).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Palette,
    Rgb24,
    Rgb32,
    Rle8,
    Rle4,
    /// 16 or 32 bits per pixel through masks (BI_RGB 16-bit is 5-5-5).
    Fields,
}

/// Decodes a BMP (the bytes start with "BM").
pub(crate) fn bmp(bytes: &[u8], max_pixels: u64) -> Result<Decoded> {
    let mut r = Reader { bytes, pos: 2 };
    r.take(8)?;
    let data_offset = r.u32()? as usize;
    let header_size = r.u32()?;
    // 12: BITMAPCOREHEADER; 40: BITMAPINFOHEADER; 52, 56, 108, 124: V2–V5.
    let core = header_size == 12;
    if header_size < 12 {
        return Err(bmp_error(format!(
            "bitmap header too small ({header_size} bytes)"
        )));
    }
    if ![12, 40, 52, 56, 108, 124].contains(&header_size) {
        return Err(bmp_error(format!(
            "unknown bitmap header type (size={header_size})"
        )));
    }
    let (width, mut height) = if core {
        (i32::from(r.u16()?), i32::from(r.u16()?))
    } else {
        let (w, h) = (r.u32()? as i32, r.u32()? as i32);
        if w < 0 {
            return Err(bmp_error(format!("negative width ({w})")));
        }
        if w > 0xFFFF || h > 0xFFFF {
            return Err(bmp_error(format!(
                "image too large (one of ({w}, {h}) > soft limit of 65535)"
            )));
        }
        if h == i32::MIN {
            return Err(bmp_error("invalid height"));
        }
        (w, h)
    };
    let top_down = height < 0;
    height = height.abs();
    if width <= 0
        || height <= 0
        || 3usize
            .checked_mul(width as usize)
            .and_then(|n| n.checked_mul(height as usize))
            .is_none()
    {
        return Err(bmp_error(format!(
            "image dimensions ({width}x{height}) are too large"
        )));
    }
    if r.u16()? != 1 {
        return Err(bmp_error("more than one plane"));
    }
    let bits = r.u16()?;
    let bad_bits = |what: &str| bmp_error(format!("invalid channel bit count for {what}: {bits}"));
    let mut colors_used = 0;
    let kind = if core {
        match bits {
            1 | 4 | 8 => Kind::Palette,
            24 => Kind::Rgb24,
            _ => return Err(bad_bits("RGB")),
        }
    } else {
        let compression = r.u32()?;
        if top_down && compression != 0 && compression != 3 {
            return Err(bmp_error(format!(
                "invalid image type {compression} for top-down image"
            )));
        }
        let kind = match (compression, bits) {
            (0, 1 | 2 | 4 | 8) => Kind::Palette,
            (0, 16) => Kind::Fields,
            (0, 24) => Kind::Rgb24,
            (0, 32) => Kind::Rgb32,
            (0, _) => return Err(bad_bits("RGB")),
            (1, 8) => Kind::Rle8,
            (1, _) => return Err(bad_bits("RLE8")),
            (2, 4) => Kind::Rle4,
            (2, _) => return Err(bad_bits("RLE4")),
            (3, 16 | 32) => Kind::Fields,
            (3, _) => return Err(bad_bits("bitfields")),
            (4, _) => return Err(bmp_error("JPEG compression is not supported")),
            (5, _) => return Err(bmp_error("PNG compression is not supported")),
            (11..=13, _) => return Err(bmp_error("CMYK is not supported")),
            _ => {
                return Err(bmp_error(format!(
                    "unknown image compression type {compression}"
                )))
            }
        };
        r.take(12)?;
        colors_used = r.u32()?;
        r.take(4)?;
        // Bit-field masks: inside V2+ headers, after a BITMAPINFOHEADER; alpha only in V3+.
        if kind == Kind::Fields {
            let fields = if compression == 3 {
                let (rm, gm, bm) = (r.u32()?, r.u32()?, r.u32()?);
                let am = if header_size >= 56 { r.u32()? } else { 0 };
                let mut f = [Bitfield { shift: 0, len: 0 }; 4];
                for (field, mask) in f.iter_mut().zip([rm, gm, bm, am]) {
                    *field = Bitfield::from_mask(mask, u32::from(bits))?;
                }
                let [fr, fg, fb, _] = f;
                if fr.len == 0 || fg.len == 0 || fb.len == 0 {
                    return Err(bmp_error(format!("missing {bits}-bit bitfield mask")));
                }
                f
            } else {
                let five = |shift| Bitfield { shift, len: 5 };
                [five(10), five(5), five(0), Bitfield { shift: 0, len: 0 }]
            };
            let (w, h) = (width as u32, height as u32);
            check_dimensions(w, h, max_pixels)?;
            return bmp_fields(bytes, data_offset, w, h, top_down, bits, fields);
        }
        kind
    };
    let mut palette = [[0u8; 3]; 256];
    if matches!(kind, Kind::Palette | Kind::Rle4 | Kind::Rle8) {
        let max_colors = 1u32 << bits;
        if colors_used > max_colors {
            return Err(bmp_error(format!(
                "palette size {colors_used} exceeds maximum size for BMP with bit count of {bits}"
            )));
        }
        let n = if colors_used == 0 {
            max_colors
        } else {
            colors_used
        } as usize;
        let step = if core { 3 } else { 4 };
        let mut p = Reader {
            bytes,
            pos: 14 + header_size as usize,
        };
        for (entry, bgr) in palette.iter_mut().zip(p.take(n * step)?.chunks_exact(step)) {
            *entry = [bgr[2], bgr[1], bgr[0]];
        }
    }
    let (w, h) = (width as u32, height as u32);
    check_dimensions(w, h, max_pixels)?;

    let (wu, hu) = (w as usize, h as usize);
    let mut out = zeroed(w, h, 3)?;
    let mut r = Reader {
        bytes,
        pos: data_offset,
    };
    let row_of = |y: usize| if top_down { y } else { hu - 1 - y };
    match kind {
        Kind::Palette => {
            let row_bytes = (usize::from(bits) * wu).div_ceil(32) * 4;
            let per_byte = 8 / usize::from(bits);
            let mask = ((1u16 << bits) - 1) as u8;
            for y in 0..hu {
                let src = r.take(row_bytes)?;
                let row = &mut out[row_of(y) * wu * 3..][..wu * 3];
                for (x, px) in row.chunks_exact_mut(3).enumerate() {
                    let byte = src[x / per_byte];
                    let shift = 8 - usize::from(bits) * (x % per_byte + 1);
                    px.copy_from_slice(&palette[usize::from((byte >> shift) & mask)]);
                }
            }
        }
        Kind::Rgb24 | Kind::Rgb32 => {
            let (step, pad) = if kind == Kind::Rgb24 {
                (3, (4 - wu * 3 % 4) % 4)
            } else {
                (4, 0)
            };
            for y in 0..hu {
                let src = r.take(wu * step + pad)?;
                let row = &mut out[row_of(y) * wu * 3..][..wu * 3];
                for (px, bgr) in row.chunks_exact_mut(3).zip(src.chunks_exact(step)) {
                    px.copy_from_slice(&[bgr[2], bgr[1], bgr[0]]);
                }
            }
        }
        Kind::Rle8 | Kind::Rle4 => bmp_rle(&mut r, &mut out, wu, hu, kind == Kind::Rle4, &palette)?,
        Kind::Fields => {}
    }
    Ok((w, h, to_rgba8(&out, 3)))
}

/// 16- or 32-bit pixels through bit fields (`[r, g, b, a]`; no alpha field → RGB, alpha 255).
fn bmp_fields(
    bytes: &[u8],
    data_offset: usize,
    w: u32,
    h: u32,
    top_down: bool,
    bits: u16,
    fields: [Bitfield; 4],
) -> Result<Decoded> {
    let (wu, hu) = (w as usize, h as usize);
    let step = usize::from(bits / 8);
    let pad = if step == 2 { wu % 2 * 2 } else { 0 };
    let alpha = fields[3].len != 0;
    let mut out = zeroed(w, h, 4)?;
    let mut r = Reader {
        bytes,
        pos: data_offset,
    };
    for y in 0..hu {
        let src = r.take(wu * step + pad)?;
        let row_index = if top_down { y } else { hu - 1 - y };
        let row = &mut out[row_index * wu * 4..][..wu * 4];
        for (px, s) in row.chunks_exact_mut(4).zip(src.chunks_exact(step)) {
            let data = if step == 2 {
                u32::from(u16::from_le_bytes([s[0], s[1]]))
            } else {
                u32::from_le_bytes([s[0], s[1], s[2], s[3]])
            };
            let a = if alpha { fields[3].read(data) } else { 255 };
            px.copy_from_slice(&[
                fields[0].read(data),
                fields[1].read(data),
                fields[2].read(data),
                a,
            ]);
        }
    }
    Ok((w, h, out))
}

/// Run-length-encoded 8- or 4-bit data into RGB rows (bottom-up), as `image` decodes it: skipped pixels (deltas,
/// early end of line or of file) are black, an 8-bit run longer than the row is cut at the row's end, any other
/// overrun is an error.
fn bmp_rle(
    r: &mut Reader,
    out: &mut [u8],
    w: usize,
    h: usize,
    four: bool,
    palette: &[[u8; 3]; 256],
) -> Result<()> {
    let corrupt = || bmp_error("corrupt RLE data");
    // The output is zeroed, so "black" needs no writing; `y` counts rows from the bottom.
    let mut y = 0;
    let mut x = 0;
    let set = |out: &mut [u8], y: usize, x: usize, index: u8| {
        let i = ((h - 1 - y) * w + x) * 3;
        out[i..i + 3].copy_from_slice(&palette[usize::from(index)]);
    };
    while y < h {
        let (control, value) = (r.u8()?, r.u8()?);
        match (control, value) {
            // End of line.
            (0, 0) => {
                y += 1;
                x = 0;
            }
            // End of file.
            (0, 1) => return Ok(()),
            (0, 2) => {
                let (dx, dy) = (usize::from(r.u8()?), usize::from(r.u8()?));
                if dy > 0 {
                    y += dy;
                    if y >= h || x > w {
                        return Err(corrupt());
                    }
                }
                // After an 8-bit run cut at the row's end, `x` may exceed `w`: no pixel is left in the row.
                if dx > w.saturating_sub(x) {
                    return Err(corrupt());
                }
                x += dx;
            }
            // Absolute mode: `n` indices, padded to an even number of bytes.
            (0, n) => {
                let n = usize::from(n);
                let mut len = if four { n.div_ceil(2) } else { n };
                len += len & 1;
                let src = r.take(len)?;
                if n > w.saturating_sub(x) {
                    return Err(corrupt());
                }
                for i in 0..n {
                    let index = if four {
                        (src[i / 2] >> (4 * (1 - i % 2))) & 15
                    } else {
                        src[i]
                    };
                    set(out, y, x + i, index);
                }
                x += n;
            }
            // A run of `n` pixels (4-bit: alternating the two nibbles of `value`).
            (n, value) => {
                let n = usize::from(n);
                if four && n > w.saturating_sub(x) {
                    return Err(corrupt());
                }
                for i in 0..n.min(w.saturating_sub(x)) {
                    let index = if four {
                        (value >> (4 * (1 - i % 2))) & 15
                    } else {
                        value
                    };
                    set(out, y, x + i, index);
                }
                x += n;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RGBA8 the way `image` 0.25 made it: `png` with `Transformations::EXPAND`, then `into_rgba8`.
    fn oracle(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        let channels = info.color_type.samples();
        let sixteen = info.bit_depth == png::BitDepth::Sixteen;
        let samples: Vec<u8> = if sixteen {
            buf.chunks_exact(2)
                .map(|b| ((u32::from(u16::from_be_bytes([b[0], b[1]])) + 128) / 257) as u8)
                .collect()
        } else {
            buf
        };
        (info.width, info.height, to_rgba8(&samples, channels))
    }

    #[test]
    fn png_matches_the_png_crate_for_every_colour_type_and_depth() {
        let (w, h) = (13u32, 11u32);
        let mut state = 12345u32;
        let mut random = move || {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (state >> 16) as u8
        };
        let cases: &[(png::ColorType, &[png::BitDepth])] = {
            use png::BitDepth::*;
            &[
                (png::ColorType::Grayscale, &[One, Two, Four, Eight, Sixteen]),
                (png::ColorType::Indexed, &[One, Two, Four, Eight]),
                (png::ColorType::GrayscaleAlpha, &[Eight, Sixteen]),
                (png::ColorType::Rgb, &[Eight, Sixteen]),
                (png::ColorType::Rgba, &[Eight, Sixteen]),
            ]
        };
        let mut checked = 0;
        for &(color, depths) in cases {
            for &depth in depths {
                for with_trns in [false, true] {
                    let bits = color.samples() * depth as usize;
                    let data: Vec<u8> = (0..(w as usize * bits).div_ceil(8) * h as usize)
                        .map(|_| random())
                        .collect();
                    let mut out = Vec::new();
                    let mut encoder = png::Encoder::new(&mut out, w, h);
                    encoder.set_color(color);
                    encoder.set_depth(depth);
                    if color == png::ColorType::Indexed {
                        let n = 1usize << (depth as usize);
                        encoder
                            .set_palette((0..3 * n.min(200)).map(|_| random()).collect::<Vec<_>>());
                    }
                    if with_trns {
                        // Gray and RGB: the first pixel's value, so that some pixels are transparent.
                        let trns: Vec<u8> = match (color, depth) {
                            (png::ColorType::Indexed, _) => (0..5).map(|_| random()).collect(),
                            (png::ColorType::Grayscale, png::BitDepth::Sixteen) => {
                                data[..2].to_vec()
                            }
                            (png::ColorType::Grayscale, _) => {
                                vec![0, data[0] >> (8 - depth as u8)]
                            }
                            (png::ColorType::Rgb, png::BitDepth::Sixteen) => data[..6].to_vec(),
                            (png::ColorType::Rgb, _) => {
                                vec![0, data[0], 0, data[1], 0, data[2]]
                            }
                            _ => continue,
                        };
                        encoder.set_trns(trns);
                    }
                    encoder.set_filter(png::Filter::Adaptive);
                    let mut writer = encoder.write_header().unwrap();
                    writer.write_image_data(&data).unwrap();
                    writer.finish().unwrap();
                    let ours = png(&out, u64::MAX).unwrap();
                    assert_eq!(ours, oracle(&out), "{color:?} {depth:?} tRNS {with_trns}");
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 26);
    }

    #[test]
    fn bitfield_scaling_is_rounded() {
        // `image`'s 5-bit lookup table, and the 1-, 2- and 7-bit formulas it used.
        let five = [
            0, 8, 16, 25, 33, 41, 49, 58, 66, 74, 82, 90, 99, 107, 115, 123, 132, 140, 148, 156,
            165, 173, 181, 189, 197, 206, 214, 222, 230, 239, 247, 255,
        ];
        for (v, &want) in five.iter().enumerate() {
            assert_eq!(Bitfield { shift: 0, len: 5 }.read(v as u32), want);
        }
        for d in 0..128u32 {
            let want = ((d << 1) | (d >> 6)) as u8;
            assert_eq!(Bitfield { shift: 0, len: 7 }.read(d), want);
        }
        assert_eq!(Bitfield { shift: 3, len: 1 }.read(8), 255);
        assert_eq!(Bitfield { shift: 0, len: 2 }.read(2), 170);
    }

    #[test]
    fn truncated_and_corrupt_pngs_are_errors() {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, 9, 9);
        encoder.set_color(png::ColorType::Rgb);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(&[7; 243]).unwrap();
        writer.finish().unwrap();
        assert_eq!(png(&out, u64::MAX).unwrap().2.len(), 9 * 9 * 4);
        for cut in [9, 20, 33, 40, out.len() - 12] {
            assert!(png(&out[..cut], u64::MAX).is_err(), "cut at {cut}");
        }
        // The IEND chunk's header is enough (as for `png`); its CRC may be missing.
        assert!(png(&out[..out.len() - 4], u64::MAX).is_ok());
        let mut bad = out.clone();
        bad[30] ^= 1; // inside IHDR: its CRC no longer matches
        assert!(png(&bad, u64::MAX).is_err());
    }
}
