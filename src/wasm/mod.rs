//! The JavaScript API (compiled only for `wasm32`): thin wrappers over the core that check every JS value at the
//! boundary, so that bad input is a thrown `Error` whose message names the field — never a trap — and the module
//! stays usable afterwards. Results are plain JS objects built with `Reflect::set`; pixel and population data are
//! copied out into fresh typed arrays, never handed out as views of wasm memory (those detach when it grows).

use crate::error::Error;
use crate::estimate::render::overlay;
use crate::estimate::{
    Estimate, Estimator, FindOptions, GenerationReport, Mode, Options, Reference,
};
use crate::image::{decode, rotate_image, ColorPlanes, RgbaImage};
use crate::search::Candidate;
use crate::segment::{find_object, Location, Roi, Silhouette, Thresholds};
use js_sys::{Array, ArrayBuffer, Float64Array, Object, Reflect, Uint8Array, Uint8ClampedArray};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;
use web_sys::{
    CanvasRenderingContext2d, HtmlCanvasElement, ImageData, OffscreenCanvas,
    OffscreenCanvasRenderingContext2d,
};

#[wasm_bindgen(typescript_custom_section)]
const TS_TYPES: &'static str = r#"
/**
 * The instance type of the global class `K` where the program's libs declare it, else `Else`. Browser classes
 * (`ImageData`, `HTMLCanvasElement`, `Request`; `WasmClass` for WebAssembly's) are named through it, so that these
 * types also compile without the DOM lib (a Node project) and are the real classes where it is there.
 */
export type IfDeclared<K extends string, Else = never> =
  typeof globalThis extends { [P in K]: { prototype: infer T } } ? T : Else;

declare global {
  // wasm-bindgen declares `[Symbol.dispose]()` on every class (for `using`): declared here too (as @types/node
  // does), so that the types compile with libs older than esnext.disposable. At run time the method is there
  // where `Symbol.dispose` is.
  interface SymbolConstructor {
    readonly dispose: unique symbol;
  }
}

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
  /** A fresh array of its own, never a view of wasm memory: hence `<ArrayBuffer>`, as `ImageData` wants. */
  data: Uint8ClampedArray<ArrayBuffer>;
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
 * empty belt); `FREED` is a method of an `Estimator` or `Reference` called after its `free()`; the others are bad
 * input, except `INTERNAL`, a bug.
 */
export interface GaOrientError extends Error {
  code: "DECODE_FAILED" | "NO_DECODER" | "NO_IMAGE_DATA" | "TOO_LARGE" | "TOO_SMALL" | "BAD_PIXELS" | "NO_OBJECT" | "BAD_OPTION" | "BAD_ARGUMENT" | "FREED" | "INTERNAL";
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
  mask: Uint8Array<ArrayBuffer>;
  /** White edges on black, RGBA, ready for `new ImageData(edges, width, height)`. */
  edges: Uint8ClampedArray<ArrayBuffer>;
  /** Where the object was found, in the input image's pixels. */
  location: Location;
  /** True when the object was found on channels with the uneven light flattened (a camera frame). */
  flattened: boolean;
  /** What was thresholded (the image, or the square cut about its object), RGBA, width × height. */
  view: Uint8ClampedArray<ArrayBuffer>;
  /** When flattened: the view's deviations from the estimated background (what the levels split), RGBA. */
  deviations: Uint8ClampedArray<ArrayBuffer> | null;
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
  mask: Uint8Array<ArrayBuffer>;
}

/** One generation of the search. */
export interface GenerationReport {
  /** 1 for the initial population. */
  generation: number;
  bestAngleDeg: number;
  bestFitness: number;
  meanFitness: number;
  /** Every individual's angle (degrees, CCW on screen), in population order. */
  angles: Float64Array<ArrayBuffer>;
  /** Every individual's fitness, same order. */
  fitnesses: Float64Array<ArrayBuffer>;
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

/** Options of `Reference.find()`; unknown keys are an error. */
export interface FindOptions {
  /** At most this many copies, best first (1..=1000, default 20). */
  maxObjects?: number;
  /** Lowest score of a copy, in [0, 1]: the edge fit of the worst-fitting third of the reference's outline (its edges across the long axis, and those at each end, at most 0.15 below it) less 0.28 × the largest shade difference of a third, less what the two-way edge fit falls short of 0.8 (default 0.5). */
  minScore?: number;
  /** Largest factor between a copy's size and the reference's, ≥ 1 (default 1: the reference's size, one camera at one height). */
  scaleTolerance?: number;
  /** Only this region of the scene is looked at (input pixels). */
  roi?: Roi;
}

/** The reference object's box, turned and scaled onto a copy, in scene pixels. */
export interface OrientedBox {
  centerX: number;
  centerY: number;
  width: number;
  height: number;
  /** CCW turn on screen, as the copy's `angleDeg`. */
  angleDeg: number;
  /** The four corners in order around the box, [x, y] each. */
  corners: [number, number][];
}

/** One copy of the reference object in a scene: its estimate (`location` is where it is in the scene), its score
 * and box. */
export interface Detection extends EstimateResult {
  /** How well every part of the reference matches it, in [0, 1]: the edge-direction fit of the worst-fitting third
   * of the reference's outline (in paper mode, the mean of `fitness` and `confidence`); copies are ranked by it. */
  score: number;
  orientedBox: OrientedBox;
}

/** What `Reference.find()` returns. */
export interface FindResult {
  /** Best first. */
  detections: Detection[];
  /** The seed every copy's estimate ran with (given, or drawn once for the scene). */
  seed: number;
}
"#;

/// What every function throws: a JS `Error` whose `message` is for people (it names the argument or field at
/// fault) and whose `code` is for programs: the core's [`Error::code`], `BAD_ARGUMENT` for a JS value of the wrong
/// kind, `NO_IMAGE_DATA` for a browser-only call where there is no `ImageData` (Node), or `INTERNAL` for what
/// cannot happen.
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

/// A number as JS writes it, and short: `NaN`, `Infinity`, `1e-300` (not 300 zeros that read as 0).
fn number_text(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "Infinity" } else { "-Infinity" }.into()
    } else if x != 0.0 && !(1e-6..1e21).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

fn type_name(v: &JsValue) -> String {
    if v.is_null() {
        "null".into()
    } else if v.is_array() {
        "an array".into()
    } else if v.is_object() && !v.is_function() {
        // The class of an object, when it has one: "a Float32Array" says more than "object". Read by Reflect,
        // which catches what a hostile getter throws.
        let class = Reflect::get(v, &JsValue::from_str("constructor"))
            .ok()
            .filter(JsValue::is_function)
            .and_then(|c| Reflect::get(&c, &JsValue::from_str("name")).ok())
            .and_then(|n| n.as_string())
            .filter(|n| !n.is_empty() && n != "Object");
        match class {
            Some(name) => format!("a {name}"),
            None => "an object".into(),
        }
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
            format!(
                "{what} must be an integer in {lo}..={hi}, got {}",
                number_text(x)
            ),
        ));
    }
    Ok(x)
}

/// An option that must be an integer in `lo..=hi`; the message has the core's shape "invalid option `field`: …".
fn option_integer(v: &JsValue, field: &str, (lo, hi): (f64, f64)) -> Result<f64, Fault> {
    integer(
        v,
        "BAD_OPTION",
        format_args!("invalid option `{field}`:"),
        lo,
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
    // What browsers pass: a real ImageData, whose sides are positive whole numbers by construction. Where there is
    // no ImageData global (Node) plain objects take the checked path: asked first, since wasm-bindgen's
    // `instanceof` there throws and catches a ReferenceError, which cost 1.4 % of a prepared 100-px estimate.
    let image_data = if has_image_data() {
        v.dyn_ref::<ImageData>()
    } else {
        None
    };
    let (width, height) = if let Some(d) = image_data {
        (d.width(), d.height())
    } else {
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
        (width, height)
    };
    // Its data is read as a plain object's: an ImageData of another pixel format (`rgba-float16`, a Float16Array)
    // is refused below rather than misread as bytes.
    let data = get_image_key(v, 2)?;
    let bytes = if let Some(a) = data.dyn_ref::<Uint8ClampedArray>() {
        copied(a.length(), || a.to_vec())
    } else if let Some(a) = data.dyn_ref::<Uint8Array>() {
        copied(a.length(), || a.to_vec())
    } else {
        return Err(Fault::new(
            "BAD_PIXELS",
            format!(
                "{name}.data must be a Uint8ClampedArray or Uint8Array of RGBA bytes, got {}",
                type_name(&data)
            ),
        ));
    };
    let empty = bytes.is_empty();
    RgbaImage::from_rgba(width, height, bytes).map_err(|e| {
        let hint = if empty {
            " (an empty array: one whose buffer was transferred, to a worker say, is empty here; pass a copy)"
        } else {
            ""
        };
        Fault::new(e.code(), format!("{name}: {e}{hint}"))
    })
}

/// The bytes of an array or buffer of `len` bytes by `copy`, not copied when it holds none: a detached one (its
/// buffer transferred to a worker) reads as empty, and copying it would throw a bare TypeError.
fn copied(len: u32, copy: impl FnOnce() -> Vec<u8>) -> Vec<u8> {
    if len > 0 {
        copy()
    } else {
        Vec::new()
    }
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

/// Calls `set(field, value)` for each key of an options object whose value is not `undefined` (`{ seed: undefined }`
/// means the default, as with JS default parameters); `undefined` / `null` for the whole object means every default.
/// Keys outside `allowed` are an error.
fn each_option(
    v: Option<&JsValue>,
    allowed: &[&'static str],
    mut set: impl FnMut(&'static str, JsValue) -> Result<(), Fault>,
) -> Result<(), Fault> {
    let Some(v) = v.filter(|v| !v.is_undefined() && !v.is_null()) else {
        return Ok(());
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
        if !value.is_undefined() {
            set(field, value)?;
        }
    }
    Ok(())
}

/// Reads an options object (or `undefined` / `null` for the defaults); keys outside `allowed` are an error.
fn options_from_js(v: Option<&JsValue>, allowed: &[&'static str]) -> Result<Options, Fault> {
    let mut o = Options::default();
    each_option(v, allowed, |field, value| {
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
            "seed" => o.seed = Some(option_integer(&value, field, (0.0, u32::MAX as f64))? as u64),
            "workingSize" => {
                o.working_size = option_integer(&value, field, (0.0, usize_max))? as usize
            }
            "refineSize" => {
                o.refine_size = option_integer(&value, field, (0.0, usize_max))? as usize
            }
            "populationSize" => {
                o.population_size = Some(option_integer(&value, field, (0.0, usize_max))? as usize)
            }
            "generations" => {
                o.generations = Some(option_integer(&value, field, (0.0, usize_max))? as usize)
            }
            "maxPixels" => o.max_pixels = option_integer(&value, field, (0.0, usize_max))? as u64,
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
        Ok(())
    })?;
    o.validate().map_err(js_err)?;
    Ok(o)
}

/// `Reference.find()`'s options: `maxObjects`, `minScore`, `scaleTolerance`, `roi`.
fn find_options_from_js(v: Option<&JsValue>) -> Result<FindOptions, Fault> {
    let mut f = FindOptions::default();
    each_option(
        v,
        &["maxObjects", "minScore", "scaleTolerance", "roi"],
        |field, value| {
            match field {
                "maxObjects" => {
                    f.max_objects = option_integer(&value, field, (1.0, 1000.0))? as usize
                }
                "minScore" | "scaleTolerance" => {
                    let x = value.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                        Fault::new(
                            "BAD_OPTION",
                            format!(
                                "invalid option `{field}`: must be a finite number, got {}",
                                describe(&value)
                            ),
                        )
                    })?;
                    if field == "minScore" {
                        f.min_score = x;
                    } else {
                        f.scale_tolerance = x;
                    }
                }
                _ => f.roi = Some(roi_from_js(&value, field)?),
            }
            Ok(())
        },
    )?;
    f.validate().map_err(js_err)?;
    Ok(f)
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
    // The keys are checked as an options object's are: a misspelt `heigth` is not silently a missing height.
    for key in Object::keys(v.unchecked_ref::<Object>()).iter() {
        let key = key.as_string().unwrap_or_default();
        if !["x", "y", "width", "height"].contains(&key.as_str()) {
            return Err(Fault::new(
                "BAD_OPTION",
                format!(
                    "invalid option `{field}`: unknown key `{key}` (expected x, y, width, height)"
                ),
            ));
        }
    }
    let part = |k: &'static str| -> Result<u32, Fault> {
        let x = get(v, k)?;
        Ok(option_integer(&x, &format!("{field}.{k}"), (0.0, u32::MAX as f64))? as u32)
    };
    Ok(Roi {
        x: part("x")?,
        y: part("y")?,
        width: part("width")?,
        height: part("height")?,
    })
}

// An estimate built in one call on the JS side, as `binarization` is: its fifteen keyed sets, two nested
// locations and an array were 5 % of a prepared estimate at 100 px in Node. The numbers arrive as one view of
// wasm memory, read before the call returns: `v` holds ten scalars, then the two locations (centroid x, y, box
// x, y, width, height), then the equivalent angles. A detection's oriented box likewise, and a location alone
// (one shape of a location for every result).
#[wasm_bindgen(inline_js = "export function location_object(v, i = 0) {
  return {
    centroidX: v[i], centroidY: v[i + 1],
    bbox: { x: v[i + 2], y: v[i + 3], width: v[i + 4], height: v[i + 5] },
  };
}
export function estimate_object(v, ambiguous, mode) {
  const location = (i) => location_object(v, i);
  return {
    angleDeg: v[0], fitness: v[1], confidence: v[2], symmetryOrder: v[3],
    equivalentAnglesDeg: Array.from(v.subarray(22)),
    ambiguous, generations: v[4], evaluations: v[5], mode, seed: v[6],
    scale: v[7], shiftX: v[8], shiftY: v[9],
    location: location(10), referenceLocation: location(16),
  };
}
export function oriented_box(v) {
  return {
    centerX: v[0], centerY: v[1], width: v[2], height: v[3], angleDeg: v[4],
    corners: [[v[5], v[6]], [v[7], v[8]], [v[9], v[10]], [v[11], v[12]]],
  };
}")]
extern "C" {
    fn location_object(v: &[f64]) -> JsValue;
    fn estimate_object(v: &[f64], ambiguous: bool, mode: &str) -> JsValue;
    fn oriented_box(v: &[f64]) -> JsValue;
}

fn location_numbers(l: &Location) -> [f64; 6] {
    [
        l.centroid.0,
        l.centroid.1,
        l.bbox.0,
        l.bbox.1,
        l.bbox.2,
        l.bbox.3,
    ]
}

fn estimate_to_js(e: &Estimate) -> JsValue {
    let mut v = Vec::with_capacity(22 + e.equivalent_angles_deg.len());
    v.extend([
        e.angle_deg,
        e.fitness,
        e.confidence,
        e.symmetry_order as f64,
        e.generations as f64,
        e.evaluations as f64,
        e.seed as f64,
        e.scale,
        e.shift.0,
        e.shift.1,
    ]);
    v.extend(location_numbers(&e.location));
    v.extend(location_numbers(&e.reference_location));
    v.extend(&e.equivalent_angles_deg);
    estimate_object(&v, e.ambiguous, e.mode.as_str())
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
    #[wasm_bindgen(unchecked_param_type = "Uint8Array | ArrayBuffer")] bytes: JsValue,
) -> Result<JsValue, Fault> {
    let bytes = if let Some(a) = bytes.dyn_ref::<Uint8Array>() {
        copied(a.length(), || a.to_vec())
    } else if let Some(b) = bytes.dyn_ref::<ArrayBuffer>() {
        copied(b.byte_length(), || Uint8Array::new(b).to_vec())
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
    set(
        &o,
        "location",
        location_object(&location_numbers(&found.location)),
    )?;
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
    Ok(estimate_to_js(&e))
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
        Some(x) => number_text(x),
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
    /// The seed of the run (given or drawn), kept for after `run()` has consumed the estimator.
    seed: u32,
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
        Ok(JsEstimator::of(estimator))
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
            Some(e) => Ok(estimate_to_js(e)),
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
        image_to_js(self.overlay_image())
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

// ---------------------------------------------------------------------------------------------------------------
// What the page and other callers should not repeat: the library's defaults and its angle difference; and the
// browser types out (an `ImageData`, drawing into a canvas), for browsers and their workers only.

#[wasm_bindgen(typescript_custom_section)]
const TS_DEFAULTS_AND_CANVAS: &'static str = r#"
/** What each option of `estimate()` / `new Estimator()` is when it is not given (`defaults()`). */
export interface Defaults {
  mode: "robust" | "paper" | "exhaustive" | "moments";
  /** `null`: none; each run draws one and reports it in its result's `seed`. */
  seed: null;
  workingSize: number;
  refineSize: number;
  thresholds: ThresholdsOption;
  /** Per mode; `null` for the modes that have no population (exhaustive, moments). */
  populationSize: { robust: number; paper: number; exhaustive: null; moments: null };
  /** Per mode, the most generations; `null` for the modes that take no such option (exhaustive, moments). */
  generations: { robust: number; paper: number; exhaustive: null; moments: null };
  foldSymmetry: boolean;
  maxPixels: number;
}

/**
 * Where `drawEdges()` and `Estimator.drawOverlay()` draw: a canvas of the page, or one in a worker (`never`
 * without the DOM lib: there is nothing to draw into in Node).
 */
export type CanvasLike = IfDeclared<"HTMLCanvasElement"> | IfDeclared<"OffscreenCanvas">;
"#;

/// Every option's default, from [`Options::default`] and the per-mode defaults of the searches, so that a page or
/// a form shows what a run will use without repeating it.
#[wasm_bindgen(unchecked_return_type = "Defaults")]
pub fn defaults() -> Result<JsValue, Fault> {
    let d = Options::default();
    let o = Object::new();
    set(&o, "mode", d.mode.as_str())?;
    set(&o, "seed", JsValue::NULL)?;
    set(&o, "workingSize", d.working_size as f64)?;
    set(&o, "refineSize", d.refine_size as f64)?;
    set(&o, "thresholds", thresholds_to_js(d.thresholds))?;
    let (population, generations) = (Object::new(), Object::new());
    for mode in Mode::ALL {
        let m = Options { mode, ..d.clone() };
        // Only the two GAs have a population and a generation limit; the baselines ignore both options.
        let (p, g) = match mode {
            Mode::Robust | Mode::Paper => (
                JsValue::from_f64(m.population() as f64),
                JsValue::from_f64(m.generation_limit() as f64),
            ),
            Mode::Exhaustive | Mode::Moments => (JsValue::NULL, JsValue::NULL),
        };
        set(&population, mode.as_str(), p)?;
        set(&generations, mode.as_str(), g)?;
    }
    set(&o, "populationSize", population)?;
    set(&o, "generations", generations)?;
    set(&o, "foldSymmetry", d.fold_symmetry)?;
    set(&o, "maxPixels", d.max_pixels as f64)?;
    Ok(o.into())
}

fn thresholds_to_js(t: Thresholds) -> JsValue {
    match t {
        Thresholds::Otsu => JsValue::from_str("otsu"),
        Thresholds::Fixed([r, g, b]) => Array::of3(&r.into(), &g.into(), &b.into()).into(),
    }
}

/// The smallest turn between two angles in degrees, modulo `period` (default 360; 360 / k for an object with
/// k-fold symmetry): how far an estimate is from a known angle.
#[wasm_bindgen(js_name = angleError)]
pub fn angle_error_js(
    #[wasm_bindgen(unchecked_param_type = "number")] a: JsValue,
    #[wasm_bindgen(unchecked_param_type = "number")] b: JsValue,
    #[wasm_bindgen(unchecked_optional_param_type = "number")] period: Option<JsValue>,
) -> Result<f64, Fault> {
    let finite = |v: &JsValue, what: &str| match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(Fault::new(
            "BAD_ARGUMENT",
            format!(
                "angleError: {what} must be a finite number, got {}",
                describe(v)
            ),
        )),
    };
    let (a, b) = (finite(&a, "a")?, finite(&b, "b")?);
    let period = match period {
        None => 360.0,
        Some(p) => match finite(&p, "period")? {
            p if p > 0.0 => p,
            p => {
                return Err(Fault::new(
                    "BAD_ARGUMENT",
                    format!(
                        "angleError: period must be positive, got {}",
                        number_text(p)
                    ),
                ))
            }
        },
    };
    // a − b overflows near f64's limits (1e308 and −1e308): both are reduced modulo the period first there, at
    // the boundary, where such numbers can come in (the core's angles are wrapped already).
    let (a, b) = if (a - b).is_finite() {
        (a, b)
    } else {
        (a.rem_euclid(period), b.rem_euclid(period))
    };
    Ok(crate::geometry::angle_error(a, b, period))
}

// Whether there is an ImageData class (browsers and their workers, not Node): `typeof` is the check of a global
// that cannot throw where it is missing.
#[wasm_bindgen(
    inline_js = "export function has_image_data() { return typeof ImageData === 'function'; }"
)]
extern "C" {
    fn has_image_data() -> bool;
}

/// The message of a thrown JS value.
fn js_message(e: &JsValue) -> String {
    match e.dyn_ref::<js_sys::Error>() {
        Some(e) => e.message().into(),
        None => describe(e),
    }
}

/// RGBA bytes in a browser `ImageData`. They are copied into a JS-owned array first: an ImageData made from a
/// Rust slice (`new_with_u8_clamped_array_and_sh`) keeps a view of wasm memory, which later calls overwrite
/// (wasm-bindgen#2445).
fn image_data(
    width: u32,
    height: u32,
    rgba: &Uint8ClampedArray,
    what: &str,
) -> Result<ImageData, Fault> {
    if !has_image_data() {
        return Err(Fault::new(
            "NO_IMAGE_DATA",
            format!(
                "{what}: this JavaScript environment has no ImageData (browsers and their workers have one, Node \
                 has none): use the result's RGBA bytes instead"
            ),
        ));
    }
    ImageData::new_with_js_u8_clamped_array_and_sh(rgba, width, height).map_err(|e| {
        Fault::new(
            "INTERNAL",
            format!("{what}: new ImageData failed: {}", js_message(&e)),
        )
    })
}

/// Puts `image` at the top left of `canvas`'s 2D context, first making the canvas the image's size (CSS may scale
/// it), as `drawImage`-style helpers do.
fn put_on_canvas(canvas: &JsValue, image: &ImageData, what: &str) -> Result<(), Fault> {
    let (w, h) = (image.width(), image.height());
    // getContext first: it throws for a canvas handed to a worker (transferControlToOffscreen), before the size
    // setters would.
    let context = |c: Result<Option<Object>, JsValue>| -> Result<Object, Fault> {
        match c {
            Ok(Some(c)) => Ok(c),
            Ok(None) => Err(Fault::new(
                "BAD_ARGUMENT",
                format!("{what}: the canvas already has a context other than \"2d\""),
            )),
            Err(e) => Err(Fault::new(
                "BAD_ARGUMENT",
                format!("{what}: the canvas gives no 2D context: {}", js_message(&e)),
            )),
        }
    };
    let wrong_context = || Fault::new("BAD_ARGUMENT", format!("{what}: not a 2D context"));
    let put = if let Some(c) = canvas.dyn_ref::<HtmlCanvasElement>() {
        let g = context(c.get_context("2d"))?
            .dyn_into::<CanvasRenderingContext2d>()
            .map_err(|_| wrong_context())?;
        if (c.width(), c.height()) != (w, h) {
            c.set_width(w);
            c.set_height(h);
        }
        g.put_image_data(image, 0.0, 0.0)
    } else if let Some(c) = canvas.dyn_ref::<OffscreenCanvas>() {
        let g = context(c.get_context("2d"))?
            .dyn_into::<OffscreenCanvasRenderingContext2d>()
            .map_err(|_| wrong_context())?;
        if (c.width(), c.height()) != (w, h) {
            c.set_width(w);
            c.set_height(h);
        }
        g.put_image_data(image, 0.0, 0.0)
    } else {
        return Err(Fault::new(
            "BAD_ARGUMENT",
            format!(
                "{what}: canvas must be an HTMLCanvasElement or OffscreenCanvas, got {}",
                type_name(canvas)
            ),
        ));
    };
    put.map_err(|e| {
        Fault::new(
            "BAD_ARGUMENT",
            format!("{what}: putImageData failed: {}", js_message(&e)),
        )
    })
}

/// The edge map of a `threshold()` result (`width`, `height`, `edges`), checked and copied into an ImageData.
fn edges_of(result: &JsValue, what: &str) -> Result<ImageData, Fault> {
    let bad = |m: String| Fault::new("BAD_ARGUMENT", format!("{what}: {m}"));
    if !result.is_object() {
        return Err(bad(format!(
            "result must be what threshold() returned, got {}",
            type_name(result)
        )));
    }
    let side = |k: &'static str| -> Result<u32, Fault> {
        let v = Reflect::get(result, &JsValue::from_str(k))
            .map_err(|_| bad(format!("cannot read `{k}`")))?;
        Ok(integer(
            &v,
            "BAD_ARGUMENT",
            format_args!("{what}: result.{k}"),
            1.0,
            u32::MAX as f64,
        )? as u32)
    };
    let (width, height) = (side("width")?, side("height")?);
    let edges = Reflect::get(result, &JsValue::from_str("edges"))
        .map_err(|_| bad("cannot read `edges`".into()))?;
    let Some(edges) = edges.dyn_ref::<Uint8ClampedArray>() else {
        return Err(bad(format!(
            "result.edges must be a Uint8ClampedArray (what threshold() returns), got {}",
            type_name(&edges)
        )));
    };
    let want = 4 * width as u64 * height as u64;
    if edges.length() as u64 != want {
        return Err(bad(format!(
            "result.edges has {} bytes, {width} x {height} RGBA needs {want}",
            edges.length()
        )));
    }
    // A copy, so that the ImageData and the result do not share (or detach) each other's pixels.
    image_data(width, height, &edges.slice(0, edges.length()), what)
}

/// The edge map of a `threshold()` result as a browser `ImageData` (white edges on black). Throws
/// `NO_IMAGE_DATA` where there is no `ImageData` (Node), `BAD_ARGUMENT` for anything but a `threshold()` result.
#[wasm_bindgen(js_name = edgesImageData, unchecked_return_type = "IfDeclared<\"ImageData\">")]
pub fn edges_image_data(
    #[wasm_bindgen(unchecked_param_type = "ThresholdResult")] result: JsValue,
) -> Result<ImageData, Fault> {
    edges_of(&result, "edgesImageData")
}

/// Draws the edge map of a `threshold()` result into a canvas (an `HTMLCanvasElement` or an `OffscreenCanvas`),
/// which is first made the edge map's size. Throws `NO_IMAGE_DATA` where there is no `ImageData` (Node),
/// `BAD_ARGUMENT` for a bad result or canvas.
#[wasm_bindgen(js_name = drawEdges)]
pub fn draw_edges(
    #[wasm_bindgen(unchecked_param_type = "ThresholdResult")] result: JsValue,
    #[wasm_bindgen(unchecked_param_type = "CanvasLike")] canvas: JsValue,
) -> Result<(), Fault> {
    put_on_canvas(&canvas, &edges_of(&result, "drawEdges")?, "drawEdges")
}

#[wasm_bindgen(js_class = Estimator)]
impl JsEstimator {
    /// The seed of the run, given or drawn: pass it back as `seed` to replay the run bit for bit.
    #[wasm_bindgen(getter)]
    pub fn seed(&self) -> u32 {
        self.seed
    }

    /// `overlay()` as a browser `ImageData`. Throws `NO_IMAGE_DATA` where there is none (Node).
    #[wasm_bindgen(js_name = overlayImageData, unchecked_return_type = "IfDeclared<\"ImageData\">")]
    pub fn overlay_image_data(&self) -> Result<ImageData, Fault> {
        let img = self.overlay_image();
        image_data(
            img.width(),
            img.height(),
            &Uint8ClampedArray::from(img.data()),
            "Estimator.overlayImageData",
        )
    }

    /// Draws `overlay()` into a canvas (an `HTMLCanvasElement` or an `OffscreenCanvas`), which is first made the
    /// overlay's size. Throws `NO_IMAGE_DATA` where there is no `ImageData` (Node), `BAD_ARGUMENT` for a bad
    /// canvas.
    #[wasm_bindgen(js_name = drawOverlay)]
    pub fn draw_overlay(
        &self,
        #[wasm_bindgen(unchecked_param_type = "CanvasLike")] canvas: JsValue,
    ) -> Result<(), Fault> {
        let what = "Estimator.drawOverlay";
        let img = self.overlay_image();
        let data = image_data(
            img.width(),
            img.height(),
            &Uint8ClampedArray::from(img.data()),
            what,
        )?;
        put_on_canvas(&canvas, &data, what)
    }
}

impl JsEstimator {
    fn of(estimator: Estimator) -> Self {
        JsEstimator {
            reference: estimator.reference().clone(),
            test: estimator.test().clone(),
            // Given seeds are checked to fit in u32, drawn ones are drawn from u32.
            seed: estimator.seed() as u32,
            estimator: Some(estimator),
            estimate: None,
            best: None,
        }
    }

    /// The overlay of `overlay()`: the best candidate so far, or before the first step the reference moved only
    /// centroid onto centroid.
    fn overlay_image(&self) -> RgbaImage {
        let c = self.best.unwrap_or_else(|| {
            let (r, t) = (self.reference.centroid(), self.test.centroid());
            Candidate {
                angle_deg: 0.0,
                fitness: 0.0,
                scale: 1.0,
                shift: (t.0 - r.0, t.1 - r.1),
            }
        });
        overlay(&self.reference, &self.test, &c)
    }
}

/// A reference prepared once for many test images (a dashboard teaches one part, then watches a stream): its
/// object is found once and its segmentations and symmetry are kept, so each estimate segments only the test. It
/// gives the same bits as `estimate(reference, test, options)` with the same options. Like `Estimator`, it holds
/// wasm memory: call `free()` when done with it (or let `using` do it).
#[wasm_bindgen(js_name = Reference)]
pub struct JsReference {
    inner: Reference,
}

#[wasm_bindgen(js_class = Reference)]
impl JsReference {
    /// Finds the object of `image` (in `options.referenceRoi`, if given); `options` are those of every estimate
    /// against it (`testRoi` included).
    #[wasm_bindgen(constructor)]
    pub fn new(
        #[wasm_bindgen(unchecked_param_type = "ImageLike")] image: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "EstimateOptions")] options: Option<Object>,
    ) -> Result<JsReference, Fault> {
        let image = image_from_js(&image, "image")?;
        let options = options_from_js(options.as_deref(), &ESTIMATE_KEYS)?;
        Ok(JsReference {
            inner: Reference::new(&image, &options).map_err(js_err)?,
        })
    }

    /// Estimates `test` against this reference in one call.
    #[wasm_bindgen(unchecked_return_type = "EstimateResult")]
    pub fn estimate(
        &self,
        #[wasm_bindgen(unchecked_param_type = "ImageLike")] test: JsValue,
    ) -> Result<JsValue, Fault> {
        let test = image_from_js(&test, "test")?;
        Ok(estimate_to_js(&self.inner.estimate(&test).map_err(js_err)?))
    }

    /// Every copy of the reference object in `scene`, best first: candidate regions of the scene, each searched
    /// as an estimate would (`mode: "paper"` looks for the one object of the scene).
    #[wasm_bindgen(unchecked_return_type = "FindResult")]
    pub fn find(
        &self,
        #[wasm_bindgen(unchecked_param_type = "ImageLike")] scene: JsValue,
        #[wasm_bindgen(unchecked_optional_param_type = "FindOptions")] options: Option<Object>,
    ) -> Result<JsValue, Fault> {
        let scene = image_from_js(&scene, "scene")?;
        let find = find_options_from_js(options.as_deref())?;
        let found = self.inner.find(&scene, &find).map_err(js_err)?;
        let detections = Array::new();
        for d in &found.detections {
            let o: JsValue = estimate_to_js(&d.estimate);
            let o: &Object = o.unchecked_ref();
            set(o, "score", d.score)?;
            let b = &d.oriented_box;
            let mut v = vec![b.center.0, b.center.1, b.size.0, b.size.1, b.angle_deg];
            v.extend(b.corners().iter().flat_map(|&(x, y)| [x, y]));
            set(o, "orientedBox", oriented_box(&v))?;
            detections.push(o);
        }
        let out = Object::new();
        set(&out, "detections", detections)?;
        set(&out, "seed", found.seed as f64)?;
        Ok(out.into())
    }

    /// A steppable `Estimator` of `test` against this reference (it does not keep the reference alive: free
    /// each one as usual).
    pub fn estimator(
        &self,
        #[wasm_bindgen(unchecked_param_type = "ImageLike")] test: JsValue,
    ) -> Result<JsEstimator, Fault> {
        let test = image_from_js(&test, "test")?;
        Ok(JsEstimator::of(
            self.inner.estimator(&test).map_err(js_err)?,
        ))
    }
}
