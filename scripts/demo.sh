#!/usr/bin/env bash
# The main job: estimate the orientation of every bundled sample test image against its reference and print a
# Fig. 3-style table (induced vs estimated).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/ga-orient
printf '%-22s %9s %10s %10s\n' sample induced robust paper
for t in samples/*_rot*.png; do
  name=$(basename "$t" .png); ref="samples/${name%_rot*}.png"; induced=${name##*_rot}
  printf '%-22s %9s %10s %10s\n' "${name%_rot*}" "$induced" "$($bin estimate "$ref" "$t")" "$($bin estimate "$ref" "$t" --mode paper)"
done
