// What the worker thread does with the client's messages (protocol: worker.js). No algorithm here: every number
// comes from the library's functions, Reference and Estimator.

/** How many progress reports a run may be ahead of the client's onProgress (each one it has handled is acked). */
const AHEAD = 4;

/** Serves `ga` (the library, ready once `ready` resolves) to a client: `post(msg, transfer)`, `listen(onMessage)`. */
export function serve(ga, ready, post, listen) {
  const references = new Map(); // id → Reference
  const runs = new Map(); // id of a running estimate or a pending find → { aborted, acked, wake }
  const tick = nextTask();
  // A library that did not load (the .wasm not found or not compiled) fails every call with one code.
  const loaded = Promise.resolve(ready).catch((e) => {
    throw Object.assign(new Error(`ga-orient worker: the library did not load: ${e?.message ?? e}`), { code: "WORKER_ERROR" });
  });
  loaded.catch(() => {}); // reported by the calls

  // The library's functions the client can call: the image or bytes first, then the arguments.
  const functions = {
    threshold: (m) => ga.threshold(m.image, ...m.args),
    rotateImage: (m) => ga.rotateImage(m.image, ...m.args),
    decodeImage: (m) => ga.decodeImage(m.bytes),
    defaults: () => ga.defaults(),
    angleError: (m) => ga.angleError(...m.args),
  };

  const fail = (id, e) => post({ id, error: { name: e?.name ?? "Error", message: String(e?.message ?? e), code: e?.code } });

  async function run(id, make, { progress, overlay }) {
    const state = runs.get(id);
    let est;
    try {
      await loaded;
      if (state.aborted) return;
      // The time spent computing this call: not the waits for the client or for other calls.
      let t0 = performance.now();
      let computeMs = 0;
      est = make();
      let sent = 0;
      // One generation per task, so an abort (or another call) gets in between.
      for (;;) {
        if (state.aborted) return post({ id, aborted: true, generation: est.generation });
        const report = est.step();
        if (report === undefined) break;
        if (progress) {
          const p = { ...report, seed: est.seed, done: est.done };
          if (overlay) p.overlay = est.overlay();
          post({ id, progress: p }, buffersOf(p));
          sent++;
        }
        computeMs += performance.now() - t0;
        await tick();
        while (sent - state.acked >= AHEAD && !state.aborted) await new Promise((wake) => (state.wake = wake));
        t0 = performance.now();
      }
      const result = { ...est.run() };
      if (overlay) result.overlay = est.overlay();
      result.computeMs = computeMs + performance.now() - t0;
      post({ id, result }, buffersOf(result));
    } catch (e) {
      fail(id, e);
    } finally {
      est?.free();
      runs.delete(id);
    }
  }

  // A find is one wasm call, which nothing interrupts: it waits one task, so that an abort sent behind it is seen
  // before it starts (one aborted while it runs has its answer dropped by the client).
  async function find(id, msg) {
    const state = runs.get(id);
    try {
      await loaded;
      const reference = prepared(msg.ref);
      await tick();
      if (state.aborted) return post({ id, aborted: true });
      const t0 = performance.now();
      const result = { ...reference.find(msg.scene, msg.options) };
      result.computeMs = performance.now() - t0;
      post({ id, result });
    } catch (e) {
      fail(id, e);
    } finally {
      runs.delete(id);
    }
  }

  listen(async (msg) => {
    const { id, type } = msg;
    const wake = (change) => {
      const state = runs.get(id);
      if (!state) return;
      change(state);
      state.wake?.();
      state.wake = null;
    };
    switch (type) {
      case "abort":
        return wake((s) => (s.aborted = true));
      case "ack":
        return wake((s) => s.acked++);
      case "release": {
        // Later calls no longer find it; a find sent before it holds it and starts a task later, so it is freed after.
        await loaded.catch(() => {});
        const reference = references.get(msg.ref);
        references.delete(msg.ref);
        if (!reference) return;
        await tick();
        return reference.free();
      }
      case "estimate":
      case "pair":
        runs.set(id, { aborted: false, acked: 0, wake: null });
        return run(id, () => (type === "pair" ? new ga.Estimator(msg.reference, msg.test, msg.options) : prepared(msg.ref).estimator(msg.test)), msg);
      case "find":
        runs.set(id, { aborted: false, acked: 0, wake: null });
        return find(id, msg);
      case "prepare":
        try {
          await loaded;
          references.set(id, new ga.Reference(msg.image, msg.options));
          return post({ id, result: id });
        } catch (e) {
          return fail(id, e);
        }
      default:
        try {
          if (!Object.hasOwn(functions, type)) {
            throw Object.assign(new Error(`ga-orient worker: unknown message type ${JSON.stringify(type)}`), { code: "BAD_ARGUMENT" });
          }
          await loaded;
          const result = functions[type](msg);
          return post({ id, result }, buffersOf(result));
        } catch (e) {
          return fail(id, e);
        }
    }
  });

  function prepared(ref) {
    const r = references.get(ref);
    if (!r) throw Object.assign(new Error(`ga-orient worker: no prepared reference ${JSON.stringify(ref)} (released?)`), { code: "BAD_ARGUMENT" });
    return r;
  }
}

/**
 * The buffers of a result's typed arrays, at its top level and one level down (a report's or an estimate's
 * `overlay`), to transfer rather than copy: the library makes each array fresh, never a view of wasm memory.
 */
function buffersOf(value, depth = 0, out = []) {
  if (value === null || typeof value !== "object") return out;
  for (const v of Object.values(value)) {
    if (ArrayBuffer.isView(v)) {
      if (v.buffer instanceof ArrayBuffer && v.byteOffset === 0 && v.byteLength === v.buffer.byteLength && !out.includes(v.buffer)) out.push(v.buffer);
    } else if (depth === 0 && v !== null && typeof v === "object" && !Array.isArray(v)) {
      buffersOf(v, 1, out);
    }
  }
  return out;
}

/**
 * A promise of the next task, after the messages already waiting: Node's setImmediate; elsewhere a MessageChannel
 * round trip (setTimeout(0) is clamped to 4 ms when nested). Not a MessageChannel in Node: it drains a port's
 * messages posted while draining in the same turn, so the client's abort would wait for the end of the run.
 */
function nextTask() {
  if (typeof setImmediate === "function") return () => new Promise((resolve) => setImmediate(resolve));
  const channel = new MessageChannel();
  const waiting = [];
  channel.port1.onmessage = () => waiting.shift()?.();
  return () =>
    new Promise((resolve) => {
      waiting.push(resolve);
      channel.port2.postMessage(0);
    });
}
