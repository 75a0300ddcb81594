//! What an estimate may be asked: the search method and its options, checked at the boundary.

use crate::error::{Error, Result};
use crate::image::DEFAULT_MAX_PIXELS;
use crate::segment::{Roi, Thresholds};
use std::fmt;
use std::str::FromStr;

/// The search method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Niching real-coded GA over angle, scale and shift, then Gauss–Newton refinement (the default).
    #[default]
    Robust,
    /// The paper's GA, faithfully: 10 chromosomes of 9 binary genes, IoU fitness about the centroids.
    Paper,
    /// Baseline: 1° grid with the robust fitness, then the same refinement.
    Exhaustive,
    /// Baseline: principal axis plus third-moment sign.
    Moments,
}

impl Mode {
    /// The mode's name as used on the command line and in JS.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Robust => "robust",
            Mode::Paper => "paper",
            Mode::Exhaustive => "exhaustive",
            Mode::Moments => "moments",
        }
    }
    /// All modes.
    pub const ALL: [Mode; 4] = [Mode::Robust, Mode::Paper, Mode::Exhaustive, Mode::Moments];
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Mode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Mode> {
        Mode::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                Error::option(
                    "mode",
                    format!("`{s}` is not one of robust, paper, exhaustive, moments"),
                )
            })
    }
}

/// Options for an estimate. Construct with `Options::default()` and change fields; [`Options::validate`] is
/// called by every entry point.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Search method.
    pub mode: Mode,
    /// Seed of the PCG random generator (`Pcg64Mcg`): the same seed gives the same run on every target. `None`
    /// draws one from the system's random source ([`draw_seed`]); the seed used is in [`crate::Estimate::seed`],
    /// so any run can be replayed.
    pub seed: Option<u64>,
    /// Longest side of the working frame in pixels (the paper's 100 × 100). 0 = full size.
    pub working_size: usize,
    /// Longest side for the final sub-pixel refinement in robust and exhaustive modes (never above full size).
    pub refine_size: usize,
    /// How the per-channel gray levels are chosen.
    pub thresholds: Thresholds,
    /// Population size; default 10 in paper mode, 24 in robust mode.
    pub population_size: Option<usize>,
    /// Maximum number of generations; default 100 in paper mode, 60 in robust mode (which may stop earlier).
    pub generations: Option<usize>,
    /// Pixel limit for each input image.
    pub max_pixels: u64,
    /// Return the angle in [0, 360/k) when the reference has k-fold rotational symmetry.
    pub fold_symmetry: bool,
    /// Only this region of the reference image is looked at (None: all of it).
    pub reference_roi: Option<Roi>,
    /// Only this region of the test image is looked at (None: all of it).
    pub test_roi: Option<Roi>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            mode: Mode::Robust,
            seed: None,
            working_size: 100,
            refine_size: 400,
            thresholds: Thresholds::Otsu,
            population_size: None,
            generations: None,
            max_pixels: DEFAULT_MAX_PIXELS,
            fold_symmetry: false,
            reference_roi: None,
            test_roi: None,
        }
    }
}

/// Upper bounds on options, so that a typo cannot make a run take hours.
const MAX_POPULATION: usize = 1000;
const MAX_GENERATIONS: usize = 100_000;
const MAX_WORKING: usize = 4096;

impl Options {
    /// Checks every field; the error names the field.
    pub fn validate(&self) -> Result<()> {
        if self.working_size != 0 && !(16..=MAX_WORKING).contains(&self.working_size) {
            return Err(Error::option(
                "workingSize",
                format!("must be 0 (full size) or 16..={MAX_WORKING}"),
            ));
        }
        if !(16..=MAX_WORKING).contains(&self.refine_size) {
            return Err(Error::option(
                "refineSize",
                format!("must be in 16..={MAX_WORKING}"),
            ));
        }
        if let Some(p) = self.population_size {
            if !(2..=MAX_POPULATION).contains(&p) {
                return Err(Error::option(
                    "populationSize",
                    format!("must be in 2..={MAX_POPULATION}, got {p}"),
                ));
            }
            if self.mode == Mode::Paper && p < 3 {
                // The two least fit are replaced every generation: with two, the fittest would be lost too.
                return Err(Error::option(
                    "populationSize",
                    "must be at least 3 in paper mode (two are replaced)",
                ));
            }
            if self.mode == Mode::Robust && p % 2 != 0 {
                return Err(Error::option(
                    "populationSize",
                    "must be even in robust mode (parents are paired)",
                ));
            }
        }
        if let Some(g) = self.generations {
            if !(1..=MAX_GENERATIONS).contains(&g) {
                return Err(Error::option(
                    "generations",
                    format!("must be in 1..={MAX_GENERATIONS}, got {g}"),
                ));
            }
        }
        if self.max_pixels == 0 {
            return Err(Error::option("maxPixels", "must be positive"));
        }
        Ok(())
    }

    pub(crate) fn population(&self) -> usize {
        self.population_size
            .unwrap_or(if self.mode == Mode::Paper { 10 } else { 24 })
    }

    pub(crate) fn generation_limit(&self) -> usize {
        self.generations
            .unwrap_or(if self.mode == Mode::Paper { 100 } else { 60 })
    }
}

/// A fresh seed from the system's random source (`getrandom`: the OS natively, `crypto.getRandomValues` in wasm),
/// in 0..=4294967295 so that it can be given back as a JS number.
pub fn draw_seed() -> Result<u64> {
    getrandom::u32().map(u64::from).map_err(|e| {
        Error::option(
            "seed",
            format!("none was given and the system's random source failed ({e}): give one"),
        )
    })
}
