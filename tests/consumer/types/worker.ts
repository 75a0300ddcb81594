// A module Web Worker (webworker lib: ImageData and OffscreenCanvas, no document, no HTMLCanvasElement).
import init, { drawEdges, edgesImageData, estimate, Estimator, threshold, type CanvasLike, type ImageLike } from "ga-orient";
import { same } from "./common.js";

same<ReturnType<typeof edgesImageData>, ImageData>(true);
same<CanvasLike, OffscreenCanvas>(true);

await init();
self.onmessage = ({ data }: MessageEvent<{ reference: ImageLike; test: ImageLike; canvas: OffscreenCanvas }>) => {
  const t = threshold(data.reference);
  const edges: ImageData = edgesImageData(t);
  drawEdges(t, data.canvas);
  const est = new Estimator(data.reference, data.test, { seed: 1 });
  est.drawOverlay(data.canvas);
  const overlay: ImageData = est.overlayImageData();
  est.free();
  self.postMessage({ angleDeg: estimate(data.reference, data.test).angleDeg, edges, overlay });
};
