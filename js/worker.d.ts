// ga-orient/worker: the library in a worker thread behind promises (hand-written; the implementation is worker.js).
import type { EstimateOptions, EstimateResult, GaOrientError, GenerationReport, ImageLike } from "./ga_orient.js";

/** What the client's promises reject with: the library's errors keep their `code` and message. */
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
  /** Transfer the images' pixel buffers to the worker (default: createWorker's `transfer`, itself default true):
   * the caller's `data` is then detached (empty). `false` copies them. A buffer is transferred only when the
   * array is all of it. */
  transfer?: boolean;
}

export interface EstimateCallOptions extends CallOptions {
  /** Cancels the run: the promise rejects at once with code `ABORTED`; the worker stays usable. */
  signal?: AbortSignalLike;
  /** Called with each generation's report, as `Estimator.step()` gives it in the worker. */
  onProgress?: (report: GenerationReport) => void;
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
  estimate(reference: PreparedReference, test: ImageLike, call?: EstimateCallOptions): Promise<EstimateResult>;
  /** `estimate(reference, test, options)` in the worker, stepped generation by generation (same bits). */
  estimatePair(reference: ImageLike, test: ImageLike, options?: EstimateOptions, call?: EstimateCallOptions): Promise<EstimateResult>;
  /** Frees a prepared reference in the worker. */
  release(reference: PreparedReference): void;
  /** Ends the worker; pending and later calls reject with code `TERMINATED`. */
  terminate(): void;
}

/** Starts ga-orient in a worker (a module Web Worker in browsers, worker_threads in Node) and returns its client. */
export function createWorker(options?: CreateWorkerOptions): WorkerClient;
