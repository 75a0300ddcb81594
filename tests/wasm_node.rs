//! The JS API in Node: `cargo test --target wasm32-unknown-unknown --profile wasm-release --test wasm_node`
//! (the runner is wasm-bindgen-test-runner, from .cargo/config.toml).
#![cfg(target_arch = "wasm32")]

include!("wasm_common/api.rs");
