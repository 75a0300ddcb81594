#!/usr/bin/env bash
# The paper's Fig. 3 protocol on the shared cases: the six induced angles (320, 150, 330, 190, 320, 50) for the
# adjustable spanner, pliers and screwdriver, estimated in paper and robust modes. Prints a Markdown table.
# Usage: bash scripts/fig3.sh [SEED]   (needs ../shared/data beside the checkout)
set -euo pipefail
cd "$(dirname "$0")/.."
seed=${1:-0}
data=../shared/data/cases
cargo build --release --quiet
bin=target/release/ga-orient
echo "| object | induced (CCW°) | paper GA | error | robust GA | error |"
echo "|---|---:|---:|---:|---:|---:|"
for tool in spanner_adjustable pliers screwdriver; do
  for n in 011 012 013 014 015 016; do
    row=$(grep "^tool_${tool}_100_${n}," "$data/cases.csv")
    ref=$data/$(echo "$row" | cut -d, -f2); test=$data/$(echo "$row" | cut -d, -f3)
    truth=$(echo "$row" | cut -d, -f4)
    p=$($bin estimate "$ref" "$test" --mode paper --seed "$seed")
    r=$($bin estimate "$ref" "$test" --mode robust --seed "$seed")
    err() { python3 -c "d=($1-$2)%360; print(f'{min(d,360-d):.2f}')"; }
    printf '| %s | %.0f | %.0f | %s | %.3f | %s |\n' "${tool//_/ }" "$truth" "$p" "$(err "$p" "$truth")" "$r" "$(err "$r" "$truth")"
  done
done
