// ga-orient/worker: the library in a worker thread behind promises (hand-written; the implementation is worker.js).
import type {
  Defaults,
  EstimateOptions,
  EstimateResult,
  FindOptions,
  FindResult,
  GaOrientError,
  GenerationReport,
  ImageLike,
  RgbaImageResult,
  Roi,
  ThresholdOptions,
  ThresholdResult,
} from "./ga_orient.js";

/** What the client's promises reject with: the library's errors keep their `code` and message. (A call whose
 * onProgress threw rejects with what it threw.) */
export interface WorkerError extends Error {
  /** The library's code, or `ABORTED` (the signal fired; `name` is "AbortError"), `TERMINATED` (terminate() or
   * the worker exited), `WORKER_ERROR` (the worker failed, e.g. its script or the wasm did not load). */
  code: GaOrientError["code"] | "ABORTED" | "TERMINATED" | "WORKER_ERROR";
}

/** A Reference kept inside the worker; `release()` it when done. */
export interface PreparedReference {
  readonly id: number;
}

/** The part of an `AbortSignal` the client uses (the DOM's and Node's fit). */
export interface AbortSignalLike {
  readonly aborted: boolean;
  readonly reason?: unknown;
  addEventListener(type: "abort", listener: () => void, options?: { once?: boolean }): void;
  removeEventListener(type: "abort", listener: () => void): void;
}

export interface CallOptions {
  /** Transfer the images' pixel buffers (and bytes) to the worker (default: createWorker's `transfer`, itself
   * default true): the caller's `data` is then detached (empty), and sending it again rejects with `BAD_PIXELS`
   * (`BAD_ARGUMENT` for bytes). `false` copies them. A buffer is transferred only when the array is all of it.
   * Results come back transferred (their arrays are fresh). */
  transfer?: boolean;
}

export interface EstimateCallOptions extends CallOptions {
  /** Cancels the run: the promise rejects at once with code `ABORTED`; the worker stays usable. */
  signal?: AbortSignalLike;
  /** Called with each generation's report, in order, one call at a time. When it returns a promise, the next
   * report (and the result) waits for it and the run pauses in the worker (at most a few generations ahead):
   * that paces or pauses a run. A throw or a rejected promise rejects the call with that error and ends the run. */
  onProgress?: (report: WorkerReport) => unknown;
  /** Also send the overlay (`Estimator.overlay()`): with each report and, at the final estimate, in the result. */
  overlay?: boolean;
}

export interface FindCallOptions extends CallOptions {
  /** Cancels the find: the promise rejects at once with code `ABORTED`. A find is one wasm call: one not yet
   * started in the worker does not start; one under way runs to its end and its answer is dropped. */
  signal?: AbortSignalLike;
}

/** A generation's report, as `Estimator.step()` gives it in the worker, with the run's seed, whether it is the last
 * and its overlay. */
export interface WorkerReport extends GenerationReport {
  /** The run's seed, given or drawn (known from the first report): pass it back as `seed` to replay the run. */
  seed: number;
  /** True on the run's last generation (`Estimator.done`): the result follows. */
  done: boolean;
  /** With `overlay: true`: the reference edges placed by this generation's best on the test edges. */
  overlay?: RgbaImageResult;
}

/** The estimate, as on the main thread, with what the worker adds. */
export interface WorkerEstimate extends EstimateResult {
  /** Milliseconds the worker computed for this call (segmenting, generations, refinement, overlays), not counting
   * the waits for onProgress or for other calls. */
  computeMs: number;
  /** With `overlay: true`: the overlay at the final estimate. */
  overlay?: RgbaImageResult;
}

/** The copies found, as `Reference.find()` gives them on the main thread, with the worker's time. */
export interface WorkerFindResult extends FindResult {
  /** Milliseconds the worker computed the find. */
  computeMs: number;
}

/** A browser `Worker` or a Node `worker_threads` Worker running ga-orient's worker-thread.js / worker-thread-node.js. */
export type WorkerLike =
  | {
      postMessage(message: unknown, transfer: ArrayBuffer[]): void;
      addEventListener(type: "message" | "error", listener: (event: any) => void): void;
      terminate(): void;
    }
  | {
      postMessage(message: unknown, transferList: ArrayBuffer[]): void;
      on(event: "message" | "error" | "exit", listener: (value: any) => void): unknown;
      terminate(): unknown;
    };

export interface CreateWorkerOptions {
  /** A worker already started on ga-orient's thread script (e.g. one a bundler made); default: a new one. */
  worker?: WorkerLike;
  /** Default of every call's `transfer` (true). */
  transfer?: boolean;
}

export interface WorkerClient {
  /** Finds the reference's object once, in the worker (as `new Reference(image, options)`). */
  prepare(image: ImageLike, options?: EstimateOptions, call?: CallOptions): Promise<PreparedReference>;
  /** `reference.estimate(test)` in the worker, stepped generation by generation (same bits). */
  estimate(reference: PreparedReference, test: ImageLike, call?: EstimateCallOptions): Promise<WorkerEstimate>;
  /** `estimate(reference, test, options)` in the worker, stepped generation by generation (same bits). */
  estimatePair(reference: ImageLike, test: ImageLike, options?: EstimateOptions, call?: EstimateCallOptions): Promise<WorkerEstimate>;
  /** `reference.find(scene, options)` in the worker: every copy of the reference object in the scene, best first
   * (same bits). The scene's pixel buffer is transferred as the other calls' images are (`transfer`). */
  find(reference: PreparedReference, scene: ImageLike, options?: FindOptions, call?: FindCallOptions): Promise<WorkerFindResult>;
  /** `threshold(image, options)` in the worker: the silhouette, its edge map, where the object is. */
  threshold(image: ImageLike, options?: ThresholdOptions & { roi?: Roi }, call?: CallOptions): Promise<ThresholdResult>;
  /** `rotateImage(image, angleDeg, fill)` in the worker: the paper's test image, turned CCW. */
  rotateImage(image: ImageLike, angleDeg: number, fill?: [number, number, number], call?: CallOptions): Promise<RgbaImageResult>;
  /** `decodeImage(bytes)` in the worker (Node's has the decoder; in browsers it rejects with `NO_DECODER`, or
   * `TOO_LARGE` when a PNG or BMP header says so). An `ArrayBuffer`, or an array that is all of its buffer, is
   * transferred unless `transfer: false`. */
  decodeImage(bytes: Uint8Array | ArrayBuffer, call?: CallOptions): Promise<RgbaImageResult>;
  /** `defaults()` of the worker's library (and a sign that it loaded: else it rejects with `WORKER_ERROR`). */
  defaults(): Promise<Defaults>;
  /** `angleError(a, b, period)`: the library's smallest turn between two angles, modulo `period` (default 360). */
  angleError(a: number, b: number, period?: number): Promise<number>;
  /** Frees a prepared reference in the worker. */
  release(reference: PreparedReference): void;
  /** Ends the worker; pending and later calls reject with code `TERMINATED`. */
  terminate(): void;
}

/** Starts ga-orient in a worker (a module Web Worker in browsers, worker_threads in Node) and returns its client. */
export function createWorker(options?: CreateWorkerOptions): WorkerClient;
