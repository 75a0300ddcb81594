//! The library as a program would use it: two image files in, the turn of the object and where it is out.
//!
//!     cargo run --release --example estimate -- samples/real_20231102150041.jpg samples/real_20231102150047.jpg
use ga_orient::{decode, estimate, Options};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    let [reference, test] = paths.as_slice() else {
        return Err("usage: estimate REFERENCE TEST".into());
    };
    let reference = decode(&std::fs::read(reference)?)?;
    let test = decode(&std::fs::read(test)?)?;
    // Defaults: robust mode and a drawn seed, reported in the estimate (give it back in `Options::seed` to replay
    // the run bit for bit, on any target).
    let e = estimate(&reference, &test, &Options::default())?;
    println!(
        "{:.2}° counter-clockwise (confidence {:.2}{})",
        e.angle_deg,
        e.confidence,
        if e.ambiguous { ", ambiguous" } else { "" }
    );
    let (x, y, w, h) = e.location.bbox;
    println!(
        "test object at x {x:.0}, y {y:.0}, {w:.0} × {h:.0} px (seed {})",
        e.seed
    );
    Ok(())
}
