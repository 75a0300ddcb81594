// ga-orient/worker in Node: the same client over a worker_threads Worker that loads the Node entry (with the decoder).
import { Worker } from "node:worker_threads";
import { createWorker as connect } from "./worker.js";

/** Starts a worker_threads Worker running ga-orient and returns its client; see worker.d.ts. */
export function createWorker(options = {}) {
  return connect({ ...options, worker: options.worker ?? new Worker(new URL("./worker-thread-node.js", import.meta.url)) });
}
