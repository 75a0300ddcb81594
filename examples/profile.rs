use ga_orient::*;
use std::time::Instant;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let r = decode(&std::fs::read(&a[1]).unwrap()).unwrap();
    let t = decode(&std::fs::read(&a[2]).unwrap()).unwrap();
    let o = Options::default();
    let s = Instant::now();
    for _ in 0..20 {
        let _ = orientation::segment(&r, 100, Thresholds::Otsu).unwrap();
    }
    eprintln!("segment {:?}", s.elapsed() / 20);
    let rs = orientation::segment(&r, 100, Thresholds::Otsu).unwrap();
    let s = Instant::now();
    for _ in 0..20 {
        let _ = orientation::detect_symmetry(&rs);
    }
    eprintln!("symmetry {:?}", s.elapsed() / 20);
    let ts = orientation::segment(&t, 100, Thresholds::Otsu).unwrap();
    let s = Instant::now();
    for _ in 0..20 {
        let _ = robust::Problem::new(&rs, &ts, None);
    }
    eprintln!("problem {:?}", s.elapsed() / 20);
    let p = robust::Problem::new(&rs, &ts, None);
    let s = Instant::now();
    let mut acc = 0.0;
    for i in 0..10000 {
        acc += p.coarse.score(&[i as f64 * 0.036, 0.0, 0.0, 0.0]);
    }
    eprintln!(
        "coarse score {:?} ({acc}) n={}",
        s.elapsed() / 10000,
        p.coarse.len()
    );
    let s = Instant::now();
    for i in 0..10000 {
        acc += p.work.score(&[i as f64 * 0.036, 0.0, 0.0, 0.0]);
    }
    eprintln!("work score {:?} ({acc})", s.elapsed() / 10000);
    for m in Mode::ALL {
        let o = Options {
            mode: m,
            ..o.clone()
        };
        let s = Instant::now();
        for _ in 0..20 {
            let _ = estimate(&r, &t, &o).unwrap();
        }
        eprintln!("{m} {:?}", s.elapsed() / 20);
    }
}
#[allow(dead_code)]
fn unused() {}
