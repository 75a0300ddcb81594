// Memory: 10 000 estimates in one wasm instance, (a) calling free() on every Estimator and (b) dropping them and
// relying on the FinalizationRegistry that wasm-bindgen's --weak-refs build registers (gc() and a yield to the
// event loop every 100 iterations, in both phases; run with --expose-gc). Reports wasm linear memory after
// warm-up and at the end; it must not grow.
//
//   node --expose-gc bench/memory.mjs [ITERATIONS]      (needs pkg/ from scripts/build-wasm.sh)
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { dirname, join } from "node:path";
import init, * as ga from "../pkg/node.js";

const root = join(dirname(fileURLToPath(import.meta.url)), "..");
const n = Number(process.argv[2] ?? 10000);
// Warm-up spans several gc() cycles: between two, up to 100 dropped Estimators are alive at once.
const warmup = Math.min(500, Math.floor(n / 2));
if (typeof globalThis.gc !== "function") {
  console.error("run with node --expose-gc");
  process.exit(2);
}
const { memory } = await init();
const mb = (b) => (b / 2 ** 20).toFixed(2);
const decode = (p) => ga.decodeImage(new Uint8Array(readFileSync(join(root, "samples", p))));
const ref = decode("sil_key_a.png");
const test = decode("sil_key_a_rot320.png");
// A short robust run and a short paper run alternate, so both engines' allocations are exercised; every 10th
// iteration also makes a failing Estimator (an all-white test), whose error path must not leak either.
const blank = { width: 64, height: 64, data: new Uint8ClampedArray(64 * 64 * 4).fill(255) };
const options = [
  { mode: "robust", seed: 1, generations: 4 },
  { mode: "paper", seed: 2, generations: 10 },
];

function once(i, free) {
  if (i % 10 === 9) {
    try {
      new ga.Estimator(ref, blank);
      throw new Error("an all-white test must be refused");
    } catch (e) {
      if (!String(e.message).includes("no object found")) throw e;
    }
  }
  const est = new ga.Estimator(ref, test, options[i % 2]);
  est.step();
  const e = est.run();
  if (!(e.angleDeg >= 0 && e.angleDeg < 360)) throw new Error(`bad angle ${e.angleDeg}`);
  if (free) est.free();
}

// FinalizationRegistry callbacks run only when the event loop gets control (as it does between a page's frames),
// so the loop yields after each gc().
const tick = () => new Promise((r) => setImmediate(r));

async function phase(name, free) {
  const t0 = performance.now();
  let afterWarmup = 0;
  for (let i = 0; i < n; i++) {
    once(i, free);
    if (i % 100 === 99) {
      globalThis.gc();
      await tick();
    }
    if (i === warmup - 1) afterWarmup = memory.buffer.byteLength;
  }
  globalThis.gc();
  await tick();
  const end = memory.buffer.byteLength;
  const ms = performance.now() - t0;
  const row = { name, iterations: n, warmup, afterWarmupMiB: mb(afterWarmup), endMiB: mb(end), grewBytes: end - afterWarmup, ms: Math.round(ms) };
  console.log(JSON.stringify(row));
  return row;
}

console.log(JSON.stringify({ start: "linear memory before any estimate", MiB: mb(memory.buffer.byteLength) }));
const a = await phase("free() on every Estimator", true);
// Give the finalizers of phase (b) a chance to run between gc() calls.
const b = await phase("automatic freeing (FinalizationRegistry + gc every 100)", false);
const failed = [a, b].filter((r) => r.grewBytes > 0);
if (failed.length) {
  console.error(`linear memory grew after warm-up: ${failed.map((r) => r.name).join(", ")}`);
  process.exit(1);
}
console.log("ok: linear memory did not grow after warm-up");
