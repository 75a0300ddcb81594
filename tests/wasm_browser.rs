//! The JS API in headless Chromium: `CHROMEDRIVER=/usr/bin/chromedriver cargo test --target wasm32-unknown-unknown
//! --profile wasm-release --test wasm_browser` (Chromium flags in webdriver.json).
#![cfg(target_arch = "wasm32")]

wasm_bindgen_test::wasm_bindgen_test_configure!(run_in_browser);

include!("wasm_common/api.rs");

/// A browser `ImageData`, made with the global constructor (no web-sys needed).
fn image_data(img: &JsValue) -> JsValue {
    let ctor = Reflect::get(&js_sys::global(), &"ImageData".into())
        .unwrap()
        .dyn_into::<js_sys::Function>()
        .unwrap();
    let args = Array::of3(&get(img, "data"), &get(img, "width"), &get(img, "height"));
    Reflect::construct(&ctor, &args).unwrap()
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
