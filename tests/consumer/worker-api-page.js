// Runs worker-api-scenario.mjs in Chromium: `ga-orient/worker` starts a module Web Worker. Bundled by esbuild (the
// thread script bundled next to it as worker-thread.js) or served unbundled through an import map. Results go to
// window.__workerApi.
import init, * as ga from "ga-orient";
import { createWorker } from "ga-orient/worker";
import { scenario } from "./worker-api-scenario.mjs";

async function load(name) {
  const blob = await (await fetch(`./samples/${name}`)).blob();
  const bitmap = await createImageBitmap(blob, { colorSpaceConversion: "none", premultiplyAlpha: "none" });
  const g = new OffscreenCanvas(bitmap.width, bitmap.height).getContext("2d", { willReadFrequently: true });
  g.drawImage(bitmap, 0, 0);
  return g.getImageData(0, 0, bitmap.width, bitmap.height);
}

// The package's thread script: bundled next to this bundle, or the installed one (the import map's target).
const makeWorker = () => new Worker(new URL(import.meta.url.includes("/bundled/") ? "./worker-thread.js" : "/node_modules/ga-orient/worker-thread.js", import.meta.url), { type: "module" });

init()
  .then(() => scenario({ ga, createWorker, load, bytes: async (name) => (await fetch(`./samples/${name}`)).arrayBuffer(), makeWorker }))
  .then(
    (out) => (window.__workerApi = out),
    (e) => (window.__workerApi = { fatal: String(e && e.stack ? e.stack : e) }),
  );
