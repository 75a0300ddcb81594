// ga-orient (WebAssembly) against OpenCV.js (@techstark/opencv-js 4.12.0-release.1) in one Node process, on the
// shared cases, the contenders alternating case by case (issue 6).
//   (cd bench && npm ci) && node bench/vs-opencv.mjs [--every K] [--seed S] [--pkg DIR] [--simd DIR]
//                                                   [--csv PATH] [--init-reps N] [--json OUT.json]
// --every K: every K-th scored case of cases.csv (default 4: ~515 cases, every object and variant represented;
//   the OpenCV.js exhaustive search costs ~70 ms per 100-px case and ~1 s per 400-px one). --every 1 = all.
// --simd DIR: also time a second ga-orient package on the same cases, labelled by --simd-label (default "simd128";
//   bench.sh passes the scalar build, labelled "scalar").
// Decoding is excluded on both sides: every image is decoded once (ga-orient's decodeImage) before the timing.
//
// What is compared, on the same RGBA pixels:
// - threshold: OpenCV.js matFromImageData + cvtColor(RGBA→GRAY) + threshold(THRESH_BINARY + THRESH_OTSU), against
//   ga-orient binarize(img) — the paper's thresholding step alone (§III.A): three per-channel Otsu levels, polarity
//   from the border and the binary image they make, copied out to JS (OpenCV's stays in its heap). Also timed:
//   OpenCV.js per-channel Otsu (split + three thresholds, no polarity or OR: less than binarize does) and ga-orient
//   threshold(img, { workingSize: 0 }), which adds the clean-up (largest components, hole filling, soft band) and
//   an edge map.
// - orientation: OpenCV.js moments (Otsu on grey, polarity from the border, largest component by
//   connectedComponentsWithStats, cv.moments → principal axis + third-moment sign) and OpenCV.js exhaustive IoU
//   search (the same mask; warpAffine of the reference mask about its centroid onto the test centroid, scaled by
//   the square root of the area ratio; 2° grid → 0.25° around the best → parabola fit: 197 warps), against
//   ga-orient estimate() in robust, paper, exhaustive and moments modes (workingSize 400 on the 400-px cases).
// Errors are circular, modulo 360/symmetry_order (like ../shared/data/score.py); symmetry_order 0 rows are skipped.
import { execFileSync, spawnSync } from "node:child_process";
import { existsSync, readFileSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { cpus, loadavg } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import { angleDiff } from "../tests/support/angles.mjs";
import { readCases } from "./cases.mjs";

const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, "..");
const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const EVERY = Math.max(1, Number(arg("every", 4)));
const seed = Number(arg("seed", 0));
const pkg = resolve(arg("pkg", join(repo, "pkg")));
const simdPkg = arg("simd", null) && resolve(arg("simd"));
const simdLabel = arg("simd-label", "simd128");
const csvPath = resolve(arg("csv", join(repo, "../shared/data/cases/cases.csv")));
const INIT_REPS = Number(arg("init-reps", 3));
const jsonOut = arg("json", null);
const require = createRequire(import.meta.url);
const cvPath = require.resolve("@techstark/opencv-js");
const cvVersion = JSON.parse(readFileSync(join(dirname(cvPath), "..", "package.json"), "utf8")).version;
for (const [p, how] of [[join(pkg, "node.js"), "bash scripts/build-wasm.sh"], [csvPath, "../shared/data beside the checkout"]]) {
  if (!existsSync(p)) {
    console.error(`missing ${p} (${how})`);
    process.exit(2);
  }
}

const all = readCases(csvPath);
const scored = all.filter((c) => c.symmetry_order !== "0");
const cases = scored.filter((_, i) => i % EVERY === 0);
const base = dirname(csvPath);
const abs = (p) => resolve(base, p);
const isLarge = (c) => c.variant === "large";

// ---------- OpenCV.js: the module export is a thenable that resolves to itself, so never `await` it ----------
function loadOpenCv() {
  return new Promise((resolveCv) => {
    const m = require(cvPath);
    if (m instanceof Promise) m.then((cv) => resolveCv({ cv }));
    else if (m.Mat && m.calledRun) resolveCv({ cv: m });
    else m.onRuntimeInitialized = () => resolveCv({ cv: m });
  }); // resolves to a box: returning the module itself from a promise chain would adopt its `then` and hang
}

const tImportCv = performance.now();
const { cv } = await loadOpenCv();
const cvInitInProcessMs = performance.now() - tImportCv;
const tImportOurs = performance.now();
const ours = await import(pathToFileURL(join(pkg, "node.js")).href);
const oursInitInProcessMs = performance.now() - tImportOurs;
const oursSimd = simdPkg ? await import(pathToFileURL(join(simdPkg, "node.js")).href) : null;

// Decoded once, outside every timed region.
const images = new Map();
const load = (p) => {
  if (!images.has(p)) images.set(p, ours.decodeImage(readFileSync(abs(p))));
  return images.get(p);
};

// ---------- OpenCV.js contenders ----------
function cvOtsu(img) {
  const src = cv.matFromImageData(img);
  const gray = new cv.Mat();
  const dst = new cv.Mat();
  cv.cvtColor(src, gray, cv.COLOR_RGBA2GRAY);
  const level = cv.threshold(gray, dst, 0, 255, cv.THRESH_BINARY + cv.THRESH_OTSU);
  src.delete();
  gray.delete();
  dst.delete();
  return level;
}

function cvOtsuPerChannel(img) {
  const src = cv.matFromImageData(img);
  const planes = new cv.MatVector();
  cv.split(src, planes);
  const dst = new cv.Mat();
  const levels = [0, 1, 2].map((c) => {
    const p = planes.get(c);
    const level = cv.threshold(p, dst, 0, 255, cv.THRESH_BINARY + cv.THRESH_OTSU);
    p.delete();
    return level;
  });
  src.delete();
  planes.delete();
  dst.delete();
  return levels[0];
}

/** Otsu on grey, polarity from the border, largest 8-connected component: { mask (Mat CV_8U, caller deletes), area, cx, cy }. */
function cvSegment(img) {
  const src = cv.matFromImageData(img);
  const gray = new cv.Mat();
  const bin = new cv.Mat();
  cv.cvtColor(src, gray, cv.COLOR_RGBA2GRAY);
  cv.threshold(gray, bin, 0, 255, cv.THRESH_BINARY + cv.THRESH_OTSU);
  // Polarity: the border is background; if most border pixels are set, the object is the dark side.
  const { rows: h, cols: w } = bin;
  const d = bin.data;
  let on = 0;
  for (let x = 0; x < w; x++) on += (d[x] > 0) + (d[(h - 1) * w + x] > 0);
  for (let y = 1; y < h - 1; y++) on += (d[y * w] > 0) + (d[y * w + w - 1] > 0);
  if (on > w + h - 2) cv.bitwise_not(bin, bin);
  const labels = new cv.Mat();
  const stats = new cv.Mat();
  const centroids = new cv.Mat();
  const n = cv.connectedComponentsWithStats(bin, labels, stats, centroids, 8, cv.CV_32S);
  let best = 0;
  let area = 0;
  for (let i = 1; i < n; i++) {
    const a = stats.intAt(i, cv.CC_STAT_AREA);
    if (a > area) (area = a), (best = i);
  }
  const cx = best ? centroids.doubleAt(best, 0) : w / 2;
  const cy = best ? centroids.doubleAt(best, 1) : h / 2;
  const mask = cv.Mat.zeros(h, w, cv.CV_8U);
  const l = labels.data32S;
  const m = mask.data;
  for (let i = 0; i < l.length; i++) if (l[i] === best && best) m[i] = 255;
  for (const x of [src, gray, bin, labels, stats, centroids]) x.delete();
  return { mask, area, cx, cy };
}

/** Principal-axis direction (radians, image coordinates, y down) with the third-moment sign along it. */
function axisAngle(mask) {
  const mo = cv.moments(mask, true);
  const theta = 0.5 * Math.atan2(2 * mo.mu11, mo.mu20 - mo.mu02);
  const c = Math.cos(theta);
  const s = Math.sin(theta);
  const skew = c * c * c * mo.mu30 + 3 * c * c * s * mo.mu21 + 3 * c * s * s * mo.mu12 + s * s * s * mo.mu03;
  return skew < 0 ? theta + Math.PI : theta;
}

const deg = (r) => (r * 180) / Math.PI;
const wrap360 = (a) => ((a % 360) + 360) % 360;

function cvMoments(refImg, testImg) {
  const r = cvSegment(refImg);
  const t = cvSegment(testImg);
  // A CCW-on-screen rotation by α turns an image-coordinate direction θ into θ − α.
  const angle = wrap360(deg(axisAngle(r.mask) - axisAngle(t.mask)));
  r.mask.delete();
  t.mask.delete();
  return angle;
}

function cvExhaustive(refImg, testImg) {
  const r = cvSegment(refImg);
  const t = cvSegment(testImg);
  const scale = Math.sqrt(t.area / Math.max(1, r.area));
  const warped = new cv.Mat();
  const inter = new cv.Mat();
  const dsize = new cv.Size(t.mask.cols, t.mask.rows);
  const center = new cv.Point(r.cx, r.cy);
  const iou = (a) => {
    // getRotationMatrix2D: positive angle = counter-clockwise on screen; then move the centroid onto the test's.
    const M = cv.getRotationMatrix2D(center, a, scale);
    M.data64F[2] += t.cx - r.cx;
    M.data64F[5] += t.cy - r.cy;
    cv.warpAffine(r.mask, warped, M, dsize, cv.INTER_LINEAR, cv.BORDER_CONSTANT, new cv.Scalar());
    M.delete();
    cv.threshold(warped, warped, 127, 255, cv.THRESH_BINARY);
    cv.bitwise_and(warped, t.mask, inter);
    const i = cv.countNonZero(inter);
    const u = cv.countNonZero(warped) + t.area - i;
    return u > 0 ? i / u : 0;
  };
  let bestA = 0;
  let bestS = -1;
  for (let a = 0; a < 360; a += 2) {
    const s = iou(a);
    if (s > bestS) (bestS = s), (bestA = a);
  }
  const fine = [];
  for (let k = -8; k <= 8; k++) fine.push([bestA + k * 0.25, k === 0 ? bestS : iou(bestA + k * 0.25)]);
  let j = 0;
  for (let k = 1; k < fine.length; k++) if (fine[k][1] > fine[j][1]) j = k;
  let angle = fine[j][0];
  if (j > 0 && j < fine.length - 1) {
    const [y0, y1, y2] = [fine[j - 1][1], fine[j][1], fine[j + 1][1]];
    const den = y0 - 2 * y1 + y2;
    if (den < 0) angle += (0.25 * 0.5 * (y0 - y2)) / den;
  }
  for (const x of [warped, inter, r.mask, t.mask]) x.delete();
  return wrap360(angle);
}

// ---------- ga-orient contenders ----------
const oursEstimate = (api, mode) => (refImg, testImg, c) =>
  api.estimate(refImg, testImg, { mode, seed, workingSize: isLarge(c) ? 400 : 100 }).angleDeg;
const oursThreshold = (img) => ours.threshold(img, { workingSize: 0 }).levels[0];
const oursBinarize = (img) => ours.binarize(img).levels[0];

const contenders = [
  ["ga-orient robust", oursEstimate(ours, "robust")],
  ["ga-orient paper", oursEstimate(ours, "paper")],
  ["ga-orient exhaustive", oursEstimate(ours, "exhaustive")],
  ["ga-orient moments", oursEstimate(ours, "moments")],
  ["OpenCV.js moments", cvMoments],
  ["OpenCV.js exhaustive IoU", cvExhaustive],
];
if (oursSimd) {
  contenders.push([`ga-orient robust (${simdLabel})`, oursEstimate(oursSimd, "robust")]);
  contenders.push([`ga-orient exhaustive (${simdLabel})`, oursEstimate(oursSimd, "exhaustive")]);
}
const thresholders = [
  ["ga-orient binarize()", oursBinarize],
  ["OpenCV.js Otsu", cvOtsu],
  ["ga-orient threshold()", oursThreshold],
  ["OpenCV.js per-channel Otsu", cvOtsuPerChannel],
];

// The error of a prediction on an object of k-fold symmetry: the smallest turn modulo 360 / k.
const circErr = (pred, truth, order) => angleDiff(pred, truth, 360 / order);

// Warm-up (JIT tier-up, wasm memory growth) on the first cases, untimed.
for (const c of cases.slice(0, 3)) {
  const [r, t] = [load(c.reference_file), load(c.test_file)];
  for (const [, f] of contenders) f(r, t, c);
  for (const [, f] of thresholders) f(t);
}

// ---------- the run: per case, every contender once, the starting contender rotating case by case ----------
const res = Object.fromEntries(contenders.map(([n]) => [n, []]));
const thr = Object.fromEntries(thresholders.map(([n]) => [n, []]));
const THR_REPS = 5;
const t0 = performance.now();
const loadStart = loadavg()[0];
cases.forEach((c, ci) => {
  const [r, t] = [load(c.reference_file), load(c.test_file)];
  const truth = Number(c.true_angle_ccw_deg);
  const order = Number(c.symmetry_order);
  for (let k = 0; k < contenders.length; k++) {
    const [name, f] = contenders[(ci + k) % contenders.length];
    const s = performance.now();
    let angle;
    try {
      angle = f(r, t, c);
    } catch (e) {
      angle = NaN;
      console.error(`${c.case_id}: ${name} failed: ${e.message ?? e}`);
    }
    const ms = performance.now() - s;
    const err = Number.isFinite(angle) ? circErr(angle, truth, order) : 180 / order;
    res[name].push({ id: c.case_id, variant: c.variant, large: isLarge(c), ms, err });
  }
  // Threshold of the same RGBA test image: median of THR_REPS alternating calls.
  const times = thresholders.map(() => []);
  for (let rep = 0; rep < THR_REPS; rep++) {
    for (let k = 0; k < thresholders.length; k++) {
      const j = (rep + k) % thresholders.length;
      const s = performance.now();
      thresholders[j][1](t);
      times[j].push(performance.now() - s);
    }
  }
  thresholders.forEach(([n], j) => thr[n].push({ large: isLarge(c), pixels: t.width * t.height, ms: median(times[j]) }));
  if ((ci + 1) % 50 === 0) process.stderr.write(`  ${ci + 1}/${cases.length} cases, ${((performance.now() - t0) / 1000).toFixed(0)} s\n`);
});
const loadEnd = loadavg()[0];

function median(xs) {
  const v = [...xs].sort((a, b) => a - b);
  const n = v.length;
  return n === 0 ? NaN : n % 2 ? v[(n - 1) / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
function pct(xs, p) {
  const v = [...xs].sort((a, b) => a - b);
  if (!v.length) return NaN;
  const x = (p / 100) * (v.length - 1);
  const lo = Math.floor(x);
  return v[lo] + (v[Math.min(lo + 1, v.length - 1)] - v[lo]) * (x - lo);
}
function summary(list) {
  const e = list.map((x) => Math.round(x.err * 1e6) / 1e6);
  const small = list.filter((x) => !x.large).map((x) => x.ms);
  const big = list.filter((x) => x.large).map((x) => x.ms);
  return {
    n: e.length,
    mean: e.reduce((a, b) => a + b, 0) / e.length,
    p95: pct(e, 95),
    max: Math.max(...e),
    within1: e.filter((x) => x <= 1 + 1e-6).length / e.length,
    within5: e.filter((x) => x <= 5 + 1e-6).length / e.length,
    ms100: median(small),
    ms400: median(big),
  };
}
const S = Object.fromEntries(Object.entries(res).map(([n, l]) => [n, summary(l)]));
const byVariant = {};
for (const [n, l] of Object.entries(res)) {
  byVariant[n] = {};
  for (const v of [...new Set(l.map((x) => x.variant))]) byVariant[n][v] = summary(l.filter((x) => x.variant === v));
}
const T = Object.fromEntries(
  Object.entries(thr).map(([n, l]) => [
    n,
    { ms100: median(l.filter((x) => !x.large).map((x) => x.ms)), ms400: median(l.filter((x) => x.large).map((x) => x.ms)) },
  ]),
);

// ---------- module size and cold init (fresh node processes) ----------
const gzipSize = (buf) => execFileSync("gzip", ["-9", "-c"], { input: buf, maxBuffer: 1 << 28 }).length;
const wasmBuf = readFileSync(join(pkg, "ga_orient_bg.wasm"));
const cvBuf = readFileSync(cvPath);
const sizes = {
  ours_wasm: wasmBuf.length,
  ours_wasm_gzip: gzipSize(wasmBuf),
  ours_js_glue: readFileSync(join(pkg, "ga_orient.js")).length,
  opencv_js: cvBuf.length,
  opencv_js_gzip: gzipSize(cvBuf),
};
function coldInit(src, type) {
  const out = [];
  for (let i = 0; i < INIT_REPS; i++) {
    const r = spawnSync("node", type === "module" ? ["--input-type=module", "-e", src] : ["-e", src], { encoding: "utf8" });
    out.push(Number(r.stdout.trim()));
  }
  return median(out);
}
const oursCold = coldInit(
  `const t=performance.now();await import(${JSON.stringify(pathToFileURL(join(pkg, "node.js")).href)});console.log(performance.now()-t)`,
  "module",
);
const cvCold = coldInit(
  `const t=performance.now();const m=require(${JSON.stringify(cvPath)});const done=()=>console.log(performance.now()-t);` +
    `if(m instanceof Promise)m.then(done);else if(m.Mat&&m.calledRun)done();else m.onRuntimeInitialized=done;`,
  "commonjs",
);

// ---------- report ----------
const f2 = (x, d = 2) => (Number.isFinite(x) ? x.toFixed(d) : "–");
const pc = (x) => `${(100 * x).toFixed(1)} %`;
const nLarge = cases.filter(isLarge).length;
const lines = [];
lines.push(
  `vs-opencv: ${cases.length} scored cases (every ${EVERY}th of ${scored.length}; ${cases.length - nLarge} at 100 px, ${nLarge} at 400 px), ` +
    `seed ${seed}, ${cpus()[0]?.model ?? "?"} × ${cpus().length}, Node ${process.version}, opencv-js ${cvVersion}, ` +
    `load average ${loadStart.toFixed(2)} → ${loadEnd.toFixed(2)}, run ${((performance.now() - t0) / 1000).toFixed(0)} s`,
);
lines.push("");
lines.push("| contender | mean ° | p95 ° | max ° | ≤1° | ≤5° | median ms @100 px | median ms @400 px |");
lines.push("|---|---:|---:|---:|---:|---:|---:|---:|");
for (const [n, s] of Object.entries(S))
  lines.push(`| ${n} | ${f2(s.mean, 3)} | ${f2(s.p95, 3)} | ${f2(s.max, 2)} | ${pc(s.within1)} | ${pc(s.within5)} | ${f2(s.ms100, 3)} | ${f2(s.ms400, 2)} |`);
lines.push("");
const cvEx = S["OpenCV.js exhaustive IoU"];
const cvMo = S["OpenCV.js moments"];
lines.push("| ratio (time ours / theirs, median per estimate) | @100 px | @400 px |");
lines.push("|---|---:|---:|");
for (const n of Object.keys(S).filter((k) => k.startsWith("ga-orient")))
  for (const [theirs, ts] of [["OpenCV.js exhaustive IoU", cvEx], ["OpenCV.js moments", cvMo]])
    lines.push(`| ${n} / ${theirs} | ${f2(S[n].ms100 / ts.ms100, 4)} (${f2(ts.ms100 / S[n].ms100, 1)}× faster) | ${f2(S[n].ms400 / ts.ms400, 4)} (${f2(ts.ms400 / S[n].ms400, 1)}× faster) |`);
lines.push("");
lines.push("| threshold of the same RGBA test image (median of 5 per image, median over images) | ms @100² | ms @400² |");
lines.push("|---|---:|---:|");
for (const [n, t] of Object.entries(T)) lines.push(`| ${n} | ${f2(t.ms100, 4)} | ${f2(t.ms400, 4)} |`);
const tb = T["ga-orient binarize()"];
const tr = T["ga-orient threshold()"];
const tc = T["OpenCV.js Otsu"];
const tp = T["OpenCV.js per-channel Otsu"];
lines.push(`| ratio binarize() / OpenCV.js Otsu | ${f2(tb.ms100 / tc.ms100, 2)} | ${f2(tb.ms400 / tc.ms400, 2)} |`);
lines.push(`| ratio binarize() / OpenCV.js per-channel Otsu | ${f2(tb.ms100 / tp.ms100, 2)} | ${f2(tb.ms400 / tp.ms400, 2)} |`);
lines.push(`| ratio threshold() / OpenCV.js Otsu | ${f2(tr.ms100 / tc.ms100, 2)} | ${f2(tr.ms400 / tc.ms400, 2)} |`);
lines.push("");
lines.push("| module | raw bytes | gzip -9 bytes | cold init in a fresh node (median of " + INIT_REPS + ") |");
lines.push("|---|---:|---:|---:|");
lines.push(`| ga-orient ga_orient_bg.wasm | ${sizes.ours_wasm} | ${sizes.ours_wasm_gzip} | ${f2(oursCold, 1)} ms |`);
lines.push(`| OpenCV.js opencv.js (wasm inlined) | ${sizes.opencv_js} | ${sizes.opencv_js_gzip} | ${f2(cvCold, 1)} ms |`);
lines.push(`| ratio ours / OpenCV.js | ${f2(sizes.ours_wasm / sizes.opencv_js, 4)} | ${f2(sizes.ours_wasm_gzip / sizes.opencv_js_gzip, 4)} (1/${f2(sizes.opencv_js_gzip / sizes.ours_wasm_gzip, 0)}) | ${f2(oursCold / cvCold, 4)} |`);
lines.push("");
const rob = S["ga-orient robust"];
const targets = [
  [`robust @100 px ≥ 20× faster than OpenCV.js exhaustive (${f2(cvEx.ms100 / rob.ms100, 1)}×) with better accuracy (mean ${f2(rob.mean, 3)}° vs ${f2(cvEx.mean, 3)}°, max ${f2(rob.max)}° vs ${f2(cvEx.max)}°)`,
    cvEx.ms100 / rob.ms100 >= 20 && rob.mean < cvEx.mean],
  [`threshold (binarize(), the paper's step) no slower than OpenCV.js Otsu (ratio ${f2(tb.ms100 / tc.ms100)} @100², ${f2(tb.ms400 / tc.ms400)} @400²)`, tb.ms100 <= tc.ms100 && tb.ms400 <= tc.ms400],
  [`.wasm gzip ≤ 1/20 of opencv.js gzip (1/${f2(sizes.opencv_js_gzip / sizes.ours_wasm_gzip, 0)})`, sizes.ours_wasm_gzip * 20 <= sizes.opencv_js_gzip],
];
for (const [what, ok] of targets) lines.push(`${ok ? "PASS" : "FAIL"}: ${what}`);
console.log(lines.join("\n"));

if (jsonOut) {
  writeFileSync(
    jsonOut,
    JSON.stringify(
      {
        cases: cases.length,
        every: EVERY,
        seed,
        machine: `${cpus()[0]?.model ?? "?"} × ${cpus().length}`,
        node: process.version,
        opencv_js: cvVersion,
        load: [loadStart, loadEnd],
        summary: S,
        by_variant: byVariant,
        threshold: T,
        sizes,
        cold_init_ms: { ours: oursCold, opencv: cvCold },
        in_process_init_ms: { ours: oursInitInProcessMs, opencv: cvInitInProcessMs },
      },
      null,
      1,
    ),
  );
}
