//! The stream of per-generation reports that the CLI's `--trace` prints and the page animates: step the search
//! one generation at a time, then finish.
//!
//!     cargo run --release --example generations -- samples/sil_key_a.png samples/sil_key_a_rot320.png
use ga_orient::{decode, Estimator, Mode, Options};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    let [reference, test] = paths.as_slice() else {
        return Err("usage: generations REFERENCE TEST".into());
    };
    let reference = decode(&std::fs::read(reference)?)?;
    let test = decode(&std::fs::read(test)?)?;
    // The paper's GA: 10 chromosomes of 9 binary genes, up to 100 generations.
    let options = Options {
        mode: Mode::Paper,
        seed: Some(7),
        ..Options::default()
    };
    let mut run = Estimator::new(&reference, &test, &options)?;
    while let Some(r) = run.step() {
        println!(
            "generation {:>3}: best {:7.2}° (fitness {:.3}), mean fitness {:.3}",
            r.generation, r.best.angle_deg, r.best.fitness, r.mean_fitness
        );
    }
    println!("estimate: {:.2}°", run.finish().angle_deg);
    Ok(())
}
