// A module Web Worker that imports the installed package's browser entry as plain ES modules (no bundler) and
// lets its default init() fetch ga_orient_bg.wasm next to it. The page never blocks on the estimate.
import init, { estimate, Estimator } from "/node_modules/ga-orient/ga_orient.js";

// The browser decodes (the browser module has no decoder), untouched by colour management.
async function pixels(bytes) {
  const bitmap = await createImageBitmap(new Blob([bytes]), { colorSpaceConversion: "none", premultiplyAlpha: "none" });
  const g = new OffscreenCanvas(bitmap.width, bitmap.height).getContext("2d", { willReadFrequently: true });
  g.drawImage(bitmap, 0, 0);
  return g.getImageData(0, 0, bitmap.width, bitmap.height);
}

const ready = (async () => {
  const t0 = performance.now();
  await init();
  return performance.now() - t0;
})();

self.onmessage = async ({ data: { id, reference, test, options } }) => {
  try {
    const initMs = await ready;
    const r = await pixels(reference);
    const t = await pixels(test);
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
