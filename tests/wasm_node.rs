//! The JS API in Node: `cargo test --target wasm32-unknown-unknown --profile wasm-release --test wasm_node`
//! (the runner is wasm-bindgen-test-runner, from .cargo/config.toml).
#![cfg(target_arch = "wasm32")]

include!("wasm_common/api.rs");

/// Node has no `ImageData` (nor canvases): the browser-only calls say so with their own code, plain
/// `{ width, height, data }` objects work everywhere (every test above passes them), and the ImageData check on
/// every image argument does not throw here.
#[wasm_bindgen_test]
fn browser_only_calls_fail_with_a_clear_code_in_node() {
    assert!(Reflect::get(&js_sys::global(), &"ImageData".into())
        .unwrap()
        .is_undefined());
    let plain = |img: &JsValue| -> JsValue {
        obj(&[
            ("width", get(img, "width")),
            ("height", get(img, "height")),
            ("data", get(img, "data")),
        ])
        .into()
    };
    let (r, t) = (plain(&image(KEY)), plain(&image(KEY_320)));
    let th = ok(wasm::threshold(r.clone(), None));
    let mut est = ok(JsEstimator::new(r, t, Some(obj(&[("seed", 1.into())]))));
    assert!(!ok(est.step()).is_undefined());
    let canvas: JsValue = Object::new().into();
    let no_image_data = |e: Fault, what: &str| {
        let e: JsValue = e.into();
        assert_eq!(code_of(&e), "NO_IMAGE_DATA", "{what}");
        let m = message_of(e);
        assert!(m.starts_with(what) && m.contains("no ImageData"), "{m}");
    };
    no_image_data(
        wasm::edges_image_data(th.clone()).unwrap_err(),
        "edgesImageData",
    );
    no_image_data(
        wasm::draw_edges(th.clone(), canvas.clone()).unwrap_err(),
        "drawEdges",
    );
    no_image_data(
        est.overlay_image_data().unwrap_err(),
        "Estimator.overlayImageData",
    );
    no_image_data(
        est.draw_overlay(canvas).unwrap_err(),
        "Estimator.drawOverlay",
    );
    // A bad result is a bad argument wherever it is passed.
    fails_with(wasm::edges_image_data(JsValue::from(3)), "BAD_ARGUMENT");
    // The estimator is still usable.
    assert!(angle_error(num(&ok(est.run()), "angleDeg"), 320.0) < 0.5);
}
