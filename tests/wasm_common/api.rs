// The JS-facing API (src/wasm/) exercised on real images inside a real JS engine. Included by
// tests/wasm_node.rs (Node) and tests/wasm_browser.rs (headless Chromium), so both engines run the same checks.

use ga_orient::wasm::{self, JsEstimator, JsReference};
use js_sys::{Array, Float64Array, Object, Reflect, Uint8Array, Uint8ClampedArray};
use ga_orient::wasm::Fault;
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::wasm_bindgen_test;

const KEY: &[u8] = include_bytes!("../../samples/sil_key_a.png");
const KEY_320: &[u8] = include_bytes!("../../samples/sil_key_a_rot320.png");
const CAR: &[u8] = include_bytes!("../../samples/sil_car.png");
const CAR_190: &[u8] = include_bytes!("../../samples/sil_car_rot190.png");

fn ok<T>(r: Result<T, Fault>) -> T {
    match r {
        Ok(v) => v,
        Err(e) => panic!("unexpected error: {}", message_of(e.into())),
    }
}

/// Every `code` a thrown error of the Rust side may carry (the JS glue adds `FREED`: scripts/build-wasm.sh).
const CODES: [&str; 10] = [
    "NO_DECODER",
    "NO_IMAGE_DATA",
    "DECODE_FAILED",
    "TOO_LARGE",
    "TOO_SMALL",
    "BAD_PIXELS",
    "NO_OBJECT",
    "BAD_OPTION",
    "BAD_ARGUMENT",
    "INTERNAL",
];

fn code_of(e: &JsValue) -> String {
    Reflect::get(e, &"code".into())
        .ok()
        .and_then(|c| c.as_string())
        .unwrap_or_default()
}

/// The error of `r` must carry `code`.
fn fails_with<T>(r: Result<T, Fault>, code: &str) {
    let Err(e) = r else {
        panic!("expected an error with code {code}")
    };
    let e: JsValue = e.into();
    assert_eq!(code_of(&e), code, "{}", message_of(e.clone()));
}

fn message_of(e: JsValue) -> String {
    assert!(
        e.is_instance_of::<js_sys::Error>(),
        "a thrown value must be a JS Error"
    );
    Reflect::get(&e, &"message".into())
        .ok()
        .and_then(|m| m.as_string())
        .unwrap_or_default()
}

/// The message of the error `r` must be, checked to contain every one of `needles`.
fn fails<T>(r: Result<T, Fault>, needles: &[&str]) {
    let Err(e) = r else {
        panic!("expected an error containing {needles:?}")
    };
    let e: JsValue = e.into();
    assert!(CODES.contains(&code_of(&e).as_str()), "code {:?}", code_of(&e));
    let m = message_of(e);
    for n in needles {
        assert!(m.contains(n), "error `{m}` should mention `{n}`");
    }
}

fn get(o: &JsValue, key: &str) -> JsValue {
    Reflect::get(o, &key.into()).unwrap()
}

fn num(o: &JsValue, key: &str) -> f64 {
    get(o, key)
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` must be a number"))
}

/// The numbers of the array at `key`.
fn numbers(o: &JsValue, key: &str) -> Vec<f64> {
    get(o, key)
        .dyn_into::<Array>()
        .unwrap_or_else(|_| panic!("`{key}` must be an array"))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn bytes(b: &[u8]) -> JsValue {
    Uint8Array::from(b).into()
}

fn image(b: &[u8]) -> JsValue {
    ok(wasm::decode_image(bytes(b)))
}

fn obj(pairs: &[(&str, JsValue)]) -> Object {
    let o = Object::new();
    for (k, v) in pairs {
        Reflect::set(&o, &(*k).into(), v).unwrap();
    }
    o
}

fn rgba(width: u32, height: u32, data: &[u8]) -> JsValue {
    obj(&[
        ("width", width.into()),
        ("height", height.into()),
        ("data", Uint8ClampedArray::from(data).into()),
    ])
    .into()
}

fn angle_error(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

#[wasm_bindgen_test]
fn decode_image_gives_imagedata_ready_rgba() {
    let img = image(KEY);
    let (w, h) = (num(&img, "width"), num(&img, "height"));
    assert!(w >= 8.0 && h >= 8.0);
    let data = get(&img, "data")
        .dyn_into::<Uint8ClampedArray>()
        .expect("data is a Uint8ClampedArray");
    assert_eq!(data.length() as f64, 4.0 * w * h);
    // An opaque sample: every alpha byte is 255.
    assert!(data.to_vec().chunks_exact(4).all(|p| p[3] == 255));
    // An ArrayBuffer is accepted too.
    let buffer = Uint8Array::from(KEY).buffer();
    assert_eq!(num(&ok(wasm::decode_image(buffer.into())), "width"), w);
}

#[wasm_bindgen_test]
fn estimate_finds_the_induced_angle_in_every_mode() {
    let (r, t) = (image(KEY), image(KEY_320));
    for (mode, tol) in [
        ("robust", 0.5),
        ("paper", 1.5),
        ("exhaustive", 0.5),
        ("moments", 2.0),
    ] {
        let o = obj(&[("mode", mode.into()), ("seed", 3.into())]);
        let e = ok(wasm::estimate(r.clone(), t.clone(), Some(o)));
        let a = num(&e, "angleDeg");
        assert!(angle_error(a, 320.0) < tol, "{mode}: {a}");
        assert_eq!(get(&e, "mode").as_string().as_deref(), Some(mode));
        for key in [
            "fitness",
            "confidence",
            "symmetryOrder",
            "generations",
            "evaluations",
            "scale",
            "shiftX",
            "shiftY",
        ] {
            assert!(num(&e, key).is_finite(), "{mode}: {key}");
        }
        assert!(get(&e, "ambiguous").as_bool().is_some());
        let eq = get(&e, "equivalentAnglesDeg")
            .dyn_into::<Array>()
            .expect("an Array");
        assert!(eq.length() >= 1);
        assert!(eq.iter().any(|x| (x.as_f64().unwrap() - a).abs() < 1e-9));
    }
}

#[wasm_bindgen_test]
fn estimate_is_reproducible_from_the_seed() {
    let (r, t) = (image(CAR), image(CAR_190));
    let run = |seed: u32| {
        let o = obj(&[("seed", seed.into()), ("mode", "paper".into())]);
        num(
            &ok(wasm::estimate(r.clone(), t.clone(), Some(o))),
            "angleDeg",
        )
    };
    let a = run(11);
    assert_eq!(a, run(11));
    assert!(angle_error(a, 190.0) < 1.5, "{a}");
    assert_eq!(num(&ok(wasm::estimate(r.clone(), t.clone(), Some(obj(&[("seed", 11.into()), ("mode", "paper".into())])))), "seed"), 11.0);
    // Defaults when options are omitted: a seed is drawn (crypto.getRandomValues) and reported, and giving it
    // back replays the run bit for bit.
    let e = ok(wasm::estimate(r.clone(), t.clone(), None));
    assert!(angle_error(num(&e, "angleDeg"), 190.0) < 0.5);
    assert_eq!(get(&e, "mode").as_string().as_deref(), Some("robust"));
    let seed = num(&e, "seed");
    assert!(seed.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&seed), "{seed}");
    let again = ok(wasm::estimate(r.clone(), t.clone(), Some(obj(&[("seed", seed.into())]))));
    assert_eq!(num(&again, "angleDeg").to_bits(), num(&e, "angleDeg").to_bits());
    assert_eq!(num(&again, "seed"), seed);
}

#[wasm_bindgen_test]
fn estimator_steps_reports_and_runs_idempotently() {
    let (r, t) = (image(KEY), image(KEY_320));
    let o = obj(&[
        ("mode", "paper".into()),
        ("seed", 7.into()),
        ("populationSize", 12.into()),
    ]);
    let mut est = ok(JsEstimator::new(r, t, Some(o)));
    assert!(!est.done());
    assert_eq!(est.generation(), 0);
    assert!(ok(est.best()).is_undefined());
    let before = ok(est.overlay());
    assert!(num(&before, "width") > 0.0);

    let rep = ok(est.step());
    assert_eq!(num(&rep, "generation"), 1.0);
    let angles = get(&rep, "angles")
        .dyn_into::<Float64Array>()
        .expect("angles is a Float64Array");
    let fitnesses = get(&rep, "fitnesses")
        .dyn_into::<Float64Array>()
        .expect("fitnesses is a Float64Array");
    assert_eq!(angles.length(), 12);
    assert_eq!(fitnesses.length(), 12);
    assert!(angles.to_vec().iter().all(|a| (0.0..360.0).contains(a)));
    let best_fitness = num(&rep, "bestFitness");
    assert!(fitnesses
        .to_vec()
        .iter()
        .all(|&f| f <= best_fitness + 1e-12));
    assert!(num(&rep, "meanFitness") <= best_fitness);
    for key in [
        "bestAngleDeg",
        "evaluations",
        "bestScale",
        "bestShiftX",
        "bestShiftY",
    ] {
        assert!(num(&rep, key).is_finite(), "{key}");
    }
    let best = ok(est.best());
    assert_eq!(num(&best, "angleDeg"), num(&rep, "bestAngleDeg"));
    assert_eq!(est.generation(), 1);

    let last = ok(est.step_many(9.into()));
    assert_eq!(num(&last, "generation"), 10.0);
    assert_eq!(est.generation(), 10);
    fails(est.step_many((-1).into()), &["stepMany", "-1"]);
    fails(est.step_many(f64::NAN.into()), &["stepMany", "NaN"]);
    fails(est.step_many(1.5.into()), &["stepMany"]);

    let e1 = ok(est.run());
    assert!(est.done());
    assert_eq!(est.generation(), 100);
    assert!(ok(est.step()).is_undefined());
    assert!(ok(est.step_many(5.into())).is_undefined());
    let e2 = ok(est.run());
    assert_eq!(num(&e1, "angleDeg"), num(&e2, "angleDeg"));
    assert_eq!(num(&e1, "generations"), 100.0);
    assert!(angle_error(num(&e1, "angleDeg"), 320.0) < 1.5);
    assert_eq!(num(&ok(est.best()), "angleDeg"), num(&e1, "angleDeg"));

    // The pictures: working-frame RGBA, the overlay has both white (test) and coloured (reference) edges.
    let ov = ok(est.overlay());
    let (w, h) = (num(&ov, "width"), num(&ov, "height"));
    let data = get(&ov, "data")
        .dyn_into::<Uint8ClampedArray>()
        .unwrap()
        .to_vec();
    assert_eq!(data.len() as f64, 4.0 * w * h);
    assert!(data
        .chunks_exact(4)
        .any(|p| p[..3] == [255, 140, 0] || p[..3] == [0, 220, 255]));
    for edges in [ok(est.reference_edges()), ok(est.test_edges())] {
        assert_eq!((num(&edges, "width"), num(&edges, "height")), (w, h));
        let d = get(&edges, "data")
            .dyn_into::<Uint8ClampedArray>()
            .unwrap()
            .to_vec();
        let white = d
            .chunks_exact(4)
            .filter(|p| *p == [255, 255, 255, 255])
            .count();
        assert!(
            white > 20 && white < (w * h / 2.0) as usize,
            "{white} edge pixels"
        );
    }
}

#[wasm_bindgen_test]
fn robust_estimator_matches_one_call_estimate() {
    let (r, t) = (image(CAR), image(CAR_190));
    let o = || Some(obj(&[("seed", 5.into())]));
    let mut est = ok(JsEstimator::new(r.clone(), t.clone(), o()));
    let mut n = 0;
    while !ok(est.step()).is_undefined() {
        n += 1;
    }
    assert!(est.done() && n >= 1);
    let stepped = ok(est.run());
    let direct = ok(wasm::estimate(r, t, o()));
    assert_eq!(num(&stepped, "angleDeg"), num(&direct, "angleDeg"));
    assert_eq!(num(&stepped, "generations"), n as f64);
}

#[wasm_bindgen_test]
fn a_prepared_reference_gives_the_one_call_bits_and_survives_bad_tests() {
    let key_400 = image(include_bytes!("../../samples/sil_key_a_400.png"));
    for mode in ["robust", "paper", "exhaustive", "moments"] {
        let o = || Some(obj(&[("seed", 9.into()), ("mode", mode.into())]));
        let reference = ok(JsReference::new(key_400.clone(), o()));
        // A 100-px test against the 400-px reference (each is cut about its object), then the reference turned.
        let turned = ok(wasm::rotate_image_js(key_400.clone(), 77.0.into(), None));
        for t in [image(KEY_320), turned] {
            let prepared = ok(reference.estimate(t.clone()));
            let direct = ok(wasm::estimate(key_400.clone(), t.clone(), o()));
            for k in ["angleDeg", "fitness", "confidence", "scale", "seed"] {
                assert_eq!(num(&prepared, k).to_bits(), num(&direct, k).to_bits(), "{mode} {k}");
            }
            let mut est = ok(reference.estimator(t.clone()));
            let stepped = ok(est.run());
            assert_eq!(num(&stepped, "angleDeg").to_bits(), num(&direct, "angleDeg").to_bits());
            drop(est);
        }
        // A test without an object fails with its code and names the test; the reference keeps working.
        let blank = rgba(64, 64, &vec![200; 64 * 64 * 4]);
        let e = reference.estimate(blank).unwrap_err();
        let e: JsValue = e.into();
        assert_eq!(code_of(&e), "NO_OBJECT");
        assert!(message_of(e).contains("test image"));
        fails_with(reference.estimate(JsValue::from_f64(3.0)), "BAD_PIXELS");
        assert!(ok(reference.estimate(image(KEY_320))).is_object());
        drop(reference);
    }
    fails_with(JsReference::new(JsValue::NULL, None), "BAD_PIXELS");
}

#[wasm_bindgen_test]
fn threshold_returns_levels_mask_and_edges() {
    let img = image(KEY);
    let th = ok(wasm::threshold(img.clone(), None));
    let (w, h) = (num(&th, "width"), num(&th, "height"));
    assert!(w.max(h) <= 100.0, "default working size is 100");
    let levels = get(&th, "levels").dyn_into::<Array>().unwrap();
    assert_eq!(levels.length(), 3);
    assert!(levels
        .iter()
        .all(|l| (0.0..=255.0).contains(&l.as_f64().unwrap())));
    let mask = get(&th, "mask")
        .dyn_into::<Uint8Array>()
        .expect("mask is a Uint8Array")
        .to_vec();
    assert_eq!(mask.len() as f64, w * h);
    assert!(mask.iter().all(|&m| m <= 1));
    let area = mask.iter().filter(|&&m| m == 1).count();
    assert!(area > 50 && (area as f64) < w * h * 0.9, "area {area}");
    let edges = get(&th, "edges")
        .dyn_into::<Uint8ClampedArray>()
        .expect("edges is a Uint8ClampedArray")
        .to_vec();
    assert_eq!(edges.len() as f64, 4.0 * w * h);
    // Every edge pixel is an object pixel.
    for (i, px) in edges.chunks_exact(4).enumerate() {
        assert!(px == [255, 255, 255, 255] || px == [0, 0, 0, 255]);
        if px[0] == 255 {
            assert_eq!(mask[i], 1);
        }
    }
    let small = ok(wasm::threshold(
        img.clone(),
        Some(obj(&[("workingSize", 50.into())])),
    ));
    assert_eq!(num(&small, "width").max(num(&small, "height")), 50.0);
    let fixed = obj(&[(
        "thresholds",
        Array::of3(&100.into(), &100.into(), &100.into()).into(),
    )]);
    let th = ok(wasm::threshold(img, Some(fixed)));
    assert_eq!(numbers(&th, "levels"), [100.0, 100.0, 100.0]);
}

#[wasm_bindgen_test]
fn binarize_returns_the_papers_binary_image_at_full_size() {
    let img = image(CAR);
    let b = ok(wasm::binarize(img.clone(), None));
    let (w, h) = (num(&b, "width"), num(&b, "height"));
    assert_eq!((w, h), (num(&img, "width"), num(&img, "height")));
    let triple = |key: &str| -> Vec<JsValue> {
        let a = get(&b, key).dyn_into::<Array>().unwrap();
        assert_eq!(a.length(), 3, "{key}");
        a.iter().collect()
    };
    triple("levels"); // asserts three of them
    let levels: Vec<u8> = numbers(&b, "levels").iter().map(|&l| l as u8).collect();
    let above: Vec<bool> = triple("objectAbove")
        .iter()
        .map(|v| v.as_bool().unwrap())
        .collect();
    let used: Vec<bool> = triple("used")
        .iter()
        .map(|v| v.as_bool().unwrap())
        .collect();
    assert!(used.iter().any(|&u| u));
    let mask = get(&b, "mask").dyn_into::<Uint8Array>().unwrap().to_vec();
    assert_eq!(mask.len() as f64, w * h);
    // The definition, pixel by pixel: object where some used channel is on its object side of the level.
    let data = get(&img, "data")
        .dyn_into::<Uint8ClampedArray>()
        .unwrap()
        .to_vec();
    for (i, px) in data.chunks_exact(4).enumerate() {
        let side = (0..3).any(|c| used[c] && (px[c] > levels[c]) == above[c]);
        assert_eq!(mask[i], u8::from(side), "pixel {i}");
    }
    let area = mask.iter().filter(|&&m| m == 1).count() as f64;
    assert!(area > 0.01 * w * h && area < 0.9 * w * h, "area {area}");
    // The same levels as the full pipeline at full size.
    let th = ok(wasm::threshold(
        img.clone(),
        Some(obj(&[("workingSize", 0.into())])),
    ));
    let th_levels: Vec<u8> = numbers(&th, "levels").iter().map(|&l| l as u8).collect();
    assert_eq!(th_levels, levels);
    // Fixed levels are taken as given; options of the other calls are refused.
    let fixed = obj(&[(
        "thresholds",
        Array::of3(&90.into(), &90.into(), &90.into()).into(),
    )]);
    let b = ok(wasm::binarize(img.clone(), Some(fixed)));
    assert_eq!(numbers(&b, "levels"), [90.0; 3]);
    fails(
        wasm::binarize(img, Some(obj(&[("workingSize", 50.into())]))),
        &["unknown option `workingSize`", "thresholds"],
    );
}

#[wasm_bindgen_test]
fn binarize_follows_the_definition_on_every_pixel_of_an_odd_sized_image() {
    // 37 × 11 = 407 pixels: 25 blocks of sixteen and a remainder of seven. All three channels separate (so all
    // are used), at different levels and with the blue object brighter than its background, and the noise has no
    // period of 16: a lane that used another channel's level or polarity would mark background pixels.
    let (w, h) = (37u32, 11u32);
    let data: Vec<u8> = (0..w * h)
        .flat_map(|i| {
            let (x, y) = (i % w, i / w);
            let object = (x as i32 - 18).pow(2) + 3 * (y as i32 - 5).pow(2) < 60;
            let v = |k: u32| ((i * (7 + 4 * k) + 13 * k) % 91) as u8;
            if object {
                [10 + v(0), 60 + v(1), 150 + v(2), 255]
            } else {
                [125 + v(0), 165 + v(1) / 2, 20 + v(2), 255]
            }
        })
        .collect();
    let b = ok(wasm::binarize(rgba(w, h, &data), None));
    let levels: Vec<u8> = numbers(&b, "levels").iter().map(|&l| l as u8).collect();
    let flags = |key: &str| -> Vec<bool> {
        let a = get(&b, key).dyn_into::<Array>().unwrap();
        a.iter().map(|v| v.as_bool().unwrap()).collect()
    };
    let (above, used) = (flags("objectAbove"), flags("used"));
    assert_eq!((above.clone(), used.clone()), (vec![false, false, true], vec![true; 3]));
    let mask = get(&b, "mask").dyn_into::<Uint8Array>().unwrap().to_vec();
    assert_eq!(mask.len(), (w * h) as usize);
    for (i, px) in data.chunks_exact(4).enumerate() {
        let side = (0..3).any(|c| used[c] && (px[c] > levels[c]) == above[c]);
        assert_eq!(mask[i], u8::from(side), "pixel {i}");
    }
    let area = mask.iter().filter(|&&m| m == 1).count();
    assert!(area > 40 && area < 300, "area {area}");
}

#[wasm_bindgen_test]
fn binarize_handles_transparency_and_refuses_blank_or_malformed_images() {
    // A dark square on a half-transparent white frame goes through the matte, like the pipeline.
    let (w, h) = (20u32, 16u32);
    let mut data = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let inside = (6..14).contains(&x) && (4..12).contains(&y);
            let (v, a) = if inside { (20, 255) } else { (240, 128) };
            data.extend_from_slice(&[v, v, v, a]);
        }
    }
    let b = ok(wasm::binarize(rgba(w, h, &data), None));
    let mask = get(&b, "mask").dyn_into::<Uint8Array>().unwrap().to_vec();
    assert_eq!(mask.iter().filter(|&&m| m == 1).count(), 64);
    fails(
        wasm::binarize(rgba(10, 10, &[255; 400]), None),
        &["no colour channel separates"],
    );
    fails(
        wasm::binarize(rgba(10, 10, &[0; 399]), None),
        &["image", "399 bytes"],
    );
    fails(wasm::binarize(JsValue::NULL, None), &["image", "null"]);
}

#[wasm_bindgen_test]
fn rotate_image_follows_the_protocol() {
    let img = image(KEY);
    let rot = ok(wasm::rotate_image_js(img.clone(), 320.0.into(), None));
    assert_eq!(num(&rot, "width"), num(&img, "width"));
    // The exposed corners take the fill colour.
    let fill = Array::of3(&1.into(), &2.into(), &3.into());
    let filled = ok(wasm::rotate_image_js(
        img.clone(),
        45.0.into(),
        Some(fill.into()),
    ));
    let data = get(&filled, "data")
        .dyn_into::<Uint8ClampedArray>()
        .unwrap()
        .to_vec();
    assert_eq!(data[..4], [1, 2, 3, 255]);
    let e = ok(wasm::estimate(
        img.clone(),
        rot,
        Some(obj(&[("seed", 1.into())])),
    ));
    assert!(angle_error(num(&e, "angleDeg"), 320.0) < 0.5);
    // 4 × 90° is the identity, exactly.
    let mut x = img.clone();
    for _ in 0..4 {
        x = ok(wasm::rotate_image_js(x, 90.0.into(), None));
    }
    assert_eq!(
        get(&x, "data")
            .dyn_into::<Uint8ClampedArray>()
            .unwrap()
            .to_vec(),
        get(&img, "data")
            .dyn_into::<Uint8ClampedArray>()
            .unwrap()
            .to_vec()
    );
    fails(
        wasm::rotate_image_js(img.clone(), f64::NAN.into(), None),
        &["angleDeg", "NaN"],
    );
    fails(
        wasm::rotate_image_js(img.clone(), "90".into(), None),
        &["angleDeg", "string"],
    );
    fails(
        wasm::rotate_image_js(
            img,
            10.0.into(),
            Some(Array::of2(&1.into(), &2.into()).into()),
        ),
        &["fill"],
    );
}

/// A program tells an empty belt from a bad file or a bug by `code`, not by message text.
#[wasm_bindgen_test]
fn errors_carry_a_stable_code() {
    let good = image(KEY);
    let blank = rgba(40, 40, &[200; 40 * 40 * 4]);
    fails_with(wasm::estimate(good.clone(), blank.clone(), None), "NO_OBJECT");
    fails_with(wasm::threshold(blank, None), "NO_OBJECT");
    fails_with(
        wasm::estimate(good.clone(), good.clone(), Some(obj(&[("mode", "fast".into())]))),
        "BAD_OPTION",
    );
    fails_with(
        wasm::estimate(good.clone(), good.clone(), Some(obj(&[("speed", 1.into())]))),
        "BAD_OPTION",
    );
    fails_with(wasm::threshold(rgba(10, 10, &[0; 399]), None), "BAD_PIXELS");
    fails_with(wasm::threshold(rgba(4, 4, &[0; 64]), None), "TOO_SMALL");
    fails_with(
        wasm::decode_image(Uint8Array::from(&b"not an image"[..]).into()),
        "DECODE_FAILED",
    );
    fails_with(wasm::decode_image(JsValue::from(3)), "BAD_ARGUMENT");
    fails_with(wasm::rotate_image_js(good.clone(), "x".into(), None), "BAD_ARGUMENT");
    fails_with(
        wasm::estimate(good.clone(), good, Some(obj(&[("maxPixels", 100.into())]))),
        "TOO_LARGE",
    );
}

#[wasm_bindgen_test]
fn bad_images_are_errors_that_name_the_problem() {
    let good = image(KEY);
    // RGBA length ≠ 4·w·h.
    fails(
        wasm::estimate(good.clone(), rgba(10, 10, &[0; 399]), None),
        &["test", "399 bytes", "400"],
    );
    fails(
        wasm::threshold(rgba(10, 10, &[0; 401]), None),
        &["image", "401 bytes"],
    );
    // Dimensions that are not positive integers.
    for bad in [
        JsValue::from(f64::NAN),
        (-4).into(),
        10.5.into(),
        "10".into(),
        JsValue::UNDEFINED,
    ] {
        let img = obj(&[
            ("width", bad),
            ("height", 10.into()),
            ("data", Uint8ClampedArray::new_with_length(400).into()),
        ]);
        fails(wasm::threshold(img.into(), None), &["image.width"]);
    }
    // data of the wrong type.
    let img = obj(&[
        ("width", 10.into()),
        ("height", 10.into()),
        ("data", Array::new_with_length(400).into()),
    ]);
    fails(
        wasm::threshold(img.into(), None),
        &["image.data", "Uint8ClampedArray"],
    );
    // Not an object at all.
    fails(
        wasm::estimate(JsValue::NULL, good.clone(), None),
        &["reference", "null"],
    );
    fails(
        wasm::estimate(good.clone(), 42.into(), None),
        &["test", "number"],
    );
    // Not an image.
    fails(
        wasm::decode_image(bytes(b"this is not an image at all")),
        &["decode"],
    );
    fails(
        wasm::decode_image(bytes(&KEY[..KEY.len() / 2])),
        &["decode"],
    );
    fails(wasm::decode_image(bytes(b"")), &["empty"]);
    fails(
        wasm::decode_image("samples/sil_key_a.png".into()),
        &["Uint8Array", "string"],
    );
    // A blank image has no object.
    let blank = rgba(40, 40, &[200; 40 * 40 * 4]);
    fails(wasm::threshold(blank.clone(), None), &["no object"]);
    fails(
        wasm::estimate(blank.clone(), good.clone(), None),
        &["no object"],
    );
    fails(JsEstimator::new(good, blank, None), &["no object"]);
}

#[wasm_bindgen_test]
fn bad_options_are_errors_that_name_the_field() {
    let (r, t) = (image(KEY), image(KEY_320));
    let est = |pairs: &[(&str, JsValue)]| wasm::estimate(r.clone(), t.clone(), Some(obj(pairs)));
    fails(est(&[("seed", (-1).into())]), &["seed", "-1"]);
    fails(est(&[("seed", f64::NAN.into())]), &["seed", "NaN"]);
    fails(est(&[("seed", 4294967296.0.into())]), &["seed"]);
    fails(est(&[("seed", 1.5.into())]), &["seed"]);
    fails(
        est(&[("workingSize", f64::NAN.into())]),
        &["workingSize", "NaN"],
    );
    fails(est(&[("workingSize", (-100).into())]), &["workingSize"]);
    fails(
        est(&[("workingSize", f64::INFINITY.into())]),
        &["workingSize", "Infinity"],
    );
    fails(est(&[("workingSize", 5.into())]), &["workingSize"]);
    fails(est(&[("refineSize", 0.into())]), &["refineSize"]);
    fails(est(&[("populationSize", (-2).into())]), &["populationSize"]);
    fails(
        est(&[("populationSize", 7.into())]),
        &["populationSize", "even"],
    );
    fails(est(&[("generations", 0.into())]), &["generations"]);
    fails(
        est(&[("generations", "ten".into())]),
        &["generations", "string"],
    );
    fails(est(&[("maxPixels", 0.into())]), &["maxPixels"]);
    fails(est(&[("maxPixels", 100.into())]), &["too large"]);
    fails(est(&[("mode", "fast".into())]), &["mode", "fast"]);
    fails(est(&[("mode", 1.into())]), &["mode", "number"]);
    fails(est(&[("thresholds", "mean".into())]), &["thresholds"]);
    fails(
        est(&[(
            "thresholds",
            Array::of3(&1.into(), &2.into(), &300.into()).into(),
        )]),
        &["thresholds"],
    );
    fails(
        est(&[("foldSymmetry", 1.into())]),
        &["foldSymmetry", "boolean"],
    );
    fails(
        est(&[("sead", 1.into())]),
        &["unknown option `sead`", "seed"],
    );
    fails(
        wasm::threshold(r.clone(), Some(obj(&[("mode", "paper".into())]))),
        &["unknown option `mode`"],
    );
    fails(
        wasm::estimate(r.clone(), t.clone(), Some(Array::new().unchecked_into())),
        &["options", "array"],
    );
    fails(
        JsEstimator::new(
            r.clone(),
            t.clone(),
            Some(obj(&[("generations", (-3).into())])),
        ),
        &["generations"],
    );
    // `undefined` values mean the default.
    let e = ok(est(&[
        ("seed", JsValue::UNDEFINED),
        ("mode", "robust".into()),
    ]));
    assert!(angle_error(num(&e, "angleDeg"), 320.0) < 0.5);
}

#[wasm_bindgen_test]
fn the_module_stays_usable_after_errors() {
    let (r, t) = (image(KEY), image(KEY_320));
    for _ in 0..3 {
        fails(
            wasm::decode_image(bytes(&[0x89, b'P', b'N', b'G', 0, 1, 2])),
            &["decode"],
        );
        fails(
            wasm::estimate(r.clone(), rgba(10, 10, &[0; 7]), None),
            &["7 bytes"],
        );
        fails(
            JsEstimator::new(
                r.clone(),
                t.clone(),
                Some(obj(&[("seed", f64::NAN.into())])),
            ),
            &["seed"],
        );
        let e = ok(wasm::estimate(
            r.clone(),
            t.clone(),
            Some(obj(&[("seed", 2.into())])),
        ));
        assert!(angle_error(num(&e, "angleDeg"), 320.0) < 0.5);
        let mut est = ok(JsEstimator::new(
            r.clone(),
            t.clone(),
            Some(obj(&[("mode", "moments".into())])),
        ));
        assert!(angle_error(num(&ok(est.run()), "angleDeg"), 320.0) < 2.0);
    }
}

/// Same seed, same result: the JS API gives the native estimates of the sample pairs bit for bit (recorded by
/// `tests/same_seed.rs` in `tests/fixtures/same_seed.tsv`), so the wasm build — SIMD lanes included — computes
/// exactly what the native one does.
#[wasm_bindgen_test]
fn estimates_equal_the_native_ones_bit_for_bit() {
    let sample = |name: &str| -> &'static [u8] {
        match name {
            "ocv_pca_part_b.png" => include_bytes!("../../samples/ocv_pca_part_b.png"),
            "ocv_pca_part_b_rot330.png" => include_bytes!("../../samples/ocv_pca_part_b_rot330.png"),
            "ocv_stuff_pencil.png" => include_bytes!("../../samples/ocv_stuff_pencil.png"),
            "ocv_stuff_pencil_rot50.png" => include_bytes!("../../samples/ocv_stuff_pencil_rot50.png"),
            "sil_apple.png" => include_bytes!("../../samples/sil_apple.png"),
            "sil_apple_rot320.png" => include_bytes!("../../samples/sil_apple_rot320.png"),
            "sil_bat.png" => include_bytes!("../../samples/sil_bat.png"),
            "sil_bat_rot150.png" => include_bytes!("../../samples/sil_bat_rot150.png"),
            "sil_car.png" => CAR,
            "sil_car_rot190.png" => CAR_190,
            "sil_key_a.png" => KEY,
            "sil_key_a_rot320.png" => KEY_320,
            "sil_key_a_400.png" => include_bytes!("../../samples/sil_key_a_400.png"),
            "real_20231102150041.jpg" => include_bytes!("../../samples/real_20231102150041.jpg"),
            "real_20231102150047.jpg" => include_bytes!("../../samples/real_20231102150047.jpg"),
            "screwdriver_20231102150824.jpg" => {
                include_bytes!("../../samples/screwdriver_20231102150824.jpg")
            }
            "screwdriver_20231102150827.jpg" => {
                include_bytes!("../../samples/screwdriver_20231102150827.jpg")
            }
            other => panic!("the fixture names an unknown sample {other}"),
        }
    };
    let fixture = include_str!("../fixtures/same_seed.tsv");
    let mut checked = 0;
    for line in fixture.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split('\t').collect();
        let (mode, r, t) = (f[0], f[1], f[2]);
        let bits = |s: &str| u64::from_str_radix(s, 16).expect("hex bits");
        let o = obj(&[("mode", mode.into()), ("seed", 0.into())]);
        let e = ok(wasm::estimate(image(sample(r)), image(sample(t)), Some(o)));
        assert_eq!(
            [num(&e, "angleDeg").to_bits(), num(&e, "fitness").to_bits()],
            [bits(f[3]), bits(f[4])],
            "{mode} {r} → {t}: wasm {} vs native {}",
            num(&e, "angleDeg"),
            f[5]
        );
        checked += 1;
    }
    assert_eq!(checked, 36);
}

#[wasm_bindgen_test]
fn defaults_are_what_a_run_without_options_uses() {
    let d = ok(wasm::defaults());
    let o = ga_orient::Options::default();
    assert_eq!(
        get(&d, "mode").as_string().as_deref(),
        Some(o.mode.as_str())
    );
    assert!(get(&d, "seed").is_null(), "no default seed: one is drawn");
    assert_eq!(num(&d, "workingSize"), o.working_size as f64);
    assert_eq!(num(&d, "refineSize"), o.refine_size as f64);
    assert_eq!(num(&d, "maxPixels"), o.max_pixels as f64);
    assert_eq!(get(&d, "thresholds").as_string().as_deref(), Some("otsu"));
    assert_eq!(get(&d, "foldSymmetry").as_bool(), Some(o.fold_symmetry));
    // The per-mode numbers are what runs without the options do: the population each report shows, the
    // generations a paper run makes (it always runs them all) and a robust run makes at most.
    let (population, generations) = (get(&d, "populationSize"), get(&d, "generations"));
    for mode in ["robust", "paper"] {
        let (p, g) = (num(&population, mode), num(&generations, mode));
        let o = obj(&[("mode", mode.into()), ("seed", 2.into())]);
        let mut est = ok(JsEstimator::new(image(KEY), image(KEY_320), Some(o)));
        let report = ok(est.step());
        assert_eq!(
            get(&report, "angles")
                .dyn_into::<Float64Array>()
                .unwrap()
                .length() as f64,
            p,
            "{mode}"
        );
        let e = ok(est.run());
        if mode == "paper" {
            assert_eq!(num(&e, "generations"), g);
        } else {
            assert!(num(&e, "generations") <= g, "{mode}");
        }
    }
    for mode in ["exhaustive", "moments"] {
        assert!(
            get(&population, mode).is_null() && get(&generations, mode).is_null(),
            "{mode}"
        );
    }
    // Given back as options, the scalar defaults change nothing.
    let given = obj(&[
        ("mode", get(&d, "mode")),
        ("workingSize", get(&d, "workingSize")),
        ("refineSize", get(&d, "refineSize")),
        ("thresholds", get(&d, "thresholds")),
        ("maxPixels", get(&d, "maxPixels")),
        ("foldSymmetry", get(&d, "foldSymmetry")),
        ("seed", 5.into()),
    ]);
    let a = ok(wasm::estimate(image(CAR), image(CAR_190), Some(given)));
    let b = ok(wasm::estimate(
        image(CAR),
        image(CAR_190),
        Some(obj(&[("seed", 5.into())])),
    ));
    assert_eq!(num(&a, "angleDeg").to_bits(), num(&b, "angleDeg").to_bits());
}

#[wasm_bindgen_test]
fn angle_error_is_the_smallest_turn() {
    let err = |a: f64, b: f64, p: Option<f64>| {
        ok(wasm::angle_error_js(
            a.into(),
            b.into(),
            p.map(JsValue::from),
        ))
    };
    assert_eq!(err(359.0, 1.0, None), 2.0);
    assert_eq!(err(1.0, 359.0, None), 2.0);
    assert_eq!(err(10.0, 185.0, Some(180.0)), 5.0);
    assert_eq!(err(-90.0, 270.0, None), 0.0);
    assert_eq!(err(0.0, 180.0, None), 180.0);
    // An estimate's error against the truth up to its symmetry: the same as the nearest equivalent angle.
    let e = ok(wasm::estimate(
        image(KEY),
        image(KEY_320),
        Some(obj(&[("seed", 1.into())])),
    ));
    let period = 360.0 / num(&e, "symmetryOrder").max(1.0);
    let nearest = numbers(&e, "equivalentAnglesDeg")
        .into_iter()
        .map(|a| angle_error(a, 320.0))
        .fold(f64::INFINITY, f64::min);
    assert!((err(320.0, num(&e, "angleDeg"), Some(period)) - nearest).abs() < 1e-9);
    for (a, b, p, needle) in [
        (
            JsValue::from("1"),
            JsValue::from(2.0),
            None,
            "a must be a finite number",
        ),
        (
            1.0.into(),
            f64::NAN.into(),
            None,
            "b must be a finite number",
        ),
        (1.0.into(), JsValue::UNDEFINED, None, "b must be"),
        (
            1.0.into(),
            2.0.into(),
            Some(JsValue::from(0.0)),
            "period must be positive",
        ),
        (
            1.0.into(),
            2.0.into(),
            Some(JsValue::from(-360.0)),
            "period must be positive",
        ),
        (
            1.0.into(),
            2.0.into(),
            Some(JsValue::from(f64::INFINITY)),
            "period must be a finite number",
        ),
        (
            1.0.into(),
            2.0.into(),
            Some(JsValue::from("360")),
            "period must be a finite number",
        ),
    ] {
        let r = wasm::angle_error_js(a, b, p);
        let Err(f) = r else {
            panic!("{needle}: expected an error")
        };
        let e: JsValue = f.into();
        assert_eq!(code_of(&e), "BAD_ARGUMENT");
        let m = message_of(e);
        assert!(m.contains("angleError") && m.contains(needle), "{m}");
    }
}

#[wasm_bindgen_test]
fn the_estimator_reports_its_seed_given_or_drawn() {
    let o = obj(&[("mode", "paper".into()), ("seed", 4_000_000_000u32.into())]);
    let mut est = ok(JsEstimator::new(image(KEY), image(KEY_320), Some(o)));
    assert_eq!(est.seed(), 4_000_000_000);
    assert_eq!(num(&ok(est.run()), "seed"), 4_000_000_000.0);
    assert_eq!(est.seed(), 4_000_000_000, "still there after run()");
    // Drawn: the getter knows it before the run, and the result agrees.
    let mut est = ok(JsEstimator::new(image(KEY), image(KEY_320), None));
    let seed = est.seed();
    assert_eq!(num(&ok(est.run()), "seed"), seed as f64);
}

#[wasm_bindgen_test]
fn find_gives_every_copy_in_a_scene_with_the_native_bits() {
    let reference = image(include_bytes!("../../samples/scene_ref_20231102150215.jpg"));
    let scene = image(include_bytes!("../../samples/scene_20231102150255.jpg"));
    let prepared = ok(JsReference::new(reference, Some(obj(&[("seed", 0.into())]))));
    let found = ok(prepared.find(scene.clone(), None));
    assert_eq!(num(&found, "seed"), 0.0);
    let detections = get(&found, "detections").dyn_into::<Array>().unwrap();
    assert_eq!(detections.length(), 1);
    let d = detections.get(0);
    // `ga-orient find samples/scene_ref_20231102150215.jpg samples/scene_20231102150255.jpg --seed 0 --json`.
    assert_eq!(num(&d, "angleDeg").to_bits(), 314.84375f64.to_bits());
    assert_eq!(num(&d, "score").to_bits(), 0.8375637079100823f64.to_bits());
    assert_eq!(num(&get(&d, "location"), "centroidX"), 506.45687499999997);
    let corners = get(&get(&d, "orientedBox"), "corners").dyn_into::<Array>().unwrap();
    assert_eq!(corners.length(), 4);
    // Options: a lower bar finds more; bad ones are refused with their code.
    let loose = ok(prepared.find(scene.clone(), Some(obj(&[("minScore", 0.0.into()), ("maxObjects", 5.into()), ("scaleTolerance", 2.0.into())]))));
    assert!(get(&loose, "detections").dyn_into::<Array>().unwrap().length() > 1);
    fails_with(prepared.find(scene.clone(), Some(obj(&[("minScore", 2.0.into())]))), "BAD_OPTION");
    fails_with(prepared.find(scene.clone(), Some(obj(&[("maxObject", 2.into())]))), "BAD_OPTION");
    fails_with(
        prepared.find(scene.clone(), Some(obj(&[("scaleTolerance", 0.5.into())]))),
        "BAD_OPTION",
    );
    fails_with(prepared.find(JsValue::from_f64(1.0), None), "BAD_PIXELS");
}
