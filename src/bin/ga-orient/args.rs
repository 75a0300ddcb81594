//! The command line's grammar (clap's derive API): the subcommands, their flags, and parsers that check every value
//! where it enters, so that a bad value is an error naming its flag before any image is read. The usage and
//! `--help` texts are generated from these definitions; the README's "Command line" section follows them (checked
//! by tests/cli.rs).

use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use ga_orient::{Error, FindOptions, Mode, Options, Roi, Thresholds};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::str::FromStr;

/// The in-plane angle that turns a reference image of an object into a test image, by per-channel thresholding
/// and a genetic algorithm.
#[derive(Parser)]
#[command(name = "ga-orient", version, propagate_version = true)]
// `ga-orient` alone is an error (one line, status 2), not the help text on stderr.
#[command(arg_required_else_help = false)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Estimate the angle (degrees counter-clockwise) that turns REFERENCE into TEST; prints it, or --json
    Estimate(EstimateArgs),
    /// Find the object in IMAGE and write its edge map (and mask) as PNG; prints the gray levels used
    Threshold(ThresholdArgs),
    /// Rotate IMAGE counter-clockwise by ANGLE degrees, corners filled with the border colour (makes test images)
    Rotate(RotateArgs),
    /// Estimate every case of a case list (cases.csv) and print the error statistics per variant
    Eval(EvalArgs),
    /// Find every copy of the object of REFERENCE in SCENE, best first: angle, centroid and score a line, or --json
    Find(FindArgs),
    /// Find the copies in every scene of a scene list (scenes.csv) and print recall and false detections
    EvalScenes(EvalScenesArgs),
}

/// How an image is segmented: shared by every command that finds the object.
#[derive(Args)]
pub struct Segmentation {
    /// Longest side of the working frame in pixels (0: full size; else 16..=4096)
    #[arg(long, value_name = "PX", default_value_t = Options::default().working_size, allow_negative_numbers = true,
          value_parser = whole::<usize>)]
    pub size: usize,
    /// Gray level per channel: Otsu's, or fixed levels 0..=255 for R, G and B
    #[arg(long, value_name = "otsu|R,G,B", default_value = "otsu", value_parser = parse_thresholds)]
    pub thresholds: Thresholds,
}

/// The flags that set estimation [`Options`], shared by `estimate` and `eval`.
#[derive(Args)]
pub struct Estimation {
    /// Search method
    #[arg(long, default_value = "robust", value_parser = mode_parser())]
    pub mode: Mode,
    /// Seed of the random generator, 0..=4294967295 (eval: one for every case); when absent one is drawn and
    /// reported by --json
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: Option<u64>,
    #[command(flatten)]
    pub segmentation: Segmentation,
    /// Population size [default: 24 in robust mode, 10 in paper mode]
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub population: Option<usize>,
    /// Most generations [default: 60 in robust mode (may stop earlier), 100 in paper mode]
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub generations: Option<usize>,
    /// Look only at this region (pixels) of both images
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_roi)]
    pub roi: Option<Roi>,
    /// Region of the reference image (overrides --roi for it)
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_roi)]
    pub reference_roi: Option<Roi>,
    /// Region of the test image (overrides --roi for it)
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_roi)]
    pub test_roi: Option<Roi>,
}

impl Estimation {
    /// The library's options (validated; the error names the flag at fault).
    pub fn options(&self, fold_symmetry: bool) -> Result<Options, String> {
        let o = Options {
            mode: self.mode,
            seed: self.seed,
            working_size: self.segmentation.size,
            thresholds: self.segmentation.thresholds,
            population_size: self.population,
            generations: self.generations,
            fold_symmetry,
            reference_roi: self.reference_roi.or(self.roi),
            test_roi: self.test_roi.or(self.roi),
            ..Options::default()
        };
        o.validate().map_err(invalid_option)?;
        Ok(o)
    }
}

impl Segmentation {
    /// The library's options for segmenting alone (validated).
    pub fn options(&self) -> Result<Options, String> {
        let o = Options {
            working_size: self.size,
            thresholds: self.thresholds,
            ..Options::default()
        };
        o.validate().map_err(invalid_option)?;
        Ok(o)
    }
}

/// The library's message, after the flag that sets the field it names.
fn invalid_option(e: Error) -> String {
    let flag = match &e {
        Error::InvalidOption { field, .. } => match *field {
            "workingSize" => Some("--size"),
            "populationSize" => Some("--population"),
            "generations" => Some("--generations"),
            "seed" => Some("--seed"),
            "maxObjects" => Some("--max-objects"),
            "minScore" => Some("--min-score"),
            "scaleTolerance" => Some("--scale-tolerance"),
            _ => None,
        },
        _ => None,
    };
    match flag {
        Some(flag) => format!("{flag}: {e}"),
        None => e.to_string(),
    }
}

/// `ga-orient estimate`.
#[derive(Args)]
pub struct EstimateArgs {
    /// Reference image (PNG, JPEG, BMP or TIFF)
    #[arg(required_unless_present = "batch")]
    pub reference: Option<PathBuf>,
    /// Test image: the same object, turned
    #[arg(required_unless_present = "batch")]
    pub test: Option<PathBuf>,
    /// Estimate every pair of a list instead (columns reference_file, test_file and optionally case_id, else the
    /// pair's number; paths
    /// relative to the list), one line a pair in the list's order: case_id,angle_deg,confidence,ambiguous,seed,error
    #[arg(long, value_name = "LIST.csv", conflicts_with_all = ["reference", "test", "trace"])]
    pub batch: Option<PathBuf>,
    /// With --batch: pairs estimated at once, each on its own thread; for one pair: the threads its reference's
    /// and test's sides may share (1: one after the other) [default: the number of cores]
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_jobs)]
    pub jobs: Option<NonZeroUsize>,
    /// With --batch: no progress bar on stderr
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub estimation: Estimation,
    /// Give the angle in [0, 360/k) when the reference has k-fold rotational symmetry
    #[arg(long)]
    pub fold: bool,
    /// Print the whole estimate (angle, fitness, confidence, locations, seed, …) as one JSON object (with --batch:
    /// one a line, with its case_id, or its error and code)
    #[arg(long)]
    pub json: bool,
    /// Print each generation's report on stderr
    #[arg(long)]
    pub trace: bool,
}

/// `ga-orient threshold`.
#[derive(Args)]
pub struct ThresholdArgs {
    /// Image to segment (PNG, JPEG, BMP or TIFF)
    pub image: PathBuf,
    /// Where to write the edge map (PNG)
    #[arg(long, value_name = "EDGES.png")]
    pub out: PathBuf,
    /// Where to write the object's mask (PNG)
    #[arg(long, value_name = "MASK.png")]
    pub mask: Option<PathBuf>,
    #[command(flatten)]
    pub segmentation: Segmentation,
    /// Look only at this region (pixels) of the image
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_roi)]
    pub roi: Option<Roi>,
}

/// `ga-orient rotate`.
#[derive(Args)]
pub struct RotateArgs {
    /// Image to rotate (PNG, JPEG, BMP or TIFF)
    pub image: PathBuf,
    /// Degrees, counter-clockwise as seen on screen
    #[arg(value_parser = parse_angle, allow_negative_numbers = true)]
    pub angle: f64,
    /// Where to write the rotated image (PNG)
    #[arg(long, value_name = "TEST.png")]
    pub out: PathBuf,
    /// Colour of the exposed corners [default: the border's median colour]
    #[arg(long, value_name = "R,G,B", value_parser = parse_rgb)]
    pub fill: Option<[u8; 3]>,
}

/// `ga-orient eval`.
#[derive(Args)]
pub struct EvalArgs {
    /// Case list: case_id, reference_file, test_file, true_angle_ccw_deg, variant, symmetry_order (paths relative
    /// to the list)
    #[arg(value_name = "CASES.csv")]
    pub cases: PathBuf,
    #[command(flatten)]
    pub estimation: Estimation,
    /// Print the statistics (and the seed used) as one JSON object
    #[arg(long)]
    pub json: bool,
    /// Write each case's estimated angle (case_id,angle_deg), in the list's order
    #[arg(long, value_name = "OUT.csv")]
    pub predictions: Option<PathBuf>,
    /// No progress bar on stderr
    #[arg(long)]
    pub quiet: bool,
    /// Cases estimated at once, each on its own thread [default: the number of cores]
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_jobs)]
    pub jobs: Option<NonZeroUsize>,
}

/// The flags of `find` and `eval-scenes`: how the reference is segmented and searched, and what is looked for.
#[derive(Args)]
pub struct Finding {
    /// Search method (paper: the one object of the scene)
    #[arg(long, default_value = "robust", value_parser = mode_parser())]
    pub mode: Mode,
    /// Seed of the random generator, 0..=4294967295 (one for every copy and scene); when absent one is drawn and
    /// reported
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_seed)]
    pub seed: Option<u64>,
    #[command(flatten)]
    pub segmentation: Segmentation,
    /// At most this many copies a scene, best first
    #[arg(long, value_name = "N", default_value_t = FindOptions::default().max_objects, allow_negative_numbers = true,
          value_parser = whole::<usize>)]
    pub max_objects: usize,
    /// Lowest score of a copy (0..=1: the edge fit of the worst-fitting third of the reference's outline, its edges
    /// across the long axis, and those at each end, at most 0.15 below it, less 0.28 × the largest shade difference
    /// of a third, less what the two-way edge fit falls short of 0.8)
    #[arg(long, value_name = "S", default_value_t = FindOptions::default().min_score, allow_negative_numbers = true)]
    pub min_score: f64,
    /// Largest factor between a copy's size and the reference's (one camera at one height: about 1)
    #[arg(long, value_name = "F", default_value_t = FindOptions::default().scale_tolerance, allow_negative_numbers = true)]
    pub scale_tolerance: f64,
    /// Look only at this region (pixels) of the scene
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_roi)]
    pub roi: Option<Roi>,
    /// Region of the reference image
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_roi)]
    pub reference_roi: Option<Roi>,
}

impl Finding {
    /// The library's options for the reference and for the search of the scene (validated).
    pub fn options(&self) -> Result<(Options, FindOptions), String> {
        let o = Options {
            mode: self.mode,
            seed: self.seed,
            working_size: self.segmentation.size,
            thresholds: self.segmentation.thresholds,
            reference_roi: self.reference_roi,
            ..Options::default()
        };
        o.validate().map_err(invalid_option)?;
        let f = FindOptions {
            max_objects: self.max_objects,
            min_score: self.min_score,
            scale_tolerance: self.scale_tolerance,
            roi: self.roi,
        };
        f.validate().map_err(invalid_option)?;
        Ok((o, f))
    }
}

/// `ga-orient find`.
#[derive(Args)]
pub struct FindArgs {
    /// Reference image: the object to look for
    pub reference: PathBuf,
    /// Scene image: a frame with any number of objects
    pub scene: PathBuf,
    #[command(flatten)]
    pub finding: Finding,
    /// Print every copy (angle, score, confidence, scale, location, oriented box) and the seed as one JSON object
    #[arg(long)]
    pub json: bool,
}

/// `ga-orient eval-scenes`.
#[derive(Args)]
pub struct EvalScenesArgs {
    /// Scene list: case_id, reference_file, scene_file, targets, dont_care (JSON lists of {angle_ccw_deg, x, y,
    /// length}; paths relative to the list), optionally class (the figures are then given per class too)
    #[arg(value_name = "SCENES.csv")]
    pub scenes: PathBuf,
    #[command(flatten)]
    pub finding: Finding,
    /// Print the figures (and the seed used) as one JSON object
    #[arg(long)]
    pub json: bool,
    /// Write every detection (case_id,angle_deg,x,y,score), the input of score_scenes.py
    #[arg(long, value_name = "OUT.csv")]
    pub predictions: Option<PathBuf>,
    /// No messages about scenes that failed
    #[arg(long)]
    pub quiet: bool,
    /// Scenes searched at once, each on its own thread [default: the number of cores]
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_jobs)]
    pub jobs: Option<NonZeroUsize>,
    /// Also print recall and false detections per frame at each of these lowest scores (0..=1), from the same
    /// finds: the curve a --min-score is chosen on
    #[arg(long, value_name = "S,S,…", value_parser = parse_curve)]
    pub curve: Option<Curve>,
}

/// The lowest scores of `eval-scenes --curve`, ascending, each once.
#[derive(Clone, Debug)]
pub struct Curve(pub Vec<f64>);

/// `S,S,…`: scores in [0, 1].
fn parse_curve(s: &str) -> Result<Curve, String> {
    let bad = || "expected scores in [0, 1] separated by commas, like 0.4,0.5,0.6".to_string();
    let mut bars = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| (0.0..=1.0).contains(v))
        })
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(bad)?;
    bars.sort_by(f64::total_cmp);
    bars.dedup();
    Ok(Curve(bars))
}

/// The modes by name, listed in `--help`.
fn mode_parser() -> impl TypedValueParser<Value = Mode> {
    PossibleValuesParser::new(Mode::ALL.map(Mode::as_str)).try_map(|s| s.parse::<Mode>())
}

/// A whole number: digits only (no sign), within the type's range.
fn whole<T: FromStr>(s: &str) -> Result<T, String> {
    s.parse().map_err(|_| {
        if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) {
            "too large".to_string()
        } else {
            "expected a whole number 0, 1, 2, …".to_string()
        }
    })
}

/// Most threads `--jobs` starts: each costs a stack, and more than the cores gain nothing.
const MAX_JOBS: usize = 256;

/// At least one thread, at most [`MAX_JOBS`].
fn parse_jobs(s: &str) -> Result<NonZeroUsize, String> {
    whole::<usize>(s)
        .ok()
        .filter(|&n| n <= MAX_JOBS)
        .and_then(NonZeroUsize::new)
        .ok_or_else(|| format!("expected a whole number 1..={MAX_JOBS}"))
}

/// A seed in 0..=4294967295: the seeds the JS API takes, so that every run can be replayed in a browser.
fn parse_seed(s: &str) -> Result<u64, String> {
    whole::<u32>(s)
        .map(u64::from)
        .map_err(|_| format!("expected a whole number 0..={}", u32::MAX))
}

/// `R,G,B`: three integers 0..=255.
fn parse_rgb(s: &str) -> Result<[u8; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || "expected three integers 0..=255 like 120,130,140".to_string();
    let [r, g, b] = parts.as_slice() else {
        return Err(bad());
    };
    let level = |p: &str| p.parse::<u8>().map_err(|_| bad());
    Ok([level(r)?, level(g)?, level(b)?])
}

/// `otsu`, or fixed levels `R,G,B`.
fn parse_thresholds(s: &str) -> Result<Thresholds, String> {
    if s == "otsu" {
        return Ok(Thresholds::Otsu);
    }
    parse_rgb(s)
        .map(Thresholds::Fixed)
        .map_err(|_| "expected `otsu` or three integers 0..=255 like 120,130,140".into())
}

/// `X,Y,W,H` in pixels.
fn parse_roi(s: &str) -> Result<Roi, String> {
    let values: Option<Vec<u32>> = s.split(',').map(|p| p.trim().parse().ok()).collect();
    match values.as_deref() {
        Some(&[x, y, width, height]) => Ok(Roi {
            x,
            y,
            width,
            height,
        }),
        _ => Err("expected X,Y,W,H (four whole numbers of pixels)".into()),
    }
}

/// A finite number of degrees.
fn parse_angle(s: &str) -> Result<f64, String> {
    let a: f64 = s
        .parse()
        .map_err(|_| "not a number of degrees".to_string())?;
    if a.is_finite() {
        Ok(a)
    } else {
        Err("not finite".into())
    }
}

/// clap's error on one line: the message with its list of values or its tip, without the usage and the "For more
/// information" lines that clap prints after it.
pub fn one_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut out = String::new();
    for line in text.lines().map(str::trim) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if line.is_empty() {
            continue;
        }
        if !out.is_empty() {
            out.push(' ');
        }
        match line.strip_prefix("tip: ") {
            Some(tip) => out.push_str(&format!("(tip: {tip})")),
            None => out.push_str(line),
        }
    }
    out.strip_prefix("error: ").unwrap_or(&out).to_string()
}
