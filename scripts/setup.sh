#!/usr/bin/env bash
# Installs what ga-orient's build and tests need, skipping whatever is already present at the pinned version.
# Sources: only the Rust crate registry, npm and Debian (see ../shared/docs/toolchain.md).
set -euo pipefail
cd "$(dirname "$0")/.."

WASM_BINDGEN_VERSION=0.2.130

have() { command -v "$1" >/dev/null 2>&1; }
step() { printf '\n== %s\n' "$*"; }

step "Rust components"
rustup component list --installed 2>/dev/null | grep -q '^rustfmt' || rustup component add rustfmt
rustup component list --installed 2>/dev/null | grep -q '^clippy' || rustup component add clippy
rustup target list --installed | grep -q '^wasm32-unknown-unknown$' || rustup target add wasm32-unknown-unknown

step "wasm-bindgen CLI $WASM_BINDGEN_VERSION"
if have wasm-bindgen && wasm-bindgen --version | grep -q "$WASM_BINDGEN_VERSION"; then
  echo "present: $(wasm-bindgen --version)"
else
  # Not --locked: its lockfile pins a webpki-roots the registry lacks. No TLS needed, so no default features.
  cargo install wasm-bindgen-cli --version "$WASM_BINDGEN_VERSION" --no-default-features
fi

step "Chromium and ChromeDriver (Debian)"
if have chromium && have chromedriver; then
  echo "present: $(chromium --version 2>/dev/null | head -n1)"
else
  export DEBIAN_FRONTEND=noninteractive
  apt-get update
  apt-get install -y --no-install-recommends chromium chromium-driver
fi

step "npm packages"
if [ -f package.json ]; then
  # The tools are checked by name: a node_modules from before they were added lacks them.
  if [ ! -d node_modules ] || [ package.json -nt node_modules ] || [ ! -x node_modules/.bin/wasm-opt ] \
    || [ ! -x node_modules/.bin/esbuild ] || [ ! -x node_modules/.bin/tsc ] || [ ! -d node_modules/vite ] \
    || [ ! -d node_modules/webpack ]; then
    npm install --no-audit --no-fund
  else
    echo "present: node_modules"
  fi
fi
