#!/usr/bin/env python3
"""Generates the bad-input corpus in tests/fixtures/bad/ and its manifest.csv.

    python3 scripts/make-bad-fixtures.py      # needs Pillow and numpy (pip install pillow numpy)

Every fixture is either derived from the licensed bundled samples (samples/*.png, Apache-2.0 AND BSD-3-Clause,
see samples/README.md) or synthesised here; the generated files are committed so the tests need no Python.
Output is deterministic (fixed seeds, no timestamps), so re-running it leaves `git status` clean.

Each manifest row is one `estimate(reference, test)` call (robust mode unless `mode` says otherwise):

    file           the fixture, relative to tests/fixtures/bad/
    role           `test` (the fixture is the test image) or `reference`
    partner        the other image, relative to the repository root
    mode           robust | paper | exhaustive | moments
    expected       ok | Decode | TooLarge | TooSmall | NoObject  (the `ga_orient::Error` variant)
    message        for errors: a substring of the error's message (also printed by the CLI after `error:`)
    angle_deg      for ok: the induced CCW angle
    tolerance_deg  for ok: the allowed error, measured modulo period_deg
    period_deg     360 / the object's rotational symmetry order
    decoded        WxH when the fixture itself must decode (to that size), empty when decoding must fail
    notes          what the fixture is
"""

import csv
import io
import struct
import zlib
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "tests" / "fixtures" / "bad"
KEY = "samples/sil_key_a.png"
KEY_400 = "samples/sil_key_a_400.png"
PART = "samples/ocv_pca_part_b.png"

rows = []


def row(file, expected, *, role="test", partner=KEY, mode="robust", message="", angle="", tol="", period=360,
        decoded="", notes=""):
    rows.append(dict(file=file, role=role, partner=partner, mode=mode, expected=expected, message=message,
                     angle_deg=angle, tolerance_deg=tol, period_deg=period, decoded=decoded, notes=notes))


def palette_png_with_plte(plte, w=20, h=20):
    """An 8-bit indexed PNG (vertical stripes of indices 0 and 1) with the given PLTE bytes."""
    import struct, zlib
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    raw = b"".join(b"\x00" + bytes((x // 5) % 2 for x in range(w)) for _ in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 3, 0, 0, 0))
            + chunk(b"PLTE", plte) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def write(name, data):
    (OUT / name).write_bytes(data)


def save(name, img, fmt=None, **kw):
    buf = io.BytesIO()
    img.save(buf, format=fmt or {"png": "PNG", "jpg": "JPEG", "bmp": "BMP"}[name.rsplit(".", 1)[1]], **kw)
    write(name, buf.getvalue())
    return buf.getvalue()


def load(path):
    return Image.open(ROOT / path).convert("RGB")


def border_median(img):
    a = np.asarray(img.convert("RGB"))
    b = np.concatenate([a[0], a[-1], a[1:-1, 0], a[1:-1, -1]])
    return tuple(int(v) for v in np.median(b, axis=0))


def rotated(img, angle):
    """CCW on screen (PIL's convention), exposed corners filled with the border median (the paper's protocol)."""
    return img.rotate(angle, resample=Image.BILINEAR, fillcolor=border_median(img))


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png_bytes(width, height, bit_depth, color_type, raw=b"", ihdr_crc_ok=True):
    """A PNG written by hand, so the header may say anything (absurd sizes, zero sizes, bad CRC)."""
    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, 0)
    ihdr_chunk = chunk(b"IHDR", ihdr)
    if not ihdr_crc_ok:
        ihdr_chunk = ihdr_chunk[:-4] + bytes(4)
    return b"\x89PNG\r\n\x1a\n" + ihdr_chunk + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def bmp_header(width, height, bpp=24, size=0):
    """BITMAPFILEHEADER + BITMAPINFOHEADER claiming any size (height may be negative: top-down)."""
    return (b"BM" + struct.pack("<IHHI", 54 + size, 0, 0, 54)
            + struct.pack("<IiiHHIIiiII", 40, width, height, 1, bpp, 0, size, 2835, 2835, 0, 0))


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    for old in OUT.iterdir():
        old.unlink()
    key = load(KEY)
    key_rot30 = rotated(key, 30)
    png = save("ok_key_rot30.png", key_rot30)
    row("ok_key_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="control: a good rotated test image")
    jpg = save("ok_key_rot30.jpg", key_rot30, quality=92)
    row("ok_key_rot30.jpg", "ok", angle=30, tol=2, decoded="100x100", notes="control: baseline JPEG")
    bmp = save("ok_key_rot30.bmp", key_rot30)
    row("ok_key_rot30.bmp", "ok", angle=30, tol=2, decoded="100x100", notes="control: 24-bit BMP")

    # --- Not an image at all -------------------------------------------------------------------------------
    write("empty.png", b"")
    row("empty.png", "Decode", message="the file is empty", notes="zero bytes")
    row("empty.png", "Decode", role="reference", message="the file is empty", notes="zero bytes as the reference")
    write("text_renamed.png", b"This is a plain text file that someone renamed to .png\n")
    row("text_renamed.png", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="text file renamed .png")
    write("html_renamed.jpg", b"<!DOCTYPE html><html><body>404 Not Found</body></html>\n")
    row("html_renamed.jpg", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="an HTTP error page saved as .jpg")
    write("random_bytes.png", np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    row("random_bytes.png", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="4 KiB of random bytes")
    write("nul_bytes.png", bytes(1024))
    row("nul_bytes.png", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="1 KiB of zeros")

    # --- Wrong magic bytes ---------------------------------------------------------------------------------
    write("png_bad_magic.png", b"\x89PNX" + png[4:])
    row("png_bad_magic.png", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="PNG with a corrupted signature")
    write("png_plte_7.png", palette_png_with_plte(bytes([0, 0, 0, 255, 255, 255, 7])))
    row("png_plte_7.png", "Decode", message="palette", notes="indexed PNG whose PLTE is 7 bytes (png 0.18 panics on it)")
    write("jpeg_bad_magic.jpg", b"\xff\xd9" + jpg[2:])
    row("jpeg_bad_magic.jpg", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="JPEG whose SOI marker is EOI")
    write("bmp_bad_magic.bmp", b"BX" + bmp[2:])
    row("bmp_bad_magic.bmp", "Decode", message="not a PNG, JPEG, BMP or TIFF", notes="BMP whose magic is BX")
    gif = save("gif_renamed.png", key_rot30, fmt="GIF")
    row("gif_renamed.png", "Decode", message="unsupported format", notes="a real GIF named .png")
    save("tiff_renamed.png", key_rot30, fmt="TIFF")
    row("tiff_renamed.png", "ok", angle=30, tol=2, decoded="100x100", notes="a real TIFF named .png: read by its content (TIFF is supported)")
    write("webp_magic.png", b"RIFF\x24\x00\x00\x00WEBPVP8 " + bytes(24))
    row("webp_magic.png", "Decode", message="unsupported format", notes="WebP signature")
    del gif

    # --- Truncated files at several offsets ----------------------------------------------------------------
    for n in [4, 8, 20, 33, 60, len(png) // 2, len(png) - 12]:
        name = f"png_trunc_{n}.png"
        write(name, png[:n])
        msg = "not a PNG, JPEG, BMP or TIFF" if n < 8 else "cannot decode image"
        row(name, "Decode", message=msg, notes=f"first {n} of {len(png)} bytes of a PNG")
    for n in [2, 100, 400, len(jpg) // 2]:
        name = f"jpeg_trunc_{n}.jpg"
        write(name, jpg[:n])
        msg = "not a PNG, JPEG, BMP or TIFF" if n < 3 else "cannot decode image"
        row(name, "Decode", message=msg, notes=f"first {n} of {len(jpg)} bytes of a JPEG")
    for n in [10, 30, 54, len(bmp) // 2]:
        name = f"bmp_trunc_{n}.bmp"
        write(name, bmp[:n])
        row(name, "Decode", message="cannot decode image", notes=f"first {n} of {len(bmp)} bytes of a BMP")

    # --- Corrupt but complete ------------------------------------------------------------------------------
    raw = b"".join(b"\x00" + bytes(16 * 3) for _ in range(16))
    write("png_bad_ihdr_crc.png", png_bytes(16, 16, 8, 2, raw, ihdr_crc_ok=False))
    row("png_bad_ihdr_crc.png", "Decode", message="cannot decode image", notes="IHDR chunk with a wrong CRC")
    broken = bytearray(png)
    idat = png.index(b"IDAT")
    for i in range(idat + 20, idat + 60):
        broken[i] ^= 0x5A
    write("png_corrupt_idat.png", bytes(broken))
    row("png_corrupt_idat.png", "Decode", message="cannot decode image", notes="40 scrambled bytes inside IDAT")
    write("png_bad_color_type.png", png_bytes(16, 16, 8, 5, raw))
    row("png_bad_color_type.png", "Decode", message="cannot decode image", notes="IHDR colour type 5 (invalid)")
    write("bmp_bad_bpp.bmp", bmp_header(16, 16, bpp=7, size=16 * 16 * 3) + bytes(16 * 16 * 3))
    row("bmp_bad_bpp.bmp", "Decode", message="cannot decode image", notes="BMP with 7 bits per pixel")

    # --- Absurd dimensions in a valid header: refused before any pixel buffer is allocated ----------------
    write("png_60000x60000.png", png_bytes(60000, 60000, 8, 2, b"\x00" * 64))
    row("png_60000x60000.png", "TooLarge", message="60000 x 60000", notes="hand-made IHDR, 64 bytes of data")
    write("png_2147483647x1.png", png_bytes(2**31 - 1, 1, 8, 6, b"\x00" * 64))
    row("png_2147483647x1.png", "TooLarge", message="2147483647 x 1", notes="largest width PNG allows")
    write("png_60000x1.png", png_bytes(60000, 1, 8, 2, b"\x00" * 64))
    row("png_60000x1.png", "TooSmall", message="60000 x 1", notes="a 1-pixel-high strip, refused by its header")
    write("png_0x0.png", png_bytes(0, 0, 8, 2, b""))
    row("png_0x0.png", "TooSmall", message="0 x 0", notes="IHDR says 0 x 0 (invalid PNG), refused by its header")
    write("bmp_60000x60000.bmp", bmp_header(60000, 60000) + bytes(64))
    row("bmp_60000x60000.bmp", "TooLarge", message="60000 x 60000", notes="hand-made BMP header, 64 bytes of data")
    write("bmp_60000x-60000.bmp", bmp_header(60000, -60000) + bytes(64))
    row("bmp_60000x-60000.bmp", "TooLarge", message="60000 x 60000", notes="top-down BMP (negative height)")
    sof = jpg.index(b"\xff\xc0")
    write("jpeg_60000x60000.jpg", jpg[: sof + 5] + struct.pack(">HH", 60000, 60000) + jpg[sof + 9:])
    row("jpeg_60000x60000.jpg", "TooLarge", message="60000 x 60000", notes="JPEG SOF0 patched to 60000 x 60000")
    big = Image.new("RGB", (6400, 6400), (255, 255, 255))
    save("png_6400x6400_valid.png", big, optimize=True)
    row("png_6400x6400_valid.png", "TooLarge", message="limit of 40000000 pixels",
        notes="a complete valid 41-megapixel image just above the default limit")

    # --- Too small / nothing to find -----------------------------------------------------------------------
    save("tiny_1x1.png", Image.new("RGB", (1, 1), (0, 0, 0)))
    row("tiny_1x1.png", "TooSmall", message="1 x 1", decoded="", notes="1 x 1 pixel")
    save("tiny_2x2.png", Image.fromarray(np.array([[[0] * 3, [255] * 3], [[255] * 3, [0] * 3]], np.uint8)))
    row("tiny_2x2.png", "TooSmall", message="2 x 2", notes="2 x 2 checkerboard")
    strip = Image.new("RGB", (7, 100), (255, 255, 255))
    ImageDraw.Draw(strip).rectangle([2, 20, 4, 80], fill=(0, 0, 0))
    save("narrow_7x100.png", strip)
    row("narrow_7x100.png", "TooSmall", message="7 x 100", notes="one side below the 8-pixel minimum")
    row("tiny_1x1.png", "TooSmall", role="reference", partner="tests/fixtures/bad/ok_key_rot30.png",
        message="1 x 1", notes="1 x 1 as the reference")
    for name, colour in [("all_white.png", (255, 255, 255)), ("all_black.png", (0, 0, 0))]:
        save(name, Image.new("RGB", (100, 100), colour))
        row(name, "NoObject", message="no colour channel separates", decoded="100x100", notes=f"uniform {colour}")
    save("all_gray.jpg", Image.new("RGB", (100, 100), (128, 128, 128)))
    row("all_gray.jpg", "NoObject", message="no colour channel separates", decoded="100x100", notes="uniform JPEG")
    row("all_white.png", "NoObject", role="reference", partner="tests/fixtures/bad/ok_key_rot30.png",
        message="no colour channel separates", decoded="100x100", notes="all-white reference")
    save("tiny_8x8_speck.png", Image.fromarray(np.pad(np.zeros((3, 3, 3), np.uint8), ((2, 3), (2, 3), (0, 0)),
                                                      constant_values=255)))
    row("tiny_8x8_speck.png", "NoObject", message="at least 12 are needed", decoded="8x8",
        notes="8 x 8 with a 3 x 3 object: too few pixels")
    save("transparent_empty.png", Image.new("RGBA", (100, 100), (0, 0, 0, 0)))
    row("transparent_empty.png", "NoObject", message="no colour channel separates", decoded="100x100",
        notes="fully transparent RGBA (composited over white)")
    low = Image.new("RGB", (100, 100), (128, 128, 128))
    ImageDraw.Draw(low).rectangle([30, 40, 80, 60], fill=(133, 133, 133))
    save("low_contrast.png", low)
    row("low_contrast.png", "NoObject", message="no colour channel separates", decoded="100x100",
        notes="object 5 gray levels above the background")
    full = Image.new("RGB", (100, 100), (20, 20, 20))
    ImageDraw.Draw(full).rectangle([0, 0, 99, 0], fill=(230, 230, 230))
    save("fill_frame.png", full)
    row("fill_frame.png", "NoObject", message="no colour channel separates", decoded="100x100",
        notes="object fills the frame: only the top row differs")

    # --- Valid but awkward images: a valid estimate is expected ---------------------------------------------
    # Object touching every border: an asymmetric cross; rotated by 90° it stays inside the frame exactly.
    cross = Image.new("RGB", (100, 100), (235, 235, 235))
    d = ImageDraw.Draw(cross)
    d.rectangle([0, 40, 99, 52], fill=(25, 25, 25))
    d.rectangle([62, 0, 70, 99], fill=(25, 25, 25))
    d.rectangle([10, 30, 24, 62], fill=(25, 25, 25))
    save("border_touching_ref.png", cross)
    save("border_touching_rot90.png", cross.transpose(Image.ROTATE_90))
    row("border_touching_rot90.png", "ok", partner="tests/fixtures/bad/border_touching_ref.png", angle=90, tol=2,
        decoded="100x100", notes="object touching all four borders, rotated 90 degrees")

    # A 1-pixel-wide hooked line (asymmetric) and its rotation, drawn analytically.
    def hook(angle):
        img = Image.new("RGB", (100, 100), (255, 255, 255))
        t = np.deg2rad(angle)
        pts = [(-35, 0), (35, 0), (35, -12)]
        # CCW on screen with y down: x' = x cos + y sin, y' = -x sin + y cos.
        xy = [(50 + x * np.cos(t) + y * np.sin(t), 50 - x * np.sin(t) + y * np.cos(t)) for x, y in pts]
        ImageDraw.Draw(img).line(xy, fill=(0, 0, 0), width=1)
        return img

    save("thin_line_ref.png", hook(0))
    save("thin_line_rot40.png", hook(40))
    row("thin_line_rot40.png", "ok", partner="tests/fixtures/bad/thin_line_ref.png", angle=40, tol=4,
        decoded="100x100", notes="1-pixel-wide hooked line, rotated 40 degrees")

    # Transparent background (RGBA, alpha 0 around the object, black under the transparency).
    a = np.asarray(key_rot30.convert("L")) > 128
    rgba = np.zeros((100, 100, 4), np.uint8)
    rgba[a] = (250, 250, 250, 255)
    save("transparent_bg_rot30.png", Image.fromarray(rgba, "RGBA"))
    row("transparent_bg_rot30.png", "ok", partner=KEY, angle=30, tol=3, decoded="100x100",
        notes="light object on a fully transparent background")
    rgba_ref = np.zeros((100, 100, 4), np.uint8)
    rgba_ref[np.asarray(key.convert("L")) > 128] = (40, 90, 200, 255)
    save("transparent_ref.png", Image.fromarray(rgba_ref, "RGBA"))
    row("transparent_ref.png", "ok", role="reference", partner="tests/fixtures/bad/ok_key_rot30.png", angle=30,
        tol=3, decoded="100x100", notes="transparent PNG as the reference")

    # Bit depths and colour types.
    g = np.asarray(key_rot30.convert("L"))
    g16 = g.astype(">u2") * 257
    write("gray16_rot30.png", png_bytes(100, 100, 16, 0, b"".join(b"\x00" + g16[y].tobytes() for y in range(100))))
    row("gray16_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="16-bit grayscale PNG (hand-encoded)")
    rgb16 = (np.asarray(key_rot30).astype(">u2") * 257)
    raw16 = b"".join(b"\x00" + rgb16[y].tobytes() for y in range(100))
    write("rgb16_rot30.png", png_bytes(100, 100, 16, 2, raw16))
    row("rgb16_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="16-bit RGB PNG (hand-encoded)")
    save("gray8_rot30.png", key_rot30.convert("L"))
    row("gray8_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="8-bit grayscale PNG")
    save("gray_alpha_rot30.png", key_rot30.convert("LA"))
    row("gray_alpha_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="gray + alpha PNG")
    save("palette_rot30.png", key_rot30.convert("P", palette=Image.ADAPTIVE, colors=16))
    row("palette_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="16-colour palette PNG")
    save("bilevel_rot30.png", key_rot30.convert("L").point(lambda v: 255 if v > 128 else 0).convert("1"))
    row("bilevel_rot30.png", "ok", angle=30, tol=2, decoded="100x100", notes="1-bit PNG")

    # Odd JPEGs.
    part = load(PART)
    part_rot = rotated(part, 330)
    save("part_rot330_420.jpg", part_rot, quality=85, subsampling=2)
    row("part_rot330_420.jpg", "ok", partner=PART, angle=330, tol=3, period=180, decoded="100x100",
        notes="4:2:0 chroma subsampling")
    save("part_rot330_progressive.jpg", part_rot, quality=85, progressive=True)
    row("part_rot330_progressive.jpg", "ok", partner=PART, angle=330, tol=3, period=180, decoded="100x100",
        notes="progressive JPEG")
    save("part_rot330_cmyk.jpg", part_rot.convert("CMYK"), quality=90)
    row("part_rot330_cmyk.jpg", "ok", partner=PART, angle=330, tol=3, period=180, decoded="100x100",
        notes="CMYK JPEG")
    save("part_rot330_gray.jpg", part_rot.convert("L"), quality=85)
    row("part_rot330_gray.jpg", "ok", partner=PART, angle=330, tol=3, period=180, decoded="100x100",
        notes="grayscale JPEG")
    save("key_rot30_q5.jpg", key_rot30, quality=5)
    row("key_rot30_q5.jpg", "ok", angle=30, tol=4, decoded="100x100", notes="JPEG at quality 5 (heavy blocking)")

    # Odd BMPs.
    save("key_rot30_8bit.bmp", key_rot30.convert("P", palette=Image.ADAPTIVE, colors=256))
    row("key_rot30_8bit.bmp", "ok", angle=30, tol=2, decoded="100x100", notes="8-bit palette BMP")
    save("key_rot30_1bit.bmp", key_rot30.convert("L").point(lambda v: 255 if v > 128 else 0).convert("1"))
    row("key_rot30_1bit.bmp", "ok", angle=30, tol=2, decoded="100x100", notes="1-bit BMP")
    top_down = np.asarray(key_rot30)[:, :, ::-1].tobytes()  # BGR rows, top to bottom, 300 bytes (no padding)
    write("key_rot30_topdown.bmp", bmp_header(100, -100, size=len(top_down)) + top_down)
    row("key_rot30_topdown.bmp", "ok", angle=30, tol=2, decoded="100x100", notes="top-down BMP (negative height)")

    # A huge but valid image: downscaled to the working frame, not refused.
    huge = rotated(load(KEY_400), 30).resize((4000, 4000), Image.NEAREST)
    canvas = Image.new("RGB", (6000, 4000), border_median(huge))
    canvas.paste(huge, (1000, 0))
    save("huge_6000x4000_rot30.png", canvas, optimize=True)
    row("huge_6000x4000_rot30.png", "ok", partner=KEY_400, angle=30, tol=3, decoded="6000x4000",
        notes="24-megapixel, highly compressible, different size and aspect from the reference")

    # Non-square frames and references and tests of different sizes.
    wide = Image.new("RGB", (160, 100), border_median(key))
    wide.paste(key, (30, 0))
    save("wide_ref.png", wide)
    save("wide_rot30.png", rotated(wide, 30))
    row("wide_rot30.png", "ok", partner="tests/fixtures/bad/wide_ref.png", angle=30, tol=2, decoded="160x100",
        notes="non-square 160 x 100 pair")
    save("key_rot30_400.png", rotated(load(KEY_400), 30))
    row("key_rot30_400.png", "ok", partner=KEY, angle=30, tol=2, decoded="400x400",
        notes="reference 100 x 100, test 400 x 400")
    row("key_rot30_400.png", "ok", role="reference", partner=KEY, angle=330, tol=2, decoded="400x400",
        notes="reference 400 x 400, test 100 x 100 (so the angle is -30)")
    save("key_rot30_on_wide.png", wide_canvas(key_rot30, (200, 120)))
    row("key_rot30_on_wide.png", "ok", partner=KEY, angle=30, tol=5, decoded="200x120",
        notes="square reference, 200 x 120 test with the object off-centre (half size in the working frame)")

    # Other modes on an awkward input.
    row("ok_key_rot30.png", "ok", mode="paper", angle=30, tol=6, decoded="100x100", notes="paper mode control")
    row("border_touching_rot90.png", "ok", partner="tests/fixtures/bad/border_touching_ref.png", mode="exhaustive",
        angle=90, tol=2, decoded="100x100", notes="exhaustive mode, object touching the borders")
    row("all_white.png", "NoObject", mode="paper", message="no colour channel separates", decoded="100x100",
        notes="paper mode, blank test")

    with open(OUT / "manifest.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    files = sorted(p.name for p in OUT.iterdir() if p.name != "manifest.csv")
    used = {r["file"] for r in rows} | {Path(r["partner"]).name for r in rows}
    missing = [p for p in files if p not in used]
    assert not missing, f"fixtures without a manifest row: {missing}"
    print(f"{len(files)} fixtures, {len(rows)} manifest rows in {OUT.relative_to(ROOT)}")


def wide_canvas(img, size):
    c = Image.new("RGB", size, border_median(img))
    c.paste(img, (size[0] - img.width - 10, size[1] - img.height - 5))
    return c


if __name__ == "__main__":
    main()
