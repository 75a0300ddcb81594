// ga-orient/worker: the library behind a promise-based client, run in a Web Worker (browsers) or a worker_threads
// Worker (Node: ./worker-node.js), so a page never freezes while it estimates. The thread keeps prepared
// References and steps each run's Estimator one generation at a time, so progress covers the whole run and an
// AbortSignal stops it between generations. Protocol (client → thread; every answer carries the call's id):
//   { id, type: "prepare", image, options }              → { id, result: id }        (a Reference kept as `id`)
//   { id, type: "estimate", ref, test, progress, overlay } → { id, progress: report }*, then { id, result }
//   { id, type: "pair", reference, test, options, progress, overlay } → same
//   { id, type: "find", ref, scene, options }            → { id, result }            (that Reference's find())
//   { id, type: "threshold" | "rotateImage" | "decodeImage" | "defaults" | "angleError", image?, bytes?, args }
//                                                        → { id, result }   (the library's function of that name,
//                                                          on the image or bytes first, then `args`)
//   { id, type: "ack" }                                  → no answer: one progress report handled by onProgress
//                                                          (the thread runs at most a few reports ahead of them)
//   { id, type: "abort" } / { type: "release", ref }     → no answer (an aborted run answers { id, aborted: true,
//                                                          generation }, a find aborted before it started
//                                                          { id, aborted: true }: the client, settled, drops them)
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

  /** Ends a call once: its promise settles with `how(call)`; later messages of it are dropped. */
  const settle = (id, how) => {
    const call = calls.get(id);
    if (!call) return;
    calls.delete(id);
    keepAlive();
    call.done();
    how(call);
  };
  const answer = (data) => {
    const id = data?.id;
    const call = calls.get(id);
    if (!call) return; // an aborted call's late messages
    if ("progress" in data) {
      // One report at a time, each after the previous one's onProgress (and its promise) is done; the ack lets the
      // thread go on, so a promise that waits paces or pauses the run.
      call.chain = call.chain.then(async () => {
        if (!calls.has(id)) return;
        try {
          await call.onProgress(data.progress);
        } catch (e) {
          worker.postMessage({ type: "abort", id });
          return settle(id, (c) => c.reject(e));
        }
        if (calls.has(id)) worker.postMessage({ type: "ack", id });
      });
      return;
    }
    // The result after the reports before it have been handled.
    call.chain.then(() =>
      settle(id, (c) => ("error" in data ? c.reject(failure(data.error.message, data.error.code, data.error.name)) : c.resolve(data.result))),
    );
  };
  const fail = (error) => {
    if (dead) return;
    dead = error;
    for (const id of [...calls.keys()]) settle(id, (c) => c.reject(error));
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
    worker.addEventListener("error", (e) => {
      e.preventDefault?.(); // reported through the calls' rejections, not as an uncaught error as well
      crashed(e);
    });
  }

  /** Posts `msg` with `images` (name → image) and `arrays` (name → bytes) as fields; resolves to its result. */
  function call(msg, { images = {}, arrays = {} }, { signal, onProgress, overlay, transfer = transferByDefault } = {}) {
    if (dead) return Promise.reject(dead);
    const what = msg.type === "find" ? "find" : "estimate";
    if (signal?.aborted) return Promise.reject(aborted(signal, what));
    // A buffer an earlier call transferred is detached here: posted again it would never arrive (Node drops the
    // message without throwing), so the call would never settle.
    for (const [key, image] of Object.entries(images)) {
      if (isDetached(image?.data)) return Promise.reject(detachedFailure(`${key}.data`, "BAD_PIXELS"));
    }
    for (const [key, bytes] of Object.entries(arrays)) {
      if (isDetached(bytes)) return Promise.reject(detachedFailure(key, "BAD_ARGUMENT"));
    }
    const id = next++;
    const buffers = transfer ? [] : null;
    for (const [key, image] of Object.entries(images)) msg[key] = plain(image, buffers);
    for (const [key, bytes] of Object.entries(arrays)) {
      msg[key] = bytes;
      adopt(bytes instanceof ArrayBuffer ? new Uint8Array(bytes) : bytes, buffers);
    }
    return new Promise((resolve, reject) => {
      // The promise settles at once; the thread stops at its next generation and frees the run's Estimator (a find
      // not yet started does not start; one under way runs to its end, and its answer is dropped).
      const abort = () => {
        if (!calls.has(id)) return;
        worker.postMessage({ type: "abort", id });
        settle(id, (c) => c.reject(aborted(signal, what)));
      };
      signal?.addEventListener("abort", abort, { once: true });
      const done = () => signal?.removeEventListener("abort", abort);
      calls.set(id, { resolve, reject, onProgress, done, chain: Promise.resolve() });
      keepAlive();
      try {
        worker.postMessage({ ...msg, id, progress: typeof onProgress === "function", overlay: Boolean(overlay) }, buffers ?? []);
      } catch (e) {
        // Not cloneable (a function in the options, say): nothing was sent.
        const error = failure(`ga-orient worker: the call cannot be sent to the worker: ${e?.message}`, "BAD_ARGUMENT");
        error.cause = e;
        settle(id, (c) => c.reject(error));
      }
    });
  }
  /** One of the library's functions, run in the thread. */
  const apply = (type, args, data, callOptions) => call({ type, args }, data, { transfer: callOptions?.transfer });

  return {
    prepare: (image, estimateOptions, callOptions) => call({ type: "prepare", options: estimateOptions }, { images: { image } }, { transfer: callOptions?.transfer }).then((id) => Object.freeze({ id })),
    estimate: (reference, test, callOptions) => call({ type: "estimate", ref: reference?.id }, { images: { test } }, callOptions),
    estimatePair: (reference, test, estimateOptions, callOptions) => call({ type: "pair", options: estimateOptions }, { images: { reference, test } }, callOptions),
    find: (reference, scene, findOptions, callOptions) => call({ type: "find", ref: reference?.id, options: findOptions }, { images: { scene } }, { signal: callOptions?.signal, transfer: callOptions?.transfer }),
    threshold: (image, thresholdOptions, callOptions) => apply("threshold", [thresholdOptions], { images: { image } }, callOptions),
    rotateImage: (image, angleDeg, fill, callOptions) => apply("rotateImage", [angleDeg, fill], { images: { image } }, callOptions),
    decodeImage: (bytes, callOptions) => apply("decodeImage", [], { arrays: { bytes } }, callOptions),
    defaults: () => apply("defaults", [], {}),
    angleError: (a, b, period) => apply("angleError", [a, b, period], {}),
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
  adopt(data, buffers);
  return { width, height, data };
}

/** Adds the buffer of the array `data` to `buffers` (when not null) if the array is all of it. */
function adopt(data, buffers) {
  const buffer = data?.buffer;
  if (buffers && buffer instanceof ArrayBuffer && data.byteOffset === 0 && data.byteLength === buffer.byteLength && !buffers.includes(buffer)) {
    buffers.push(buffer);
  }
}

/** Whether the buffer of `data` (a typed array or an ArrayBuffer) is detached: no view of it can be made. */
function isDetached(data) {
  const buffer = data instanceof ArrayBuffer ? data : data?.buffer;
  if (!(buffer instanceof ArrayBuffer)) return false;
  if (typeof buffer.detached === "boolean") return buffer.detached;
  if (buffer.byteLength !== 0) return false;
  try {
    new Uint8Array(buffer);
    return false;
  } catch {
    return true;
  }
}

function detachedFailure(what, code) {
  return failure(
    `ga-orient worker: ${what} is empty: its buffer was transferred to the worker by an earlier call; pass a copy (data.slice()), or { transfer: false }`,
    code,
  );
}

function failure(message, code, name) {
  const e = new Error(message);
  if (name && name !== "Error") e.name = name;
  if (code !== undefined) e.code = code;
  return e;
}

function aborted(signal, what) {
  const e = failure(`ga-orient worker: ${what} aborted`, "ABORTED", "AbortError");
  if (signal.reason !== undefined) e.cause = signal.reason;
  return e;
}
