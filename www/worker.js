// The page's only owner of the wasm module. It keeps the decoded reference and test images, runs the library's
// Estimator one generation at a time when asked, and posts back the library's own result objects: postMessage
// clones them, and the typed arrays the library made fresh for each result are transferred, not copied. No
// algorithm here: every number the page shows comes from ga-orient.
//
// Protocol (page → worker), every message carries an `id`; the answer carries the same id:
//   { type: 'init' }                                   → { type: 'ready', defaults }   (defaults() of the library)
//   { type: 'set', role, image, name }                 → { type: 'thresholded', role, name, image, result }
//       role = 'reference' | 'test'; image = { width, height, data }; result = threshold() output
//   { type: 'decode', role, bytes, name }              → same as 'set', when the browser could not decode: the
//                                                        browser module has no decoder, so this is a NO_DECODER
//                                                        (or TOO_LARGE, read from a PNG or BMP header) error
//   { type: 'roi', roi }                               → 'thresholded' for the reference inside roi (null: all)
//   { type: 'make-test', angle }                       → { type: 'made-test', angle, image, result }
//   { type: 'start', options, truth }                  → { type: 'started', seed }   (truth: the known angle or null)
//   { type: 'step', count }                            → { type: 'reports', reports, overlay, done, estimate, error, ms }
//   { type: 'evaluate', angles, options }              → { type: 'eval-row', index, induced, estimate, error, ms }*
//                                                        then { type: 'eval-done' }
//   { type: 'frame', image, options }                  → { type: 'live', estimate, ms }   (camera; image = test,
//                                                        against a Reference prepared once per reference image
//                                                        and options)
// `error` is the library's angleError between the estimate and the known angle, up to the object's symmetry (null
// when there is no known angle). Any failure answers { type: 'error', id, message, code } (the library's error
// code) and leaves the worker usable.

import init, * as ga from '../pkg/ga_orient.js';

let ready = null;
const images = { reference: null, test: null };
let estimator = null;
let truth = null; // the known angle of the current run's pair, or null
let computeMs = 0;

// The buffers of a threshold() result's fresh typed arrays (the images the worker keeps are cloned instead).
const thresholdBuffers = (t) => [t.mask, t.edges, t.view, t.deviations].filter(Boolean).map((a) => a.buffer);

// How far an estimate is from a known angle: the library's angle error modulo the turn that maps the object onto
// itself (360 / k for k-fold symmetry, so the nearest equivalent angle counts).
const errorOf = (known, e) => (known == null ? null : ga.angleError(known, e.angleDeg, 360 / Math.max(1, e.symmetryOrder)));

function dropEstimator() {
  if (estimator) {
    try { estimator.free(); } catch { /* already freed */ }
    estimator = null;
  }
}

// The live camera's prepared reference: made once for the current reference image and options, so each frame only
// segments the frame (the same bits as estimate(reference, frame, options)).
let prepared = null; // { image, key, reference }

function preparedReference(options) {
  const image = need('reference');
  const key = JSON.stringify(options ?? {});
  if (!prepared || prepared.image !== image || prepared.key !== key) {
    if (prepared) prepared.reference.free();
    prepared = null;
    prepared = { image, key, reference: new ga.Reference(image, options) };
  }
  return prepared.reference;
}

function need(role) {
  if (!images[role]) throw new Error(`no ${role} image yet: choose one first`);
  return images[role];
}

/** Answers one message: the reply and the buffers to transfer with it. */
async function handle(msg) {
  const { type, id } = msg;
  if (!ready) ready = init();
  await ready;
  switch (type) {
    case 'init':
      return [{ type: 'ready', id, defaults: ga.defaults() }];
    case 'decode':
    case 'set': {
      const image = type === 'decode' ? ga.decodeImage(new Uint8Array(msg.bytes)) : msg.image;
      // Threshold first: an image with no object is rejected before it replaces the current one.
      const result = ga.threshold(image);
      images[msg.role] = image;
      dropEstimator();
      return [{ type: 'thresholded', id, role: msg.role, name: msg.name, image, result }, thresholdBuffers(result)];
    }
    case 'roi': {
      const image = need('reference');
      const result = ga.threshold(image, msg.roi ? { roi: msg.roi } : undefined);
      dropEstimator();
      return [{ type: 'thresholded', id, role: 'reference', image, result }, thresholdBuffers(result)];
    }
    case 'make-test': {
      const image = ga.rotateImage(need('reference'), msg.angle);
      const result = ga.threshold(image);
      images.test = image;
      dropEstimator();
      return [{ type: 'made-test', id, angle: msg.angle, image, result }, thresholdBuffers(result)];
    }
    case 'start': {
      dropEstimator();
      const t0 = performance.now();
      estimator = new ga.Estimator(need('reference'), need('test'), msg.options);
      computeMs = performance.now() - t0;
      truth = msg.truth ?? null;
      return [{ type: 'started', id, seed: estimator.seed }];
    }
    case 'step': {
      if (!estimator) throw new Error('no run in progress: press Run');
      const reports = [];
      const t0 = performance.now();
      let done = estimator.done;
      for (let i = 0; i < msg.count && !done; i++) {
        const r = estimator.step();
        if (r === undefined) done = true;
        else reports.push(r);
      }
      done = done || estimator.done;
      const estimate = done ? estimator.run() : null;
      computeMs += performance.now() - t0;
      const overlay = estimator.overlay();
      const error = estimate && errorOf(truth, estimate);
      const transfer = [overlay.data.buffer, ...reports.flatMap((r) => [r.angles.buffer, r.fitnesses.buffer])];
      return [{ type: 'reports', id, reports, overlay, done, estimate, error, ms: computeMs }, transfer];
    }
    case 'evaluate': {
      const reference = need('reference');
      for (let index = 0; index < msg.angles.length; index++) {
        const induced = msg.angles[index];
        const test = ga.rotateImage(reference, induced);
        const t0 = performance.now();
        const estimate = ga.estimate(reference, test, msg.options);
        const ms = performance.now() - t0;
        self.postMessage({ type: 'eval-row', id, index, induced, estimate, error: errorOf(induced, estimate), ms });
      }
      return [{ type: 'eval-done', id }];
    }
    case 'frame': {
      const t0 = performance.now();
      const estimate = preparedReference(msg.options).estimate(msg.image);
      return [{ type: 'live', id, estimate, ms: performance.now() - t0 }];
    }
    default:
      throw new Error(`unknown message type ${type}`);
  }
}

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    const [reply, transfer = []] = await handle(msg);
    self.postMessage(reply, transfer);
  } catch (err) {
    self.postMessage({ type: 'error', id: msg.id, request: msg.type, role: msg.role, message: String(err?.message ?? err), code: err?.code ?? 'INTERNAL' });
  }
};
