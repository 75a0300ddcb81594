//! What the integration tests over case lists share: the CLI's case-list parser and seeded options.

#[allow(dead_code)]
#[path = "../../src/bin/ga-orient/cases.rs"]
pub mod cases;

use ga_orient::Options;

/// The default options with seed 0, so that the accuracy floors are asserted on one fixed run.
pub fn seeded() -> Options {
    Options {
        seed: Some(0),
        ..Options::default()
    }
}
