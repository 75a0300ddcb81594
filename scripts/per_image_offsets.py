#!/usr/bin/env python3
"""Per-image offsets of real-pair errors (README, "Real camera frames").

    ga-orient eval ../shared/data/real/cases.csv --predictions /tmp/pred.csv
    python3 scripts/per_image_offsets.py ../shared/data/real/cases.csv /tmp/pred.csv

Fits error(A->B) ~ b_B - b_A (least squares, offsets summing to zero) to the signed errors within 5 degrees of each
variant and prints the offsets and the residuals: small residuals with large offsets mean the errors belong to
images (how each image's object is outlined), not to pairs.
"""
import csv
import statistics
import sys
from collections import defaultdict


def signed(pred, truth):
    d = (pred - truth) % 360.0
    return d - 360.0 if d > 180.0 else d


def main(cases_csv, predictions_csv):
    cases = list(csv.DictReader(open(cases_csv)))
    pred = {r["case_id"]: float(r["angle_deg"]) for r in csv.DictReader(open(predictions_csv))}
    name = lambda path: path.rsplit("/", 1)[-1].rsplit(".", 1)[0]
    for variant in sorted({c["variant"] for c in cases}):
        pairs = []
        for c in cases:
            if c["variant"] == variant and c["case_id"] in pred:
                d = signed(pred[c["case_id"]], float(c["true_angle_ccw_deg"]))
                if abs(d) <= 5.0:
                    pairs.append((name(c["reference_file"]), name(c["test_file"]), d))
        images = sorted({x for a, b, _ in pairs for x in (a, b)})
        offset = {m: 0.0 for m in images}
        # Gauss-Seidel on the normal equations (the graph Laplacian); then centre the offsets.
        for _ in range(2000):
            for m in images:
                terms = [offset[a] + d for a, b, d in pairs if b == m] + [offset[b] - d for a, b, d in pairs if a == m]
                offset[m] = sum(terms) / len(terms)
            mean = sum(offset.values()) / len(offset)
            offset = {m: v - mean for m, v in offset.items()}
        residual = [abs(d - (offset[b] - offset[a])) for a, b, d in pairs]
        print(f"{variant}: {len(pairs)} pairs within 5 deg; |error| median {statistics.median(abs(d) for *_, d in pairs):.2f}, "
              f"residual after per-image offsets: median {statistics.median(residual):.2f}, max {max(residual):.2f}")
        print("  offsets: " + ", ".join(f"{m[-4:]} {v:+.2f}" for m, v in offset.items()))


if __name__ == "__main__":
    main(*sys.argv[1:3])
