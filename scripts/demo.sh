#!/usr/bin/env bash
# The main job: install what is missing, build the WebAssembly package (pkg/) and serve the demo page
# (index.html + www/) on 127.0.0.1, printing its URL. PORT=8000 by default; a free one is picked if it is taken.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
bash scripts/build-wasm.sh

port="${PORT:-8000}"
if ! python3 -c "import socket,sys; s=socket.socket(); s.bind(('127.0.0.1', int(sys.argv[1])))" "$port" 2>/dev/null; then
  port=$(python3 -c "import socket; s=socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
fi

printf '\n== ga-orient demo page: http://127.0.0.1:%s/  (Ctrl-C stops the server)\n\n' "$port"
exec python3 -m http.server --bind 127.0.0.1 "$port"
