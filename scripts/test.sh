#!/usr/bin/env bash
# Everything that must pass, in order: set-up, formatting, lints, native tests, wasm tests, page tests.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh

echo; echo "== cargo fmt --check"
cargo fmt --all -- --check

echo; echo "== cargo clippy -D warnings"
cargo clippy --all-targets -- -D warnings

echo; echo "== cargo test (native)"
cargo test --release

echo; echo "== cargo clippy --target wasm32-unknown-unknown -D warnings"
cargo clippy --all-targets --target wasm32-unknown-unknown -- -D warnings

echo; echo "== wasm-bindgen tests: the v128 lanes (src/lanes.rs, in Node), Node (tests/wasm_node.rs) and headless Chromium (tests/wasm_browser.rs)"
CHROMEDRIVER=${CHROMEDRIVER:-/usr/bin/chromedriver} WASM_BINDGEN_TEST_TIMEOUT=${WASM_BINDGEN_TEST_TIMEOUT:-60} \
  cargo test --target wasm32-unknown-unknown --profile wasm-release --lib --test wasm_node --test wasm_browser

echo; echo "== npm package: build, pack, install in a throwaway project (Node ESM, esbuild + Chromium, module worker)"
tarball=$(bash scripts/build-wasm.sh --pack)
node tests/consumer/run.mjs "$tarball"

echo; echo "== page tests (Playwright, headless Debian Chromium; tests/page)"
# The page needs pkg/: build it when missing or older than what it is built from.
if [ ! -f pkg/ga_orient_bg.wasm ] || [ -n "$(find src Cargo.toml Cargo.lock scripts/build-wasm.sh -newer pkg/ga_orient_bg.wasm -print -quit)" ]; then
  bash scripts/build-wasm.sh
fi
node --test tests/page/page.test.mjs

echo; echo "== bad-input corpus and JS-boundary validation through the wasm build in Node (tests/node)"
if [ ! -f pkg/ga_orient_bg.wasm ] || [ -n "$(find src Cargo.toml Cargo.lock scripts/build-wasm.sh -newer pkg/ga_orient_bg.wasm -print -quit)" ]; then
  bash scripts/build-wasm.sh
fi
node tests/node/bad_inputs.mjs

echo; echo "== the JS example (examples/estimate.mjs) on a bundled real pair"
node examples/estimate.mjs samples/real_20231102150041.jpg samples/real_20231102150047.jpg
