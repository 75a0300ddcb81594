//! Real camera frames (workbench, fixed camera, the tool turned by hand; CC BY 4.0, `samples/README.md`): the bundled
//! pairs always, and the 90 shared real cases (`../shared/data/real`) when they are beside the checkout.
#![cfg(not(target_arch = "wasm32"))]

mod common;

use common::cases::parse_cases;
use common::seeded;
use ga_orient::geometry::angle_error;
use ga_orient::image::RgbaImage;
use ga_orient::{decode, estimate, Error, Options, Roi};
use std::path::Path;

fn sample(name: &str) -> RgbaImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("samples")
        .join(name);
    decode(&std::fs::read(path).expect("sample exists")).expect("sample decodes")
}

/// A `w` × `h` window of an image.
fn cut(img: &RgbaImage, x: u32, y: u32, w: u32, h: u32) -> RgbaImage {
    let mut data = Vec::with_capacity((w * h * 4) as usize);
    for row in y..y + h {
        let start = ((row * img.width() + x) * 4) as usize;
        data.extend_from_slice(&img.data()[start..start + (w * 4) as usize]);
    }
    RgbaImage::from_rgba(w, h, data).expect("valid window")
}

/// Nearest-neighbour enlargement by an integer factor (the same object, framed by a camera twice as close).
fn enlarged(img: &RgbaImage, k: u32) -> RgbaImage {
    let (w, h) = (img.width() * k, img.height() * k);
    let mut data = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let i = (((y / k) * img.width() + x / k) * 4) as usize;
            data.extend_from_slice(&img.data()[i..i + 4]);
        }
    }
    RgbaImage::from_rgba(w, h, data).expect("valid image")
}

/// The camera's region of interest: the bench, below the tape strip (the shared cases' `roi` variant).
const BENCH: Roi = Roi {
    x: 0,
    y: 110,
    width: 853,
    height: 370,
};

/// Seeded options that look only at [`BENCH`] in both images.
fn in_bench() -> Options {
    Options {
        reference_roi: Some(BENCH),
        test_roi: Some(BENCH),
        ..seeded()
    }
}

/// A found box (x, y, width, height) against a hand-drawn polygon's: a few pixels either way.
fn assert_near_box(got: (f64, f64, f64, f64), want: (f64, f64, f64, f64), what: &str) {
    let (x, y, w, h) = got;
    for (g, t) in [
        (x, want.0),
        (y, want.1),
        (x + w, want.0 + want.2),
        (y + h, want.1 + want.3),
    ] {
        assert!((g - t).abs() < 12.0, "{what}: box {got:?} vs {want:?}");
    }
}

/// Truth of the bundled pairs (`../shared/data/real/cases.csv`) and the objects' boxes (`object_boxes.csv`).
const RATCHET: (&str, &str, f64) = ("real_20231102150041.jpg", "real_20231102150047.jpg", 185.34);
const SPANNER: (&str, &str, f64) = ("real_20231102150218.jpg", "real_20231102150225.jpg", 299.96);
const RATCHET_BOXES: [(f64, f64, f64, f64); 2] =
    [(384.0, 235.0, 125.0, 142.0), (359.0, 160.0, 136.0, 128.0)];

#[test]
fn whole_frames_give_the_angle_and_where_the_tool_is() {
    for (r, t, truth) in [RATCHET, SPANNER] {
        let e = estimate(&sample(r), &sample(t), &seeded()).expect("estimates");
        assert!(
            angle_error(e.angle_deg, truth, 360.0) < 3.0,
            "{r} → {t}: {} vs {truth}",
            e.angle_deg
        );
        assert!(
            (e.scale - 1.0).abs() < 0.05,
            "one camera: scale {}",
            e.scale
        );
    }
    let e = estimate(&sample(RATCHET.0), &sample(RATCHET.1), &seeded()).unwrap();
    for (loc, truth) in [e.reference_location, e.location].iter().zip(RATCHET_BOXES) {
        assert_near_box(loc.bbox, truth, "the ratchet");
        let (x, y, w, h) = loc.bbox;
        let (cx, cy) = loc.centroid;
        assert!(cx > x && cx < x + w && cy > y && cy < y + h);
    }
}

#[test]
fn a_region_of_interest_is_honoured_and_locations_stay_in_frame_pixels() {
    let (roi, options) = (BENCH, in_bench());
    let e = estimate(&sample(RATCHET.0), &sample(RATCHET.1), &options).expect("estimates");
    assert!(
        angle_error(e.angle_deg, RATCHET.2, 360.0) < 3.0,
        "{}",
        e.angle_deg
    );
    assert!(
        (e.location.bbox.1 - RATCHET_BOXES[1].1).abs() < 12.0,
        "{:?}",
        e.location
    );
    // A region holding only bench and stains: no object (the message says what to do), or a stain matched with a
    // confidence well below a correct estimate's (about 0.8 on these frames).
    let empty = Options {
        test_roi: Some(Roi {
            x: 600,
            y: 300,
            width: 200,
            height: 150,
        }),
        ..seeded()
    };
    match estimate(&sample(RATCHET.0), &sample(RATCHET.1), &empty) {
        Err(Error::NoObject(m)) => {
            assert!(m.starts_with("in the test image"), "{m}");
            assert!(m.contains("region of interest"), "{m}");
        }
        Ok(e) => assert!(e.confidence < 0.5, "a stain taken confidently: {e:?}"),
        other => panic!("expected no object or a low confidence, got {other:?}"),
    }
    let outside = Options {
        reference_roi: Some(Roi { y: 400, ..roi }),
        ..seeded()
    };
    assert!(matches!(
        estimate(&sample(RATCHET.0), &sample(RATCHET.1), &outside),
        Err(Error::InvalidOption {
            field: "referenceRoi",
            ..
        })
    ));
}

#[test]
fn a_hand_cut_crop_matches_a_whole_frame_at_another_scale() {
    // The reference cut by hand around the ratchet; the test frame enlarged twice (a closer camera).
    let reference = cut(&sample(RATCHET.0), 316, 176, 260, 260);
    let test = enlarged(&sample(RATCHET.1), 2);
    let e = estimate(&reference, &test, &seeded()).expect("estimates");
    assert!(
        angle_error(e.angle_deg, RATCHET.2, 360.0) < 5.0,
        "{}",
        e.angle_deg
    );
    assert!((e.scale - 2.0).abs() < 0.1, "scale {}", e.scale);
    // The README's scale note: far beyond the old 0.7–1.4 range.
    let (x, y, _, _) = e.location.bbox;
    assert!(
        (x - 2.0 * RATCHET_BOXES[1].0).abs() < 24.0 && (y - 2.0 * RATCHET_BOXES[1].1).abs() < 24.0
    );
}

/// A bundled frame, its object's polygon box (x, y, width, height) and the corner of the 260 × 260 crop about it.
type Framed = (&'static str, (f64, f64, f64, f64), (u32, u32));

/// Hammers from the same camera (a tool type the shared real cases do not hold; `scripts/other-tools.py` made the
/// truth); …150011 is another hammer of the same shape.
const HAMMERS: [Framed; 3] = [
    (
        "hammer_20231102150008.jpg",
        (317.0, 269.0, 214.0, 74.0),
        (281, 180),
    ),
    (
        "hammer_20231102150011.jpg",
        (292.0, 140.0, 139.0, 203.0),
        (233, 118),
    ),
    (
        "hammer_20231102150014.jpg",
        (255.0, 305.0, 216.0, 104.0),
        (242, 220),
    ),
];

/// A hammer's dark head and handle threshold apart (its chrome shaft is the colour of the bench), and a crop's
/// bottom edge holds the bench's dark edge: the tool is found whole and the bench edge is not a part of it, in the
/// whole frame, in the camera's region of interest and in the crop.
#[test]
fn a_hammer_is_found_head_and_handle_and_turned_in_frames_regions_and_crops() {
    for (a, b, truth) in [(0, 1, 67.95), (0, 2, 202.00), (1, 2, 134.05)] {
        let ((ra, box_a, crop_a), (rb, box_b, crop_b)) = (HAMMERS[a], HAMMERS[b]);
        let (fa, fb) = (sample(ra), sample(rb));
        let e = estimate(&fa, &fb, &seeded()).expect("estimates");
        assert_near_box(e.reference_location.bbox, box_a, ra);
        assert_near_box(e.location.bbox, box_b, rb);
        let in_roi = in_bench();
        let crops = (
            cut(&fa, crop_a.0, crop_a.1, 260, 260),
            cut(&fb, crop_b.0, crop_b.1, 260, 260),
        );
        for (how, e) in [
            ("frames", e),
            ("region", estimate(&fa, &fb, &in_roi).expect("estimates")),
            (
                "crops",
                estimate(&crops.0, &crops.1, &seeded()).expect("estimates"),
            ),
        ] {
            assert!(
                angle_error(e.angle_deg, truth, 360.0) < 2.0,
                "{ra} → {rb} ({how}): {} vs {truth}",
                e.angle_deg
            );
        }
    }
}

/// A screwdriver whose thin chrome blade the levels miss in one frame (its located object is the handle, 0.44 of
/// the other's radius): the smaller object is looked for again as a copy of the other's, on the edges, and the
/// whole tool turns, not the handle end for end (165° off before). As the test, the test's object is found again;
/// as the reference, the reference's. Frames, the camera's region and crops.
#[test]
fn an_object_that_lost_a_part_is_found_again_as_a_copy_of_the_other() {
    let (red, black) = (
        sample("screwdriver_20231102150824.jpg"),
        sample("screwdriver_20231102150827.jpg"),
    );
    let in_roi = in_bench();
    let crops = (
        cut(&red, 296, 154, 260, 260),
        cut(&black, 280, 117, 260, 260),
    );
    for (a, b, truth) in [
        ((&red, &crops.0), (&black, &crops.1), 169.05),
        ((&black, &crops.1), (&red, &crops.0), 360.0 - 169.05),
    ] {
        for (how, e) in [
            ("frames", estimate(a.0, b.0, &seeded())),
            ("region", estimate(a.0, b.0, &in_roi)),
            ("crops", estimate(a.1, b.1, &seeded())),
        ] {
            let e = e.expect("estimates");
            assert!(
                angle_error(e.angle_deg, truth, 360.0) < 2.0,
                "({how}, truth {truth}): {}",
                e.angle_deg
            );
        }
    }
}

#[test]
fn shared_real_cases_meet_their_floor_when_present() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real");
    let Ok(text) = std::fs::read_to_string(dir.join("cases.csv")) else {
        use std::io::Write;
        // Past the harness's capture, so that a run on a lone clone says what it did not check.
        let _ = writeln!(
            std::io::stderr(),
            "tests/real_frames.rs: the shared real cases skipped: ../shared/data/real is not beside the checkout"
        );
        return;
    };
    let cases = parse_cases(&text, &dir).expect("cases.csv parses");
    let mut by_variant: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for c in &cases {
        let load = |p: &Path| decode(&std::fs::read(p).expect("readable")).expect("decodes");
        // Every pair gives an estimate: a frame that does not segment whole at the working size is cut about its
        // object instead (crop …150119 did not, once).
        let e = estimate(&load(&c.reference), &load(&c.test), &seeded())
            .unwrap_or_else(|e| panic!("{}: {e}", c.id));
        let err = angle_error(e.angle_deg, c.true_angle_deg, 360.0);
        by_variant.entry(c.variant.clone()).or_default().push(err);
    }
    // Regression floors: what the current build measures, less a margin (README "Real camera frames").
    for (variant, floor) in [("frame", 0.95), ("roi", 0.95), ("crop", 0.95)] {
        let errs = &by_variant[variant];
        let within = errs.iter().filter(|&&e| e <= 5.0).count() as f64 / errs.len() as f64;
        assert!(
            within >= floor,
            "{variant}: {within:.2} within 5° (floor {floor})"
        );
    }
}

/// Seeds whose search once left a ratchet on its wrong end (the edge orientations hold modulo 180°, and the
/// search had no leader at the right end): the best pose's half turn is settled too and wins.
#[test]
fn seeds_that_ended_on_the_wrong_end_give_the_right_one_when_present() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real");
    if !dir.join("cases.csv").exists() {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "tests/real_frames.rs: the wrong-end seeds skipped: ../shared/data/real is not beside the checkout"
        );
        return;
    }
    let load =
        |p: std::path::PathBuf| decode(&std::fs::read(p).expect("readable")).expect("decodes");
    for (variant, r, t, truth, seed) in [
        (
            "roi",
            "20231102150041",
            "20231102150047",
            185.34,
            1599435267,
        ),
        (
            "frame",
            "20231102150047",
            "20231102150104",
            106.62,
            1475967474,
        ),
        (
            "crop",
            "20231102150047",
            "20231102150104",
            106.62,
            1823296038,
        ),
    ] {
        let (r, t) = (
            load(dir.join(variant).join(format!("{r}.jpg"))),
            load(dir.join(variant).join(format!("{t}.jpg"))),
        );
        let o = Options {
            seed: Some(seed),
            ..Options::default()
        };
        let e = estimate(&r, &t, &o).expect("estimates");
        assert!(
            angle_error(e.angle_deg, truth, 360.0) < 2.0,
            "{variant}, seed {seed}: {} vs {truth}",
            e.angle_deg
        );
    }
}

/// `find_object` is what an estimate sees of one image: on a camera frame the flattened deviations of a square
/// cut about the tool, on a studio photo the paper's thresholds on the whole frame.
#[test]
fn find_object_shows_what_the_estimate_thresholds() {
    use ga_orient::segment::{find_object, segment};
    use ga_orient::Thresholds;
    let frame = sample(RATCHET.0);
    let found = find_object(&frame, None, 100, Thresholds::Otsu).expect("finds the ratchet");
    assert!(found.deviations.is_some(), "a camera frame is flattened");
    assert_eq!((found.view.width, found.view.height), (100, 100));
    assert_near_box(found.location.bbox, RATCHET_BOXES[0], "find_object");
    // The same as the estimate's reference location.
    let e = estimate(&frame, &sample(RATCHET.1), &seeded()).unwrap();
    assert_eq!(found.location, e.reference_location);
    // A region of interest keeps frame pixels; one without the tool finds no tool there.
    let roi = Roi {
        x: 300,
        y: 150,
        width: 300,
        height: 300,
    };
    let inside =
        find_object(&frame, Some(roi), 100, Thresholds::Otsu).expect("finds it inside the ROI");
    assert!((inside.location.centroid.0 - found.location.centroid.0).abs() < 3.0);
    assert!((inside.location.centroid.1 - found.location.centroid.1).abs() < 3.0);
    let outside = Roi {
        x: 0,
        y: 0,
        width: 853,
        height: 60,
    };
    assert!(find_object(&frame, Some(outside), 100, Thresholds::Otsu).is_err());
    // A studio photo: exactly the paper's segmentation of the whole frame.
    let key = sample("sil_key_a.png");
    let studio = find_object(&key, None, 100, Thresholds::Otsu).expect("finds the key");
    assert!(studio.deviations.is_none());
    let paper = segment(&key, 100, Thresholds::Otsu).unwrap();
    assert_eq!(studio.silhouette.mask(), paper.mask());
}

/// Natively a one-shot estimate on camera frames makes the reference's side and the test's on two threads
/// (feature `parallel`), and the edge polish of the search's leaders too: on two threads it gives the estimate
/// one thread gives, bit for bit, one-shot and against a prepared reference.
#[cfg(feature = "parallel")]
#[test]
fn two_threads_give_the_estimate_of_one() {
    let pools = [1, 2].map(|n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("a pool")
    });
    let o = seeded();
    for (a, b) in [
        ("real_20231102150041.jpg", "real_20231102150047.jpg"),
        ("hammer_20231102150008.jpg", "hammer_20231102150014.jpg"),
        (
            "screwdriver_20231102150824.jpg",
            "screwdriver_20231102150827.jpg",
        ),
    ] {
        let (r, t) = (sample(a), sample(b));
        let [one, two] = pools.each_ref().map(|p| {
            p.install(|| {
                let prepared = ga_orient::Reference::new(&r, &o).expect("the reference segments");
                (
                    estimate(&r, &t, &o).expect("an estimate"),
                    prepared.estimate(&t).expect("an estimate"),
                )
            })
        });
        assert_eq!(one, two, "{a} / {b}");
        assert_eq!(one.0, one.1, "{a} / {b}: prepared against one-shot");
    }
}
