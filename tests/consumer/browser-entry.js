// The browser consumer: bundled by esbuild from `import … from "ga-orient"` (the package's browser condition),
// served with the .wasm next to the bundle. Results go to window.__results for run.mjs (Playwright) to check.
import init, { decodeImage, estimate, threshold, binarize, Estimator } from "ga-orient";

async function bytes(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  return new Uint8Array(await res.arrayBuffer());
}

/** The file's pixels as the browser decodes them, untouched by colour management (as a page would get them). */
async function pixels(url) {
  const bitmap = await createImageBitmap(new Blob([await bytes(url)]), { colorSpaceConversion: "none", premultiplyAlpha: "none" });
  const g = new OffscreenCanvas(bitmap.width, bitmap.height).getContext("2d", { willReadFrequently: true });
  g.drawImage(bitmap, 0, 0);
  return g.getImageData(0, 0, bitmap.width, bitmap.height);
}

async function main() {
  const cases = await (await fetch("./cases.json")).json();
  const t0 = performance.now();
  await init({ module_or_path: new URL("./ga_orient_bg.wasm", import.meta.url) });
  const out = { initMs: performance.now() - t0, estimates: [], errors: [], worker: [] };

  // ImageData in, decoded by the browser, as a page gets it from a canvas: the browser module has no decoder.
  const load = (name) => pixels(`./samples/${name}`);
  try {
    decodeImage(await bytes(`./samples/${cases[0].reference}`));
  } catch (e) {
    out.noDecoder = e.code;
  }
  for (const c of cases) {
    const e = estimate(await load(c.reference), await load(c.test), { mode: c.mode, seed: c.seed });
    out.estimates.push({ ...c, angleDeg: e.angleDeg });
  }
  const ref = await load(cases[0].reference);
  const th = threshold(ref);
  out.thresholdEdgesOk = new ImageData(th.edges, th.width, th.height).width === th.width;
  const b = binarize(ref);
  out.binarizeOk = b.mask instanceof Uint8Array && b.mask.length === ref.width * ref.height && b.mask.some((v) => v === 1);
  try {
    new Estimator(ref, ref, { populationSize: Number.NaN });
  } catch (e) {
    out.errors.push({ isError: e instanceof Error, message: e.message });
  }
  out.afterError = estimate(ref, await load(cases[0].test), { seed: cases[0].seed, mode: cases[0].mode }).angleDeg;
  // The bundled glue's guard of `this`: a freed Estimator, and a method called on an object of another kind.
  const est = new Estimator(ref, ref, { seed: 1 });
  est.free();
  est.free();
  for (const call of [() => est.step(), () => Estimator.prototype.run.call({})]) {
    try {
      call();
    } catch (e) {
      out.guard = [...(out.guard ?? []), `${e.code}: ${e.message}`];
    }
  }

  // The same estimates inside a module Web Worker.
  const worker = new Worker("./worker.js", { type: "module" });
  const pending = new Map();
  worker.onmessage = ({ data }) => pending.get(data.id)(data);
  worker.onerror = (e) => {
    out.workerError = String(e.message || e);
    window.__results = out;
  };
  const ask = (msg) => new Promise((resolve) => pending.set(msg.id, resolve) && worker.postMessage(msg));
  let id = 0;
  for (const c of cases) {
    const [reference, test] = [await bytes(`./samples/${c.reference}`), await bytes(`./samples/${c.test}`)];
    const r = await ask({ id: id++, reference: reference.buffer, test: test.buffer, options: { mode: c.mode, seed: c.seed } });
    out.worker.push({ ...c, ...r });
  }
  worker.terminate();
  window.__results = out;
}

main().catch((e) => {
  window.__results = { fatal: String(e && e.stack ? e.stack : e) };
});
