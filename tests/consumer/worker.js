// A module Web Worker that imports the installed package's browser entry as plain ES modules (no bundler) and
// lets its default init() fetch ga_orient_bg.wasm next to it. The page never blocks on the estimate.
import init, { decodeImage, estimate, Estimator } from "/node_modules/ga-orient/ga_orient.js";

const ready = (async () => {
  const t0 = performance.now();
  await init();
  return performance.now() - t0;
})();

self.onmessage = async ({ data: { id, reference, test, options } }) => {
  try {
    const initMs = await ready;
    const r = decodeImage(new Uint8Array(reference));
    const t = decodeImage(new Uint8Array(test));
    const e = estimate(r, t, options);
    const est = new Estimator(r, t, options);
    let reports = 0;
    while (est.step() !== undefined) reports++;
    const stepped = est.run();
    est.free();
    self.postMessage({ id, initMs, angleDeg: e.angleDeg, steppedAngleDeg: stepped.angleDeg, reports });
  } catch (err) {
    self.postMessage({ id, error: String(err && err.message) });
  }
};
