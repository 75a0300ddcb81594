//! Prints the per-channel threshold decisions for images: `cargo run --example levels -- IMAGE...`
fn main() {
    for path in std::env::args().skip(1) {
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        let Ok(img) = ga_orient::decode(&bytes) else {
            continue;
        };
        let planes = ga_orient::imageio::ColorPlanes::from_rgba(&img).resized_to_fit(100);
        match ga_orient::threshold::channel_levels(&planes, ga_orient::Thresholds::Otsu) {
            Ok(levels) => {
                let s: Vec<String> = levels
                    .iter()
                    .map(|l| {
                        format!(
                            "{}{} sep={:.2} contrast={:.0}{}",
                            l.level,
                            if l.object_above { "+" } else { "-" },
                            l.separability,
                            l.contrast,
                            if l.used { "" } else { " (unused)" }
                        )
                    })
                    .collect();
                println!("{path}: {}", s.join(" | "));
            }
            Err(e) => println!("{path}: {e}"),
        }
    }
}
