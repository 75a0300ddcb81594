// What the worker thread does with the client's messages (protocol: worker.js). No algorithm here: every number
// comes from the library's Reference and Estimator.

/** Serves `ga` (the library, ready once `ready` resolves) to a client: `post(msg, transfer)`, `listen(onMessage)`. */
export function serve(ga, ready, post, listen) {
  const references = new Map(); // id → Reference
  const runs = new Map(); // id of a running estimate → { aborted }
  const tick = nextTask();

  const fail = (id, e) => post({ id, error: { name: e?.name ?? "Error", message: String(e?.message ?? e), code: e?.code } });

  async function run(id, make, progress) {
    const state = runs.get(id);
    let est;
    try {
      await ready;
      if (state.aborted) return;
      est = make();
      // One generation per task, so an abort (or another call) gets in between.
      for (;;) {
        if (state.aborted) return post({ id, aborted: true, generation: est.generation });
        const report = est.step();
        if (report === undefined) break;
        if (progress) post({ id, progress: report }, [report.angles.buffer, report.fitnesses.buffer]);
        await tick();
      }
      post({ id, result: est.run() });
    } catch (e) {
      fail(id, e);
    } finally {
      est?.free();
      runs.delete(id);
    }
  }

  listen(async (msg) => {
    const { id, type } = msg;
    switch (type) {
      case "abort":
        if (runs.has(id)) runs.get(id).aborted = true;
        return;
      case "release":
        references.get(msg.ref)?.free();
        references.delete(msg.ref);
        return;
      case "estimate":
      case "pair":
        runs.set(id, { aborted: false });
        return run(id, () => (type === "pair" ? new ga.Estimator(msg.reference, msg.test, msg.options) : prepared(msg.ref).estimator(msg.test)), msg.progress);
      case "prepare":
        try {
          await ready;
          references.set(id, new ga.Reference(msg.image, msg.options));
          return post({ id, result: id });
        } catch (e) {
          return fail(id, e);
        }
      default:
        return fail(id, Object.assign(new Error(`ga-orient worker: unknown message type ${JSON.stringify(type)}`), { code: "BAD_ARGUMENT" }));
    }
  });

  function prepared(ref) {
    const r = references.get(ref);
    if (!r) throw Object.assign(new Error(`ga-orient worker: no prepared reference ${JSON.stringify(ref)} (released?)`), { code: "BAD_ARGUMENT" });
    return r;
  }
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
