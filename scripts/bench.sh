#!/usr/bin/env bash
# Reproduces the figures in BENCHMARKS.md (issue 6): the native criterion benchmarks, wasm vs native, a prepared
# reference in Node, ga-orient (wasm) vs OpenCV.js in Node, and the scalar (no simd128) build. Not part of
# scripts/test.sh. Takes ~10–20 min on 2 cores.
#   bash scripts/bench.sh                 # everything
#   EVERY=8 bash scripts/bench.sh         # a sparser case subset for the Node comparison (default every 4th case)
#   SKIP_NATIVE=1 / SKIP_SIMD=1 / SKIP_WASM_SPEED=1 bash scripts/bench.sh
# Writes target/bench/{criterion.txt,prepared.txt,vs-opencv.txt,vs-opencv.json,wasm-speed.txt}; prints the tables.
# Timings are only as good as the machine is idle: the load average is printed before and after each part.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/bench
mkdir -p "$out"
load() { echo "load average: $(cut -d' ' -f1-3 /proc/loadavg) ($1)"; }

echo "== machine"
lscpu | grep -E '^(Model name|CPU\(s\)|Thread|Core)' || true
echo "rustc: $(rustc --version)   node: $(node --version)"
load start

# The wasm packages are built into target/bench/ (not pkg/, which other scripts own and may rebuild meanwhile).
echo "== building wasm (default) → $out/pkg"
OUT=$out/pkg CARGO_TARGET_DIR=target/bench-wasm bash scripts/build-wasm.sh
simd_args=()
if [ -z "${SKIP_SIMD:-}" ]; then
  # The shipped build has simd128 (.cargo/config.toml); this is the scalar one, for comparison.
  echo "== building wasm (scalar, -simd128) → $out/pkg-simd"
  OUT=$out/pkg-simd CARGO_TARGET_DIR=target/bench-wasm-simd RUSTFLAGS="-C target-feature=-simd128" \
    bash scripts/build-wasm.sh
  simd_args=(--simd "$out/pkg-simd" --simd-label scalar)
fi
(cd bench && { [ -d node_modules/@techstark/opencv-js ] || npm ci --no-audit --no-fund; })

if [ -z "${SKIP_NATIVE:-}" ]; then
  echo "== native criterion benchmarks (short runs: warm-up 1 s, measurement 3 s, 20 samples)"
  load before
  cargo bench --bench orientation -- --warm-up-time 1 --measurement-time 3 --sample-size 20 \
    >"$out/criterion.txt"
  # The criterion estimates as a table (median of the [low median high] interval), then the 50-case table.
  python3 - "$out/criterion.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
print("| benchmark | time (criterion [low, estimate, high]) |\n|---|---|")
for m in re.finditer(r"^(\S+/\S+)\s*\n?\s*time:\s*\[([^\]]+)\]", text, re.M):
    print(f"| {m.group(1)} | {m.group(2)} |")
tail = text.split("per-case ms per estimate", 1)
if len(tail) == 2:
    print("\nper-case ms per estimate" + tail[1].rstrip())
PY
  load after
fi

if [ -z "${SKIP_WASM_SPEED:-}" ]; then
  echo "== wasm vs native per estimate (bench/wasm-speed.mjs, 50 cases, robust and exhaustive)"
  cargo build --quiet --release
  for mode in robust exhaustive; do
    node bench/wasm-speed.mjs --cases 50 --mode "$mode" --pkg "$out/pkg" --no-chromium | tail -n 1
  done | tee "$out/wasm-speed.txt"
  load after
fi

echo "== a prepared Reference against the one-shot estimate() in Node (bench/prepared.mjs)"
load before
node bench/prepared.mjs --pkg "$out/pkg" | tee "$out/prepared.txt"
load after

echo "== ga-orient (wasm) vs OpenCV.js (bench/vs-opencv.mjs, every ${EVERY:-4}th case)"
load before
node bench/vs-opencv.mjs --every "${EVERY:-4}" --pkg "$out/pkg" "${simd_args[@]}" --json "$out/vs-opencv.json" \
  | tee "$out/vs-opencv.txt"
load after
