// Speed of the WebAssembly build against the native CLI on the same shared cases, plus module init times.
//   node bench/wasm-speed.mjs [--cases N] [--mode robust|paper|exhaustive|moments] [--seed S] [--pkg DIR]
//                             [--csv PATH] [--rounds R] [--no-chromium] [--per-case]
// Needs pkg/ (bash scripts/build-wasm.sh) and target/release/ga-orient (cargo build --release); the cases come from
// ../shared/data/cases/cases.csv beside the checkout. Per-estimate times exclude decoding on both sides: the CLI's
// `estimate --json` reports elapsed_ms for Estimator::new + finish; this script times estimate() on decoded images.
// Exits non-zero if an estimate fails or a wasm angle differs from the native one (same seed) by more than 1e-6°.
import { execFileSync, spawnSync } from "node:child_process";
import { existsSync, readFileSync } from "node:fs";
import { cpus } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import { launchChromium, serveStatic } from "../tests/support/chromium.mjs";
import { readCases } from "./cases.mjs";

const repo = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const N = Number(arg("cases", 100));
const mode = arg("mode", "robust");
const seed = Number(arg("seed", 0));
const pkg = resolve(arg("pkg", join(repo, "pkg")));
const csvPath = resolve(arg("csv", join(repo, "../shared/data/cases/cases.csv")));
const cli = join(repo, "target/release/ga-orient");
for (const [p, how] of [[join(pkg, "node.js"), "bash scripts/build-wasm.sh"], [cli, "cargo build --release"], [csvPath, "../shared/data beside the checkout"]]) {
  if (!existsSync(p)) {
    console.error(`missing ${p} (${how})`);
    process.exit(2);
  }
}

const all = readCases(csvPath);
const scored = all.filter((c) => c.symmetry_order !== "0");
// Every k-th case, so that every object and variant is represented.
const step = Math.max(1, Math.floor(scored.length / N));
const cases = scored.filter((_, i) => i % step === 0).slice(0, N);
const base = dirname(csvPath);
const abs = (p) => resolve(base, p);

// Per case, interleaved so that both sides see the same machine load (2 shared cores here): the native CLI's
// `estimate --json` (its elapsed_ms times Evolution::new + finish, decoding excluded) and the wasm estimate() on
// already-decoded images in this process. ROUNDS passes; each case keeps its fastest time on each side.
const ROUNDS = Number(arg("rounds", 3));
let exitCode = 0;
{
  const t0 = performance.now();
  const api = await import(pathToFileURL(join(pkg, "node.js")).href);
  var importMs = performance.now() - t0;
  const cache = new Map();
  const load = (p) => {
    if (!cache.has(p)) cache.set(p, api.decodeImage(readFileSync(abs(p))));
    return cache.get(p);
  };
  const first = cases[0];
  api.estimate(load(first.reference_file), load(first.test_file), { mode, seed }); // warm-up (JIT tier-up)
  const best = cases.map(() => ({ wasm: Infinity, native: Infinity }));
  var worst = 0;
  var failed = 0;
  for (let round = 0; round < ROUNDS; round++) {
    cases.forEach((c, i) => {
      // One thread each: wasm has one, and natively a pair's two sides may otherwise share the cores.
      const args = ["estimate", abs(c.reference_file), abs(c.test_file), "--json", "--mode", mode, "--seed", String(seed), "--jobs", "1"];
      const run = spawnSync(cli, args, { encoding: "utf8" });
      let n;
      try {
        n = JSON.parse(run.stdout);
      } catch {
        failed++;
        console.error(`${c.case_id}: native failed: ${run.stderr.trim()}`);
        return;
      }
      const [r, t] = [load(c.reference_file), load(c.test_file)];
      const s = performance.now();
      let angle;
      try {
        angle = api.estimate(r, t, { mode, seed }).angleDeg;
      } catch (e) {
        failed++;
        console.error(`${c.case_id}: wasm failed: ${e.message}`);
        return;
      }
      const ms = performance.now() - s;
      best[i].wasm = Math.min(best[i].wasm, ms);
      best[i].native = Math.min(best[i].native, n.elapsed_ms);
      const d = Math.abs(angle - n.angle_deg);
      worst = Math.max(worst, d);
      if (!(d <= 1e-6)) console.error(`${c.case_id}: wasm ${angle} vs native ${n.angle_deg}`);
    });
  }
  const stat = (xs) => {
    const v = [...xs].sort((a, b) => a - b);
    return { mean: v.reduce((a, b) => a + b, 0) / v.length, median: v[Math.floor(v.length / 2)] };
  };
  var w = stat(best.map((b) => b.wasm));
  var nat = stat(best.map((b) => b.native));
  var perCase = stat(best.map((b) => b.wasm / b.native));
  if (process.argv.includes("--per-case")) {
    cases.forEach((c, i) => console.log(`${c.case_id} wasm ${best[i].wasm.toFixed(2)} native ${best[i].native.toFixed(2)} ms`));
  }
}
{
  // Init: a fresh Node process importing the package (read + compile + instantiate), median of 5.
  const nodeInit = [];
  for (let i = 0; i < 5; i++) {
    const src = `const t=performance.now();await import(${JSON.stringify(pathToFileURL(join(pkg, "node.js")).href)});console.log(performance.now()-t)`;
    const r = spawnSync("node", ["--input-type=module", "-e", src], { encoding: "utf8" });
    nodeInit.push(Number(r.stdout.trim()));
  }
  nodeInit.sort((a, b) => a - b);
  const chromiumInit = process.argv.includes("--no-chromium") ? null : await chromiumInitTimes(pkg, 5);

  const wasmBytes = readFileSync(join(pkg, "ga_orient_bg.wasm"));
  const gz = execFileSync("gzip", ["-9", "-c"], { input: wasmBytes, maxBuffer: 1 << 26 }).length;
  const summary = {
    machine: `${cpus()[0]?.model ?? "?"} × ${cpus().length}, Node ${process.version}`,
    cases: cases.length,
    mode,
    seed,
    wasm_bytes: wasmBytes.length,
    wasm_gzip_bytes: gz,
    node_import_ms_median: nodeInit[2],
    chromium_init_ms_median: chromiumInit ? chromiumInit[2] : null,
    rounds: ROUNDS,
    wasm_mean_ms: w.mean,
    wasm_median_ms: w.median,
    native_mean_ms: nat.mean,
    native_median_ms: nat.median,
    ratio_of_means: w.mean / nat.mean,
    ratio_per_case_median: perCase.median,
    max_angle_diff_deg: worst,
    failed,
  };
  console.log(JSON.stringify(summary));
  console.log(
    `wasm-speed: ${cases.length} cases (${mode}, seed ${seed}, best of ${ROUNDS}): wasm ${w.mean.toFixed(2)} ms mean / ` +
      `${w.median.toFixed(2)} median, native ${nat.mean.toFixed(2)} / ${nat.median.toFixed(2)} → wasm/native ` +
      `×${summary.ratio_of_means.toFixed(2)} (means), ×${perCase.median.toFixed(2)} (median per case); ` +
      `max |Δangle| ${worst.toExponential(1)}°; ` +
      `init Node ${nodeInit[2].toFixed(1)} ms, Chromium ${chromiumInit ? chromiumInit[2].toFixed(1) : "-"} ms; ` +
      `.wasm ${wasmBytes.length} B, ${gz} B gzipped (import in this process ${importMs.toFixed(1)} ms)`,
  );
  if (failed > 0 || !(worst <= 1e-6)) exitCode = 1;
}
process.exit(exitCode);

/** `await init()` (fetch + streaming compile + instantiate) in fresh headless-Chromium contexts; sorted ms. */
async function chromiumInitTimes(dir, runs) {
  const page = `<script type="module">
    const t0 = performance.now();
    const { default: init } = await import("./ga_orient.js");
    await init();
    window.__initMs = performance.now() - t0;
  </script>`;
  const server = await serveStatic(dir, { pages: { "/": page } });
  const browser = await launchChromium();
  const times = [];
  try {
    for (let i = 0; i < runs; i++) {
      const context = await browser.newContext(); // a fresh cache each time: no compiled-code reuse
      const page = await context.newPage();
      await page.goto(server.url);
      await page.waitForFunction(() => window.__initMs !== undefined, null, { timeout: 60_000 });
      times.push(await page.evaluate(() => window.__initMs));
      await context.close();
    }
  } finally {
    await browser.close();
    await server.close();
  }
  return times.sort((a, b) => a - b);
}
