// The ga-orient/worker client, exercised the same way in Node (worker-api-node.mjs) and in Chromium
// (worker-api-page.js, bundled by esbuild and unbundled): every worker result is compared with the main thread's,
// bit for bit, with the same seed. Returns a list of { ok, what } for run.mjs to report.

/** `load(name)` gives a sample's RGBA pixels, `bytes(name)` its file as an ArrayBuffer; `ga` is the library on the
 * main thread; `makeWorker()` starts the package's thread script (for the `worker` option). */
export async function scenario({ ga, createWorker, load, bytes, makeWorker }) {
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
    check(same(library(r), expected[name]) && r.computeMs >= 0 && !("overlay" in r), `estimate(handle, ${name}) equals Reference.estimate on the main thread (${r.angleDeg.toFixed(3)}°; computeMs ${r.computeMs?.toFixed(1)})`);
    const inOrder = reports.every((g, i) => g === i + 1);
    check(reports.length === r.generations && inOrder && r.generations > 0, `estimate(handle, ${name}): onProgress for every one of its ${r.generations} generations (${reports.length})`);
    check(detached(sent), `estimate(handle, ${name}): the test's pixel buffer was transferred`);
  }
  const kept = copy(tests["sil_key_a_rot320.png"]);
  const notTransferred = await client.estimate(handle, kept, { transfer: false });
  check(kept.data.byteLength === reference.width * reference.height * 4 && same(library(notTransferred), expected["sil_key_a_rot320.png"]), "estimate(…, { transfer: false }) copies: the caller's buffer stays");

  // estimatePair: a one-off pair, as estimate() on the main thread.
  const pairReports = [];
  const pair = await client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), options, { onProgress: (p) => pairReports.push(p) });
  check(same(library(pair), pairExpected), `estimatePair() equals estimate() on the main thread (${pair.angleDeg.toFixed(3)}°)`);
  check(pairReports.length === pair.generations && pairReports[0].angles instanceof Float64Array && pairReports.every((p) => p.seed === pair.seed && !("overlay" in p)), `estimatePair(): ${pairReports.length} GenerationReports with their Float64Arrays and the run's seed`);

  // overlay: each report's and the result's overlay is the Estimator's overlay() at that point on the main thread.
  const stepped = new ga.Estimator(reference, tests["sil_key_a_rot320.png"], options);
  const mainOverlays = [];
  for (let r; (r = stepped.step()) !== undefined; ) mainOverlays.push({ report: r, overlay: stepped.overlay(), done: stepped.done });
  const mainFinal = stepped.run();
  const mainFinalOverlay = stepped.overlay();
  stepped.free();
  const overlaid = [];
  const withOverlay = await client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), options, { overlay: true, onProgress: (p) => overlaid.push(p) });
  const { overlay: finalOverlay, ...withoutOverlay } = withOverlay;
  check(overlaid.length === mainOverlays.length && overlaid.every(({ overlay, seed, done, ...report }, i) => same(report, mainOverlays[i].report) && same(overlay, mainOverlays[i].overlay) && seed === mainFinal.seed && done === mainOverlays[i].done) && overlaid.at(-1)?.done === true,
    `estimatePair(…, { overlay: true }): every report (${overlaid.length}) carries Estimator.overlay() and .done of its generation, as on the main thread (the last one done)`);
  check(same(library(withoutOverlay), mainFinal) && same(finalOverlay, mainFinalOverlay) && finalOverlay.data instanceof Uint8ClampedArray, "… and the result carries the overlay at the final estimate");
  const preparedOverlay = await client.estimate(handle, copy(tests["sil_key_a_rot320.png"]), { overlay: true });
  check(same(preparedOverlay.overlay, mainFinalOverlay), "estimate(handle, …, { overlay: true }) without onProgress: the result's overlay");

  // Pacing: an onProgress promise holds the next report and the result; the thread waits a few generations ahead.
  const paced = makeWorker();
  let seenGeneration = 0;
  const seen = (m) => m?.progress && (seenGeneration = Math.max(seenGeneration, m.progress.generation));
  if (typeof paced.on === "function") paced.on("message", seen);
  else paced.addEventListener("message", (e) => seen(e.data));
  const pacedClient = createWorker({ worker: paced, transfer: false });
  const paperOptions = { ...options, mode: "paper" };
  const order = [];
  let aheadWhilePaused = -1;
  const pacedResult = await pacedClient.estimatePair(reference, tests["sil_key_a_rot320.png"], paperOptions, {
    onProgress: async (p) => {
      order.push(p.generation);
      if (p.generation !== 3) return;
      await new Promise((resolve) => setTimeout(resolve, 300));
      aheadWhilePaused = seenGeneration;
    },
  });
  order.push("result");
  const inOrder = order.length === 101 && order.slice(0, 100).every((g, i) => g === i + 1);
  check(inOrder && aheadWhilePaused >= 3 && aheadWhilePaused <= 3 + 8, `onProgress returning a promise paces the run: reports in order, the result last; paused at generation 3, the thread reached ${aheadWhilePaused}`);
  check(same(library(pacedResult), ga.estimate(reference, tests["sil_key_a_rot320.png"], paperOptions)), "a paced run gives estimate()'s bits");
  const thrown = new Error("drawing failed");
  const threw = await outcome(pacedClient.estimatePair(reference, tests["sil_key_a_rot320.png"], paperOptions, { onProgress: (p) => { if (p.generation === 2) throw thrown; } }));
  check(threw.error === thrown, `an onProgress that throws rejects the call with its error (${threw.error?.message})`);
  const pacedAfter = await pacedClient.estimatePair(reference, tests["sil_key_a_rot320.png"], options);
  check(same(library(pacedAfter), pairExpected), "the worker is usable after that");
  pacedClient.terminate();

  // The library's functions, in the worker: the main thread's answers.
  const thresholdSent = copy(reference);
  const roi = { x: 10, y: 10, width: reference.width - 20, height: reference.height - 20 };
  const thresholdKinds = [
    ["threshold(image)", await client.threshold(thresholdSent), ga.threshold(reference)],
    ["threshold(image, { roi, workingSize: 64 })", await client.threshold(reference, { roi, workingSize: 64 }, { transfer: false }), ga.threshold(reference, { roi, workingSize: 64 })],
  ];
  for (const [what, got, want] of thresholdKinds) check(same(got, want) && got.edges instanceof Uint8ClampedArray && got.mask instanceof Uint8Array, `${what} equals the main thread's (levels ${got.levels})`);
  check(detached(thresholdSent) && reference.data.byteLength > 0, "threshold(): the image is transferred, unless { transfer: false }");
  const turned = await client.rotateImage(copy(reference), 40);
  const filled = await client.rotateImage(copy(reference), 123.5, [255, 0, 0]);
  check(same(turned, tests["rotateImage(reference, 40)"]) && same(filled, ga.rotateImage(reference, 123.5, [255, 0, 0])), "rotateImage(image, angle[, fill]) equals the main thread's");
  check(same(await client.defaults(), ga.defaults()), "defaults() equals the main thread's");
  const errors = await Promise.all([client.angleError(350, 10), client.angleError(10, 100, 90), client.angleError(0, 359.5)]);
  check(same(errors, [ga.angleError(350, 10), ga.angleError(10, 100, 90), ga.angleError(0, 359.5)]), `angleError(a, b[, period]) equals the main thread's (${errors})`);
  const file = await bytes("sil_key_a.png");
  let mainDecoded;
  try {
    mainDecoded = { value: ga.decodeImage(file.slice(0)) };
  } catch (e) {
    mainDecoded = { error: e };
  }
  const decoded = await outcome(client.decodeImage(file));
  check(file.byteLength === 0, "decodeImage(): the ArrayBuffer is transferred");
  check(mainDecoded.value ? same(decoded.value, mainDecoded.value) : decoded.error?.code === mainDecoded.error.code && decoded.error.message === mainDecoded.error.message,
    `decodeImage(bytes) does as the main thread's (${mainDecoded.value ? "decoded" : mainDecoded.error.code})`);
  // A buffer sent once is detached here: sent again, the call rejects at once (it used to never settle in Node).
  const resent = await Promise.all([
    outcome(client.threshold(thresholdSent)),
    outcome(client.estimate(handle, thresholdSent)),
    outcome(client.estimatePair(copy(reference), thresholdSent, options)),
    outcome(client.decodeImage(file)),
  ]);
  check(resent.every((r, i) => r.error?.code === (i === 3 ? "BAD_ARGUMENT" : "BAD_PIXELS") && /transferred to the worker by an earlier call/.test(r.error.message)),
    `a detached buffer sent again rejects with BAD_PIXELS (images) or BAD_ARGUMENT (bytes), saying so (${resent.map((r) => r.error?.code)})`);
  const unsendable = await outcome(client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), { ...options, seed: () => 1 }));
  check(unsendable.error?.code === "BAD_ARGUMENT" && unsendable.error.cause !== undefined, `a call that cannot be cloned rejects with BAD_ARGUMENT (${unsendable.error?.code}: ${unsendable.error?.message})`);
  const notImage = await outcome(client.decodeImage(new Uint8Array([1, 2, 3])));
  check(["DECODE_FAILED", "NO_DECODER"].includes(notImage.error?.code), `decodeImage(not an image) rejects with the library's code (${notImage.error?.code})`);
  let blankThresholdError;
  try {
    ga.threshold(blank);
  } catch (e) {
    blankThresholdError = e;
  }
  const badThreshold = await outcome(client.threshold(copy(blank)));
  check(badThreshold.error?.code === "NO_OBJECT" && badThreshold.error.message === blankThresholdError?.message, `threshold(blank) rejects with NO_OBJECT and the library's message (${badThreshold.error?.message})`);

  // find: every copy of a prepared reference in a scene with several tools (the bundled scene: three spanners, one
  // of them the reference's), as Reference.find on the main thread; the scene's pixel buffer is transferred.
  const sceneOptions = { seed: 0 };
  const spanner = await load("scene_ref_20231102150215.jpg");
  const scene = await load("scene_20231102150255.jpg");
  const mainSpanner = new ga.Reference(spanner, sceneOptions);
  const foundExpected = mainSpanner.find(scene);
  const fewOptions = { maxObjects: 2, minScore: 0.5, roi: { x: 300, y: 100, width: 400, height: 300 } };
  const fewExpected = mainSpanner.find(scene, fewOptions);
  mainSpanner.free();
  const spannerHandle = await client.prepare(copy(spanner), sceneOptions);
  const sentScene = copy(scene);
  const found = await client.find(spannerHandle, sentScene);
  const copyFound = found.detections[0];
  check(same(library(found), foundExpected) && found.detections.length === 1 && copyFound.orientedBox.corners.length === 4 && found.computeMs >= 0,
    `find(handle, scene) equals Reference.find on the main thread: ${found.detections.length} copy, ${copyFound?.angleDeg.toFixed(2)}° at x ${copyFound?.location.centroidX.toFixed(0)}, y ${copyFound?.location.centroidY.toFixed(0)}, score ${copyFound?.score.toFixed(3)} (computeMs ${found.computeMs?.toFixed(0)})`);
  check(detached(sentScene), "find(): the scene's pixel buffer was transferred");
  const keptScene = copy(scene);
  const few = await client.find(spannerHandle, keptScene, fewOptions, { transfer: false });
  check(same(library(few), fewExpected) && keptScene.data.byteLength === scene.data.byteLength, `find(…, { maxObjects, minScore, roi }, { transfer: false }) equals the main thread's (${few.detections.length} of at most 2) and copies the scene`);
  const badFind = await outcome(client.find(spannerHandle, copy(scene), { maxObjects: 0 }));
  check(badFind.error?.code === "BAD_OPTION", `find(…, { maxObjects: 0 }) rejects with BAD_OPTION (${badFind.error?.message})`);
  const findStopper = new AbortController();
  findStopper.abort();
  const findBefore = await outcome(client.find(spannerHandle, copy(scene), undefined, { signal: findStopper.signal }));
  check(findBefore.error?.code === "ABORTED" && findBefore.error.name === "AbortError", `a find with an already aborted signal rejects with code ABORTED (${findBefore.error?.message})`);
  // Aborts seen from the thread (a worker of our own): a find aborted while another one runs never starts; one
  // aborted while it runs rejects at once, and the answer the thread sends when it ends is dropped.
  const findThread = makeWorker();
  const answers = [];
  const heard = (m) => m?.id !== undefined && answers.push(m);
  if (typeof findThread.on === "function") findThread.on("message", heard);
  else findThread.addEventListener("message", (e) => heard(e.data));
  const finder = createWorker({ worker: findThread, transfer: false });
  const finderHandle = await finder.prepare(spanner, sceneOptions);
  const running = new AbortController();
  const queued = new AbortController();
  const first = outcome(finder.find(finderHandle, scene, undefined, { signal: running.signal }));
  await new Promise((resolve) => setTimeout(resolve, 20)); // the first find is under way in the thread
  const second = outcome(finder.find(finderHandle, scene, undefined, { signal: queued.signal }));
  queued.abort();
  running.abort();
  const [firstOut, secondOut] = await Promise.all([first, second]);
  const afterAborts = await finder.find(finderHandle, scene);
  const [firstId, secondId] = [2, 3]; // the ids the client gave them (prepare was 1)
  const answerOf = (id) => answers.find((m) => m.id === id);
  check(firstOut.error?.code === "ABORTED" && secondOut.error?.code === "ABORTED" && /find aborted/.test(secondOut.error.message), `finds aborted while running and while queued reject with code ABORTED (${secondOut.error?.message})`);
  check(answerOf(secondId)?.aborted === true && !("result" in answerOf(secondId)), `the queued find never started: the thread answered ${JSON.stringify(answerOf(secondId))}`);
  check(same(library(afterAborts), foundExpected), `the next find gives the same bits (the running one's answer was ${answerOf(firstId) ? ("result" in answerOf(firstId) ? "its result, dropped" : JSON.stringify(answerOf(firstId))) : "not heard"})`);
  // A find sent before release() runs on the reference; one sent after it rejects.
  const lastFind = outcome(finder.find(finderHandle, scene));
  finder.release(finderHandle);
  const releasedFind = await outcome(finder.find(finderHandle, scene));
  check(same(library((await lastFind).value ?? {}), foundExpected) && releasedFind.error?.code === "BAD_ARGUMENT", `find() then release(): the find runs, a find after it rejects with BAD_ARGUMENT (${releasedFind.error?.message})`);
  finder.terminate();

  // Abort: mid-run (from the first report) and before the call; the worker stays usable.
  const controller = new AbortController();
  const mid = await outcome(client.estimate(handle, copy(tests["sil_key_a_rot320.png"]), { signal: controller.signal, onProgress: () => controller.abort() }));
  check(mid.error?.code === "ABORTED" && mid.error.name === "AbortError" && mid.error instanceof Error, `an estimate aborted mid-run rejects with code ABORTED (${mid.error?.name}: ${mid.error?.code})`);
  const before = await outcome(client.estimatePair(copy(reference), copy(reference), options, { signal: controller.signal }));
  check(before.error?.code === "ABORTED", "an estimate with an already aborted signal rejects with code ABORTED");
  const after = await client.estimate(handle, copy(tests["sil_key_a_rot320.png"]));
  check(same(library(after), expected["sil_key_a_rot320.png"]), "after an abort the next estimate still works, with the same bits");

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
  check(same(library(paperAfter), ga.estimate(reference, tests["sil_key_a_rot320.png"], paper)) && paperAfter.generations === 100, "createWorker({ worker }) adopts a started thread; the same paper run again gives estimate()'s bits");
  adopted.terminate();

  // The library's errors, with their code and message.
  const bad = await outcome(client.estimate(handle, copy(blank)));
  check(bad.error instanceof Error && bad.error.code === "NO_OBJECT" && bad.error.code === blankError?.code && bad.error.message === blankError?.message, `a blank test rejects with the library's code and message (${bad.error?.code}: ${bad.error?.message})`);
  const badOption = await outcome(client.prepare(copy(reference), { populationSize: -1 }));
  check(badOption.error?.code === "BAD_OPTION", `prepare() with a bad option rejects with BAD_OPTION (${badOption.error?.message})`);
  client.release(handle);
  client.release(spannerHandle);
  const released = await outcome(client.estimate(handle, copy(reference)));
  check(released.error?.code === "BAD_ARGUMENT", `estimate() on a released reference rejects with BAD_ARGUMENT (${released.error?.message})`);
  const stillOk = await client.estimatePair(copy(reference), copy(tests["sil_key_a_rot320.png"]), options);
  check(same(library(stillOk), pairExpected), "the worker is usable after those errors");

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

/** An estimate without what the worker adds (computeMs, overlay): the library's fields. */
function library(e) {
  const { computeMs, overlay, ...rest } = e;
  return rest;
}

/** Deep equality with Object.is on the leaves: the same bits. */
function same(a, b) {
  if (Object.is(a, b)) return true;
  if (typeof a !== "object" || typeof b !== "object" || a === null || b === null) return false;
  if (ArrayBuffer.isView(a) || ArrayBuffer.isView(b)) {
    if (a.constructor !== b.constructor || a.length !== b.length) return false;
    for (let i = 0; i < a.length; i++) if (!Object.is(a[i], b[i])) return false;
    return true;
  }
  const ka = Object.keys(a);
  return ka.length === Object.keys(b).length && ka.every((k) => same(a[k], b[k]));
}
