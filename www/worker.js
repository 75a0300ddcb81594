// The page's only owner of the wasm module. It keeps the decoded reference and test images, runs the library's
// Estimator one generation at a time when asked, and posts back exactly what the API reports. No algorithm here:
// every number the page shows comes from ga-orient.
//
// Protocol (page → worker), every message carries an `id`; the answer carries the same id:
//   { type: 'init' }                                   → { type: 'ready' }
//   { type: 'set', role, image, name }                 → { type: 'thresholded', role, name, result }
//       role = 'reference' | 'test'; image = { width, height, data }; result = threshold() output
//   { type: 'decode', role, bytes, name }              → same as 'set', when the browser could not decode: the
//                                                        browser module has no decoder, so this is a NO_DECODER
//                                                        (or TOO_LARGE, read from a PNG or BMP header) error
//   { type: 'roi', roi }                               → 'thresholded' for the reference inside roi (null: all)
//   { type: 'make-test', angle }                       → { type: 'made-test', angle, image, result }
//   { type: 'start', options }                         → { type: 'started', referenceEdges, testEdges, overlay }
//   { type: 'step', count }                            → { type: 'reports', reports, overlay, done, estimate, ms }
//   { type: 'evaluate', angles, options }              → { type: 'eval-row', index, induced, estimate, ms }* then
//                                                        { type: 'eval-done' }
//   { type: 'frame', image, options }                  → { type: 'live', estimate, ms }   (camera; image = test)
// Any failure answers { type: 'error', id, message, code } (the library's error code) and leaves the worker usable.

import init, * as ga from '../pkg/ga_orient.js';

let ready = null;
const images = { reference: null, test: null };
let estimator = null;
let computeMs = 0;

const plainImage = (img) => ({ width: img.width, height: img.height, data: img.data });

function plainThreshold(t) {
  return {
    width: t.width,
    height: t.height,
    levels: Array.from(t.levels),
    mask: t.mask,
    edges: t.edges,
    location: plainLocation(t.location),
    flattened: t.flattened,
    view: t.view,
    deviations: t.deviations,
  };
}

function plainLocation(l) {
  return l && { centroidX: l.centroidX, centroidY: l.centroidY, bbox: { ...l.bbox } };
}

function plainReport(r) {
  return {
    generation: r.generation,
    bestAngleDeg: r.bestAngleDeg,
    bestFitness: r.bestFitness,
    meanFitness: r.meanFitness,
    angles: Float64Array.from(r.angles),
    fitnesses: Float64Array.from(r.fitnesses),
    evaluations: r.evaluations,
    bestScale: r.bestScale,
    bestShiftX: r.bestShiftX,
    bestShiftY: r.bestShiftY,
  };
}

function plainEstimate(e) {
  return {
    angleDeg: e.angleDeg,
    fitness: e.fitness,
    confidence: e.confidence,
    symmetryOrder: e.symmetryOrder,
    equivalentAnglesDeg: Array.from(e.equivalentAnglesDeg ?? []),
    ambiguous: e.ambiguous,
    generations: e.generations,
    evaluations: e.evaluations,
    mode: e.mode,
    scale: e.scale,
    shiftX: e.shiftX,
    shiftY: e.shiftY,
    location: plainLocation(e.location),
    referenceLocation: plainLocation(e.referenceLocation),
  };
}

// Only the options the page sets; empty fields are left to the library's defaults.
function cleanOptions(o = {}) {
  const out = {};
  for (const [k, v] of Object.entries(o)) if (v !== undefined && v !== null && v !== '') out[k] = v;
  return out;
}

function dropEstimator() {
  if (estimator) {
    try { estimator.free(); } catch { /* already freed */ }
    estimator = null;
  }
}

function need(role) {
  if (!images[role]) throw new Error(`no ${role} image yet: choose one first`);
  return images[role];
}

async function handle(msg) {
  const { type, id } = msg;
  if (!ready) ready = init();
  await ready;
  switch (type) {
    case 'init':
      return { type: 'ready', id };
    case 'decode':
    case 'set': {
      const image = type === 'decode' ? plainImage(ga.decodeImage(new Uint8Array(msg.bytes))) : msg.image;
      // Threshold first: an image with no object is rejected before it replaces the current one.
      const result = plainThreshold(ga.threshold(image));
      images[msg.role] = image;
      dropEstimator();
      return { type: 'thresholded', id, role: msg.role, name: msg.name, image, result };
    }
    case 'roi': {
      const image = need('reference');
      const result = plainThreshold(ga.threshold(image, msg.roi ? { roi: msg.roi } : undefined));
      dropEstimator();
      return { type: 'thresholded', id, role: 'reference', image, result };
    }
    case 'make-test': {
      const image = plainImage(ga.rotateImage(need('reference'), msg.angle));
      const result = plainThreshold(ga.threshold(image));
      images.test = image;
      dropEstimator();
      return { type: 'made-test', id, angle: msg.angle, image, result };
    }
    case 'start': {
      dropEstimator();
      const t0 = performance.now();
      estimator = new ga.Estimator(need('reference'), need('test'), cleanOptions(msg.options));
      computeMs = performance.now() - t0;
      return {
        type: 'started',
        id,
        referenceEdges: plainImage(estimator.referenceEdges),
        testEdges: plainImage(estimator.testEdges),
      };
    }
    case 'step': {
      if (!estimator) throw new Error('no run in progress: press Run');
      const reports = [];
      const t0 = performance.now();
      let done = estimator.done;
      for (let i = 0; i < msg.count && !done; i++) {
        const r = estimator.step();
        if (r === undefined) done = true;
        else reports.push(plainReport(r));
      }
      done = done || estimator.done;
      const estimate = done ? plainEstimate(estimator.run()) : null;
      computeMs += performance.now() - t0;
      const overlay = plainImage(estimator.overlay());
      return { type: 'reports', id, reports, overlay, done, estimate, ms: computeMs };
    }
    case 'evaluate': {
      const reference = need('reference');
      const options = cleanOptions(msg.options);
      for (let index = 0; index < msg.angles.length; index++) {
        const induced = msg.angles[index];
        const test = ga.rotateImage(reference, induced);
        const t0 = performance.now();
        const estimate = plainEstimate(ga.estimate(reference, test, options));
        const ms = performance.now() - t0;
        self.postMessage({ type: 'eval-row', id, index, induced, estimate, ms });
      }
      return { type: 'eval-done', id };
    }
    case 'frame': {
      const t0 = performance.now();
      const estimate = plainEstimate(ga.estimate(need('reference'), msg.image, cleanOptions(msg.options)));
      return { type: 'live', id, estimate, ms: performance.now() - t0 };
    }
    default:
      throw new Error(`unknown message type ${type}`);
  }
}

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    self.postMessage(await handle(msg));
  } catch (err) {
    self.postMessage({ type: 'error', id: msg.id, request: msg.type, role: msg.role, message: String(err?.message ?? err), code: err?.code ?? 'INTERNAL' });
  }
};
