//! Four `f32` lanes, and the few loops over bytes and floats that wasm needs written in lanes. The fitness and its
//! linearisation take the reference points four at a time: on wasm32 with `simd128` a lane group is one `v128` and
//! each operation one SIMD instruction (the compiler vectorised the plain arrays only in part); elsewhere it is an
//! array the compiler may vectorise. Both do the same IEEE operations lane by lane in the same order — nothing
//! fused, nothing relaxed — so results are bit-identical across targets, which same-seed-same-result needs.

use std::ops::{Add, Div, Mul, Sub};

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod imp {
    use core::arch::wasm32::*;

    /// Four `f32` lanes in one `v128`.
    #[derive(Clone, Copy)]
    pub struct F4(v128);

    /// Four `i32` lanes in one `v128`.
    #[derive(Clone, Copy)]
    pub struct I4(v128);

    impl F4 {
        #[inline(always)]
        pub fn splat(v: f32) -> Self {
            F4(f32x4_splat(v))
        }
        #[inline(always)]
        pub fn new(a: [f32; 4]) -> Self {
            F4(f32x4(a[0], a[1], a[2], a[3]))
        }
        #[inline(always)]
        pub fn to_array(self) -> [f32; 4] {
            [
                f32x4_extract_lane::<0>(self.0),
                f32x4_extract_lane::<1>(self.0),
                f32x4_extract_lane::<2>(self.0),
                f32x4_extract_lane::<3>(self.0),
            ]
        }
        /// Per lane `if o < self { o } else { self }` (wasm's `pmin`).
        #[inline(always)]
        pub fn pmin(self, o: Self) -> Self {
            F4(f32x4_pmin(self.0, o.0))
        }
        /// Per lane `if self < o { o } else { self }` (wasm's `pmax`).
        #[inline(always)]
        pub fn pmax(self, o: Self) -> Self {
            F4(f32x4_pmax(self.0, o.0))
        }
        /// Per lane `|v|`.
        #[inline(always)]
        pub fn abs(self) -> Self {
            F4(f32x4_abs(self.0))
        }
        /// Per lane `v as i32` for a sample position clamped to a grid, 0 ≤ v < 2²³ (other inputs: unspecified).
        #[inline(always)]
        pub fn grid_index(self) -> I4 {
            I4(i32x4_trunc_sat_f32x4(self.0))
        }
        #[inline(always)]
        pub(super) fn add(self, o: Self) -> Self {
            F4(f32x4_add(self.0, o.0))
        }
        #[inline(always)]
        pub(super) fn sub(self, o: Self) -> Self {
            F4(f32x4_sub(self.0, o.0))
        }
        #[inline(always)]
        pub(super) fn mul(self, o: Self) -> Self {
            F4(f32x4_mul(self.0, o.0))
        }
        #[inline(always)]
        pub(super) fn div(self, o: Self) -> Self {
            F4(f32x4_div(self.0, o.0))
        }
    }

    impl I4 {
        /// Per lane `v as f32`.
        #[inline(always)]
        pub fn to_f4(self) -> F4 {
            F4(f32x4_convert_i32x4(self.0))
        }
        /// Per lane `self · m + a` (wrapping; the callers' values are small).
        #[inline(always)]
        pub fn mul_add(self, m: i32, a: I4) -> I4 {
            I4(i32x4_add(i32x4_mul(self.0, i32x4_splat(m)), a.0))
        }
        #[inline(always)]
        pub fn to_array(self) -> [i32; 4] {
            [
                i32x4_extract_lane::<0>(self.0),
                i32x4_extract_lane::<1>(self.0),
                i32x4_extract_lane::<2>(self.0),
                i32x4_extract_lane::<3>(self.0),
            ]
        }
    }

    /// [`super::cells`]: each lane's two pairs as two 8-byte loads, the four lanes' pairs unzipped by shuffles
    /// (sixteen scalar loads and twelve lane inserts otherwise).
    #[inline(always)]
    pub fn cells(data: &[f32], at: [usize; 4], below: usize) -> [F4; 4] {
        // The bounds: a cell's two rows lie inside one slice, checked once per lane.
        let rows = |k: usize| {
            let c = &data[at[k]..][..below + 2];
            (c.as_ptr() as *const u64, c[below..].as_ptr() as *const u64)
        };
        let [(t0, b0), (t1, b1), (t2, b2), (t3, b3)] = [rows(0), rows(1), rows(2), rows(3)];
        // SAFETY: each pointer is the start of two `f32` inside a slice checked above; the loads are 1-aligned.
        let (t01, t23, b01, b23) = unsafe {
            (
                v128_load64_lane::<1>(v128_load64_zero(t0), t1),
                v128_load64_lane::<1>(v128_load64_zero(t2), t3),
                v128_load64_lane::<1>(v128_load64_zero(b0), b1),
                v128_load64_lane::<1>(v128_load64_zero(b2), b3),
            )
        };
        [
            F4(i32x4_shuffle::<0, 2, 4, 6>(t01, t23)),
            F4(i32x4_shuffle::<1, 3, 5, 7>(t01, t23)),
            F4(i32x4_shuffle::<0, 2, 4, 6>(b01, b23)),
            F4(i32x4_shuffle::<1, 3, 5, 7>(b01, b23)),
        ]
    }

    /// [`super::pair_cells`]: each lane's row of a cell (two pairs, 16 bytes) as one load, the four lanes' rows
    /// transposed by shuffles.
    #[inline(always)]
    pub fn pair_cells(data: &[[f32; 2]], at: [usize; 4], below: usize) -> [[F4; 4]; 2] {
        let rows = |k: usize| {
            let c = &data[at[k]..][..below + 2];
            (
                c.as_ptr() as *const v128,
                c[below..].as_ptr() as *const v128,
            )
        };
        let [(t0, b0), (t1, b1), (t2, b2), (t3, b3)] = [rows(0), rows(1), rows(2), rows(3)];
        // SAFETY: each pointer is the start of two `[f32; 2]` (16 bytes) inside a slice checked above; `v128_load`
        // has no alignment requirement.
        let (top, bottom) = unsafe {
            (
                [v128_load(t0), v128_load(t1), v128_load(t2), v128_load(t3)],
                [v128_load(b0), v128_load(b1), v128_load(b2), v128_load(b3)],
            )
        };
        // Lane k's row is (x, y) of its left corner, then of its right: transposed, a vector per value.
        let transpose = |r: [v128; 4]| {
            let (t0, t1) = (
                i32x4_shuffle::<0, 4, 1, 5>(r[0], r[1]),
                i32x4_shuffle::<0, 4, 1, 5>(r[2], r[3]),
            );
            let (t2, t3) = (
                i32x4_shuffle::<2, 6, 3, 7>(r[0], r[1]),
                i32x4_shuffle::<2, 6, 3, 7>(r[2], r[3]),
            );
            [
                F4(i32x4_shuffle::<0, 1, 4, 5>(t0, t1)),
                F4(i32x4_shuffle::<2, 3, 6, 7>(t0, t1)),
                F4(i32x4_shuffle::<0, 1, 4, 5>(t2, t3)),
                F4(i32x4_shuffle::<2, 3, 6, 7>(t2, t3)),
            ]
        };
        let ([x00, y00, x10, y10], [x01, y01, x11, y11]) = (transpose(top), transpose(bottom));
        [[x00, x10, x01, x11], [y00, y10, y01, y11]]
    }

    /// [`super::mark_beyond`]: sixteen values compared at a time, their masks narrowed to bytes.
    #[inline(always)]
    pub fn mark_beyond(marks: &mut [bool], values: &[f32], level: f32, above: bool) {
        let (t, one) = (f32x4_splat(level), u8x16_splat(1));
        let mut done = 0;
        for (m, v) in marks.chunks_exact_mut(16).zip(values.chunks_exact(16)) {
            let quad = |k: usize| {
                let q = &v[4 * k..4 * k + 4];
                // SAFETY: `q` is four `f32` (16 bytes) of `values`; `v128_load` has no alignment requirement.
                let x = unsafe { v128_load(q.as_ptr() as *const v128) };
                if above {
                    f32x4_gt(x, t)
                } else {
                    f32x4_lt(x, t)
                }
            };
            // A lane's mask is all ones or zero: narrowed with signed saturation it stays all ones, and `& 1`
            // makes it a `bool`'s byte.
            let hits = v128_and(
                i8x16_narrow_i16x8(
                    i16x8_narrow_i32x4(quad(0), quad(1)),
                    i16x8_narrow_i32x4(quad(2), quad(3)),
                ),
                one,
            );
            let at = m.as_mut_ptr() as *mut v128;
            // SAFETY: `m` is sixteen `bool`s (16 bytes) of `marks`, each 0 or 1 before and after: the or of two
            // such bytes is one.
            unsafe { v128_store(at, v128_or(v128_load(at as *const v128), hits)) };
            done += 16;
        }
        super::mark_beyond_each(&mut marks[done..], &values[done..], level, above);
    }

    /// [`super::chamfer_row`] sixteen pixels at a time by the recurrence's closed form,
    /// `o[i] = min(start + 5(i + 1), min over j ≤ i of v[j] + 5(i − j))` (saturating): doubling shifts within a
    /// block, then the block before carried in. A saturating add of two steps is the add of their sum, so each
    /// value is the recurrence's.
    #[inline(always)]
    pub fn chamfer_row(out: &mut [u8], v: &[u8], start: u8, backward: bool) {
        let n = out.len();
        let far = u8x16_splat(u8::MAX);
        // The carry's cost to each lane: 5(i + 1).
        let ramp = u8x16(
            5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80,
        );
        // Lane i takes lane i − K, K·5 steps on (255 where there is none).
        let step = |x: v128, shifted: v128, k: u8| {
            u8x16_min(x, u8x16_add_sat(shifted, u8x16_splat(5 * k)))
        };
        let reverse =
            |x: v128| i8x16_shuffle::<15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0>(x, x);
        let mut carry = start;
        let mut block = 0;
        while block + 16 <= n {
            // Lane i is the i-th pixel in the sweep's direction.
            let at = if backward { n - block - 16 } else { block };
            let src = &v[at..at + 16];
            // SAFETY: `src` is sixteen bytes of `v`; `v128_load` has no alignment requirement.
            let mut x = unsafe { v128_load(src.as_ptr() as *const v128) };
            if backward {
                x = reverse(x);
            }
            x = step(
                x,
                i8x16_shuffle::<16, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14>(x, far),
                1,
            );
            x = step(
                x,
                i8x16_shuffle::<16, 16, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13>(x, far),
                2,
            );
            x = step(
                x,
                i8x16_shuffle::<16, 16, 16, 16, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11>(x, far),
                4,
            );
            x = step(
                x,
                i8x16_shuffle::<16, 16, 16, 16, 16, 16, 16, 16, 0, 1, 2, 3, 4, 5, 6, 7>(x, far),
                8,
            );
            x = u8x16_min(x, u8x16_add_sat(u8x16_splat(carry), ramp));
            carry = u8x16_extract_lane::<15>(x);
            if backward {
                x = reverse(x);
            }
            let dst = &mut out[at..at + 16];
            // SAFETY: `dst` is sixteen bytes of `out`.
            unsafe { v128_store(dst.as_mut_ptr() as *mut v128, x) };
            block += 16;
        }
        let rest = n - block;
        if backward {
            super::chamfer_row_each(&mut out[..rest], &v[..rest], carry, true);
        } else {
            super::chamfer_row_each(&mut out[block..], &v[block..], carry, false);
        }
    }

    /// [`super::add_bytes`]: sixteen bytes widened to two vectors of `u16` and added at a time (the compiler's own
    /// version moved each byte through lane extracts).
    #[inline(always)]
    pub fn add_bytes(sums: &mut [u16], bytes: &[u8]) {
        let mut done = 0;
        for (s, b) in sums.chunks_exact_mut(16).zip(bytes.chunks_exact(16)) {
            // SAFETY: `b` is sixteen bytes of `bytes` and `s` sixteen `u16` (32 bytes) of `sums`; `v128_load` and
            // `v128_store` have no alignment requirement.
            unsafe {
                let x = v128_load(b.as_ptr() as *const v128);
                let (lo, hi) = (
                    s.as_mut_ptr() as *mut v128,
                    s.as_mut_ptr().add(8) as *mut v128,
                );
                v128_store(lo, i16x8_add(v128_load(lo), u16x8_extend_low_u8x16(x)));
                v128_store(hi, i16x8_add(v128_load(hi), u16x8_extend_high_u8x16(x)));
            }
            done += 16;
        }
        super::add_bytes_each(&mut sums[done..], &bytes[done..]);
    }
}

#[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
mod imp {
    /// Four `f32` lanes.
    #[derive(Clone, Copy)]
    pub struct F4([f32; 4]);

    /// Four `i32` lanes.
    #[derive(Clone, Copy)]
    pub struct I4([i32; 4]);

    impl F4 {
        #[inline(always)]
        pub fn splat(v: f32) -> Self {
            F4([v; 4])
        }
        #[inline(always)]
        pub fn new(a: [f32; 4]) -> Self {
            F4(a)
        }
        #[inline(always)]
        pub fn to_array(self) -> [f32; 4] {
            self.0
        }
        /// `f` on each pair of lanes.
        #[inline(always)]
        fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
            F4(std::array::from_fn(|k| f(self.0[k], o.0[k])))
        }
        /// Per lane `if o < self { o } else { self }` (wasm's `pmin`).
        #[inline(always)]
        pub fn pmin(self, o: Self) -> Self {
            self.zip(o, |a, b| if b < a { b } else { a })
        }
        /// Per lane `if self < o { o } else { self }` (wasm's `pmax`).
        #[inline(always)]
        pub fn pmax(self, o: Self) -> Self {
            self.zip(o, super::pmax)
        }
        /// Per lane `|v|`.
        #[inline(always)]
        pub fn abs(self) -> Self {
            F4(self.0.map(f32::abs))
        }
        /// Per lane `v as i32` for a sample position clamped to a grid, 0 ≤ v < 2²³ (other inputs: unspecified).
        /// In float operations, which vectorise: a saturating `as` does not, and was a third of the fitness's
        /// instructions.
        #[inline(always)]
        pub fn grid_index(self) -> I4 {
            // Adding 2²³ rounds to an integer (ties to even) exactly in this range; a step back where that rounded
            // up gives the floor, which is the truncation of a non-negative value. The sum's low mantissa bits are
            // then the integer.
            const SHIFT: f32 = 8_388_608.0;
            I4(std::array::from_fn(|k| {
                let v = self.0[k];
                let rounded = (v + SHIFT) - SHIFT;
                // A select between constants, which compiles to a mask (a select of the difference branched).
                let floor = rounded - if rounded > v { 1.0 } else { 0.0 };
                ((floor + SHIFT).to_bits() as i32).wrapping_sub(SHIFT.to_bits() as i32)
            }))
        }
        #[inline(always)]
        pub(super) fn add(self, o: Self) -> Self {
            self.zip(o, |a, b| a + b)
        }
        #[inline(always)]
        pub(super) fn sub(self, o: Self) -> Self {
            self.zip(o, |a, b| a - b)
        }
        #[inline(always)]
        pub(super) fn mul(self, o: Self) -> Self {
            self.zip(o, |a, b| a * b)
        }
        #[inline(always)]
        pub(super) fn div(self, o: Self) -> Self {
            self.zip(o, |a, b| a / b)
        }
    }

    impl I4 {
        /// Per lane `v as f32`.
        #[inline(always)]
        pub fn to_f4(self) -> F4 {
            F4(self.0.map(|v| v as f32))
        }
        /// Per lane `self · m + a` (wrapping; the callers' values are small).
        #[inline(always)]
        pub fn mul_add(self, m: i32, a: I4) -> I4 {
            I4(std::array::from_fn(|k| {
                self.0[k].wrapping_mul(m).wrapping_add(a.0[k])
            }))
        }
        #[inline(always)]
        pub fn to_array(self) -> [i32; 4] {
            self.0
        }
    }

    /// [`super::cells`], lane by lane.
    #[inline(always)]
    pub fn cells(data: &[f32], at: [usize; 4], below: usize) -> [F4; 4] {
        let cell = |k: usize| {
            let c = &data[at[k]..][..below + 2];
            [c[0], c[1], c[below], c[below + 1]]
        };
        let c = [cell(0), cell(1), cell(2), cell(3)];
        let corner = |n: usize| F4([c[0][n], c[1][n], c[2][n], c[3][n]]);
        [corner(0), corner(1), corner(2), corner(3)]
    }

    /// [`super::pair_cells`], lane by lane.
    #[inline(always)]
    pub fn pair_cells(data: &[[f32; 2]], at: [usize; 4], below: usize) -> [[F4; 4]; 2] {
        let c = at.map(|i| {
            let c = &data[i..][..below + 2];
            [c[0], c[1], c[below], c[below + 1]]
        });
        std::array::from_fn(|k| std::array::from_fn(|n| F4(std::array::from_fn(|l| c[l][n][k]))))
    }

    /// [`super::mark_beyond`], value by value (the compiler vectorises it).
    #[inline(always)]
    pub fn mark_beyond(marks: &mut [bool], values: &[f32], level: f32, above: bool) {
        super::mark_beyond_each(marks, values, level, above);
    }

    /// [`super::chamfer_row`], pixel by pixel.
    #[inline(always)]
    pub fn chamfer_row(out: &mut [u8], v: &[u8], start: u8, backward: bool) {
        super::chamfer_row_each(out, v, start, backward);
    }

    /// [`super::add_bytes`], byte by byte (the compiler vectorises it).
    #[inline(always)]
    pub fn add_bytes(sums: &mut [u16], bytes: &[u8]) {
        super::add_bytes_each(sums, bytes);
    }
}

pub use imp::F4;

/// The four corners of each lane's bilinear cell in `data`, a grid `below` values wide: lane k's cell starts at
/// `at[k]`, so its corners are `data[at[k]]`, the value after it, and the two `below` on. Returned as top-left,
/// top-right, bottom-left, bottom-right. Panics if a cell runs past `data` (the callers clamp to the grid).
#[inline(always)]
pub fn cells(data: &[f32], at: [usize; 4], below: usize) -> [F4; 4] {
    imp::cells(data, at, below)
}

/// [`cells`] of a grid of pairs: the corners of each of the two components, `[component][corner]`.
#[inline(always)]
pub fn pair_cells(data: &[[f32; 2]], at: [usize; 4], below: usize) -> [[F4; 4]; 2] {
    imp::pair_cells(data, at, below)
}

/// Marks (sets to `true`) each of `marks` whose value in `values` is above `level` (below it unless `above`),
/// leaving the others as they are: one channel's vote in the paper's binary image (§III.A).
pub fn mark_beyond(marks: &mut [bool], values: &[f32], level: f32, above: bool) {
    let n = marks.len().min(values.len());
    imp::mark_beyond(&mut marks[..n], &values[..n], level, above);
}

/// [`mark_beyond`] one value at a time.
#[inline(always)]
fn mark_beyond_each(marks: &mut [bool], values: &[f32], level: f32, above: bool) {
    if above {
        marks
            .iter_mut()
            .zip(values)
            .for_each(|(m, &v)| *m |= v > level);
    } else {
        marks
            .iter_mut()
            .zip(values)
            .for_each(|(m, &v)| *m |= v < level);
    }
}

/// `sums[i] += bytes[i]` for each i of the shorter (wrapping past `u16::MAX`; the callers' sums stay below it).
pub fn add_bytes(sums: &mut [u16], bytes: &[u8]) {
    let n = sums.len().min(bytes.len());
    imp::add_bytes(&mut sums[..n], &bytes[..n]);
}

/// [`add_bytes`] one byte at a time.
#[inline(always)]
fn add_bytes_each(sums: &mut [u16], bytes: &[u8]) {
    for (s, &v) in sums.iter_mut().zip(bytes) {
        *s = s.wrapping_add(u16::from(v));
    }
}

/// The serial term of a chamfer sweep along a row (5 steps a pixel): `out[i] = min(v[i], out[i − 1] + 5)`, from
/// `out[−1] = start`, saturating at 255; from the right end (`out[n]` = `start`) when `backward`. `out` and `v` are
/// as long.
pub fn chamfer_row(out: &mut [u8], v: &[u8], start: u8, backward: bool) {
    let n = out.len().min(v.len());
    imp::chamfer_row(&mut out[..n], &v[..n], start, backward);
}

/// [`chamfer_row`] pixel by pixel.
#[inline(always)]
fn chamfer_row_each(out: &mut [u8], v: &[u8], start: u8, backward: bool) {
    let mut run = start;
    if backward {
        for (o, &v) in out.iter_mut().zip(v).rev() {
            run = v.min(run.saturating_add(5));
            *o = run;
        }
    } else {
        for (o, &v) in out.iter_mut().zip(v) {
            run = v.min(run.saturating_add(5));
            *o = run;
        }
    }
}

/// `if a < b { b } else { a }`: one lane of [`F4::pmax`], wasm's `pmax`. For values that are never NaN nor −0 it is
/// `f32::max`, whose NaN rule costs wasm several instructions (a lane or a scalar).
#[inline(always)]
pub fn pmax(a: f32, b: f32) -> f32 {
    if a < b {
        b
    } else {
        a
    }
}

impl F4 {
    /// The sum of the lanes, ((l0 + l1) + l2) + l3, in double precision.
    #[inline(always)]
    pub fn sum_f64(self) -> f64 {
        let l = self.to_array();
        ((l[0] as f64 + l[1] as f64) + l[2] as f64) + l[3] as f64
    }

    /// The sum of the lanes, ((l0 + l1) + l2) + l3.
    #[inline(always)]
    pub fn sum(self) -> f32 {
        let l = self.to_array();
        ((l[0] + l[1]) + l[2]) + l[3]
    }

    /// Per lane `f(v)`, one lane at a time (for what has no SIMD instruction).
    #[inline(always)]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        F4::new(self.to_array().map(f))
    }
}

impl std::fmt::Debug for F4 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.to_array().fmt(f)
    }
}

impl Default for F4 {
    fn default() -> Self {
        F4::splat(0.0)
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4::$f(self, o)
            }
        }
    };
}
lane_op!(Add, add);
lane_op!(Sub, sub);
lane_op!(Mul, mul);
lane_op!(Div, div);

/// Sample points in groups of four, lane by lane: x, y, a value, and a weight that is 1 for a point and 0 for the
/// padding that fills the last group (a copy of its first point, so every lane stays finite).
#[derive(Clone, Debug, Default)]
pub struct Quads {
    groups: Vec<Quad>,
    len: usize,
}

/// Four sample points of [`Quads`].
#[derive(Clone, Copy, Debug)]
pub struct Quad {
    pub x: F4,
    pub y: F4,
    pub value: F4,
    pub live: F4,
}

impl Quads {
    /// Groups `points` (x, y, value) by four, in order.
    pub fn new(points: &[[f32; 3]]) -> Self {
        let groups = points
            .chunks(4)
            .map(|c| {
                let (mut g, mut live) = ([c[0]; 4], [0f32; 4]);
                for (k, &p) in c.iter().enumerate() {
                    g[k] = p;
                    live[k] = 1.0;
                }
                Quad {
                    x: F4::new(g.map(|p| p[0])),
                    y: F4::new(g.map(|p| p[1])),
                    value: F4::new(g.map(|p| p[2])),
                    live: F4::new(live),
                }
            })
            .collect();
        Quads {
            groups,
            len: points.len(),
        }
    }

    /// Number of points (not counting the padding).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The groups.
    pub fn groups(&self) -> &[Quad] {
        &self.groups
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Also in wasm (`cargo test --target wasm32-unknown-unknown --lib`), where the lanes are `v128`.
    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn cells_are_each_lanes_four_corners() {
        let (w, h) = (7usize, 5usize);
        let data: Vec<f32> = (0..w * h).map(|i| i as f32 * 1.5 - 3.0).collect();
        let pairs: Vec<[f32; 2]> = (0..w * h).map(|i| [i as f32, -(i as f32) - 0.25]).collect();
        // Cells at the corners of the grid and inside it, in every lane order.
        for at in [[0, 5, 8, 22], [26, 0, 12, 1], [3, 3, 26, 9]] {
            let want = |k: usize| [at[k], at[k] + 1, at[k] + w, at[k] + w + 1];
            let got = cells(&data, at, w);
            for n in 0..4 {
                let lanes = got[n].to_array();
                for k in 0..4 {
                    assert_eq!(
                        lanes[k],
                        data[want(k)[n]],
                        "cell {at:?} lane {k} corner {n}"
                    );
                }
            }
            let got = pair_cells(&pairs, at, w);
            for (c, corners) in got.iter().enumerate() {
                for n in 0..4 {
                    let lanes = corners[n].to_array();
                    for k in 0..4 {
                        assert_eq!(
                            lanes[k],
                            pairs[want(k)[n]][c],
                            "cell {at:?} lane {k} corner {n}"
                        );
                    }
                }
            }
        }
    }

    // Also in wasm (`cargo test --target wasm32-unknown-unknown --lib`), where the lanes are `v128`.
    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn mark_beyond_sets_the_marks_beyond_the_level_and_keeps_the_rest() {
        for n in 0..40 {
            let values: Vec<f32> = (0..n)
                .map(|i| match i % 5 {
                    0 => f32::NAN,
                    1 => 10.5,
                    _ => (i * 7 % 23) as f32,
                })
                .collect();
            let before: Vec<bool> = (0..n).map(|i| i % 3 == 0).collect();
            for above in [true, false] {
                let mut marks = before.clone();
                mark_beyond(&mut marks, &values, 10.5, above);
                for i in 0..n {
                    let beyond = if above {
                        values[i] > 10.5
                    } else {
                        values[i] < 10.5
                    };
                    assert_eq!(marks[i], before[i] || beyond, "n {n} i {i} above {above}");
                }
            }
        }
    }

    // Also in wasm (`cargo test --target wasm32-unknown-unknown --lib`), where the lanes are `v128`.
    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn a_chamfer_row_is_the_recurrence() {
        // Rows of every length to three blocks and a remainder, values near 0 and near the saturation, both ways.
        let mut state = 7u32;
        let mut next = move || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 24) as u8
        };
        for n in 0..53 {
            for (start, high) in [(0u8, false), (255, false), (40, true), (255, true)] {
                let v: Vec<u8> = (0..n)
                    .map(|_| if high { 200 + next() % 56 } else { next() })
                    .collect();
                for backward in [false, true] {
                    let mut want = vec![0u8; n];
                    let mut run = start;
                    for k in 0..n {
                        let i = if backward { n - 1 - k } else { k };
                        run = v[i].min(run.saturating_add(5));
                        want[i] = run;
                    }
                    let mut got = vec![0u8; n];
                    chamfer_row(&mut got, &v, start, backward);
                    assert_eq!(got, want, "n {n} start {start} backward {backward}");
                }
            }
        }
    }

    // Also in wasm (`cargo test --target wasm32-unknown-unknown --lib`), where the lanes are `v128`.
    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn add_bytes_adds_each_byte_to_its_sum() {
        for n in 0..50 {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 37 % 256) as u8).collect();
            let before: Vec<u16> = (0..n).map(|i| (i * 1_000 % 65_000) as u16 + 255).collect();
            let mut sums = before.clone();
            add_bytes(&mut sums, &bytes);
            let want: Vec<u16> = before
                .iter()
                .zip(&bytes)
                .map(|(&s, &b)| s + u16::from(b))
                .collect();
            assert_eq!(sums, want, "n {n}");
        }
    }

    #[test]
    #[should_panic]
    #[cfg(not(target_arch = "wasm32"))]
    fn a_cell_past_the_grid_panics() {
        let data = vec![0.0f32; 12];
        cells(&data, [0, 0, 0, 7], 4);
    }

    // Also in wasm (`cargo test --target wasm32-unknown-unknown --lib`), where the lanes are `v128`.
    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn lanes_compute_what_the_scalar_expressions_do() {
        let a = F4::new([1.5, -2.0, f32::NAN, 0.0]);
        let b = F4::new([0.5, 3.0, 1.0, -0.0]);
        let bits = |v: F4| v.to_array().map(f32::to_bits);
        let each = |f: fn(f32, f32) -> f32| {
            let (x, y) = (a.to_array(), b.to_array());
            [0, 1, 2, 3].map(|k| f(x[k], y[k]).to_bits())
        };
        assert_eq!(bits(a + b), each(|x, y| x + y));
        assert_eq!(bits(a - b), each(|x, y| x - y));
        assert_eq!(bits(a * b), each(|x, y| x * y));
        assert_eq!(bits(a / b), each(|x, y| x / y));
        assert_eq!(bits(a.pmin(b)), each(|x, y| if y < x { y } else { x }));
        assert_eq!(bits(a.pmax(b)), each(|x, y| if x < y { y } else { x }));
        let t = F4::new([2.7, 1.5, 3e6, 0.0]).grid_index();
        assert_eq!(t.to_array(), [2, 1, 3_000_000, 0]);
        assert_eq!(t.to_f4().to_array(), [2.0, 1.0, 3e6, 0.0]);
        // Grid positions: every quarter up to a large grid, and the values beside each integer.
        for i in 0..40_000 {
            let v = i as f32 * 0.25;
            let (below, above) = (
                f32::from_bits(v.to_bits().max(1) - 1),
                f32::from_bits(v.to_bits() + 1),
            );
            let near = [v, below.max(0.0), above, v + 0.999];
            let g = F4::new(near).grid_index().to_array();
            assert_eq!(g, near.map(|v| v as i32), "{near:?}");
        }
        assert_eq!(
            F4::new([1.0, 2.0, 3.0, 0.0])
                .grid_index()
                .mul_add(10, t)
                .to_array()[..2],
            [12, 21]
        );
        assert_eq!(F4::new([1.0, 2.0, 3.0, 4.5]).sum(), 10.5);
    }

    // Also in wasm (`cargo test --target wasm32-unknown-unknown --lib`), where the lanes are `v128`.
    #[cfg_attr(not(target_arch = "wasm32"), test)]
    #[cfg_attr(target_arch = "wasm32", wasm_bindgen_test::wasm_bindgen_test)]
    fn quads_pad_the_last_group_with_dead_lanes() {
        let points: Vec<[f32; 3]> = (0..6)
            .map(|i| [i as f32, 10.0 + i as f32, -(i as f32)])
            .collect();
        let q = Quads::new(&points);
        assert_eq!((q.len(), q.groups().len()), (6, 2));
        let last = q.groups()[1];
        assert_eq!(last.x.to_array(), [4.0, 5.0, 4.0, 4.0]);
        assert_eq!(last.live.to_array(), [1.0, 1.0, 0.0, 0.0]);
        assert_eq!(q.groups()[0].value.to_array(), [0.0, -1.0, -2.0, -3.0]);
    }
}
