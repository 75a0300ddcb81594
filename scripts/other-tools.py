#!/usr/bin/env python3
"""Real pairs and scenes of tool types the shared real cases do not hold (hammers, screwdrivers, gas-wrench pliers,
cutting pliers, ...): a check that the real-frame method is general, made with the protocol of
../shared/data/real/SOURCE.md.

    python3 scripts/other-tools.py ROKEY_GIT_DIR OUT_DIR
    ga-orient eval OUT_DIR/cases.csv --seed 0
    ga-orient eval-scenes OUT_DIR/scenes.csv --seed 0 --predictions P.csv
    python3 ../shared/data/scenes/score_scenes.py OUT_DIR/scenes.csv P.csv

ROKEY_GIT_DIR is a clone of github:congtongc/Rokey (CC BY 4.0 frames of one fixed camera over a workbench, a
Roboflow export of "tools-segmentation-2" v4 by Reshetnev University); needs numpy and opencv-python-headless.

- The 2023-11-02 frames. The export made three versions of each, each flipped horizontally and/or vertically at
  random: the version and flip that best match the fixed camera's bench (samples/real_20231102150041.jpg,
  unflipped) are kept, with the polygons flipped the same way; the frame is stretched back from 640 x 480 to
  853 x 480.
- Registration: a polygon's mask turned about its centroid onto another's (best IoU, to 0.05 deg); at IoU >= 0.80
  the two are the same shape and the turn is the truth. Some pairs are two instances of one shape (another colour
  or make): docs/ACCURACY.md names them.
- Pairs (`cases.csv`): frames holding one tool of a class other than ratchet and adjustable spanner, two of one
  class that register; variants `frame`, `roi` (rows 110..480) and `crop` (260 x 260 about the polygon's centroid).
- Scenes (`scenes.csv`, the columns of ../shared/data/scenes/scenes.csv): each such one-tool frame's crop is a
  reference; every frame with two tools or more holding an instance of its class that registers is a scene, those
  instances its targets, the class's other instances don't-care.
"""
import csv
import itertools
import json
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
FLIPS = [None, 1, 0, -1]


def git(repo, *args, text=False):
    return subprocess.run(["git", "-C", repo, *args], capture_output=True, check=True, text=text).stdout


def normalised_gray(img):
    g = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY).astype(np.float32)
    return (g - g.mean()) / g.std()


def load_frames(repo):
    """{timestamp: (853 x 480 image, [(class, polygon in pixels)])}, each frame unflipped."""
    here = os.path.dirname(os.path.abspath(__file__))
    anchor = cv2.imread(os.path.join(here, "..", "samples", "real_20231102150041.jpg"))
    anchor = normalised_gray(cv2.resize(anchor, (640, 480), interpolation=cv2.INTER_AREA))
    labels = {}
    for f in git(repo, "ls-tree", "-r", "--name-only", COMMIT, FOLDER, text=True).splitlines():
        m = re.search(r"/labels/(20231102\d+)_jpg", f)
        if m:
            labels.setdefault(m.group(1), []).append(f)
    frames = {}
    for ts, versions in sorted(labels.items()):
        best = None
        for label in versions:
            image = label.replace("/labels/", "/images/").replace(".txt", ".jpg")
            img = cv2.imdecode(np.frombuffer(git(repo, "show", f"{COMMIT}:{image}"), np.uint8), cv2.IMREAD_COLOR)
            g = normalised_gray(img)
            for code in FLIPS:
                d = float(np.median(np.abs((g if code is None else cv2.flip(g, code)) - anchor)))
                if best is None or d < best[0]:
                    best = (d, code, img, label)
        _, code, img, label = best
        objects = []
        for line in git(repo, "show", f"{COMMIT}:{label}", text=True).splitlines():
            v = line.split()
            if len(v) < 7:
                continue
            p = np.array([float(x) for x in v[1:]]).reshape(-1, 2)
            if code in (1, -1):
                p[:, 0] = 1 - p[:, 0]
            if code in (0, -1):
                p[:, 1] = 1 - p[:, 1]
            objects.append((NAMES[int(v[0])], p * [W, H]))
        if code is not None:
            img = cv2.flip(img, code)
        frames[ts] = (cv2.resize(img, (W, H), interpolation=cv2.INTER_CUBIC), objects)
    return frames


def mask_of(p, size, offset):
    m = np.zeros(size[::-1], np.uint8)
    cv2.fillPoly(m, [np.round((p + offset) * 8).astype(np.int32)], 1, shift=3)
    return m


def centroid(p):
    ys, xs = np.nonzero(mask_of(p, (W, H), (0, 0)))
    return xs.mean(), ys.mean()


def register(pa, pb):
    """Best IoU of polygon `pa`'s mask turned CCW (on screen) about its centroid onto `pb`'s, and the angle."""
    side = int(max(np.ptp(pa, axis=0).max(), np.ptp(pb, axis=0).max()) * 1.6) + 8
    ma = mask_of(pa, (side, side), side / 2 - pa.mean(axis=0)).astype(np.float32)
    mb = mask_of(pb, (side, side), side / 2 - pb.mean(axis=0)) > 0
    (ya, xa), (yb, xb) = np.nonzero(ma), np.nonzero(mb)
    ca, cb = (xa.mean(), ya.mean()), (xb.mean(), yb.mean())

    def iou(t):
        m = cv2.getRotationMatrix2D(ca, t, 1.0)
        m[0, 2] += cb[0] - ca[0]
        m[1, 2] += cb[1] - ca[1]
        r = cv2.warpAffine(ma, m, (side, side), flags=cv2.INTER_LINEAR) > 0.5
        return np.logical_and(r, mb).sum() / np.logical_or(r, mb).sum()

    best = max((iou(t), t) for t in range(0, 360, 2))
    for step in (1, 0.25, 0.05):
        best = max((iou(best[1] + k * step), best[1] + k * step) for k in range(-4, 5))
    return best[0], best[1] % 360


def crop_about(img, p):
    cx, cy = centroid(p)
    x0, y0 = min(max(int(round(cx)) - 130, 0), W - 260), min(max(int(round(cy)) - 130, 0), H - 260)
    return img[y0:y0 + 260, x0:x0 + 260]


def write(out, name, img):
    path = os.path.join(out, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if not os.path.exists(path):
        cv2.imwrite(path, img, [cv2.IMWRITE_JPEG_QUALITY, 92])
    return name


def pairs(frames, singles, out):
    rows = []
    for ta, tb in itertools.combinations(singles, 2):
        (ia, [(ca, pa)]), (ib, [(cb, pb)]) = frames[ta], frames[tb]
        if ca != cb:
            continue
        iou, angle = register(pa, pb)
        if iou < MIN_IOU:
            continue
        for v, cut in (("frame", lambda i, p: i), ("roi", lambda i, p: i[110:H]), ("crop", crop_about)):
            ra, rb = (write(out, f"{v}/{ts}.jpg", cut(i, p)) for ts, i, p in ((ta, ia, pa), (tb, ib, pb)))
            rows.append([f"other_{v}_{ta}_{tb}", ra, rb, f"{angle:.2f}", v, f"class={ca}; mask IoU={iou:.3f}", 1])
    with open(os.path.join(out, "cases.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case_id", "reference_file", "test_file", "true_angle_ccw_deg", "variant", "notes",
                    "symmetry_order"])
        w.writerows(rows)
    return len(rows) // 3


def scenes(frames, singles, out):
    # Each instance's place, length (its polygon's longest chord) and area, once for every reference.
    instances = {
        ts: [(c, p, {"x": round(x, 1), "y": round(y, 1),
                     "length": round(max(float(np.hypot(*(u - v))) for u, v in itertools.combinations(p, 2)), 1)},
              cv2.contourArea(p.astype(np.float32)))
             for c, p in objects for x, y in [centroid(p)]]
        for ts, (_, objects) in frames.items() if len(objects) >= 2
    }
    rows = []
    for rt in singles:
        image, [(cls, rp)] = frames[rt]
        area = cv2.contourArea(rp.astype(np.float32))
        ref = None
        for st, objects in instances.items():
            if st == rt:
                continue
            targets, dont_care = [], []
            for c, p, at, a in objects:
                if c != cls:
                    continue
                iou, angle = register(rp, p) if 0.75 < a / area < 1.33 else (0.0, 0.0)
                if iou >= MIN_IOU:
                    targets.append({"angle_ccw_deg": round(angle, 2), **at})
                else:
                    dont_care.append(at)
            if targets:
                ref = ref or write(out, f"refs/{rt}.jpg", crop_about(image, rp))
                rows.append([f"scene_{rt}_{st}", ref, write(out, f"scenes/{st}.jpg", frames[st][0]),
                             json.dumps(targets), json.dumps(dont_care), len(objects), cls])
    with open(os.path.join(out, "scenes.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case_id", "reference_file", "scene_file", "targets", "dont_care", "n_objects", "class"])
        w.writerows(rows)
    return len(rows), sum(len(json.loads(r[3])) for r in rows)


def main(repo, out):
    frames = load_frames(repo)
    singles = [ts for ts, (_, o) in frames.items() if len(o) == 1 and o[0][0] not in SEEN]
    n_pairs = pairs(frames, singles, out)
    n_scenes, n_targets = scenes(frames, singles, out)
    print(f"{n_pairs} pairs in {out}/cases.csv; {n_scenes} scenes, {n_targets} targets in {out}/scenes.csv")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
