#!/usr/bin/env bash
# Runs each cargo-fuzz target (fuzz/fuzz_targets/) for SECONDS (default 60) one after the other, in one process
# each (the machine is shared), and prints the executions and time of each run. Not part of scripts/test.sh.
#
#   bash scripts/fuzz.sh [SECONDS] [TARGET…]
#
# Crashes land in fuzz/artifacts/TARGET/; keep any as a regression input in tests/fixtures/fuzz/ (see
# tests/bad_inputs.rs). The growing corpora stay in fuzz/corpus/ (git-ignored).
set -euo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(decode_estimate estimate_rgba)

rustup toolchain list | grep -q nightly || rustup toolchain install nightly --profile minimal
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz

# Seeds for the decoder: the bundled samples and the bad-input corpus (files under 64 KiB).
seeds=fuzz/seeds/decode_estimate
mkdir -p "$seeds"
find samples tests/fixtures/bad tests/fixtures/fuzz -maxdepth 1 -type f -size -64k \
  \( -name '*.png' -o -name '*.jpg' -o -name '*.bmp' \) -exec cp -n {} "$seeds"/ \; 2>/dev/null || true

for t in "${targets[@]}"; do
  mkdir -p "fuzz/corpus/$t" "fuzz/artifacts/$t"
  extra=()
  [ -d "fuzz/seeds/$t" ] && extra=("fuzz/seeds/$t")
  log="fuzz/artifacts/$t/last-run.log"
  echo "== cargo fuzz run $t for ${seconds}s"
  start=$(date +%s)
  status=0
  cargo +nightly fuzz run "$t" "fuzz/corpus/$t" "${extra[@]}" -- \
    -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=30 \
    -print_final_stats=1 >"$log" 2>&1 || status=$?
  end=$(date +%s)
  runs=$(grep -oE 'Done [0-9]+ runs' "$log" | tail -1 | grep -oE '[0-9]+' || echo '?')
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo "$runs")
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 || true)
  echo "$t: ${execs} executions in $((end - start)) s (${cov:-cov: ?}), corpus $(ls "fuzz/corpus/$t" | wc -l) inputs"
  if [ "$status" -ne 0 ]; then
    echo "$t: FAILED (status $status) — see $log; crash inputs:"
    ls "fuzz/artifacts/$t" | grep -v last-run.log || true
    exit "$status"
  fi
done
