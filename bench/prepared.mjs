// A prepared Reference against the one-shot estimate() in Node (issue 15's target: ≥ 1.5× at 100 px), on the wasm
// module over the same pairs as criterion's `prepared_reference` group:
//   node bench/prepared.mjs [--pkg DIR]... [--reps R] [--every K] [--json]
// The bundled 100-px key pair and the pair of real camera frames (samples/), and, when ../shared/data is beside the
// checkout, every K-th (default 8th) scored `plain` 100-px pair of the synthetic list. Each pair gets R (default
// 300; 60 for the frames, 30 per pair of the set) calls of each kind, one-shot and prepared alternating so that both
// see the same load; a pair's figure is its median, the set's the sum of its pairs' medians. With several --pkg
// (two builds to compare), every call alternates between the builds too: this VM's speed drifts within minutes, and
// builds timed one after the other differ by the drift. Exits non-zero if a prepared estimate differs from the
// one-shot one, or one build's estimate from another's (same seed, same bits).
import { existsSync, readFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import { readCases } from "./cases.mjs";

const repo = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const pkgs = process.argv.flatMap((a, i) => (a === "--pkg" ? [resolve(process.argv[i + 1])] : []));
if (!pkgs.length) pkgs.push(join(repo, "pkg"));
const every = Number(arg("every", 8));
const reps = arg("reps", null);
const json = process.argv.includes("--json");
const apis = [];
for (const pkg of pkgs) {
  if (!existsSync(join(pkg, "node.js"))) {
    console.error(`missing ${join(pkg, "node.js")} (bash scripts/build-wasm.sh)`);
    process.exit(2);
  }
  apis.push(await import(pathToFileURL(join(pkg, "node.js")).href));
}
const options = { seed: 0 };
const median = (v) => [...v].sort((a, b) => a - b)[v.length >> 1];

/**
 * Per build, the median one-shot and prepared times (ms) of one pair (its encoded files) over `n` alternating
 * calls of each.
 */
function time(referenceBytes, testBytes, n) {
  const sides = apis.map((api) => {
    const [reference, test] = [api.decodeImage(referenceBytes), api.decodeImage(testBytes)];
    return { api, reference, test, prepared: new api.Reference(reference, options), one: [], prep: [] };
  });
  try {
    for (let i = 0; i < n; i++) {
      let first;
      for (const s of sides) {
        let t0 = performance.now();
        const a = s.api.estimate(s.reference, s.test, options);
        s.one.push(performance.now() - t0);
        t0 = performance.now();
        const b = s.prepared.estimate(s.test);
        s.prep.push(performance.now() - t0);
        if (i > 0) continue;
        if (a.angleDeg !== b.angleDeg || a.fitness !== b.fitness) {
          throw new Error(`prepared ${b.angleDeg}° against one-shot ${a.angleDeg}°: not the same bits`);
        }
        first ??= a;
        if (a.angleDeg !== first.angleDeg || a.fitness !== first.fitness) {
          throw new Error(`one build gives ${a.angleDeg}°, another ${first.angleDeg}°: not the same bits`);
        }
      }
    }
    return sides.map((s) => ({ oneShotMs: median(s.one), preparedMs: median(s.prep) }));
  } finally {
    sides.forEach((s) => s.prepared.free());
  }
}

const rows = [];
const report = (name, pairs, times) => {
  times.forEach(({ oneShotMs: one, preparedMs: prep }, k) => {
    rows.push({ name, pkg: pkgs[k], pairs, oneShotMs: one, preparedMs: prep, ratio: one / prep });
    if (json) return;
    const build = pkgs.length > 1 ? `  [${pkgs[k]}]` : "";
    console.log(
      `${name.padEnd(38)} one-shot ${one.toFixed(3)} ms  prepared ${prep.toFixed(3)} ms  ${(one / prep).toFixed(2)}×${build}`,
    );
  });
};
const sample = (name) => readFileSync(join(repo, "samples", name));
for (const [name, r, t, n] of [
  ["key_100px (samples/sil_key_a*)", "sil_key_a.png", "sil_key_a_rot320.png", 300],
  ["real_853x480 (samples/real_*)", "real_20231102150041.jpg", "real_20231102150047.jpg", 60],
]) {
  const [reference, test] = [sample(r), sample(t)];
  time(reference, test, 5); // warm-up (JIT tier-up)
  report(name, 1, time(reference, test, Number(reps ?? n)));
}
const csv = join(repo, "../shared/data/cases/cases.csv");
if (existsSync(csv)) {
  const base = dirname(csv);
  const set = readCases(csv)
    .filter((c) => c.variant === "plain" && c.symmetry_order !== "0" && c.reference_file.includes("_100_"))
    .filter((_, i) => i % every === 0);
  const sums = apis.map(() => ({ oneShotMs: 0, preparedMs: 0 }));
  for (const c of set) {
    const bytes = (f) => readFileSync(join(base, f));
    time(bytes(c.reference_file), bytes(c.test_file), Number(reps ?? 30)).forEach((m, k) => {
      sums[k].oneShotMs += m.oneShotMs / set.length;
      sums[k].preparedMs += m.preparedMs / set.length;
    });
  }
  report(`set_100px (every ${every}th plain pair)`, set.length, sums);
} else if (!json) {
  console.log(`set_100px skipped: ${csv} is absent (../shared/data beside the checkout)`);
}
if (json) console.log(JSON.stringify({ pkgs, rows }, null, 2));
