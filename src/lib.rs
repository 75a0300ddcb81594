#![doc = include_str!("../README.md")]
#![deny(missing_docs)]
// No panic paths on user data: library code returns `Error`s (issue 7). Tests may unwrap.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod baselines;
pub mod cases;
pub mod edges;
pub mod error;
pub mod field;
pub mod geometry;
pub mod imageio;
mod lanes;
pub mod locate;
mod math;
pub mod orientation;
pub mod paper;
pub mod render;
pub mod robust;
pub mod silhouette;
pub mod threshold;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use error::{Error, Result};
pub use imageio::{decode, RgbaImage};
pub use locate::{Location, Roi};
pub use orientation::{estimate, Candidate, Estimate, Evolution, GenerationReport, Mode, Options};
pub use silhouette::{EdgeMap, Silhouette};
pub use threshold::Thresholds;
