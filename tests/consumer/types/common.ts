// Every export of ga-orient and every field of its results, used as the README documents them. Compiled (never
// run) by ../types.mjs against the installed tarball in every configuration, with the DOM lib or without it.
import init, {
  angleError,
  binarize,
  decodeImage,
  defaults,
  estimate,
  Estimator,
  initSync,
  Reference,
  rotateImage,
  threshold,
} from "ga-orient";
import type {
  BestCandidate,
  BinarizeResult,
  Defaults,
  EstimateOptions,
  EstimateResult,
  Detection,
  FindOptions,
  FindResult,
  OrientedBox,
  GaOrientError,
  GenerationReport,
  ImageLike,
  InitOutput,
  Location,
  RgbaImageResult,
  Roi,
  ThresholdOptions,
  ThresholdResult,
  ThresholdsOption,
} from "ga-orient";

/** `true` only when A and B are the same type (not merely assignable, and never `any`). */
export type Equals<A, B> = (<T>() => T extends A ? 1 : 2) extends <T>() => T extends B ? 1 : 2 ? true : false;
export const same = <A, B>(ok: Equals<A, B>) => ok;

// Results are fresh arrays, never views of wasm memory: typed so (`new ImageData()` needs `<ArrayBuffer>`).
same<RgbaImageResult["data"], Uint8ClampedArray<ArrayBuffer>>(true);
same<ThresholdResult["edges"], Uint8ClampedArray<ArrayBuffer>>(true);
same<ThresholdResult["mask"], Uint8Array<ArrayBuffer>>(true);
same<BinarizeResult["mask"], Uint8Array<ArrayBuffer>>(true);
same<GenerationReport["angles"], Float64Array<ArrayBuffer>>(true);
same<Parameters<typeof decodeImage>[0], Uint8Array | ArrayBuffer>(true);

type Mode = "robust" | "paper" | "exhaustive" | "moments";

/** The README's error codes, exactly: this switch does not compile if the declared union differs from them. */
export function describe(e: unknown): string {
  if (!(e instanceof Error) || !("code" in e)) return "not ours";
  const { code } = e as GaOrientError;
  switch (code) {
    case "NO_OBJECT":
    case "BAD_OPTION":
    case "BAD_PIXELS":
    case "BAD_ARGUMENT":
    case "DECODE_FAILED":
    case "NO_DECODER":
    case "NO_IMAGE_DATA":
    case "TOO_LARGE":
    case "TOO_SMALL":
    case "FREED":
    case "INTERNAL":
      return `${code}: ${e.message}`;
    default: {
      const unknown: never = code;
      return unknown;
    }
  }
}

export async function everything(reference: ImageLike, test: ImageLike, wasm: Uint8Array<ArrayBuffer>): Promise<number> {
  const output: InitOutput = await init(); // a no-op in Node; browsers fetch the .wasm next to the module
  const pages: number = initSync({ module: wasm }).memory.buffer.byteLength / 65536 + output.memory.grow(0);

  const plain: ImageLike = { width: 2, height: 1, data: new Uint8ClampedArray(8) };
  const bytes: ImageLike = { width: 2, height: 1, data: new Uint8Array(8) };
  const roi: Roi = { x: 0, y: 0, width: 8, height: 8 };
  const thresholds: ThresholdsOption = [128, 128, 128];
  const options: EstimateOptions = {
    mode: "robust",
    seed: 1,
    workingSize: 100,
    refineSize: 400,
    populationSize: 24,
    generations: 60,
    thresholds: "otsu",
    foldSymmetry: false,
    maxPixels: 40_000_000,
    referenceRoi: roi,
    testRoi: roi,
  };
  const d: Defaults = defaults();
  const limits: (number | null)[] = [d.populationSize.robust, d.generations.paper, d.populationSize.moments, d.seed];
  const sameShape: EstimateOptions = { mode: d.mode, workingSize: d.workingSize, refineSize: d.refineSize, thresholds: d.thresholds, foldSymmetry: d.foldSymmetry, maxPixels: d.maxPixels };

  const e: EstimateResult = estimate(reference, test, options);
  const numbers: number[] = [
    e.angleDeg, e.fitness, e.confidence, e.symmetryOrder, e.generations, e.evaluations, e.seed, e.scale, e.shiftX,
    e.shiftY, ...e.equivalentAnglesDeg, angleError(e.angleDeg, 320), angleError(e.angleDeg, 40, 180),
  ];
  const ambiguous: boolean = e.ambiguous;
  const mode: Mode = e.mode;
  const where: Location = e.location;
  const { x, y, width, height } = e.location.bbox;
  const centre: [number, number] = [where.centroidX + e.referenceLocation.centroidY, x + y + width + height];
  const replay = estimate(reference, test, { seed: e.seed, mode }).angleDeg; // the seed replays the run

  const turned: RgbaImageResult = rotateImage(reference, 320);
  const filled = rotateImage(turned, 10, [255, 255, 255]);
  estimate(turned, filled); // results are images too
  estimate(plain, bytes, {});
  estimate(reference, test, sameShape);

  const thresholdOptions: ThresholdOptions = { workingSize: 0, thresholds };
  const t: ThresholdResult = threshold(reference, { ...thresholdOptions, roi });
  const levels: [number, number, number] = t.levels;
  const mask: Uint8Array = t.mask;
  const edges: Uint8ClampedArray = t.edges;
  const flattened: boolean = t.flattened;
  const view: Uint8ClampedArray = t.view;
  const deviations: number = t.deviations?.length ?? 0;
  numbers.push(t.width * t.height, threshold(reference).location.bbox.width);

  const b: BinarizeResult = binarize(reference, { thresholds: "otsu" });
  const above: boolean = b.objectAbove[0] && b.used[1];
  const black: number = b.mask.length - b.width * b.height + b.levels[2];

  const est = new Estimator(reference, test, { mode: "paper", seed: 7 });
  let report: GenerationReport | undefined;
  while ((report = est.step()) !== undefined) {
    const angles: Float64Array = report.angles;
    const fitnesses: Float64Array = report.fitnesses;
    numbers.push(report.generation, report.bestAngleDeg, report.bestFitness, report.meanFitness, report.evaluations);
    numbers.push(report.bestScale, report.bestShiftX, report.bestShiftY, angles[0] + fitnesses[0]);
    const overlay: RgbaImageResult = est.overlay();
    numbers.push(overlay.width * overlay.height - overlay.data.length / 4);
  }
  numbers.push(est.stepMany(3)?.generation ?? 0, est.seed);
  const done: boolean = est.done;
  const generation: number = est.generation;
  const best: BestCandidate | undefined = est.best;
  numbers.push(best?.angleDeg ?? 0, best?.fitness ?? 0, best?.scale ?? 1, best?.shiftX ?? 0, best?.shiftY ?? 0);
  numbers.push(est.referenceEdges.data.length + est.testEdges.width);
  const final: EstimateResult = est.run();
  est.free(); // releases its wasm memory now (README: when free() is needed)

  // A reference prepared once for many tests; it and its estimators are freed like any wasm-bindgen object.
  const prepared = new Reference(reference, { mode: "robust", seed: 1, referenceRoi: roi });
  const againstIt: EstimateResult = prepared.estimate(test);
  const stepper: Estimator = prepared.estimator(test);
  numbers.push(againstIt.angleDeg, stepper.step()?.bestAngleDeg ?? 0);
  stepper.free();
  // Every copy of the reference in a scene, best first.
  const look: FindOptions = { maxObjects: 5, minScore: 0.7, scaleTolerance: 1.2, roi };
  const found: FindResult = prepared.find(test, look);
  for (const d of found.detections as Detection[]) {
    const box: OrientedBox = d.orientedBox;
    const [x0, y0] = box.corners[0];
    numbers.push(d.score, d.angleDeg, d.location.centroidX, box.centerX, box.centerY, box.width, box.height, box.angleDeg, x0, y0);
  }
  numbers.push(found.seed);
  prepared.free();

  try {
    estimate(reference, { width: 10, height: 10, data: new Uint8ClampedArray(399) });
  } catch (err) {
    const code: GaOrientError["code"] = (err as GaOrientError).code;
    if (code === "NO_OBJECT") return -1; // the normal "nothing there" of a live feed
    describe(err);
  }
  try {
    decodeImage(new Uint8Array([1, 2, 3]));
  } catch (err) {
    if ((err as GaOrientError).code === "DECODE_FAILED") numbers.push(0);
  }
  void [pages, limits, ambiguous, centre, replay, levels, mask, edges, flattened, view, deviations, above, black];
  void [done, generation];
  return final.angleDeg + numbers.length;
}

// ga-orient/worker: the same estimates from a worker thread, behind promises.
import { createWorker } from "ga-orient/worker";
import type { AbortSignalLike, CallOptions, CreateWorkerOptions, EstimateCallOptions, FindCallOptions, PreparedReference, WorkerClient, WorkerError, WorkerEstimate, WorkerFindResult, WorkerLike, WorkerReport } from "ga-orient/worker";

export async function inWorker(reference: ImageLike, test: ImageLike, signal: AbortSignalLike, worker?: WorkerLike): Promise<number> {
  const options: CreateWorkerOptions = { transfer: true, worker };
  const client: WorkerClient = createWorker(options);
  const copy: CallOptions = { transfer: false };
  const d: Defaults = await client.defaults();
  const handle: PreparedReference = await client.prepare(reference, { seed: 1, workingSize: d.workingSize }, copy);
  const reports: GenerationReport[] = [];
  const call: EstimateCallOptions = { signal, onProgress: (r: GenerationReport) => reports.push(r), transfer: false };
  // A paced run with overlays: each report waits for the previous one's promise.
  const paced: EstimateCallOptions = {
    overlay: true,
    onProgress: async (r: WorkerReport) => {
      const o: RgbaImageResult | undefined = r.overlay;
      reports.push(r);
      if (!r.done) await Promise.resolve(o ? o.width : r.seed); // e.g. the next animation frame, or a paused run's resume
    },
  };
  try {
    const e: EstimateResult = await client.estimate(handle, test, call);
    const pair: WorkerEstimate = await client.estimatePair(reference, test, { mode: "paper" }, { signal });
    const shown: WorkerEstimate = await client.estimatePair(reference, test, undefined, paced);
    const ms: number = pair.computeMs + (shown.overlay?.data.length ?? 0);
    const t: ThresholdResult = await client.threshold(reference, { roi: { x: 0, y: 0, width: 8, height: 8 }, workingSize: 0 }, copy);
    const turned: RgbaImageResult = await client.rotateImage(reference, 40, [0, 0, 0], copy);
    const again: RgbaImageResult = await client.rotateImage(turned, 10);
    const decoded: RgbaImageResult = await client.decodeImage(new Uint8Array([1, 2, 3]), { transfer: false });
    const fromFile: RgbaImageResult = await client.decodeImage(new ArrayBuffer(8));
    const error: number = await client.angleError(e.angleDeg, 320, 360 / Math.max(1, e.symmetryOrder));
    const period: number = await client.angleError(e.angleDeg, pair.angleDeg);
    // Every copy of the prepared reference in a scene, best first; the scene's buffer is transferred by default.
    const look: FindCallOptions = { signal, transfer: false };
    const found: WorkerFindResult = await client.find(handle, test, { maxObjects: 10, minScore: 0.7 }, look);
    const all: FindResult = await client.find(handle, again);
    same<WorkerFindResult["detections"], Detection[]>(true);
    const outlines: [number, number][][] = found.detections.map((d: Detection) => d.orientedBox.corners);
    const labels: string[] = all.detections.map((d) => `${d.angleDeg.toFixed(1)}° ${d.score.toFixed(2)}`);
    const findMs: number = found.computeMs + found.seed + outlines.length + labels.length;
    return e.angleDeg + pair.angleDeg + reports.length + handle.id + ms + t.levels[0] + again.width + decoded.height + fromFile.width + error + period + findMs;
  } catch (err) {
    const code: WorkerError["code"] = (err as WorkerError).code;
    if (code === "ABORTED" || code === "TERMINATED" || code === "WORKER_ERROR" || code === "NO_OBJECT") return -1;
    throw err;
  } finally {
    client.release(handle);
    client.terminate();
  }
}
