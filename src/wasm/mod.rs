//! The JavaScript API (compiled only for `wasm32`): thin wrappers over the core that check every JS value at the
//! boundary, so that bad input is a thrown `Error` whose message names the field — never a trap — and the module
//! stays usable afterwards. Results are plain JS objects built with `Reflect::set`; pixel and population data are
//! copied out into fresh typed arrays, never handed out as views of wasm memory (those detach when it grows).

use crate::error::Error;
use crate::estimate::render::overlay;
use crate::estimate::{Estimate, Estimator, GenerationReport, Mode, Options};
use crate::image::{decode, rotate_image, ColorPlanes, RgbaImage};
use crate::search::Candidate;
use crate::segment::{find_object, Location, Roi, Silhouette, Thresholds};
use js_sys::{Array, ArrayBuffer, Float64Array, Object, Reflect, Uint8Array, Uint8ClampedArray};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

#[wasm_bindgen(typescript_custom_section)]
const TS_TYPES: &'static str = r#"
/** RGBA pixels, row-major, 4 bytes per pixel: an `ImageData` or anything shaped like one. */
export interface ImageLike {
  readonly width: number;
  readonly height: number;
  readonly data: Uint8ClampedArray | Uint8Array;
}

/** An RGBA image made by ga-orient; `data` is ready for `new ImageData(data, width, height)`. */
export interface RgbaImageResult {
  width: number;
  height: number;
  data: Uint8ClampedArray;
}

/** Per-channel gray levels: Otsu's (the default) or fixed R, G, B levels in 0..=255. */
export type ThresholdsOption = "otsu" | [number, number, number];

/** Options of `threshold()`. */
export interface ThresholdOptions {
  /** Longest side of the working frame in pixels; 0 = full size (default 100). */
  workingSize?: number;
  thresholds?: ThresholdsOption;
}

/** Options of `estimate()` and `new Estimator()`; unknown keys are an error. */
export interface EstimateOptions extends ThresholdOptions {
  /** Search method (default "robust"). */
  mode?: "robust" | "paper" | "exhaustive" | "moments";
  /** Seed of the PCG generator, an integer in 0..=4294967295: the same seed gives the same run everywhere. Without
   * one a seed is drawn (crypto.getRandomValues) and reported in the result's `seed`. */
  seed?: number;
  /** Longest side for the final sub-pixel refinement (default 400). */
  refineSize?: number;
  /** Population size (default 10 in paper mode, 24 in robust mode; even in robust mode). */
  populationSize?: number;
  /** Maximum number of generations (default 100 in paper mode, 60 in robust mode). */
  generations?: number;
  /** Return the angle in [0, 360/k) when the reference has k-fold symmetry. */
  foldSymmetry?: boolean;
  /** Pixel limit for each input image (default 40 000 000). */
  maxPixels?: number;
  /** Only this region of the reference image is looked at (input pixels). */
  referenceRoi?: Roi;
  /** Only this region of the test image is looked at (input pixels). */
  testRoi?: Roi;
}

/**
 * What every function and method throws: an `Error` whose `message` names the argument or option at fault and
 * whose `code` says what kind of failure it is. `NO_OBJECT` is the normal "nothing there" of a live feed (an
 * empty belt); the others are bad input, except `INTERNAL`, a bug.
 */
export interface GaOrientError extends Error {
  code: "DECODE_FAILED" | "TOO_LARGE" | "TOO_SMALL" | "BAD_PIXELS" | "NO_OBJECT" | "BAD_OPTION" | "BAD_ARGUMENT" | "INTERNAL";
}

/** A rectangle of an image in its pixels: whole numbers, inside the image, each side at least 8. */
export interface Roi {
  x: number;
  y: number;
  width: number;
  height: number;
}

/** Where the object was found, in the input image's pixels (the whole image, not the region of interest). */
export interface Location {
  centroidX: number;
  centroidY: number;
  /** The object's bounding box. */
  bbox: { x: number; y: number; width: number; height: number };
}

/** What `threshold()` sees: the working-frame silhouette and its edge map. */
export interface ThresholdResult {
  /** Size of the working frame: the image at the working size, or the square cut about its object. */
  width: number;
  height: number;
  /** The gray level chosen for R, G and B. */
  levels: [number, number, number];
  /** 1 for object pixels, 0 for background, row-major. */
  mask: Uint8Array;
  /** White edges on black, RGBA, ready for `new ImageData(edges, width, height)`. */
  edges: Uint8ClampedArray;
  /** Where the object was found, in the input image's pixels. */
  location: Location;
  /** True when the object was found on channels with the uneven light flattened (a camera frame). */
  flattened: boolean;
  /** What was thresholded (the image, or the square cut about its object), RGBA, width × height. */
  view: Uint8ClampedArray;
  /** When flattened: the view's deviations from the estimated background (what the levels split), RGBA. */
  deviations: Uint8ClampedArray | null;
}

/** What `binarize()` returns: the paper's thresholding step alone (§III.A), at full size, before any clean-up. */
export interface BinarizeResult {
  width: number;
  height: number;
  /** The gray level chosen for R, G and B: a value above it is on the upper side. */
  levels: [number, number, number];
  /** Per channel: whether the object is the upper (brighter) side. */
  objectAbove: [boolean, boolean, boolean];
  /** Per channel: whether it separates object from background well enough to vote. */
  used: [boolean, boolean, boolean];
  /** 1 where some used channel puts the pixel on the object side, 0 elsewhere, row-major. */
  mask: Uint8Array;
}

/** One generation of the search. */
export interface GenerationReport {
  /** 1 for the initial population. */
  generation: number;
  bestAngleDeg: number;
  bestFitness: number;
  meanFitness: number;
  /** Every individual's angle (degrees, CCW on screen), in population order. */
  angles: Float64Array;
  /** Every individual's fitness, same order. */
  fitnesses: Float64Array;
  /** Fitness evaluations so far. */
  evaluations: number;
  bestScale: number;
  bestShiftX: number;
  bestShiftY: number;
}

/** The best candidate so far. */
export interface BestCandidate {
  angleDeg: number;
  fitness: number;
  scale: number;
  shiftX: number;
  shiftY: number;
}

/** The final estimate. */
export interface EstimateResult {
  /** CCW angle of the test object relative to the reference, in [0, 360) (or [0, 360/k) when folding). */
  angleDeg: number;
  fitness: number;
  /** In [0, 1]. */
  confidence: number;
  /** 1 none, k k-fold, 0 circular. */
  symmetryOrder: number;
  equivalentAnglesDeg: number[];
  ambiguous: boolean;
  generations: number;
  evaluations: number;
  mode: "robust" | "paper" | "exhaustive" | "moments";
  /** The seed of the run, given or drawn: pass it back as `seed` to replay the run bit for bit. */
  seed: number;
  scale: number;
  shiftX: number;
  shiftY: number;
  /** Where the object is in the test image. */
  location: Location;
  /** Where the object is in the reference image. */
  referenceLocation: Location;
}
"#;

/// What every function throws: a JS `Error` whose `message` is for people (it names the argument or field at
/// fault) and whose `code` is for programs: the core's [`Error::code`], `BAD_ARGUMENT` for a JS value of the wrong
/// kind, or `INTERNAL` for what cannot happen.
pub struct Fault {
    code: &'static str,
    message: String,
}

impl Fault {
    fn new(code: &'static str, message: impl Into<String>) -> Self {
        Fault {
            code,
            message: message.into(),
        }
    }
}

impl From<Error> for Fault {
    fn from(e: Error) -> Self {
        Fault::new(e.code(), e.to_string())
    }
}

impl From<Fault> for JsValue {
    fn from(f: Fault) -> Self {
        let e = js_sys::Error::new(&f.message);
        // Setting a data property on a fresh Error cannot fail.
        let _ = Reflect::set(&e, &JsValue::from_str("code"), &JsValue::from_str(f.code));
        e.into()
    }
}

/// A core error as a thrown [`Fault`].
fn js_err(e: Error) -> Fault {
    e.into()
}

/// Sets `key` on a fresh object. Setting a data property on a plain `Object` cannot fail, but a failure is still
/// reported rather than ignored.
fn set(obj: &Object, key: &'static str, value: impl Into<JsValue>) -> Result<(), Fault> {
    Reflect::set(obj, &JsValue::from_str(key), &value.into())
        .map(|_| ())
        .map_err(|_| {
            Fault::new(
                "INTERNAL",
                format!("cannot set `{key}` on the result object"),
            )
        })
}

/// Reads `key`: one of ours (option keys are matched against the allowed list first).
fn get(obj: &JsValue, key: &'static str) -> Result<JsValue, Fault> {
    Reflect::get(obj, &JsValue::from_str(key))
        .map_err(|_| Fault::new("BAD_OPTION", format!("cannot read `{key}`")))
}

fn type_name(v: &JsValue) -> String {
    if v.is_null() {
        "null".into()
    } else if v.is_array() {
        "an array".into()
    } else {
        v.js_typeof()
            .as_string()
            .unwrap_or_else(|| "an unknown value".into())
    }
}

/// A JS number that must be a finite integer in `lo..=hi`.
fn integer(
    v: &JsValue,
    code: &'static str,
    what: impl std::fmt::Display,
    lo: f64,
    hi: f64,
) -> Result<f64, Fault> {
    let Some(x) = v.as_f64() else {
        return Err(Fault::new(
            code,
            format!("{what} must be a number, got {}", type_name(v)),
        ));
    };
    if !x.is_finite() || x.fract() != 0.0 || x < lo || x > hi {
        return Err(Fault::new(
            code,
            format!("{what} must be an integer in {lo}..={hi}, got {x}"),
        ));
    }
    Ok(x)
}

/// An option that must be a non-negative integer; the message has the core's shape "invalid option `field`: …".
fn option_integer(v: &JsValue, field: &str, hi: f64) -> Result<f64, Fault> {
    integer(
        v,
        "BAD_OPTION",
        format_args!("invalid option `{field}`:"),
        0.0,
        hi,
    )
}

/// The keys of an image object.
const IMAGE_KEY_NAMES: [&str; 3] = ["width", "height", "data"];

thread_local! {
    /// [`IMAGE_KEY_NAMES`] as JS strings, made once: every call reads them, and making a JS string from Rust text
    /// decodes it anew each time.
    static IMAGE_KEYS: [JsValue; 3] = IMAGE_KEY_NAMES.map(JsValue::from_str);
}

/// [`get`] for the keys of an image object, by index into [`IMAGE_KEY_NAMES`].
fn get_image_key(obj: &JsValue, k: usize) -> Result<JsValue, Fault> {
    IMAGE_KEYS
        .with(|keys| Reflect::get(obj, &keys[k]))
        .map_err(|_| {
            Fault::new(
                "BAD_PIXELS",
                format!("cannot read `{}`", IMAGE_KEY_NAMES[k]),
            )
        })
}

/// Reads `{ width, height, data }` (an `ImageData` or a plain object) into an [`RgbaImage`], copying the pixels.
fn image_from_js(v: &JsValue, name: &str) -> Result<RgbaImage, Fault> {
    if !v.is_object() {
        return Err(Fault::new(
            "BAD_PIXELS",
            format!(
                "{name} must be an ImageData or {{ width, height, data }} object, got {}",
                type_name(v)
            ),
        ));
    }
    let width = integer(
        &get_image_key(v, 0)?,
        "BAD_PIXELS",
        format_args!("{name}.width"),
        1.0,
        u32::MAX as f64,
    )? as u32;
    let height = integer(
        &get_image_key(v, 1)?,
        "BAD_PIXELS",
        format_args!("{name}.height"),
        1.0,
        u32::MAX as f64,
    )? as u32;
    let data = get_image_key(v, 2)?;
    let bytes = if let Some(a) = data.dyn_ref::<Uint8ClampedArray>() {
        a.to_vec()
    } else if let Some(a) = data.dyn_ref::<Uint8Array>() {
        a.to_vec()
    } else {
        return Err(Fault::new(
            "BAD_PIXELS",
            format!(
                "{name}.data must be a Uint8ClampedArray or Uint8Array of RGBA bytes, got {}",
                type_name(&data)
            ),
        ));
    };
    RgbaImage::from_rgba(width, height, bytes)
        .map_err(|e| Fault::new(e.code(), format!("{name}: {e}")))
}

fn image_to_js(img: RgbaImage) -> Result<JsValue, Fault> {
    let o = Object::new();
    set(&o, "width", img.width())?;
    set(&o, "height", img.height())?;
    set(&o, "data", Uint8ClampedArray::from(img.data()))?;
    Ok(o.into())
}

fn thresholds_from_js(v: &JsValue) -> Result<Thresholds, Fault> {
    if v.as_string().as_deref() == Some("otsu") {
        return Ok(Thresholds::Otsu);
    }
    let levels = triplet(
        v,
        "BAD_OPTION",
        "invalid option `thresholds`: must be \"otsu\" or [r, g, b] levels in 0..=255",
    )?;
    Ok(Thresholds::Fixed(levels))
}

/// An array of exactly three integers in 0..=255.
fn triplet(v: &JsValue, code: &'static str, message: &str) -> Result<[u8; 3], Fault> {
    let fail = || Fault::new(code, message);
    let array = v.dyn_ref::<Array>().ok_or_else(fail)?;
    if array.length() != 3 {
        return Err(fail());
    }
    let mut out = [0u8; 3];
    for (i, o) in out.iter_mut().enumerate() {
        let x = array.get(i as u32).as_f64().ok_or_else(fail)?;
        if !x.is_finite() || x.fract() != 0.0 || !(0.0..=255.0).contains(&x) {
            return Err(fail());
        }
        *o = x as u8;
    }
    Ok(out)
}

const ESTIMATE_KEYS: [&str; 11] = [
    "referenceRoi",
    "testRoi",
    "mode",
    "seed",
    "workingSize",
    "refineSize",
    "populationSize",
    "generations",
    "thresholds",
    "foldSymmetry",
    "maxPixels",
];
const THRESHOLD_KEYS: [&str; 3] = ["roi", "workingSize", "thresholds"];
const BINARIZE_KEYS: [&str; 1] = ["thresholds"];

/// Reads an options object (or `undefined` / `null` for the defaults); keys outside `allowed` are an error.
fn options_from_js(v: Option<&JsValue>, allowed: &[&'static str]) -> Result<Options, Fault> {
    let mut o = Options::default();
    let Some(v) = v.filter(|v| !v.is_undefined() && !v.is_null()) else {
        return Ok(o);
    };
    if !v.is_object() || v.is_array() {
        return Err(Fault::new(
            "BAD_OPTION",
            format!("options must be an object, got {}", type_name(v)),
        ));
    }
    for key in Object::keys(v.unchecked_ref::<Object>()).iter() {
        let key = key.as_string().unwrap_or_default();
        let Some(&field) = allowed.iter().find(|&&k| k == key) else {
            return Err(Fault::new(
                "BAD_OPTION",
                format!(
                    "unknown option `{key}` (expected one of: {})",
                    allowed.join(", ")
                ),
            ));
        };
        let value = get(v, field)?;
        if value.is_undefined() {
            continue; // `{ seed: undefined }` means the default, as with JS default parameters
        }
        let usize_max = (1u64 << 53) as f64;
        match field {
            "mode" => {
                let s = value.as_string().ok_or_else(|| {
                    Fault::new("BAD_OPTION", format!(
                        "invalid option `mode`: must be one of \"robust\", \"paper\", \"exhaustive\", \"moments\", got {}",
                        type_name(&value)
                    ))
                })?;
                o.mode = s.parse::<Mode>().map_err(js_err)?;
            }
            "seed" => o.seed = Some(option_integer(&value, field, u32::MAX as f64)? as u64),
            "workingSize" => o.working_size = option_integer(&value, field, usize_max)? as usize,
            "refineSize" => o.refine_size = option_integer(&value, field, usize_max)? as usize,
            "populationSize" => {
                o.population_size = Some(option_integer(&value, field, usize_max)? as usize)
            }
            "generations" => {
                o.generations = Some(option_integer(&value, field, usize_max)? as usize)
            }
            "maxPixels" => o.max_pixels = option_integer(&value, field, usize_max)? as u64,
            "thresholds" => o.thresholds = thresholds_from_js(&value)?,
            "referenceRoi" => o.reference_roi = Some(roi_from_js(&value, field)?),
            "testRoi" => o.test_roi = Some(roi_from_js(&value, field)?),
            // threshold() looks at one image: its region is kept in the reference's slot.
            "roi" => o.reference_roi = Some(roi_from_js(&value, field)?),
            "foldSymmetry" => {
                o.fold_symmetry = value.as_bool().ok_or_else(|| {
                    Fault::new(
                        "BAD_OPTION",
                        format!(
                            "invalid option `foldSymmetry`: must be a boolean, got {}",
                            type_name(&value)
                        ),
                    )
                })?;
            }
            _ => {
                return Err(Fault::new(
                    "BAD_OPTION",
                    format!("unknown option `{field}`"),
                ))
            }
        }
    }
    o.validate().map_err(js_err)?;
    Ok(o)
}

/// `{x, y, width, height}`, whole numbers of pixels (checked against the image by the core).
fn roi_from_js(v: &JsValue, field: &str) -> Result<Roi, Fault> {
    if !v.is_object() || v.is_array() {
        return Err(Fault::new(
            "BAD_OPTION",
            format!(
                "invalid option `{field}`: must be {{x, y, width, height}}, got {}",
                type_name(v)
            ),
        ));
    }
    let part = |k: &'static str| -> Result<u32, Fault> {
        let x = get(v, k)?;
        Ok(option_integer(&x, field, u32::MAX as f64)? as u32)
    };
    Ok(Roi {
        x: part("x")?,
        y: part("y")?,
        width: part("width")?,
        height: part("height")?,
    })
}

fn location_to_js(l: &Location) -> Result<JsValue, Fault> {
    let o = Object::new();
    set(&o, "centroidX", l.centroid.0)?;
    set(&o, "centroidY", l.centroid.1)?;
    let b = Object::new();
    set(&b, "x", l.bbox.0)?;
    set(&b, "y", l.bbox.1)?;
    set(&b, "width", l.bbox.2)?;
    set(&b, "height", l.bbox.3)?;
    set(&o, "bbox", b)?;
    Ok(o.into())
}

fn estimate_to_js(e: &Estimate) -> Result<JsValue, Fault> {
    let o = Object::new();
    set(&o, "angleDeg", e.angle_deg)?;
    set(&o, "fitness", e.fitness)?;
    set(&o, "confidence", e.confidence)?;
    set(&o, "symmetryOrder", e.symmetry_order)?;
    let equivalent: Array = e
        .equivalent_angles_deg
        .iter()
        .map(|&a| JsValue::from_f64(a))
        .collect();
    set(&o, "equivalentAnglesDeg", equivalent)?;
    set(&o, "ambiguous", e.ambiguous)?;
    set(&o, "generations", e.generations as f64)?;
    set(&o, "evaluations", e.evaluations as f64)?;
    set(&o, "mode", e.mode.as_str())?;
    set(&o, "seed", e.seed as f64)?;
    set(&o, "scale", e.scale)?;
    set(&o, "shiftX", e.shift.0)?;
    set(&o, "shiftY", e.shift.1)?;
    set(&o, "location", location_to_js(&e.location)?)?;
    set(
        &o,
        "referenceLocation",
        location_to_js(&e.reference_location)?,
    )?;
    Ok(o.into())
}

fn report_to_js(r: &GenerationReport) -> Result<JsValue, Fault> {
    let o = Object::new();
    set(&o, "generation", r.generation as f64)?;
    set(&o, "bestAngleDeg", r.best.angle_deg)?;
    set(&o, "bestFitness", r.best.fitness)?;
    set(&o, "meanFitness", r.mean_fitness)?;
    set(&o, "angles", Float64Array::from(r.angles_deg.as_slice()))?;
    set(&o, "fitnesses", Float64Array::from(r.fitnesses.as_slice()))?;
    set(&o, "evaluations", r.evaluations as f64)?;
    set(&o, "bestScale", r.best.scale)?;
    set(&o, "bestShiftX", r.best.shift.0)?;
    set(&o, "bestShiftY", r.best.shift.1)?;
    Ok(o.into())
}

fn candidate_to_js(c: &Candidate) -> Result<JsValue, Fault> {
    let o = Object::new();
    set(&o, "angleDeg", c.angle_deg)?;
    set(&o, "fitness", c.fitness)?;
    set(&o, "scale", c.scale)?;
    set(&o, "shiftX", c.shift.0)?;
    set(&o, "shiftY", c.shift.1)?;
    Ok(o.into())
}

/// Decodes PNG, JPEG, BMP or TIFF bytes into RGBA (the Node entry; the browser module has no decoder).
#[wasm_bindgen(js_name = decodeImage, unchecked_return_type = "RgbaImageResult")]
pub fn decode_image(
    #[wasm_bindgen(unchecked_param_type = "Uint8Array")] bytes: JsValue,
) -> Result<JsValue, Fault> {
    let bytes = if let Some(a) = bytes.dyn_ref::<Uint8Array>() {
        a.to_vec()
    } else if let Some(b) = bytes.dyn_ref::<ArrayBuffer>() {
        Uint8Array::new(b).to_vec()
    } else {
        return Err(Fault::new(
            "BAD_ARGUMENT",
            format!(
                "decodeImage: bytes must be a Uint8Array (or ArrayBuffer), got {}",
                type_name(&bytes)
            ),
        ));
    };
    image_to_js(decode(&bytes).map_err(js_err)?)
}

/// Finds the object as an estimate does (on a camera frame: flattened light, a square cut about the object),
/// thresholds each channel (paper §III.A) at the working size and returns the cleaned-up silhouette, where it is,
/// and what was thresholded.
#[wasm_bindgen(unchecked_return_type = "ThresholdResult")]
pub fn threshold(
    #[wasm_bindgen(unchecked_param_type = "ImageLike")] image: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "ThresholdOptions & { roi?: Roi }")]
    options: Option<Object>,
) -> Result<JsValue, Fault> {
    let image = image_from_js(&image, "image")?;
    let options = options_from_js(options.as_deref(), &THRESHOLD_KEYS)?;
    let found = find_object(
        &image,
        options.reference_roi,
        options.working_size,
        options.thresholds,
    )
    .map_err(js_err)?;
    let s = &found.silhouette;
    let o = Object::new();
    set(&o, "width", s.width() as u32)?;
    set(&o, "height", s.height() as u32)?;
    let levels: Array = s
        .levels()
        .map(|l| l.iter().map(|c| JsValue::from(c.level)).collect())
        .unwrap_or_else(|| Array::of3(&JsValue::NULL, &JsValue::NULL, &JsValue::NULL));
    set(&o, "levels", levels)?;
    let mask: Vec<u8> = s.mask().iter().map(|&m| m as u8).collect();
    set(&o, "mask", Uint8Array::from(mask.as_slice()))?;
    set(
        &o,
        "edges",
        Uint8ClampedArray::from(s.edge_map().to_rgba().data()),
    )?;
    set(&o, "location", location_to_js(&found.location)?)?;
    set(&o, "flattened", found.deviations.is_some())?;
    set(
        &o,
        "view",
        Uint8ClampedArray::from(found.view.to_rgba().data()),
    )?;
    let deviations = match &found.deviations {
        Some(d) => Uint8ClampedArray::from(stretched(d).to_rgba().data()).into(),
        None => JsValue::NULL,
    };
    set(&o, "deviations", deviations)?;
    Ok(o.into())
}

/// For display: the planes scaled so that their largest value is white.
fn stretched(p: &ColorPlanes) -> ColorPlanes {
    let top = p.channels.iter().flatten().fold(1.0f32, |m, &v| m.max(v));
    let k = 255.0 / top;
    ColorPlanes {
        width: p.width,
        height: p.height,
        channels: p
            .channels
            .each_ref()
            .map(|c| c.iter().map(|v| v * k).collect()),
    }
}

/// The paper's thresholding step alone (§III.A): three per-channel gray levels and the binary image they make, at
/// the image's full size, with no clean-up — the like-for-like counterpart of an Otsu binarisation.
#[wasm_bindgen(unchecked_return_type = "BinarizeResult")]
pub fn binarize(
    #[wasm_bindgen(unchecked_param_type = "ImageLike")] image: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "{ thresholds?: ThresholdsOption }")]
    options: Option<Object>,
) -> Result<JsValue, Fault> {
    let image = image_from_js(&image, "image")?;
    let options = options_from_js(options.as_deref(), &BINARIZE_KEYS)?;
    let b = crate::segment::threshold::binarize(&image, options.thresholds).map_err(js_err)?;
    let [l0, l1, l2] = b.levels.map(|l| l.level);
    let bits = |f: fn(&crate::segment::threshold::ChannelLevel) -> bool| {
        b.levels
            .iter()
            .enumerate()
            .map(|(c, l)| u8::from(f(l)) << c)
            .sum::<u8>()
    };
    Ok(binarization(
        b.width as u32,
        b.height as u32,
        l0,
        l1,
        l2,
        bits(|l| l.object_above),
        bits(|l| l.used),
        &b.mask,
    ))
}

// The binarize() result built in one call on the JS side: an object literal there costs a fraction of eleven
// crossings (an object, six keyed sets, three arrays, a typed array), which were a quarter of the call at 100².
// The mask arrives as a view of wasm memory and is copied once, by `slice`.
#[wasm_bindgen(
    inline_js = "export function binarization(width, height, l0, l1, l2, above, used, mask) {
  const bit = (v, c) => ((v >> c) & 1) === 1;
  return {
    width, height, levels: [l0, l1, l2],
    objectAbove: [bit(above, 0), bit(above, 1), bit(above, 2)],
    used: [bit(used, 0), bit(used, 1), bit(used, 2)],
    mask: mask.slice(),
  };
}"
)]
extern "C" {
    #[allow(clippy::too_many_arguments)]
    fn binarization(
        width: u32,
        height: u32,
        l0: u8,
        l1: u8,
        l2: u8,
        above: u8,
        used: u8,
        mask: &[u8],
    ) -> JsValue;
}

/// Estimates in one call: the angle of the object in `test` relative to `reference`.
#[wasm_bindgen(unchecked_return_type = "EstimateResult")]
pub fn estimate(
    #[wasm_bindgen(unchecked_param_type = "ImageLike")] reference: JsValue,
    #[wasm_bindgen(unchecked_param_type = "ImageLike")] test: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "EstimateOptions")] options: Option<Object>,
) -> Result<JsValue, Fault> {
    let (reference, test) = (
        image_from_js(&reference, "reference")?,
        image_from_js(&test, "test")?,
    );
    let options = options_from_js(options.as_deref(), &ESTIMATE_KEYS)?;
    let e = crate::estimate::estimate(&reference, &test, &options).map_err(js_err)?;
    estimate_to_js(&e)
}

/// The paper's test-image protocol (§VI.B): rotate CCW by `angleDeg` about the centre, bilinear, and fill the
/// exposed corners with `fill` (default: the median colour of the border).
#[wasm_bindgen(js_name = rotateImage, unchecked_return_type = "RgbaImageResult")]
pub fn rotate_image_js(
    #[wasm_bindgen(unchecked_param_type = "ImageLike")] image: JsValue,
    #[wasm_bindgen(js_name = angleDeg, unchecked_param_type = "number")] angle_deg: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "[number, number, number]")] fill: Option<
        Object,
    >,
) -> Result<JsValue, Fault> {
    let image = image_from_js(&image, "image")?;
    let angle = match angle_deg.as_f64() {
        Some(a) if a.is_finite() => a,
        _ => {
            return Err(Fault::new(
                "BAD_ARGUMENT",
                format!(
                    "rotateImage: angleDeg must be a finite number, got {}",
                    describe(&angle_deg)
                ),
            ))
        }
    };
    let fill = match fill {
        None => None,
        Some(f) => Some(triplet(
            &f,
            "BAD_ARGUMENT",
            "rotateImage: fill must be [r, g, b] with integers in 0..=255",
        )?),
    };
    image_to_js(rotate_image(&image, angle, fill))
}

fn describe(v: &JsValue) -> String {
    match v.as_f64() {
        Some(x) => x.to_string(),
        None => type_name(v),
    }
}

/// A steppable estimate: JS owns the loop (e.g. one `step()` per animation frame).
#[wasm_bindgen(js_name = Estimator)]
pub struct JsEstimator {
    /// `None` once `run()` has consumed it.
    estimator: Option<Estimator>,
    estimate: Option<Estimate>,
    best: Option<Candidate>,
    reference: Silhouette,
    test: Silhouette,
}

#[wasm_bindgen(js_class = Estimator)]
impl JsEstimator {
    /// Segments both images and prepares the search; nothing runs until `step()`, `stepMany()` or `run()`.
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "ImageLike")] reference: JsValue,
        #[wasm_bindgen(unchecked_param_type = "ImageLike")] test: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "EstimateOptions")] options: Option<Object>,
    ) -> Result<JsEstimator, Fault> {
        let (reference, test) = (
            image_from_js(&reference, "reference")?,
            image_from_js(&test, "test")?,
        );
        let options = options_from_js(options.as_deref(), &ESTIMATE_KEYS)?;
        let estimator = Estimator::new(&reference, &test, &options).map_err(js_err)?;
        Ok(JsEstimator {
            reference: estimator.reference().clone(),
            test: estimator.test().clone(),
            estimator: Some(estimator),
            estimate: None,
            best: None,
        })
    }

    /// Runs one generation and returns its report, or `undefined` when the search is done.
    #[wasm_bindgen(unchecked_return_type = "GenerationReport | undefined")]
    pub fn step(&mut self) -> Result<JsValue, Fault> {
        match self.estimator.as_mut().and_then(Estimator::step) {
            Some(r) => {
                self.best = Some(r.best);
                report_to_js(&r)
            }
            None => Ok(JsValue::UNDEFINED),
        }
    }

    /// Runs up to `n` generations and returns the last report, or `undefined` if none ran.
    #[wasm_bindgen(js_name = stepMany, unchecked_return_type = "GenerationReport | undefined")]
    pub fn step_many(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number")] n: JsValue,
    ) -> Result<JsValue, Fault> {
        let n = integer(&n, "BAD_ARGUMENT", "stepMany: n", 0.0, u32::MAX as f64)? as u64;
        let mut last = None;
        for _ in 0..n {
            match self.estimator.as_mut().and_then(Estimator::step) {
                Some(r) => last = Some(r),
                None => break,
            }
        }
        match last {
            Some(r) => {
                self.best = Some(r.best);
                report_to_js(&r)
            }
            None => Ok(JsValue::UNDEFINED),
        }
    }

    /// Runs what is left, refines and returns the final estimate. Calling it again returns the same estimate.
    #[wasm_bindgen(unchecked_return_type = "EstimateResult")]
    pub fn run(&mut self) -> Result<JsValue, Fault> {
        if let Some(estimator) = self.estimator.take() {
            let e = estimator.finish();
            self.best = Some(Candidate {
                angle_deg: e.angle_deg,
                fitness: e.fitness,
                scale: e.scale,
                shift: e.shift,
            });
            self.estimate = Some(e);
        }
        match &self.estimate {
            Some(e) => estimate_to_js(e),
            None => Err(Fault::new(
                "INTERNAL",
                "Estimator: no estimate (internal state lost)",
            )),
        }
    }

    /// True when no further generation will run (`step()` would return `undefined`).
    #[wasm_bindgen(getter)]
    pub fn done(&self) -> bool {
        self.estimator.as_ref().is_none_or(Estimator::is_done)
    }

    /// Generations run so far.
    #[wasm_bindgen(getter)]
    pub fn generation(&self) -> u32 {
        let g = match (&self.estimator, &self.estimate) {
            (Some(ev), _) => ev.generation(),
            (None, Some(e)) => e.generations,
            (None, None) => 0,
        };
        g as u32
    }

    /// The best candidate so far (the final one after `run()`), or `undefined` before the first step.
    #[wasm_bindgen(getter, unchecked_return_type = "BestCandidate | undefined")]
    pub fn best(&self) -> Result<JsValue, Fault> {
        match &self.best {
            Some(c) => candidate_to_js(c),
            None => Ok(JsValue::UNDEFINED),
        }
    }

    /// Reference edges (orange; cyan where they meet) placed by the best candidate on the test edges (white), in
    /// the working frame. Before the first step the reference is only moved centroid onto centroid.
    #[wasm_bindgen(unchecked_return_type = "RgbaImageResult")]
    pub fn overlay(&self) -> Result<JsValue, Fault> {
        let c = self.best.unwrap_or_else(|| {
            let (r, t) = (self.reference.centroid(), self.test.centroid());
            Candidate {
                angle_deg: 0.0,
                fitness: 0.0,
                scale: 1.0,
                shift: (t.0 - r.0, t.1 - r.1),
            }
        });
        image_to_js(overlay(&self.reference, &self.test, &c))
    }

    /// The reference's edge map in the working frame, white on black.
    #[wasm_bindgen(getter, js_name = referenceEdges, unchecked_return_type = "RgbaImageResult")]
    pub fn reference_edges(&self) -> Result<JsValue, Fault> {
        image_to_js(self.reference.edge_map().to_rgba())
    }

    /// The test's edge map in the working frame, white on black.
    #[wasm_bindgen(getter, js_name = testEdges, unchecked_return_type = "RgbaImageResult")]
    pub fn test_edges(&self) -> Result<JsValue, Fault> {
        image_to_js(self.test.edge_map().to_rgba())
    }
}
