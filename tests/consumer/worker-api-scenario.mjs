// The ga-orient/worker client, exercised the same way in Node (worker-api-node.mjs) and in Chromium
// (worker-api-page.js, bundled by esbuild and unbundled): every worker result is compared with the main thread's,
// bit for bit, with the same seed. Returns a list of { ok, what } for run.mjs to report.

/** `load(name)` gives a sample's RGBA pixels; `ga` is the library on the main thread; `makeWorker()` starts the
 * package's thread script (for the `worker` option). */
export async function scenario({ ga, createWorker, load, makeWorker }) {
  const checks = [];
  const check = (ok, what) => checks.push({ ok: Boolean(ok), what });
  const t0 = performance.now();
  const options = { seed: 5 };
  const reference = await load("sil_key_a.png");
  const tests = { "sil_key_a_rot320.png": await load("sil_key_a_rot320.png"), "rotateImage(reference, 40)": ga.rotateImage(reference, 40) };
  const copy = (img) => ({ width: img.width, height: img.height, data: img.data.slice() });
  const detached = (img) => img.data.byteLength === 0 && img.data.buffer.byteLength === 0;

  // The main thread's answers.
  const main = new ga.Reference(reference, options);
  const expected = Object.fromEntries(Object.entries(tests).map(([name, t]) => [name, main.estimate(t)]));
  main.free();
  const pairExpected = ga.estimate(reference, tests["sil_key_a_rot320.png"], options);
  const blank = { width: 64, height: 64, data: new Uint8ClampedArray(64 * 64 * 4).fill(255) };
  let blankError;
  try {
    ga.estimate(reference, blank, options);
  } catch (e) {
    blankError = e;
  }

  const client = createWorker();
  // In a browser, an ImageData as a canvas gives it: its buffer is transferred too.
  const sentReference = typeof ImageData === "function" ? new ImageData(reference.data.slice(), reference.width, reference.height) : copy(reference);
  const handle = await client.prepare(sentReference, options);
  check(detached(sentReference), "prepare(): the reference's pixel buffer was transferred (detached on the caller's side)");
  for (const [name, test] of Object.entries(tests)) {
    const sent = copy(test);
    const reports = [];
    const r = await client.estimate(handle, sent, { onProgress: (p) => reports.push(p.generation) });
    check(same(r, expected[name]), `estimate(handle, ${name}) equals Reference.estimate on the main thread (${r.angleDeg.toFixed(3)}°)`);
    const inOrder = reports.every((g, i) => g === i + 1);
    check(reports.length === r.generations && inOrder && r.generations > 0, `estimate(handle, ${name}): onProgress for every one of its ${r.generations} generations (${reports.length})`);
    check(detached(sent), `estimate(handle, ${name}): the test's pixel buffer was transferred`);
  }
  const kept = copy(tests["sil_key_a_rot320.png"]);
  const notTransferred = await client.estimate(handle, kept, { transfer: false });
  check(kept.data.byteLength === reference.width * reference.height * 4 && same(notTransferred, expected["sil_key_a_rot320.png"]), "estimate(…, { transfer: false }) copies: the caller's buffer stays");

  // estimatePair: a one-off pair, as estimate() on the main thread.
  const pairReports = [];
  const pair = await client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), options, { onProgress: (p) => pairReports.push(p) });
  check(same(pair, pairExpected), `estimatePair() equals estimate() on the main thread (${pair.angleDeg.toFixed(3)}°)`);
  check(pairReports.length === pair.generations && pairReports[0].angles instanceof Float64Array, `estimatePair(): ${pairReports.length} GenerationReports with their Float64Arrays`);

  // Abort: mid-run (from the first report) and before the call; the worker stays usable.
  const controller = new AbortController();
  const mid = await outcome(client.estimate(handle, copy(tests["sil_key_a_rot320.png"]), { signal: controller.signal, onProgress: () => controller.abort() }));
  check(mid.error?.code === "ABORTED" && mid.error.name === "AbortError" && mid.error instanceof Error, `an estimate aborted mid-run rejects with code ABORTED (${mid.error?.name}: ${mid.error?.code})`);
  const before = await outcome(client.estimatePair(copy(reference), copy(reference), options, { signal: controller.signal }));
  check(before.error?.code === "ABORTED", "an estimate with an already aborted signal rejects with code ABORTED");
  const after = await client.estimate(handle, copy(tests["sil_key_a_rot320.png"]));
  check(same(after, expected["sil_key_a_rot320.png"]), "after an abort the next estimate still works, with the same bits");

  // Abort seen from the thread: on a worker of our own (the `worker` option), whose raw answers say where the run
  // stopped. A paper run has 100 generations; it is aborted at the third report.
  const own = makeWorker();
  const stopped = new Promise((resolve) => {
    const seen = (m) => m?.aborted && resolve(m.generation);
    if (typeof own.on === "function") own.on("message", seen);
    else own.addEventListener("message", (e) => seen(e.data));
  });
  const adopted = createWorker({ worker: own, transfer: false });
  const stopper = new AbortController();
  const paper = { ...options, mode: "paper" };
  const early = await outcome(adopted.estimatePair(reference, tests["sil_key_a_rot320.png"], paper, { signal: stopper.signal, onProgress: (p) => p.generation === 3 && stopper.abort("enough") }));
  let timer;
  const generation = await Promise.race([stopped, new Promise((resolve) => (timer = setTimeout(resolve, 5000, "no answer")))]);
  clearTimeout(timer);
  check(early.error?.code === "ABORTED" && early.error.cause === "enough" && typeof generation === "number" && generation < 100, `the thread stopped the aborted run at generation ${generation} of 100 and freed its Estimator (signal.reason is the error's cause)`);
  const paperAfter = await adopted.estimatePair(reference, tests["sil_key_a_rot320.png"], paper);
  check(same(paperAfter, ga.estimate(reference, tests["sil_key_a_rot320.png"], paper)) && paperAfter.generations === 100, "createWorker({ worker }) adopts a started thread; the same paper run again gives estimate()'s bits");
  adopted.terminate();

  // The library's errors, with their code and message.
  const bad = await outcome(client.estimate(handle, copy(blank)));
  check(bad.error instanceof Error && bad.error.code === "NO_OBJECT" && bad.error.code === blankError?.code && bad.error.message === blankError?.message, `a blank test rejects with the library's code and message (${bad.error?.code}: ${bad.error?.message})`);
  const badOption = await outcome(client.prepare(copy(reference), { populationSize: -1 }));
  check(badOption.error?.code === "BAD_OPTION", `prepare() with a bad option rejects with BAD_OPTION (${badOption.error?.message})`);
  client.release(handle);
  const released = await outcome(client.estimate(handle, copy(reference)));
  check(released.error?.code === "BAD_ARGUMENT", `estimate() on a released reference rejects with BAD_ARGUMENT (${released.error?.message})`);
  const stillOk = await client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), options);
  check(same(stillOk, pairExpected), "the worker is usable after those errors");

  // terminate(): pending and later calls reject.
  const pending = [client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), { ...options, mode: "paper" }), client.prepare(copy(reference))].map(outcome);
  client.terminate();
  const ended = await Promise.all(pending);
  check(ended.every((o) => o.error?.code === "TERMINATED"), `terminate() rejects the pending calls with TERMINATED (${ended.map((o) => o.error?.code)})`);
  const later = await outcome(client.estimatePair(reference, reference));
  check(later.error?.code === "TERMINATED", "a call after terminate() rejects with TERMINATED");
  return { checks, ms: performance.now() - t0 };
}

const outcome = (promise) => promise.then((value) => ({ value }), (error) => ({ error }));

/** Deep equality with Object.is on the leaves: the same bits. */
function same(a, b) {
  if (Object.is(a, b)) return true;
  if (typeof a !== "object" || typeof b !== "object" || a === null || b === null) return false;
  const ka = Object.keys(a);
  return ka.length === Object.keys(b).length && ka.every((k) => same(a[k], b[k]));
}
