// A prepared Reference against the one-shot estimate() in Node (issue 15's target: ≥ 1.5× at 100 px), on the wasm
// module over the same pairs as criterion's `prepared_reference` group:
//   node bench/prepared.mjs [--pkg DIR] [--reps R] [--every K] [--json]
// The bundled 100-px key pair and the pair of real camera frames (samples/), and, when ../shared/data is beside the
// checkout, every K-th (default 8th) scored `plain` 100-px pair of the synthetic list. Each pair gets R (default
// 300; 30 per pair of the set) calls of each kind, one-shot and prepared alternating so that both see the same load;
// a pair's figure is its median, the set's the sum of its pairs' medians. Exits non-zero if a prepared estimate
// differs from the one-shot one (same seed, same bits).
import { existsSync, readFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import { readCases } from "./cases.mjs";

const repo = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const pkg = resolve(arg("pkg", join(repo, "pkg")));
const every = Number(arg("every", 8));
const reps = arg("reps", null);
const json = process.argv.includes("--json");
if (!existsSync(join(pkg, "node.js"))) {
  console.error(`missing ${join(pkg, "node.js")} (bash scripts/build-wasm.sh)`);
  process.exit(2);
}
const api = await import(pathToFileURL(join(pkg, "node.js")).href);
const options = { seed: 0 };
const median = (v) => [...v].sort((a, b) => a - b)[v.length >> 1];

/** Median one-shot and prepared times (ms) of one pair over `n` alternating calls of each. */
function time(reference, test, n) {
  const prepared = new api.Reference(reference, options);
  try {
    const [one, prep] = [[], []];
    for (let i = 0; i < n; i++) {
      let t0 = performance.now();
      const a = api.estimate(reference, test, options);
      one.push(performance.now() - t0);
      t0 = performance.now();
      const b = prepared.estimate(test);
      prep.push(performance.now() - t0);
      if (i === 0 && (a.angleDeg !== b.angleDeg || a.fitness !== b.fitness)) {
        throw new Error(`prepared ${b.angleDeg}° against one-shot ${a.angleDeg}°: not the same bits`);
      }
    }
    return { oneShotMs: median(one), preparedMs: median(prep) };
  } finally {
    prepared.free();
  }
}

const image = (path) => api.decodeImage(readFileSync(path));
const rows = [];
const report = (name, pairs, one, prep) => {
  rows.push({ name, pairs, oneShotMs: one, preparedMs: prep, ratio: one / prep });
  if (!json) console.log(`${name.padEnd(38)} one-shot ${one.toFixed(3)} ms  prepared ${prep.toFixed(3)} ms  ${(one / prep).toFixed(2)}×`);
};
const sample = (name) => image(join(repo, "samples", name));
for (const [name, r, t, n] of [
  ["key_100px (samples/sil_key_a*)", "sil_key_a.png", "sil_key_a_rot320.png", 300],
  ["real_853x480 (samples/real_*)", "real_20231102150041.jpg", "real_20231102150047.jpg", 60],
]) {
  const [reference, test] = [sample(r), sample(t)];
  time(reference, test, 5); // warm-up (JIT tier-up)
  const m = time(reference, test, Number(reps ?? n));
  report(name, 1, m.oneShotMs, m.preparedMs);
}
const csv = join(repo, "../shared/data/cases/cases.csv");
if (existsSync(csv)) {
  const base = dirname(csv);
  const set = readCases(csv)
    .filter((c) => c.variant === "plain" && c.symmetry_order !== "0" && c.reference_file.includes("_100_"))
    .filter((_, i) => i % every === 0);
  let [one, prep] = [0, 0];
  for (const c of set) {
    const m = time(image(join(base, c.reference_file)), image(join(base, c.test_file)), Number(reps ?? 30));
    one += m.oneShotMs;
    prep += m.preparedMs;
  }
  report(`set_100px (every ${every}th plain pair)`, set.length, one / set.length, prep / set.length);
} else if (!json) {
  console.log(`set_100px skipped: ${csv} is absent (../shared/data beside the checkout)`);
}
if (json) console.log(JSON.stringify({ pkg, rows }, null, 2));
