use ga_orient::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let r = decode(&std::fs::read(&a[1]).unwrap()).unwrap();
    let t = decode(&std::fs::read(&a[2]).unwrap()).unwrap();
    let what = a[3].as_str();
    let rs = orientation::segment(&r, 100, Thresholds::Otsu).unwrap();
    let ts = orientation::segment(&t, 100, Thresholds::Otsu).unwrap();
    let iters: usize = std::env::var("ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    for _ in 0..iters {
        match what {
            "segment" => {
                std::hint::black_box(orientation::segment(&r, 100, Thresholds::Otsu).unwrap());
            }
            "problem" => {
                std::hint::black_box(robust::Problem::new(&rs, &ts, None));
            }
            "symmetry" => {
                std::hint::black_box(orientation::detect_symmetry(&rs));
            }
            _ => {
                std::hint::black_box(estimate(&r, &t, &Options::default()).unwrap());
            }
        }
    }
}
