// Consumer test of the packed npm package, as users get it:
//   1. a throwaway project `npm install`s the tarball; its package.json and files are checked;
//   2. its .d.ts compiles under `tsc --strict` in seven configurations (with and without the DOM lib; bundler,
//      node16 and node10 resolution; a worker; no ambient types) for consumers that use every export (types.mjs);
//   3. Node ESM imports "ga-orient" from the project (node-consumer.mjs);
//   4. a browser consumer bundled with esbuild runs in headless Chromium, and the package loads and estimates
//      inside a module Web Worker in the same page;
//   5. the README's bundler recipes: a tiny app built by `vite build`, served by Vite's dev server, and built by
//      webpack 5, each estimating one sample pair in Chromium (bundlers.mjs, apps/);
//   6. the Worker API (`ga-orient/worker`, worker-api-scenario.mjs): in Node (worker_threads) and in Chromium (a
//      module Worker, from an esbuild bundle and unbundled through an import map), against main-thread results;
//   7. every wasm angle equals the native CLI's (target/release/ga-orient estimate … --json --seed N) to 1e-6°.
// Usage: node tests/consumer/run.mjs PATH/TO/ga-orient-X.Y.Z.tgz      (scripts/test.sh builds and packs it)
import { execFileSync, spawnSync } from "node:child_process";
import { copyFileSync, existsSync, mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { angleDiff as angleError } from "../support/angles.mjs";
import { launchChromium, serveStatic } from "../support/chromium.mjs";
import { prepareApps, viteBuild, viteDev, webpackBuild } from "./bundlers.mjs";
import { checkTypes } from "./types.mjs";

const started = performance.now();
const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, "../..");
const tarball = resolve(process.argv[2] ?? "");
if (!process.argv[2] || !existsSync(tarball)) {
  console.error("usage: node tests/consumer/run.mjs ga-orient-X.Y.Z.tgz (bash scripts/build-wasm.sh --pack makes it)");
  process.exit(2);
}
// Pairs from samples/ (licensed, bundled) with their induced angle; each runs in every mode with a fixed seed.
const PAIRS = [
  ["sil_key_a.png", "sil_key_a_rot320.png", 320],
  ["ocv_pca_part_b.png", "ocv_pca_part_b_rot330.png", 330],
];
const MODES = { robust: 0.5, paper: 1.5, exhaustive: 0.5, moments: 2.0 };
const CASES = PAIRS.flatMap(([reference, test, truth], i) =>
  Object.keys(MODES).map((mode) => ({ reference, test, truth, mode, seed: 11 + i })),
);

let failures = 0;
const check = (ok, what) => {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures++;
};
const seconds = (t0) => `${((performance.now() - t0) / 1000).toFixed(1)} s`;

// Native reference angles from the CLI, same seeds.
const cli = join(repo, "target/release/ga-orient");
// Always (re)build: a stale binary would compare the wasm with an older algorithm. A no-op when up to date.
execFileSync("cargo", ["build", "--release", "--quiet", "--bin", "ga-orient"], { cwd: repo, stdio: "inherit" });
const native = new Map();
for (const c of CASES) {
  const args = ["estimate", join(repo, "samples", c.reference), join(repo, "samples", c.test)];
  const json = execFileSync(cli, [...args, "--json", "--mode", c.mode, "--seed", String(c.seed)], { encoding: "utf8" });
  native.set(`${c.reference}|${c.mode}|${c.seed}`, JSON.parse(json).angle_deg);
}
const checkEstimates = (where, list, key = "angleDeg") => {
  check(list.length === CASES.length, `${where}: ${list.length}/${CASES.length} estimates`);
  let worst = 0;
  for (const e of list) {
    const n = native.get(`${e.reference}|${e.mode}|${e.seed}`);
    const a = e[key];
    check(typeof a === "number" && angleError(a, e.truth) < MODES[e.mode], `${where}: ${e.mode} ${e.test} → ${a?.toFixed(3)}° (induced ${e.truth}°)`);
    worst = Math.max(worst, Math.abs(a - n));
  }
  check(worst <= 1e-6, `${where}: equals native for the same seeds (max |wasm − native| = ${worst.toExponential(2)}°)`);
};

// 1. A throwaway project installs the tarball.
const project = mkdtempSync(join(tmpdir(), "ga-orient-consumer-"));
const cleanup = () => rmSync(project, { recursive: true, force: true });
let browser;
try {
  let t0 = performance.now();
  writeFileSync(join(project, "package.json"), JSON.stringify({ name: "consumer", private: true, type: "module" }));
  execFileSync("npm", ["install", "--no-audit", "--no-fund", "--silent", tarball], { cwd: project, stdio: "inherit" });
  const installed = join(project, "node_modules/ga-orient");
  const manifest = JSON.parse(readFileSync(join(installed, "package.json"), "utf8"));
  check(manifest.name === "ga-orient" && manifest.type === "module" && manifest.sideEffects === false, "package.json: name, type module, sideEffects false");
  const workerFiles = ["worker.js", "worker.d.ts", "ts5.6/worker.d.ts", "worker-node.js", "worker-thread.js", "worker-thread-node.js", "worker-serve.js"];
  for (const f of ["ga_orient.js", "ga_orient.d.ts", "ts5.6/ga_orient.d.ts", "ga_orient_bg.wasm", "node.js", "node/ga_orient.js", "node/ga_orient_bg.wasm", ...workerFiles]) {
    check(existsSync(join(installed, f)), `installed package has ${f}`);
  }
  console.log(`     install: ${seconds(t0)}`);

  // 2. TypeScript consumers against the installed .d.ts.
  t0 = performance.now();
  await checkTypes({ repo, project, installed, check });
  console.log(`     types: ${seconds(t0)}`);

  // 3. Node ESM: `import … from "ga-orient"` inside the project.
  t0 = performance.now();
  copyFileSync(join(here, "node-consumer.mjs"), join(project, "node-consumer.mjs"));
  const run = spawnSync("node", ["node-consumer.mjs", join(repo, "samples"), JSON.stringify(CASES)], { cwd: project, encoding: "utf8" });
  if (run.status !== 0) {
    check(false, `node consumer exited with ${run.status}: ${run.stderr}`);
  } else {
    const out = JSON.parse(run.stdout.trim().split("\n").pop());
    checkEstimates("node", out.estimates);
    const expect = ["399 bytes", "seed", "decode", "unknown option `wrkingSize`", "Estimator.step(): this Estimator has been freed"];
    out.errors.forEach((e, i) => check(e && e.isError && e.message.includes(expect[i]), `node: thrown Error mentions "${expect[i]}": ${e && e.message}`));
    // The library's own errors carry a stable code (the last one the glue's guard's, for a freed object).
    const codes = ["BAD_PIXELS", "BAD_OPTION", "DECODE_FAILED", "BAD_OPTION", "FREED"];
    codes.forEach((c, i) => check(out.errors[i]?.code === c, `node: error ${i} has code ${c}: ${out.errors[i]?.code}`));
    check(out.arrayBuffer, "node: decodeImage(ArrayBuffer) decodes as decodeImage(Uint8Array) does (the .d.ts says both)");
    check(out.disposable !== false, `node: Estimator.prototype[Symbol.dispose] is free() (${out.disposable === null ? "no Symbol.dispose in this Node" : "for using"})`);
    check(out.binarize.levelsMatch && out.binarize.shape && out.binarize.stable, `node: binarize() levels, mask shape, mask is a copy ${JSON.stringify(out.binarize)}`);
    check(out.stepped.generation === 3 && typeof out.stepped.best === "number" && !out.stepped.done, "node: Estimator.stepMany(3), .generation, .best, .done");
    check(angleError(out.afterErrors, 40) < 0.5 && angleError(out.afterFree, 40) < 0.5, `node: usable after errors and free() (${out.afterErrors}°, ${out.afterFree}°)`);
    console.log(`     node: import + init ${out.initMs.toFixed(2)} ms; ${seconds(t0)}`);
  }

  // 3b. The Worker API in Node: `ga-orient/worker` resolves to the worker_threads client.
  t0 = performance.now();
  for (const f of ["worker-api-node.mjs", "worker-api-scenario.mjs"]) copyFileSync(join(here, f), join(project, f));
  const workerRun = spawnSync("node", ["worker-api-node.mjs", join(repo, "samples")], { cwd: project, encoding: "utf8", timeout: 60_000 });
  reportWorkerApi("node worker_threads", workerRun.status === 0 ? JSON.parse(workerRun.stdout.trim().split("\n").pop()) : { fatal: `exited with ${workerRun.status}: ${workerRun.stderr}` }, t0);

  // 4. Browser: esbuild bundles the consumer against the installed package; Chromium runs it and a module worker.
  t0 = performance.now();
  const site = join(project, "site");
  mkdirSync(join(site, "samples"), { recursive: true });
  const esbuild = await import("esbuild");
  writeFileSync(join(project, "browser-entry.js"), readFileSync(join(here, "browser-entry.js")));
  // The README's esbuild recipe: bundle, and copy the .wasm next to the bundle (esbuild leaves
  // `new URL(…, import.meta.url)` alone, so init() fetches it from there).
  await esbuild.build({
    entryPoints: [join(project, "browser-entry.js")],
    absWorkingDir: project,
    bundle: true,
    format: "esm",
    platform: "browser",
    outfile: join(site, "bundle.js"),
    logLevel: "warning",
  });
  copyFileSync(join(installed, "ga_orient_bg.wasm"), join(site, "ga_orient_bg.wasm"));
  copyFileSync(join(here, "index.html"), join(site, "index.html"));
  copyFileSync(join(here, "worker.js"), join(site, "worker.js"));
  writeFileSync(join(site, "cases.json"), JSON.stringify(CASES));
  for (const [r, t] of PAIRS) for (const f of [r, t]) copyFileSync(join(repo, "samples", f), join(site, "samples", f));
  browser = await launchChromium();
  // The worker imports the installed package's browser entry unbundled, from /node_modules/ga-orient/.
  const server = await serveStatic(site, { mounts: { "/node_modules/ga-orient/": installed } });
  const results = await pageResult(server.url, "__results").finally(server.close);
  if (results.fatal) {
    check(false, `browser consumer: ${results.fatal}`);
  } else {
    checkEstimates("chromium (esbuild bundle, ImageData)", results.estimates);
    check(results.thresholdEdgesOk, "chromium: threshold edges go straight into new ImageData");
    check(results.binarizeOk, "chromium: binarize() from the bundle (its JS snippet included) gives a full-size mask");
    check(results.noDecoder === "NO_DECODER", `chromium: the browser module has no decoder (decodeImage throws NO_DECODER): ${results.noDecoder}`);
    check(results.errors.length === 1 && results.errors[0].isError && results.errors[0].message.includes("populationSize"), `chromium: thrown Error names the field: ${results.errors[0]?.message}`);
    check(angleError(results.afterError, CASES[0].truth) < MODES[CASES[0].mode], "chromium: usable after an error");
    check(results.guard?.length === 2 && results.guard[0].startsWith("FREED: Estimator.step()") && results.guard[1].startsWith("BAD_ARGUMENT: Estimator.run() was called on an Object"),
      `chromium (bundle): a freed Estimator throws FREED, another object as \`this\` BAD_ARGUMENT, freeing twice nothing: ${results.guard}`);
    check(!results.workerError, `chromium: worker loaded ${results.workerError ?? ""}`);
    const bad = results.worker.filter((w) => w.error);
    check(bad.length === 0, `module Web Worker: no errors ${bad.map((w) => w.error).join("; ")}`);
    checkEstimates("module Web Worker", results.worker.filter((w) => !w.error));
    check(results.worker.every((w) => w.steppedAngleDeg === w.angleDeg && w.reports >= 1), "module Web Worker: Estimator stepping ends at estimate()'s angle");
    console.log(`     chromium: init ${results.initMs.toFixed(2)} ms (page, fetch + compile), ${results.worker[0]?.initMs?.toFixed(2)} ms (worker); ${seconds(t0)}`);
  }

  // 4b. The Worker API in Chromium. esbuild bundles the page and, as a second entry, the package's thread script
  // to worker-thread.js next to the bundle, where the client's `new URL("./worker-thread.js", import.meta.url)`
  // looks. Unbundled, an import map points at the installed package, whose worker-thread.js imports its neighbours.
  t0 = performance.now();
  const workerSite = join(project, "worker-site");
  mkdirSync(join(workerSite, "samples"), { recursive: true });
  for (const f of ["worker-api-page.js", "worker-api-scenario.mjs"]) copyFileSync(join(here, f), join(workerSite, f));
  await esbuild.build({
    entryPoints: { "worker-api-bundle": join(workerSite, "worker-api-page.js"), "worker-thread": "ga-orient/worker-thread" },
    absWorkingDir: project,
    bundle: true,
    format: "esm",
    platform: "browser",
    outdir: join(workerSite, "bundled"),
    logLevel: "warning",
  });
  copyFileSync(join(installed, "ga_orient_bg.wasm"), join(workerSite, "bundled/ga_orient_bg.wasm"));
  for (const f of ["sil_key_a.png", "sil_key_a_rot320.png", "scene_ref_20231102150215.jpg", "scene_20231102150255.jpg"]) copyFileSync(join(repo, "samples", f), join(workerSite, "samples", f));
  const importMap = JSON.stringify({ imports: { "ga-orient": "/node_modules/ga-orient/ga_orient.js", "ga-orient/worker": "/node_modules/ga-orient/worker.js" } });
  const workerServer = await serveStatic(workerSite, {
    mounts: { "/node_modules/ga-orient/": installed, "/bundled/samples/": join(workerSite, "samples"), "/unbundled/samples/": join(workerSite, "samples") },
    pages: {
      "/bundled/": '<!doctype html><meta charset="utf-8"><script type="module" src="./worker-api-bundle.js"></script>',
      "/unbundled/": `<!doctype html><meta charset="utf-8"><script type="importmap">${importMap}</script><script type="module" src="/worker-api-page.js"></script>`,
    },
  });
  try {
    for (const how of ["bundled", "unbundled"]) {
      const t1 = performance.now();
      reportWorkerApi(`chromium module Worker (${how === "bundled" ? "esbuild bundle" : "unbundled, import map"})`, await pageResult(`${workerServer.url}${how}/`, "__workerApi"), t1);
    }
  } finally {
    await workerServer.close();
  }
  console.log(`     worker API in chromium: ${seconds(t0)}`);

  // 5. The bundler recipes: each app estimates CASES[0] in Chromium, as the CLI does with the same seed.
  const app = prepareApps(project, join(repo, "samples"), CASES[0]);
  const recipes = [
    ["vite build", async () => serveStatic(await viteBuild(app))],
    ["vite dev server", () => viteDev(app)],
    ["webpack 5", async () => serveStatic(await webpackBuild(app))],
  ];
  for (const [name, serve] of recipes) {
    t0 = performance.now();
    let r;
    try {
      const server = await serve();
      r = await pageResult(server.url, "__result").finally(server.close);
    } catch (e) {
      r = { fatal: String(e && e.stack ? e.stack : e) };
    }
    if (r.fatal) {
      check(false, `${name}: ${r.fatal}`);
      continue;
    }
    const n = native.get(`${r.reference}|${r.mode}|${r.seed}`);
    check(angleError(r.angleDeg, r.truth) < MODES[r.mode] && Math.abs(r.angleDeg - n) <= 1e-6, `${name}: the app's estimate ${r.angleDeg.toFixed(3)}° (induced ${r.truth}°) equals native's (wasm init ${r.initMs.toFixed(0)} ms; ${seconds(t0)})`);
  }
} finally {
  await browser?.close();
  cleanup();
}

console.log(failures === 0 ? `consumer tests: all passed (${CASES.length} cases × node, chromium, worker; 3 bundler recipes; ${seconds(started)})` : `consumer tests: ${failures} FAILED (${seconds(started)})`);
process.exit(failures === 0 ? 0 : 1);

/** Reports the checks of one worker-api-scenario.mjs run (or its `fatal`). */
function reportWorkerApi(where, out, t0) {
  if (out.fatal) return check(false, `${where}: ${out.fatal}`);
  for (const c of out.checks) check(c.ok, `${where}: ${c.what}`);
  console.log(`     ${where}: scenario ${out.ms.toFixed(0)} ms; ${seconds(t0)}`);
}

/** Opens `url` in the shared Chromium and waits for the page to set `window[key]`; page errors join a `fatal`. */
async function pageResult(url, key) {
  const page = await browser.newPage();
  const logs = [];
  page.on("console", (m) => logs.push(m.text()));
  page.on("pageerror", (e) => logs.push(String(e)));
  try {
    await page.goto(url);
    await page.waitForFunction((k) => window[k] !== undefined, key, { timeout: 120_000 });
    const results = await page.evaluate((k) => window[k], key);
    if (results.fatal && logs.length) results.fatal += `\n${logs.join("\n")}`;
    return results;
  } catch (e) {
    return { fatal: `${e.message}\n${logs.join("\n")}` };
  } finally {
    await page.close();
  }
}
