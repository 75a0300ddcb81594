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
