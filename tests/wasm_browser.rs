//! The JS API in headless Chromium: `CHROMEDRIVER=/usr/bin/chromedriver cargo test --target wasm32-unknown-unknown
//! --profile wasm-release --test wasm_browser` (Chromium flags in webdriver.json).
#![cfg(target_arch = "wasm32")]

wasm_bindgen_test::wasm_bindgen_test_configure!(run_in_browser);

include!("wasm_common/api.rs");

use web_sys::{
    CanvasRenderingContext2d, HtmlCanvasElement, ImageData, OffscreenCanvas,
    OffscreenCanvasRenderingContext2d,
};

const RATCHET: &[u8] = include_bytes!("../samples/real_20231102150041.jpg");
const RATCHET_TEST: &[u8] = include_bytes!("../samples/real_20231102150047.jpg");

/// A browser `ImageData` of `{ width, height, data }`, as a JsValue.
fn image_data(img: &JsValue) -> JsValue {
    let data = get(img, "data").dyn_into::<Uint8ClampedArray>().unwrap();
    ImageData::new_with_js_u8_clamped_array_and_sh(
        &data,
        num(img, "width") as u32,
        num(img, "height") as u32,
    )
    .unwrap()
    .into()
}

/// A canvas element of the page (`document.createElement("canvas")`), 1 × 1 until drawn into.
fn page_canvas() -> HtmlCanvasElement {
    let document = Reflect::get(&js_sys::global(), &"document".into()).unwrap();
    let create = get(&document, "createElement")
        .dyn_into::<js_sys::Function>()
        .unwrap();
    let c: HtmlCanvasElement = create
        .call1(&document, &"canvas".into())
        .unwrap()
        .dyn_into()
        .unwrap();
    c.set_width(1);
    c.set_height(1);
    c
}

/// What a canvas shows: its size and RGBA pixels, read back with getImageData.
fn shown(canvas: &JsValue) -> (u32, u32, Vec<u8>) {
    if let Some(c) = canvas.dyn_ref::<HtmlCanvasElement>() {
        let g: CanvasRenderingContext2d = c.get_context("2d").unwrap().unwrap().dyn_into().unwrap();
        let d = g
            .get_image_data(0.0, 0.0, c.width() as f64, c.height() as f64)
            .unwrap();
        (c.width(), c.height(), d.data().0)
    } else {
        let c = canvas.dyn_ref::<OffscreenCanvas>().unwrap();
        let g: OffscreenCanvasRenderingContext2d =
            c.get_context("2d").unwrap().unwrap().dyn_into().unwrap();
        let d = g
            .get_image_data(0.0, 0.0, c.width() as f64, c.height() as f64)
            .unwrap();
        (c.width(), c.height(), d.data().0)
    }
}

fn bytes_at(o: &JsValue, key: &str) -> Vec<u8> {
    get(o, key)
        .dyn_into::<Uint8ClampedArray>()
        .unwrap()
        .to_vec()
}

#[wasm_bindgen_test]
fn image_data_is_accepted_everywhere() {
    let (r, t) = (image_data(&image(KEY)), image_data(&image(KEY_320)));
    assert_eq!(
        js_sys::Object::get_prototype_of(&r).constructor().name(),
        "ImageData"
    );
    let e = ok(wasm::estimate(
        r.clone(),
        t.clone(),
        Some(obj(&[("seed", 4.into())])),
    ));
    assert!(angle_error(num(&e, "angleDeg"), 320.0) < 0.5);
    let th = ok(wasm::threshold(r.clone(), None));
    // The edges are ImageData-ready: a new ImageData accepts them as they are.
    let edges = obj(&[
        ("data", get(&th, "edges")),
        ("width", get(&th, "width")),
        ("height", get(&th, "height")),
    ]);
    let _ = image_data(&edges.into());
    let rot = ok(wasm::rotate_image_js(r.clone(), 30.0.into(), None));
    let _ = image_data(&rot);
    let mut est = ok(JsEstimator::new(r, t, None));
    assert!(!ok(est.step()).is_undefined());
    let _ = image_data(&ok(est.overlay()));
}

#[wasm_bindgen_test]
fn a_real_image_data_reads_as_its_plain_copy() {
    // The real camera frames: the ImageData and a plain object of the same pixels give the same estimate.
    let (r, t) = (image(RATCHET), image(RATCHET_TEST));
    let (rd, td) = (image_data(&r), image_data(&t));
    assert!(rd.is_instance_of::<ImageData>());
    let seed = || Some(obj(&[("seed", 8.into())]));
    let a = ok(wasm::estimate(rd.clone(), td, seed()));
    let b = ok(wasm::estimate(r.clone(), t, seed()));
    assert_eq!(num(&a, "angleDeg").to_bits(), num(&b, "angleDeg").to_bits());
    assert!(
        angle_error(num(&a, "angleDeg"), 185.34) < 5.0,
        "{}",
        num(&a, "angleDeg")
    );
    let (ta, tb) = (ok(wasm::threshold(rd, None)), ok(wasm::threshold(r, None)));
    assert_eq!(bytes_at(&ta, "edges"), bytes_at(&tb, "edges"));
    // An ImageData of another pixel format holds no bytes (a Float16Array): refused, not misread.
    let ctor = get(&js_sys::global(), "ImageData")
        .dyn_into::<js_sys::Function>()
        .unwrap();
    let float = Reflect::construct(
        &ctor,
        &Array::of3(
            &16.into(),
            &16.into(),
            &obj(&[("pixelFormat", "rgba-float16".into())]),
        ),
    );
    if let Ok(f) = float {
        if !get(&f, "data").is_instance_of::<Uint8ClampedArray>() {
            fails(
                wasm::threshold(f, None),
                &["image.data", "Uint8ClampedArray"],
            );
        }
    }
}

#[wasm_bindgen_test]
fn the_edge_map_as_image_data_and_on_a_canvas() {
    for sample in [KEY, RATCHET] {
        let th = ok(wasm::threshold(image(sample), None));
        let (w, h) = (num(&th, "width") as u32, num(&th, "height") as u32);
        let edges = bytes_at(&th, "edges");
        let d = ok(wasm::edges_image_data(th.clone()));
        assert_eq!((d.width(), d.height()), (w, h));
        assert_eq!(d.data().0, edges);
        // Its own copy: not the result's array, not a view of wasm memory (which later calls overwrite).
        let data = get(&d, "data").dyn_into::<Uint8ClampedArray>().unwrap();
        assert!(
            data.buffer()
                != get(&th, "edges")
                    .dyn_into::<Uint8ClampedArray>()
                    .unwrap()
                    .buffer()
        );
        assert!(JsValue::from(data.buffer()) != get(&wasm_bindgen::memory(), "buffer"));
        // A canvas of the page and an OffscreenCanvas (what a worker has) are sized to the map and show it.
        let offscreen: JsValue = OffscreenCanvas::new(3, 3).unwrap().into();
        for canvas in [JsValue::from(page_canvas()), offscreen] {
            ok(wasm::draw_edges(th.clone(), canvas.clone()));
            assert_eq!(shown(&canvas), (w, h, edges.clone()));
        }
    }
}

#[wasm_bindgen_test]
fn the_overlay_as_image_data_and_on_a_canvas() {
    let o = obj(&[("seed", 3.into())]);
    let mut est = ok(JsEstimator::new(
        image(RATCHET),
        image(RATCHET_TEST),
        Some(o),
    ));
    let canvas = JsValue::from(page_canvas());
    // Before the first step (centroid on centroid), after some, and after the run: always the overlay().
    for steps in [0, 5, u32::MAX] {
        if steps == u32::MAX {
            ok(est.run());
        } else if steps > 0 {
            ok(est.step_many(steps.into()));
        }
        let ov = ok(est.overlay());
        let (w, h) = (num(&ov, "width") as u32, num(&ov, "height") as u32);
        let d = ok(est.overlay_image_data());
        assert_eq!(
            (d.width(), d.height(), d.data().0),
            (w, h, bytes_at(&ov, "data"))
        );
        ok(est.draw_overlay(canvas.clone()));
        assert_eq!(shown(&canvas), (w, h, bytes_at(&ov, "data")));
        let off = JsValue::from(OffscreenCanvas::new(w, h).unwrap());
        ok(est.draw_overlay(off.clone()));
        assert_eq!(shown(&off), (w, h, bytes_at(&ov, "data")));
    }
    // An ImageData made earlier keeps its pixels while wasm memory is reused and grows.
    let d = ok(est.overlay_image_data());
    let before = d.data().0;
    for _ in 0..3 {
        ok(wasm::estimate(
            image(RATCHET),
            image(RATCHET_TEST),
            Some(obj(&[("seed", 1.into())])),
        ));
    }
    assert_eq!(d.data().0, before);
}

#[wasm_bindgen_test]
fn drawing_into_a_bad_canvas_or_from_a_bad_result_is_a_bad_argument() {
    let th = ok(wasm::threshold(image(KEY), None));
    let mut est = ok(JsEstimator::new(
        image(KEY),
        image(KEY_320),
        Some(obj(&[("seed", 1.into())])),
    ));
    // Not a canvas.
    for canvas in [
        JsValue::UNDEFINED,
        3.into(),
        Object::new().into(),
        image_data(&image(KEY)),
    ] {
        let Err(e) = wasm::draw_edges(th.clone(), canvas.clone()) else {
            panic!("drawEdges drew into a non-canvas")
        };
        let e: JsValue = e.into();
        assert_eq!(code_of(&e), "BAD_ARGUMENT");
        assert!(message_of(e).contains("HTMLCanvasElement or OffscreenCanvas"));
        fails_with(est.draw_overlay(canvas), "BAD_ARGUMENT");
    }
    // A canvas handed over to a worker (transferControlToOffscreen) has no context of its own.
    let handed = page_canvas();
    let transfer = get(&handed, "transferControlToOffscreen")
        .dyn_into::<js_sys::Function>()
        .unwrap();
    transfer.call0(&handed).unwrap();
    fails(
        wasm::draw_edges(th.clone(), handed.clone().into()),
        &["drawEdges", "2D context"],
    );
    fails(
        est.draw_overlay(handed.into()),
        &["Estimator.drawOverlay", "2D context"],
    );
    // Not a threshold() result.
    let edges = get(&th, "edges");
    let with = |k: &str, v: JsValue| -> JsValue {
        let o = obj(&[
            ("width", get(&th, "width")),
            ("height", get(&th, "height")),
            ("edges", edges.clone()),
        ]);
        Reflect::set(&o, &k.into(), &v).unwrap();
        o.into()
    };
    for (result, needle) in [
        (JsValue::NULL, "result must be"),
        (with("width", 0.into()), "result.width"),
        (with("height", 2.5.into()), "result.height"),
        (
            with("edges", Uint8Array::new_with_length(16).into()),
            "result.edges must be a Uint8ClampedArray",
        ),
        (
            with("edges", Uint8ClampedArray::new_with_length(16).into()),
            "result.edges has 16 bytes",
        ),
        (ok(est.overlay()), "result.edges must be"),
    ] {
        fails_with(wasm::edges_image_data(result.clone()), "BAD_ARGUMENT");
        fails(
            wasm::draw_edges(result, page_canvas().into()),
            &["drawEdges", needle],
        );
    }
    // The module and the estimator are still usable.
    ok(est.step());
    ok(est.draw_overlay(page_canvas().into()));
}
