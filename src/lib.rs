#![doc = include_str!("../README.md")]
#![deny(missing_docs)]
// No panic paths on user data: library code returns `Error`s (issue 7). Tests may unwrap.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

// The pipeline, in order: each module uses only the ones above it.
pub mod error;
pub mod estimate;
pub mod geometry;
pub mod image;
mod lanes;
mod math;
mod order;
mod parallel;
pub mod search;
pub mod segment;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::{Error, Result};
pub use estimate::{
    draw_seed, estimate, Detection, Estimate, Estimator, FindOptions, Findings, GenerationReport,
    Mode, Options, OrientedBox, Reference,
};
pub use image::{decode, RgbaImage};
pub use search::{Candidate, Chromosome};
pub use segment::{EdgeMap, Location, Roi, Silhouette, Thresholds};
