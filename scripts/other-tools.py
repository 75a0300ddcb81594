#!/usr/bin/env python3
"""Real pairs of tool types the shared real cases do not hold (hammers, screwdrivers, gas wrenches, pliers, ...):
a check that the real-frame method is general, made with the protocol of ../shared/data/real/SOURCE.md.

    python3 scripts/other-tools.py ROKEY_GIT_DIR OUT_DIR
    ga-orient eval OUT_DIR/cases.csv --seed 0

ROKEY_GIT_DIR is a clone of github:congtongc/Rokey (CC BY 4.0 frames of one fixed camera over a workbench, a
Roboflow export of "tools-segmentation-2" v4 by Reshetnev University); needs numpy and opencv-python-headless.

- The 2023-11-02 frames that hold exactly one tool, of a class other than ratchet and adjustable spanner.
- The export made three versions of each frame, each flipped horizontally and/or vertically at random: the version
  and flip that best match the fixed camera's bench (samples/real_20231102150041.jpg, unflipped) are kept, with the
  polygon flipped the same way; the frame is stretched back from 640 x 480 to 853 x 480.
- Truth: the reference polygon's mask turned about its centroid onto the test's (best IoU, to 0.05 deg); pairs of
  one class whose masks register at IoU >= 0.80 are kept. Some pairs are two instances of one shape (another
  colour or make): docs/ACCURACY.md names them.
- Variants as the shared cases: `frame`, `roi` (rows 110..480) and `crop` (260 x 260 about the polygon's centroid).
"""
import csv
import itertools
import os
import re
import subprocess
import sys

import cv2
import numpy as np

COMMIT = "7ca2b02bd970e2c9a3d491f8de34b2c5d6db1699"
FOLDER = "Calibration&Yolo_v11/Ultralytics/tools_data1"
NAMES = ["Adjustable spanner", "Backsaw", "Calipers", "Cutting pliers", "Drill", "Gas wrench", "Gun", "Hammer",
         "Hand", "Handsaw", "Needle-nose pliers", "Pliers", "Ratchet", "Screwdriver", "Tape measure",
         "Utility knife", "Wrench"]
SEEN = {"Ratchet", "Adjustable spanner"}
W, H = 853, 480
MIN_IOU = 0.80
FLIPS = [(None, "none"), (1, "h"), (0, "v"), (-1, "hv")]


def git(repo, *args, text=False):
    return subprocess.run(["git", "-C", repo, *args], capture_output=True, check=True, text=text).stdout


def normalised_gray(img):
    g = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float32)
    return (g - g.mean()) / g.std()


def main(repo, out):
    here = os.path.dirname(os.path.abspath(__file__))
    anchor = cv2.imread(os.path.join(here, "..", "samples", "real_20231102150041.jpg"))
    anchor = normalised_gray(cv2.resize(anchor, (640, 480), interpolation=cv2.INTER_AREA))
    files = git(repo, "ls-tree", "-r", "--name-only", COMMIT, FOLDER, text=True).splitlines()
    labels = {}
    for f in files:
        m = re.search(r"/labels/(20231102\d+)_jpg", f)
        if m:
            labels.setdefault(m.group(1), []).append(f)
    items = {}
    for ts, versions in sorted(labels.items()):
        objects = [line.split() for line in git(repo, "show", f"{COMMIT}:{versions[0]}", text=True).splitlines()]
        objects = [o for o in objects if len(o) >= 7]
        if len(objects) != 1 or NAMES[int(objects[0][0])] in SEEN:
            continue
        best = None
        for label in versions:
            image = label.replace("/labels/", "/images/").replace(".txt", ".jpg")
            img = cv2.imdecode(np.frombuffer(git(repo, "show", f"{COMMIT}:{image}"), np.uint8), cv2.IMREAD_COLOR)
            g = normalised_gray(img)
            for code, name in FLIPS:
                d = float(np.median(np.abs((g if code is None else cv2.flip(g, code)) - anchor)))
                if best is None or d < best[0]:
                    best = (d, code, img, label)
        _, code, img, label = best
        obj = [line.split() for line in git(repo, "show", f"{COMMIT}:{label}", text=True).splitlines()][0]
        p = np.array([float(v) for v in obj[1:]]).reshape(-1, 2)
        if code is not None:
            img = cv2.flip(img, code)
            if code in (1, -1):
                p[:, 0] = 1 - p[:, 0]
            if code in (0, -1):
                p[:, 1] = 1 - p[:, 1]
        img = cv2.resize(img, (W, H), interpolation=cv2.INTER_CUBIC)
        mask = np.zeros((H, W), np.uint8)
        cv2.fillPoly(mask, [np.round(p * [W, H] * 8).astype(np.int32)], 1, shift=3)
        items[ts] = (NAMES[int(obj[0])], img, mask)
    for v in ("frame", "roi", "crop"):
        os.makedirs(os.path.join(out, v), exist_ok=True)
    rows = []
    for (ta, a), (tb, b) in itertools.combinations(sorted(items.items()), 2):
        if a[0] != b[0]:
            continue
        iou, angle = register(a[2], b[2])
        if iou < MIN_IOU:
            continue
        files = {v: [] for v in ("frame", "roi", "crop")}
        for ts, (_, img, mask) in ((ta, a), (tb, b)):
            ys, xs = np.nonzero(mask)
            cx, cy = int(round(xs.mean())), int(round(ys.mean()))
            x0, y0 = min(max(cx - 130, 0), W - 260), min(max(cy - 130, 0), H - 260)
            for v, part in (("frame", img), ("roi", img[110:H]), ("crop", img[y0:y0 + 260, x0:x0 + 260])):
                name = f"{v}/{ts}.jpg"
                cv2.imwrite(os.path.join(out, name), part, [cv2.IMWRITE_JPEG_QUALITY, 92])
                files[v].append(name)
        for v in ("frame", "roi", "crop"):
            rows.append([f"other_{v}_{ta}_{tb}", files[v][0], files[v][1], f"{angle:.2f}", v,
                         f"class={a[0]}; mask IoU={iou:.3f}", 1])
    with open(os.path.join(out, "cases.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case_id", "reference_file", "test_file", "true_angle_ccw_deg", "variant", "notes",
                    "symmetry_order"])
        w.writerows(rows)
    print(f"{len(rows)} cases ({len(rows) // 3} pairs) in {out}/cases.csv")


def register(ma, mb):
    """Best IoU of mask `ma` turned CCW (on screen) about its centroid onto `mb`'s centroid, and the angle."""
    ya, xa = np.nonzero(ma)
    yb, xb = np.nonzero(mb)
    ca, cb = (xa.mean(), ya.mean()), (xb.mean(), yb.mean())

    def iou(t):
        m = cv2.getRotationMatrix2D(ca, t, 1.0)
        m[0, 2] += cb[0] - ca[0]
        m[1, 2] += cb[1] - ca[1]
        r = cv2.warpAffine(ma.astype(np.float32), m, (W, H), flags=cv2.INTER_LINEAR) > 0.5
        return np.logical_and(r, mb > 0).sum() / np.logical_or(r, mb > 0).sum()

    best = max((iou(t), t) for t in range(0, 360, 2))
    for step in (1, 0.25, 0.05):
        best = max((iou(best[1] + k * step), best[1] + k * step) for k in range(-4, 5))
    return best[0], best[1] % 360


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
