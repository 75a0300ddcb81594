// ga-orient/worker: the library behind a promise-based client, run in a Web Worker (browsers) or a worker_threads
// Worker (Node: ./worker-node.js), so a page never freezes while it estimates. The thread keeps prepared
// References and steps each run's Estimator one generation at a time, so progress covers the whole run and an
// AbortSignal stops it between generations. Protocol (client → thread; every answer carries the call's id):
//   { id, type: "prepare", image, options }              → { id, result: id }        (a Reference kept as `id`)
//   { id, type: "estimate", ref, test, progress }        → { id, progress: report }*, then { id, result }
//   { id, type: "pair", reference, test, options, progress } → same
//   { id, type: "abort" } / { type: "release", ref }     → no answer (an aborted run answers { id, aborted: true,
//                                                          generation }, which the client, already settled, drops)
// A failure answers { id, error: { name, message, code } }.

/** Starts a worker (or adopts `options.worker`) and returns its client; see worker.d.ts. */
export function createWorker(options = {}) {
  const worker = options.worker ?? new Worker(new URL("./worker-thread.js", import.meta.url), { type: "module" });
  const transferByDefault = options.transfer ?? true;
  const calls = new Map();
  let next = 1;
  let dead = null;
  // Node: the worker keeps the process alive only while a call is pending (no terminate() needed to exit).
  const keepAlive = () => typeof worker.unref === "function" && (calls.size ? worker.ref() : worker.unref());
  keepAlive();

  const answer = (data) => {
    const call = calls.get(data?.id);
    if (!call) return; // an aborted call's late messages
    if ("progress" in data) return call.onProgress?.(data.progress);
    calls.delete(data.id);
    keepAlive();
    call.done();
    if ("error" in data) call.reject(failure(data.error.message, data.error.code, data.error.name));
    else call.resolve(data.result);
  };
  const fail = (error) => {
    if (dead) return;
    dead = error;
    for (const call of calls.values()) {
      call.done();
      call.reject(error);
    }
    calls.clear();
    keepAlive();
  };
  const crashed = (e) => {
    fail(failure(`ga-orient worker: ${e?.message || "the worker failed (could its script or the wasm not load?)"}`, "WORKER_ERROR"));
    worker.terminate();
  };
  if (typeof worker.on === "function") {
    // Node's worker_threads
    worker.on("message", answer);
    worker.on("error", crashed);
    worker.on("exit", () => fail(failure("ga-orient worker: the worker exited", "TERMINATED")));
  } else {
    worker.addEventListener("message", (e) => answer(e.data));
    worker.addEventListener("error", crashed);
  }

  function call(msg, images, { signal, onProgress, transfer = transferByDefault } = {}) {
    if (dead) return Promise.reject(dead);
    if (signal?.aborted) return Promise.reject(aborted(signal));
    const id = next++;
    const buffers = [];
    for (const [key, image] of Object.entries(images)) msg[key] = plain(image, transfer && buffers);
    return new Promise((resolve, reject) => {
      // The promise settles at once; the thread stops at its next generation and frees the run's Estimator.
      const abort = () => {
        calls.delete(id);
        keepAlive();
        worker.postMessage({ type: "abort", id });
        reject(aborted(signal));
      };
      signal?.addEventListener("abort", abort, { once: true });
      const done = () => signal?.removeEventListener("abort", abort);
      calls.set(id, { resolve, reject, onProgress, done });
      keepAlive();
      try {
        worker.postMessage({ ...msg, id, progress: typeof onProgress === "function" }, buffers);
      } catch (e) {
        // Not cloneable (a function in the options, a detached buffer): nothing was sent.
        calls.delete(id);
        keepAlive();
        done();
        reject(e);
      }
    });
  }

  return {
    prepare: (image, estimateOptions, callOptions) => call({ type: "prepare", options: estimateOptions }, { image }, { transfer: callOptions?.transfer }).then((id) => Object.freeze({ id })),
    estimate: (reference, test, callOptions) => call({ type: "estimate", ref: reference?.id }, { test }, callOptions),
    estimatePair: (reference, test, estimateOptions, callOptions) => call({ type: "pair", options: estimateOptions }, { reference, test }, callOptions),
    release(reference) {
      if (!dead) worker.postMessage({ type: "release", ref: reference?.id });
    },
    terminate() {
      fail(failure("ga-orient worker: terminated", "TERMINATED"));
      worker.terminate();
    },
  };
}

/** `{ width, height, data }` of an image; its pixel buffer joins `buffers` (to be transferred) when it owns it whole. */
function plain(image, buffers) {
  const { width, height, data } = image ?? {};
  const buffer = data?.buffer;
  if (buffers && buffer instanceof ArrayBuffer && data.byteOffset === 0 && data.byteLength === buffer.byteLength && !buffers.includes(buffer)) {
    buffers.push(buffer);
  }
  return { width, height, data };
}

function failure(message, code, name) {
  const e = new Error(message);
  if (name && name !== "Error") e.name = name;
  if (code !== undefined) e.code = code;
  return e;
}

function aborted(signal) {
  const e = failure("ga-orient worker: estimate aborted", "ABORTED", "AbortError");
  if (signal.reason !== undefined) e.cause = signal.reason;
  return e;
}
