//! Every copy of a reference object in a scene with several objects (`Reference::find`), on the bundled real frames
//! (CC BY 4.0, samples/README.md) and, when `../shared/data/scenes` is beside the checkout, on its scene list.

mod common;

use common::cases::parse_scenes;
use common::seeded;
use ga_orient::geometry::angle_error;
use ga_orient::{decode, FindOptions, Reference, RgbaImage};
use std::path::Path;

fn sample(name: &str) -> RgbaImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("samples")
        .join(name);
    decode(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn the_copy_among_three_spanners_is_found_turned_and_placed_and_the_other_models_are_not() {
    let reference = Reference::new(&sample("scene_ref_20231102150215.jpg"), &seeded()).unwrap();
    let found = reference
        .find(&sample("scene_20231102150255.jpg"), &FindOptions::default())
        .unwrap();
    assert_eq!(found.seed, 0);
    // The truth (samples/README.md): 315.96° at (502.9, 266.1), 197.8 px long; the other two are other models.
    assert_eq!(found.detections.len(), 1, "{:?}", found.detections);
    let d = &found.detections[0];
    assert!(
        angle_error(d.estimate.angle_deg, 315.96, 360.0) <= 2.0,
        "{}",
        d.estimate.angle_deg
    );
    let (x, y) = d.estimate.location.centroid;
    assert!((x - 502.9).hypot(y - 266.1) <= 197.8 / 4.0, "{x}, {y}");
    assert!(d.score >= FindOptions::default().min_score && d.score <= 1.0);
    // The oriented box holds the centroid and is the reference object's size.
    let b = d.oriented_box;
    assert!((b.center.0 - x).hypot(b.center.1 - y) < b.size.0.max(b.size.1) / 2.0);
    assert_eq!(b.angle_deg, d.estimate.angle_deg);
    assert_eq!(
        d.estimate.scale, 1.0,
        "the default keeps the reference's size"
    );
    // Without the bar, other tools' parts come too, every one ranked below the copy; a looser scale finds the same
    // copy with a scale within the bound.
    let scene = sample("scene_20231102150255.jpg");
    let no_bar = FindOptions {
        min_score: 0.0,
        ..FindOptions::default()
    };
    let all = reference.find(&scene, &no_bar).unwrap();
    assert!(all.detections.len() > 1);
    assert_eq!(all.detections[0], *d);
    assert!(all.detections.windows(2).all(|w| w[0].score >= w[1].score));
    assert!(all.detections[1].score < FindOptions::default().min_score);
    let loose = reference
        .find(
            &scene,
            &FindOptions {
                scale_tolerance: 1.12,
                ..FindOptions::default()
            },
        )
        .unwrap();
    let l = &loose.detections[0];
    assert!(angle_error(l.estimate.angle_deg, 315.96, 360.0) <= 2.0);
    assert!(
        (1.0 / 1.12..=1.12).contains(&l.estimate.scale),
        "{}",
        l.estimate.scale
    );
}

/// `image` as a monochrome camera records it: each pixel's Rec. 601 luma in all three channels.
fn monochrome(image: &RgbaImage) -> RgbaImage {
    let grey = image
        .data()
        .chunks_exact(4)
        .flat_map(|p| {
            let y = 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]);
            let y = y.round() as u8;
            [y, y, y, p[3]]
        })
        .collect();
    RgbaImage::from_rgba(image.width(), image.height(), grey).unwrap()
}

#[test]
fn a_monochrome_frame_scores_the_copy_as_its_colour_frame_does() {
    // The same yellow-handled hammer in two frames, turned by 202.00° (samples/README.md).
    let (reference, scene) = (
        sample("hammer_20231102150008.jpg"),
        sample("hammer_20231102150014.jpg"),
    );
    let best = |reference: &RgbaImage, scene: &RgbaImage| {
        let found = Reference::new(reference, &seeded())
            .unwrap()
            .find(scene, &FindOptions::default())
            .unwrap();
        assert_eq!(found.detections.len(), 1, "{:?}", found.detections);
        let d = found.detections[0].clone();
        assert!(
            angle_error(d.estimate.angle_deg, 202.0, 360.0) <= 2.0,
            "{}",
            d.estimate.angle_deg
        );
        d
    };
    let colour = best(&reference, &scene);
    let grey = best(&reference, &monochrome(&scene));
    let (x, y) = grey.estimate.location.centroid;
    let (cx, cy) = colour.estimate.location.centroid;
    assert!((x - cx).hypot(y - cy) <= 3.0, "{x}, {y} against {cx}, {cy}");
    // Its thirds compared by brightness: compared colour by colour, the grey handle scored 0.10 lower.
    assert!(
        (grey.score - colour.score).abs() <= 0.02,
        "{} against {}",
        grey.score,
        colour.score
    );
    // A reference taught from a grey frame finds it in colour.
    best(&monochrome(&reference), &scene);
}

#[test]
fn a_region_of_interest_and_max_objects_limit_what_is_found() {
    let reference = Reference::new(&sample("scene_ref_20231102150215.jpg"), &seeded()).unwrap();
    let scene = sample("scene_20231102150255.jpg");
    let loose = |roi, max_objects| FindOptions {
        min_score: 0.0,
        max_objects,
        roi,
        ..FindOptions::default()
    };
    assert_eq!(
        reference
            .find(&scene, &loose(None, 1))
            .unwrap()
            .detections
            .len(),
        1
    );
    // The left half of the frame holds no copy of the reference: whatever is found there lies in it.
    let left = ga_orient::Roi {
        x: 0,
        y: 0,
        width: 420,
        height: 480,
    };
    for d in reference
        .find(&scene, &loose(Some(left), 20))
        .unwrap()
        .detections
    {
        assert!(d.estimate.location.centroid.0 < 420.0);
        assert!(d.score < FindOptions::default().min_score, "{d:?}");
    }
    let outside = ga_orient::Roi {
        x: 800,
        y: 0,
        width: 100,
        height: 100,
    };
    assert_eq!(
        reference
            .find(&scene, &loose(Some(outside), 20))
            .unwrap_err()
            .code(),
        "BAD_OPTION"
    );
}

#[test]
fn an_empty_bench_has_no_copies_and_the_same_seed_finds_the_same_bits() {
    let reference = Reference::new(&sample("scene_ref_20231102150215.jpg"), &seeded()).unwrap();
    let empty = RgbaImage::from_rgba(320, 240, [200u8, 198, 190, 255].repeat(320 * 240)).unwrap();
    assert!(reference
        .find(&empty, &FindOptions::default())
        .unwrap()
        .detections
        .is_empty());
    let scene = sample("scene_20231102150255.jpg");
    let a = reference.find(&scene, &FindOptions::default()).unwrap();
    let b = Reference::new(&sample("scene_ref_20231102150215.jpg"), &seeded())
        .unwrap()
        .find(&scene, &FindOptions::default())
        .unwrap();
    assert_eq!(a, b);
}

/// A chrome combination wrench on the white bench (samples/README.md): the flattened frame's levels miss it (a dark
/// stain deviates from the bench far more), its outline does not. Its reference finds it, and the bundled scene,
/// which holds no copy of it, gives no detection.
#[test]
fn a_chrome_wrench_as_pale_as_the_bench_is_found_by_its_outline() {
    let wrench = sample("wrench_ref_20231102150625.jpg");
    let reference = Reference::new(&wrench, &seeded()).unwrap();
    // The wrench lies within x 90–175, y 40–217 of the crop (its ring's shadow included); the stain the flattened
    // levels took, at x 176–197, y 219–243, is left out.
    let (x, y, bw, bh) = reference.estimate(&wrench).unwrap().reference_location.bbox;
    assert!(
        x >= 90.0 && y >= 40.0 && x + bw <= 175.0 && y + bh <= 218.0 && bh > 150.0,
        "{:?}",
        (x, y, bw, bh)
    );
    let found = reference
        .find(&sample("scene_20231102150255.jpg"), &FindOptions::default())
        .unwrap();
    assert!(found.detections.is_empty(), "{:?}", found.detections);
}

/// A reference region of interest that holds a stain beside the wrench but not the wrench: the scan shrinks the
/// stain with the scene until nothing is left. The error says the reference, not the scene, is what cannot be
/// searched, where its object lies and what to do; a region about the wrench scans.
#[test]
fn a_reference_too_small_to_scan_for_is_named_in_the_error() {
    let roi = |x, y, width, height| ga_orient::Options {
        reference_roi: Some(ga_orient::Roi {
            x,
            y,
            width,
            height,
        }),
        ..seeded()
    };
    let wrench = sample("wrench_ref_20231102150625.jpg");
    let scene = sample("scene_20231102150255.jpg");
    let stain = Reference::new(&wrench, &roi(160, 200, 60, 60)).expect("the stain is found");
    match stain.find(&scene, &FindOptions::default()) {
        Err(ga_orient::Error::NoObject(m)) => {
            assert!(m.contains("in the reference image"), "{m}");
            assert!(m.contains("20 x 21 px at x 176, y 222"), "{m}");
            assert!(m.contains("region of interest"), "{m}");
        }
        other => panic!("expected the reference named, got {other:?}"),
    }
    let reference = Reference::new(&wrench, &roi(90, 40, 85, 175)).unwrap();
    assert!(reference.find(&scene, &FindOptions::default()).is_ok());
}

/// The shared scene list (every fourth scene), seed 0: the recall and false detections measured when `find` was
/// built (README, "Every copy in a scene") must hold.
#[test]
fn shared_scenes_recall_and_false_detections_hold() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/scenes");
    let Ok(text) = std::fs::read_to_string(dir.join("scenes.csv")) else {
        use std::io::Write;
        // Past the harness's capture, so that a run on a lone clone says what it did not check.
        let _ = writeln!(
            std::io::stderr(),
            "tests/find.rs: the shared scenes skipped: ../shared/data/scenes is not beside the checkout"
        );
        return;
    };
    let scenes = parse_scenes(&text, &dir).unwrap();
    let (mut targets, mut found, mut false_detections, mut frames) = (0, 0, 0, 0);
    let mut references = std::collections::BTreeMap::new();
    for s in scenes.iter().step_by(4) {
        let reference = references.entry(s.reference.clone()).or_insert_with(|| {
            Reference::new(
                &decode(&std::fs::read(&s.reference).unwrap()).unwrap(),
                &seeded(),
            )
            .unwrap()
        });
        let scene = decode(&std::fs::read(&s.scene).unwrap()).unwrap();
        let detections = reference
            .find(&scene, &FindOptions::default())
            .unwrap()
            .detections;
        frames += 1;
        targets += s.targets.len();
        for d in &detections {
            let (x, y) = d.estimate.location.centroid;
            let near = |t: &&common::cases::Target| (x - t.x).hypot(y - t.y) <= t.length / 4.0;
            match s.targets.iter().find(near) {
                Some(t) => {
                    found +=
                        usize::from(angle_error(d.estimate.angle_deg, t.angle_deg, 360.0) <= 5.0)
                }
                None if s.dont_care.iter().any(|t| near(&t)) => {}
                None => false_detections += 1,
            }
        }
    }
    let recall = found as f64 / targets as f64;
    let fpf = false_detections as f64 / frames as f64;
    eprintln!("{frames} scenes: recall {recall:.3} within 5°, {fpf:.3} false detections per frame");
    // Measured: 0.967 and 0.028 on these 71 scenes (README: 95.2 % and 0.039 on all 281).
    assert!(recall >= 0.90, "recall {recall}");
    assert!(fpf <= 0.06, "false per frame {fpf}");
}

/// A `w` × `h` bench with a dark shape at each (centre x, centre y, CCW turn) of `at`: `inside(u, v)` in the shape's
/// own frame (y up on screen: CCW on screen turns x towards −y).
fn painted(
    w: u32,
    h: u32,
    at: &[(f64, f64, f64)],
    ink: [u8; 3],
    inside: impl Fn(f64, f64) -> bool,
) -> RgbaImage {
    let mut data = [205u8, 200, 190, 255].repeat((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let on = at.iter().any(|&(cx, cy, deg)| {
                let (s, c) = deg.to_radians().sin_cos();
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                inside(c * dx - s * dy, s * dx + c * dy)
            });
            if on {
                let i = ((y * w + x) * 4) as usize;
                data[i..i + 3].copy_from_slice(&ink);
            }
        }
    }
    RgbaImage::from_rgba(w, h, data).unwrap()
}

/// An L of 3-px strokes on `w` × `h` bench, its corner at (cx, cy), its 60-px and 30-px arms turned `deg` CCW.
fn thin_l(w: u32, h: u32, cx: f64, cy: f64, deg: f64) -> RgbaImage {
    painted(w, h, &[(cx, cy, deg)], [40, 40, 45], |u, v| {
        ((0.0..60.0).contains(&u) && v.abs() <= 1.5)
            || ((0.0..30.0).contains(&-v) && u.abs() <= 1.5)
    })
}

#[test]
fn a_reference_too_thin_to_sample_inside_is_found_on_its_edges() {
    // 3-px strokes leave no sample 2 px inside the outline: the shade check has nothing to compare.
    let reference = Reference::new(&thin_l(120, 120, 40.0, 70.0, 0.0), &seeded()).unwrap();
    let scene = thin_l(320, 240, 150.0, 130.0, 40.0);
    let found = reference.find(&scene, &FindOptions::default()).unwrap();
    let d = found.detections.first().expect("the L is found");
    assert!(
        angle_error(d.estimate.angle_deg, 40.0, 360.0) <= 3.0,
        "{d:?}"
    );
}

/// A `w` × `h` bench with dark 80 × 14 px bars, each given by its centre and CCW turn; a bar may run out of the
/// frame.
fn bars(w: u32, h: u32, at: &[(f64, f64, f64)]) -> RgbaImage {
    painted(w, h, at, [45, 40, 40], |u, v| {
        u.abs() <= 40.0 && v.abs() <= 7.0
    })
}

#[test]
fn a_longer_bar_running_out_of_the_frame_is_not_a_copy_cut_off_by_the_border() {
    let reference = Reference::new(&bars(160, 160, &[(80.0, 80.0, 0.0)]), &seeded()).unwrap();
    // A copy turned 30° inside the frame, and a bar twice as long whose inner 80 px show at the right border: the
    // border is where the frame ends, not where the bar does.
    let scene = bars(
        360,
        240,
        &[(110.0, 120.0, 30.0), (320.0, 60.0, 0.0), (400.0, 60.0, 0.0)],
    );
    let found = reference.find(&scene, &FindOptions::default()).unwrap();
    let at = |d: &ga_orient::Detection| d.estimate.location.centroid;
    let copy = found
        .detections
        .iter()
        .find(|d| (at(d).0 - 110.0).hypot(at(d).1 - 120.0) < 10.0)
        .expect("the copy inside the frame is found");
    assert!(
        angle_error(copy.estimate.angle_deg, 30.0, 180.0) <= 2.0,
        "{copy:?}"
    );
    assert!(
        found.detections.iter().all(|d| at(d).0 < 250.0),
        "{:?}",
        found.detections
    );
}

/// A `w` × `h` bench with screwdrivers, each given by its centre and CCW turn: a 60 × 16 px handle and a 70 × 3 px
/// blade along its axis.
fn screwdrivers(w: u32, h: u32, at: &[(f64, f64, f64)]) -> RgbaImage {
    painted(w, h, at, [50, 45, 45], |u, v| {
        ((0.0..60.0).contains(&u) && v.abs() <= 8.0)
            || ((-70.0..0.0).contains(&u) && v.abs() <= 1.5)
    })
}

#[test]
fn copies_lying_side_by_side_are_each_found() {
    let reference =
        Reference::new(&screwdrivers(240, 120, &[(120.0, 60.0, 0.0)]), &seeded()).unwrap();
    // The reference's radius is 85.5 px (its blade's tip from the centroid, which lies 15.3 px from the handle's
    // end). Two copies head to tail, their centroids 50 px apart across their length: more than the half radius
    // that makes two detections one, less than the scan's 0.7 radius that made two peaks one.
    let centroids = [(200.0, 100.0, 0.0), (205.0, 150.0, 180.0)];
    let at = centroids.map(|(x, y, deg): (f64, f64, f64)| {
        let (s, c) = deg.to_radians().sin_cos();
        (x - 15.3 * c, y + 15.3 * s, deg)
    });
    let found = reference
        .find(&screwdrivers(400, 300, &at), &FindOptions::default())
        .unwrap();
    for (x, y, deg) in centroids {
        let copy = found.detections.iter().find(|d| {
            let c = d.estimate.location.centroid;
            (c.0 - x).hypot(c.1 - y) < 5.0
        });
        let copy = copy.unwrap_or_else(|| panic!("no copy at ({x}, {y}): {:?}", found.detections));
        assert!(
            angle_error(copy.estimate.angle_deg, deg, 360.0) <= 2.0,
            "{copy:?}"
        );
    }
}
