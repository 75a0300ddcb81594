// What every bundler recipe's app does once the package is loaded: the browser decodes the sample pair named in
// case.json (served beside the page), one estimate, and the result in window.__result for run.mjs.

/** The file's pixels as the browser decodes them, untouched by colour management. */
async function pixels(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`${url}: HTTP ${res.status}`);
  const bitmap = await createImageBitmap(await res.blob(), { colorSpaceConversion: "none", premultiplyAlpha: "none" });
  const g = new OffscreenCanvas(bitmap.width, bitmap.height).getContext("2d", { willReadFrequently: true });
  g.drawImage(bitmap, 0, 0);
  return g.getImageData(0, 0, bitmap.width, bitmap.height);
}

/** Runs `ready()` (the recipe's `init`), then `estimate` on the case; reports either way. */
export function report(ready, estimate) {
  (async () => {
    const t0 = performance.now();
    await ready();
    const initMs = performance.now() - t0;
    const c = await (await fetch("./case.json")).json();
    const e = estimate(await pixels(`./${c.reference}`), await pixels(`./${c.test}`), { mode: c.mode, seed: c.seed });
    return { ...c, angleDeg: e.angleDeg, initMs };
  })().then(
    (r) => (window.__result = r),
    (e) => (window.__result = { fatal: String(e && e.stack ? e.stack : e) }),
  );
}
