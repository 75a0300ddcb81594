//! Runs robust estimates over a cases CSV, for instruction profiling of a representative mix:
//! `valgrind --tool=callgrind ./target/release/examples/prof_cases target/bench/cases50.csv`
use ga_orient::*;
use std::path::Path;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&a[1]).unwrap();
    let base = Path::new(&a[1]).parent().unwrap();
    let cases = cases::parse_cases(&text, base).unwrap();
    let pairs: Vec<_> = cases
        .iter()
        .filter(|c| !c.variant.starts_with("large"))
        .map(|c| {
            (
                decode(&std::fs::read(&c.reference).unwrap()).unwrap(),
                decode(&std::fs::read(&c.test).unwrap()).unwrap(),
            )
        })
        .collect();
    let o = Options::default();
    let start = std::time::Instant::now();
    let mut times = Vec::new();
    let rounds: usize = std::env::var("ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    for (r, t) in pairs.iter().cycle().take(rounds * pairs.len()) {
        let s = std::time::Instant::now();
        std::hint::black_box(estimate(r, t, &o).unwrap());
        times.push(s.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "{} cases, total {:?}, median {:.3} ms",
        pairs.len(),
        start.elapsed(),
        times[times.len() / 2]
    );
}
