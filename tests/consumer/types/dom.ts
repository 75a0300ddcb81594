// A browser project (DOM lib): pixels from a canvas, results straight into ImageData and onto canvases.
import init, {
  decodeImage,
  drawEdges,
  edgesImageData,
  estimate,
  Estimator,
  rotateImage,
  threshold,
  type CanvasLike,
  type GaOrientError,
  type InitInput,
  type InitOutput,
} from "ga-orient";
import { everything, same } from "./common.js";

// With the DOM lib the types are the DOM's own (not stand-ins, not `never`).
same<ReturnType<typeof edgesImageData>, ImageData>(true);
same<CanvasLike, HTMLCanvasElement | OffscreenCanvas>(true);
same<InitOutput["memory"], WebAssembly.Memory>(true);
same<InitInput, any>(false);
const inputs: InitInput[] = [new URL("x.wasm", "http://x/"), new Request("x.wasm"), new Response(), new ArrayBuffer(8)];

await init({ module_or_path: new URL("ga-orient/ga_orient_bg.wasm", import.meta.url) });
await init({ module_or_path: "/assets/ga_orient_bg.wasm" });
await init({ module_or_path: fetch("/assets/ga_orient_bg.wasm") });
await init({ module_or_path: await WebAssembly.compileStreaming(fetch("/assets/ga_orient_bg.wasm")) });
await init();
await init({ module_or_path: inputs[0] });

async function pixels(url: string): Promise<ImageData> {
  const bitmap = await createImageBitmap(await (await fetch(url)).blob(), {
    colorSpaceConversion: "none",
    premultiplyAlpha: "none",
  });
  const g = new OffscreenCanvas(bitmap.width, bitmap.height).getContext("2d");
  if (!g) throw new Error("no 2d context");
  g.drawImage(bitmap, 0, 0);
  return g.getImageData(0, 0, bitmap.width, bitmap.height);
}

const reference = await pixels("samples/sil_key_a.png");
const test = rotateImage(reference, 320);
const canvas = document.querySelector("canvas") as HTMLCanvasElement;
const ctx = canvas.getContext("2d")!;

const th = threshold(reference);
ctx.putImageData(new ImageData(th.edges, th.width, th.height), 0, 0);
ctx.putImageData(new ImageData(th.view, th.width, th.height), 0, 0);
if (th.deviations) ctx.putImageData(new ImageData(th.deviations, th.width, th.height), 0, 0);
ctx.putImageData(new ImageData(test.data, test.width, test.height), 0, 0);
ctx.putImageData(edgesImageData(th), 0, 0);
drawEdges(th, canvas);
drawEdges(th, new OffscreenCanvas(1, 1));

const est = new Estimator(reference, test, { mode: "paper", seed: 7 });
const frame = () => {
  const r = est.step();
  if (r) {
    const o = est.overlay();
    ctx.putImageData(new ImageData(o.data, o.width, o.height), 0, 0);
    ctx.putImageData(est.overlayImageData(), 0, 0);
    est.drawOverlay(canvas);
    requestAnimationFrame(frame);
  } else {
    const e = est.run();
    console.log(e.angleDeg, e.seed, e.location.bbox.x);
    est.free();
  }
};
requestAnimationFrame(frame);
const edges = new ImageData(est.referenceEdges.data, est.referenceEdges.width, est.referenceEdges.height);

// The browser module has no decoder: decodeImage throws NO_DECODER, whatever the bytes come as.
const res = await fetch("samples/sil_key_a.png");
try {
  decodeImage(await res.clone().arrayBuffer());
  decodeImage(new Uint8Array(await res.arrayBuffer()));
} catch (err) {
  if ((err as GaOrientError).code !== "NO_DECODER") throw err;
}
const wasm = new Uint8Array(await (await fetch("/assets/ga_orient_bg.wasm")).arrayBuffer());
console.log(estimate(reference, test, { seed: 1 }).angleDeg, edges.width, await everything(reference, test, wasm));

// The Worker API with the DOM's AbortSignal and a module Worker started by the page (as a bundler would see it).
import { inWorker } from "./common.js";
const page = new Worker(new URL("ga-orient/worker-thread", import.meta.url), { type: "module" });
console.log(await inWorker(reference, test, new AbortController().signal, page), await inWorker(reference, test, AbortSignal.timeout(1000)));
