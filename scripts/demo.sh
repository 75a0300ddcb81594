#!/usr/bin/env bash
# The main job: install what is missing, build the WebAssembly package (pkg/) and serve the demo page
# (index.html + www/) on 127.0.0.1, printing its URL. PORT=8000 by default; a free one is picked if it is taken.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
bash scripts/build-wasm.sh

exec node scripts/static-server.mjs "${PORT:-8000}"
