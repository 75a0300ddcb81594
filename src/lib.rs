#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod error;
pub mod field;
pub mod geometry;
pub mod imageio;
pub mod paper;
pub mod silhouette;
pub mod threshold;
