// The page: inputs, controls and drawing. It holds no algorithm: the package's Worker API (ga-orient/worker, built
// into pkg/ by scripts/build-wasm.sh) runs the wasm module in a worker thread, and every number shown here is one
// the library reported.

import { drawImage, drawImageWithBoxes, drawOutlines, canvasPoint, drawDial, drawChart, placeholder } from './draw.js';

const $ = (sel) => document.querySelector(sel);
const MAX_BYTES = 64 * 1024 * 1024; // a file larger than this is refused before decoding
// The six induced angles of the paper's Fig. 3, in its order: the test is the reference turned digitally.
const FIG3 = [
  ['sil_key_a', 320, 'key'],
  ['sil_bat', 150, 'bat'],
  ['ocv_pca_part_b', 330, 'part'],
  ['sil_car', 190, 'car'],
  ['sil_apple', 320, 'apple'],
  ['ocv_stuff_pencil', 50, 'pencil'],
].map(([name, angle, label]) => ({ reference: `${name}.png`, test: `${name}_rot${angle}.png`, angle, label }));
// Real camera pairs (../shared/data/real, CC BY 4.0): the tool turned by hand; truth from the dataset's outlines.
const REAL = [
  { reference: 'real_20231102150041.jpg', test: 'real_20231102150047.jpg', angle: 185.34, label: 'ratchet, camera' },
  { reference: 'real_20231102150218.jpg', test: 'real_20231102150225.jpg', angle: 299.96, label: 'spanner, camera' },
];
const SAMPLES = [...FIG3, ...REAL];
// A frame with three adjustable spanners (../shared/data/scenes, CC BY 4.0) and a crop of one of them as the reference.
const SCENE_SAMPLE = { reference: 'scene_ref_20231102150215.jpg', scene: 'scene_20231102150255.jpg' };

// The module loads once, in the worker; its first answer is the library's defaults (ga-orient's defaults()), which
// the option fields show and the page's own checks use. The page keeps its images (it redraws them and sends
// them again), so calls copy them to the worker, unless one hands over a buffer the page no longer needs.
const library = import('../pkg/worker.js').then(async ({ createWorker }) => {
  const client = createWorker({ transfer: false });
  return { client, defaults: await client.defaults() };
});
/** The worker's client, once the library has loaded. */
const worker = async () => (await library).client;

const state = {
  images: { reference: null, test: null }, // { name, width, height }
  pixels: { reference: null, test: null }, // the decoded RGBA, for redrawing with boxes
  found: { reference: null, test: null }, // where the library found each object: { x, y, width, height }
  roi: null, // region of interest dragged on the reference, in its pixels
  truth: null, // true CCW angle of the current pair when known
  truthSource: '',
  loadToken: { reference: 0, test: 0 },
  runToken: 0,
  run: null, // the AbortController of the run in the worker
  active: false, // a run is in progress in the worker for the current pair
  paused: false,
  gate: null, // lets a paused run's report go (Step or Resume)
  credits: 0, // Step presses made before the report they let go arrived
  drawnAt: 0,
  history: [],
  overlay: null, // the last report's overlay
  lastReport: null,
  limit: 0,
  startedAt: 0,
  options: null,
  lastRun: null,
  evalRows: [],
  camera: null,
  defaults: null, // the library's defaults(), once it is loaded
  scene: null, // the scene image: { name, image }
  sceneToken: 0,
  sceneFind: null, // the AbortController of the scene's find in the worker
};

// ---------------------------------------------------------------------------------------------------------------
// State, status and errors

const STATUS = { idle: 'Ready', running: 'Running…', done: 'Done', error: 'Something went wrong' };
function setState(s, text) {
  document.body.dataset.state = s;
  $('#status-text').textContent = text ?? STATUS[s];
}
function showError(err) {
  const message = String(err?.message ?? err);
  $('#error').textContent = message;
  setState('error', 'Error — see the message above');
}
function clearError() {
  $('#error').textContent = '';
}

// ---------------------------------------------------------------------------------------------------------------
// Inputs: decode in the browser (createImageBitmap → canvas → ImageData), hand RGBA to the worker.

async function decodeBlob(blob, name) {
  if (blob.size === 0) throw new Error(`${name} is empty (0 bytes).`);
  if (blob.size > MAX_BYTES) {
    throw new Error(`${name} is ${(blob.size / 1048576).toFixed(0)} MB; files over ${MAX_BYTES / 1048576} MB are refused.`);
  }
  // The <img> load reads the header, so a huge image is refused before its pixels are decoded.
  const url = URL.createObjectURL(blob);
  try {
    const img = new Image();
    img.src = url;
    await new Promise((resolve, reject) => {
      img.onload = resolve;
      img.onerror = () => reject(new Error('undecodable'));
    });
    const pixels = img.naturalWidth * img.naturalHeight;
    const { maxPixels } = (await library).defaults; // the library's own limit per image
    if (pixels > maxPixels) {
      throw new Error(`${name} is ${img.naturalWidth} × ${img.naturalHeight} = ${(pixels / 1e6).toFixed(1)} megapixels; the limit is ${maxPixels / 1e6} megapixels.`);
    }
    const bitmap = await createImageBitmap(blob);
    const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
    const g = canvas.getContext('2d', { willReadFrequently: true });
    g.drawImage(bitmap, 0, 0);
    bitmap.close();
    const data = g.getImageData(0, 0, canvas.width, canvas.height);
    return { width: data.width, height: data.height, data: data.data };
  } catch (err) {
    if (err.message.includes('megapixels')) throw err;
    return null; // the browser could not decode it: let the library's decoder try (and explain)
  } finally {
    URL.revokeObjectURL(url);
  }
}

function truthFromName(name) {
  const m = /_rot(\d+(?:\.\d+)?)/.exec(name);
  return m ? Number(m[1]) : null;
}

/** A file's RGBA pixels, decoded off the main thread: by the browser, else by the worker's library. */
async function readImage(blob, name, role) {
  const image = await decodeBlob(blob, name);
  if (image) return image;
  const bytes = await blob.arrayBuffer();
  // The browser could not decode it. The page's wasm module has no decoder of its own (browsers decode), but it
  // still reads a PNG or BMP header, to say when an image is too large rather than unreadable.
  return (await worker()).decodeImage(bytes, { transfer: true }).catch((err) => {
    throw new Error(err.code === 'NO_DECODER'
      ? `The ${role} image ${name} is not an image this browser can read (PNG, JPEG, BMP, GIF, WebP…), or it is damaged.`
      : `The ${role} image ${name} could not be read: ${err.message}`);
  });
}

/** Loads a file (or fetched blob) as the reference or the test image. */
async function loadImage(role, blob, name, { truth } = {}) {
  const token = ++state.loadToken[role];
  clearError();
  setState(document.body.dataset.state === 'running' ? 'running' : 'idle', `Reading ${name}…`);
  try {
    const w = await worker();
    const image = await readImage(blob, name, role);
    if (token !== state.loadToken[role]) return false;
    // Threshold first: an image with no object is refused before it replaces the current one.
    const result = await w.threshold(image);
    if (token !== state.loadToken[role]) return false;
    if (role === 'reference') setRoi(null);
    showThresholded(role, { image, result }, name);
    if (role === 'reference') {
      state.truth = null;
      state.truthSource = '';
    } else {
      const t = truth ?? truthFromName(name);
      state.truth = Number.isFinite(t) ? t : null;
      state.truthSource = truth != null ? 'known' : 'from the file name';
    }
    afterInputChange();
    setState('idle', `Loaded ${name}`);
    return true;
  } catch (err) {
    if (token === state.loadToken[role]) showError(err);
    return false;
  }
}

const FOUND_COLOR = '#14b8a6';
const ROI_COLOR = '#f59e0b';

/** The image as loaded, with the found object's box and (on the reference) the region of interest. */
function drawOriginal(role, dragging = null) {
  const boxes = [state.found[role] && { ...state.found[role], color: FOUND_COLOR }];
  if (role === 'reference') {
    const roi = dragging ?? state.roi;
    if (roi) boxes.push({ ...roi, color: ROI_COLOR, dashed: true });
  }
  drawImageWithBoxes($(`#${role}-original`), state.pixels[role], boxes);
  const f = state.found[role];
  document.body.dataset[`${role}Box`] = f ? [f.x, f.y, f.width, f.height].map(Math.round).join(',') : '';
}

const bboxOf = (location) => location && { ...location.bbox };

function showThresholded(role, reply, name) {
  const { image, result } = reply;
  state.pixels[role] = image;
  state.found[role] = bboxOf(result.location);
  drawOriginal(role);
  const size = { width: result.width, height: result.height };
  drawImage($(`#${role}-source`), { ...size, data: result.view });
  drawImage($(`#${role}-edges`), { ...size, data: result.edges });
  const flat = Boolean(result.flattened);
  $(`#${role}-pair`).classList.toggle('flattened', flat);
  $(`#${role}-pair .deviations`).hidden = !flat;
  if (flat) drawImage($(`#${role}-deviations`), { ...size, data: result.deviations });
  $(`#${role}-source-label`).textContent = flat ? 'a) the square cut about the found object' : 'a) RGB image (working size)';
  $(`#${role}-edges-label`).textContent = flat ? 'c) binary edge map' : 'b) binary edge map';
  const b = result.location.bbox;
  $(`#${role}-found`).textContent = `Object found at x ${Math.round(b.x)}, y ${Math.round(b.y)}, ${Math.round(b.width)} × ${Math.round(b.height)} px`
    + (flat ? ' — on a camera frame: light flattened, levels split the deviations' : ' — the paper\'s thresholds on the whole frame');
  document.body.dataset[`${role}Flattened`] = String(flat);
  renderLevels($(`#${role}-levels`), result.levels);
  state.images[role] = { name, width: image.width, height: image.height, levels: result.levels };
  $(`#${role}-name`).textContent = `${name} · ${image.width} × ${image.height}`;
  $(`#${role}-drop`).classList.add('loaded');
  document.body.dataset[role] = name;
  $('#camera-reference').disabled = !state.camera;
  if (role === 'reference') {
    $('#scene-sample').setAttribute('aria-pressed', 'false');
    findInScene(); // a scene shown is searched for the new reference
  }
}

function renderLevels(el, levels) {
  el.replaceChildren();
  const title = document.createElement('span');
  title.className = 'levels-title';
  title.textContent = 'Gray-level threshold per channel (0–255):';
  el.append(title);
  ['r', 'g', 'b'].forEach((ch, i) => {
    const v = levels?.[i];
    const item = document.createElement('span');
    item.className = `level ${ch}`;
    const bar = document.createElement('span');
    bar.className = 'bar';
    if (Number.isFinite(v)) {
      const mark = document.createElement('i');
      mark.style.left = `${(v / 255) * 100}%`;
      bar.append(mark);
    }
    item.append(ch.toUpperCase(), bar, Number.isFinite(v) ? String(Math.round(v)) : '—');
    item.title = `${{ r: 'Red', g: 'Green', b: 'Blue' }[ch]} channel threshold`;
    el.append(item);
  });
}

function afterInputChange() {
  showTruth();
  resetRun();
  for (const b of document.querySelectorAll('#samples .sample')) b.setAttribute('aria-pressed', 'false');
}

async function loadSample(sample, button) {
  const fetchBlob = async (file) => {
    const res = await fetch(`samples/${file}`);
    if (!res.ok) throw new Error(`could not load samples/${file} (HTTP ${res.status})`);
    return res.blob();
  };
  try {
    const [ref, test] = await Promise.all([fetchBlob(sample.reference), fetchBlob(sample.test)]);
    if (!(await loadImage('reference', ref, sample.reference))) return;
    if (!(await loadImage('test', test, sample.test, { truth: sample.angle }))) return;
    button?.setAttribute('aria-pressed', 'true');
  } catch (err) {
    showError(err);
  }
}

function setupInputs() {
  for (const role of ['reference', 'test', 'scene']) {
    const load = (file) => (role === 'scene' ? loadScene(file, file.name) : loadImage(role, file, file.name));
    const input = $(`#${role}-input`);
    input.addEventListener('change', () => {
      const file = input.files?.[0];
      if (file) load(file);
      input.value = '';
    });
    const zone = $(`#${role}-drop`);
    zone.addEventListener('dragover', (e) => { e.preventDefault(); zone.classList.add('over'); });
    zone.addEventListener('dragleave', () => zone.classList.remove('over'));
    zone.addEventListener('drop', (e) => {
      e.preventDefault();
      zone.classList.remove('over');
      const file = e.dataTransfer?.files?.[0];
      if (file) load(file);
      else showError('Drop an image file (PNG, JPEG, BMP…).');
    });
    // The test and scene panels open the file picker on a click; the reference panel too, unless the pointer drags
    // out a region of interest on a loaded image.
    if (role !== 'reference') zone.querySelector('.frame').addEventListener('click', () => input.click());
  }
  $('#scene-sample').addEventListener('click', (e) => loadSceneSample(e.currentTarget));
  setupRoi();
  // Dropping outside a zone must not navigate away from the page.
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => e.preventDefault());

  const box = $('#samples');
  for (const s of SAMPLES) {
    const b = document.createElement('button');
    b.type = 'button';
    b.className = 'sample';
    b.setAttribute('aria-pressed', 'false');
    b.setAttribute('aria-label', `Sample ${s.label}, turned ${s.angle} degrees`);
    const img = document.createElement('img');
    img.src = `samples/${s.test}`;
    img.alt = '';
    img.width = 60;
    img.height = 60;
    const cap = document.createElement('span');
    cap.textContent = `${s.label} ${s.angle}°`;
    b.append(img, cap);
    b.addEventListener('click', () => loadSample(s, b));
    box.append(b);
  }

  $('#make-random').addEventListener('click', () => {
    $('#make-angle').value = (Math.random() * 360).toFixed(1);
  });
  $('#make-test').addEventListener('click', makeTest);
}

async function makeTest() {
  clearError();
  const angle = Number($('#make-angle').value);
  if (!Number.isFinite(angle) || angle < 0 || angle > 360) return showError('The angle must be a number from 0 to 360.');
  if (!state.images.reference) return showError('Choose a reference image first.');
  const token = ++state.loadToken.test;
  try {
    const w = await worker();
    const image = await w.rotateImage(state.pixels.reference, angle);
    const result = await w.threshold(image);
    if (token !== state.loadToken.test) return;
    const name = `${state.images.reference.name.replace(/\.[^.]*$/, '')}_rot${angle}.png (made here)`;
    showThresholded('test', { image, result }, name);
    state.truth = angle;
    state.truthSource = 'induced';
    afterInputChange();
    setState('idle', `Made a test image turned ${angle}°`);
  } catch (err) {
    showError(err);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The GA run: the worker runs it; the page draws each generation's report and holds the next one (onProgress's
// promise) for the chosen pace, or while paused until Step or Resume.

function readOptions() {
  const o = { mode: $('#mode').value };
  const seed = $('#seed').value.trim();
  const pop = $('#population').value.trim();
  const gens = $('#generations').value.trim();
  const int = (v, name) => {
    const n = Number(v);
    if (!Number.isInteger(n) || n < 0) throw new Error(`${name} must be a whole number ≥ 0.`);
    return n;
  };
  if (seed) o.seed = int(seed, 'Seed');
  if (pop) o.populationSize = int(pop, 'Population');
  if (gens) o.generations = int(gens, 'Generations');
  const size = $('#working-size').value.trim();
  if (size) o.workingSize = int(size, 'Working size');
  if (state.roi) o.referenceRoi = { ...state.roi };
  return o;
}

// Only for the chart's x axis: the library stops the run itself. The baselines have no generation limit (0: the
// axis grows with the reports).
function defaultLimit(o) {
  return o.generations ?? state.defaults?.generations[o.mode] ?? 0;
}

async function startRun() {
  if (!state.images.reference || !state.images.test) throw new Error('Choose a reference and a test image first.');
  const options = readOptions();
  const w = await worker();
  stopRun();
  const token = state.runToken;
  const controller = new AbortController();
  state.run = controller;
  state.active = true;
  state.history = [];
  state.lastReport = null;
  state.options = options;
  state.limit = defaultLimit(options);
  state.startedAt = performance.now();
  state.drawnAt = 0;
  clearResult();
  drawGa();
  $('#pause').disabled = false;
  const truth = state.truth;
  // The whole run in the worker, its reports (with the overlay) paced by onProgress's promise.
  w.estimatePair(state.pixels.reference, state.pixels.test, options, { signal: controller.signal, overlay: true, onProgress: (r) => progress(token, r) })
    .then((e) => token === state.runToken && finish(e, truth, token))
    .catch((err) => {
      if (token !== state.runToken) return; // reset or replaced: its rejection (ABORTED) is expected
      state.active = false;
      $('#pause').disabled = true;
      showError(err);
    });
}

async function run() {
  clearError();
  state.paused = false;
  setPauseButton();
  setState('running');
  try {
    await startRun();
  } catch (err) {
    showError(err);
  }
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** One generation's report: drawn, then held for the chosen pace, or while paused until Step or Resume. */
async function progress(token, report) {
  if (token !== state.runToken) return;
  const { overlay, seed, done, ...generation } = report; // the library's GenerationReport, and the run's seed
  const t0 = performance.now();
  if (report.generation === 1) showSeed(seed);
  state.history.push(generation);
  state.lastReport = generation;
  state.overlay = overlay;
  const speed = Number($('#speed').value);
  // Instant runs are drawn at most every 30 ms (and at the end); paced ones every generation.
  if (speed !== 0 || state.paused || t0 - state.drawnAt > 30) drawRun();
  if (done) return; // the result follows
  if (state.paused) {
    setState('running', 'Paused — press Step for the next generation');
    if (state.credits > 0) state.credits--;
    else await new Promise((resolve) => (state.gate = resolve));
  } else if (speed > 0) {
    await sleep(Math.max(0, 1000 / speed - (performance.now() - t0)));
  }
}

function drawRun() {
  state.drawnAt = performance.now();
  if (state.overlay) drawImage($('#overlay'), state.overlay);
  drawGa();
}

/** Lets a held report go. */
function release() {
  const gate = state.gate;
  state.gate = null;
  gate?.();
}

/** Ends the current run, if any: the worker stops it at its next generation. */
function stopRun() {
  state.runToken++;
  state.run?.abort();
  state.run = null;
  state.active = false;
  state.credits = 0;
  release();
}

async function stepOnce() {
  clearError();
  if (state.active) {
    if (!state.paused) {
      state.paused = true;
      setPauseButton();
      setState('running', 'Paused — press Step for the next generation');
    } else if (state.gate) release();
    else state.credits++;
    return;
  }
  state.paused = true;
  setPauseButton();
  setState('running', 'Paused — press Step for the next generation');
  try {
    await startRun();
  } catch (err) {
    showError(err);
  }
}

function togglePause() {
  if (!state.active) return;
  state.paused = !state.paused;
  setPauseButton();
  if (state.paused) setState('running', 'Paused');
  else {
    setState('running');
    release();
  }
}

function setPauseButton() {
  const b = $('#pause');
  b.textContent = state.paused ? 'Resume' : 'Pause';
  b.setAttribute('aria-pressed', String(state.paused));
}

function resetRun() {
  stopRun();
  state.paused = false;
  state.history = [];
  state.lastReport = null;
  state.overlay = null;
  state.limit = 0;
  setPauseButton();
  $('#pause').disabled = true;
  clearResult();
  drawGa();
  placeholder($('#overlay'), 'Press Run: the overlay follows the best angle');
  if (document.body.dataset.state !== 'error') setState('idle');
}

function showTruth() {
  $('#test-truth').textContent = state.truth != null ? `turned by ${state.truth}°` : 'turned by ?';
}

function drawGa() {
  const r = state.lastReport;
  drawDial($('#dial'), r, state.truth);
  let limit = state.limit;
  if (!limit) {
    try { limit = defaultLimit(readOptions()); } catch { limit = 0; }
  }
  drawChart($('#fitness-chart'), state.history, limit);
  $('#generation').textContent = String(r ? r.generation : 0);
  $('#generation-limit').textContent = state.limit ? ` of at most ${state.limit}` : '';
  $('#live-best').textContent = r ? `${r.bestAngleDeg.toFixed(2)}° (fitness ${r.bestFitness.toFixed(3)})` : '—';
  $('#live-evals').textContent = r ? String(r.evaluations) : '—';
}

const fmt = (v, d = 2) => (Number.isFinite(v) ? v.toFixed(d) : '—');

/** How far an estimate is from a known angle: the library's angle error modulo the turn that maps the object onto
 * itself (360 / k for k-fold symmetry, so the nearest equivalent angle counts). */
const errorOf = async (known, e) => (known == null ? null : (await worker()).angleError(known, e.angleDeg, 360 / Math.max(1, e.symmetryOrder)));

async function finish(result, truth, token) {
  const { overlay, computeMs, ...e } = result; // the library's estimate, and what the worker adds
  state.active = false;
  $('#pause').disabled = true;
  drawGa();
  drawImage($('#overlay'), overlay ?? state.overlay); // at the final, refined estimate
  const error = await errorOf(truth, e);
  if (token !== state.runToken) return;
  state.found.reference = bboxOf(e.referenceLocation);
  state.found.test = bboxOf(e.location);
  drawOriginal('reference');
  drawOriginal('test');
  const wall = performance.now() - state.startedAt;
  $('#result-angle').textContent = fmt(e.angleDeg, 2);
  $('#result-fitness').textContent = fmt(e.fitness, 4);
  $('#result-confidence').textContent = fmt(e.confidence, 3);
  $('#result-symmetry').textContent = e.symmetryOrder === 0 ? '0 (circular)' : e.symmetryOrder === 1 ? '1 (none)' : `${e.symmetryOrder}-fold`;
  $('#result-equivalents').textContent = e.equivalentAnglesDeg.length ? e.equivalentAnglesDeg.map((a) => `${fmt(a, 1)}°`).join(', ') : '—';
  $('#result-generations').textContent = String(e.generations);
  $('#result-evaluations').textContent = String(e.evaluations);
  $('#result-time').textContent = `${fmt(computeMs, 0)} ms compute · ${fmt(wall / 1000, 1)} s shown`;
  $('#result-mode').textContent = e.mode + (e.ambiguous ? ' · ambiguous' : '');
  showSeed(e.seed);
  const truthLine = $('#result-truth');
  truthLine.replaceChildren();
  if (truth != null && error != null) {
    const span = document.createElement('span');
    span.className = error <= 1 ? 'ok' : 'bad';
    span.textContent = `error ${fmt(error, 2)}°`;
    truthLine.append(`True angle ${truth}° (${state.truthSource}) · `, span);
  } else {
    truthLine.textContent = 'True angle unknown for this pair.';
  }
  state.lastRun = {
    tool: 'ga-orient demo page',
    date: new Date().toISOString(),
    reference: state.images.reference,
    test: state.images.test,
    trueAngleDeg: truth,
    options: state.options,
    estimate: e,
    computeMs,
    wallMs: wall,
    // The reports as the library gave them; typed arrays as plain arrays, for JSON.
    generations: state.history.map((r) => ({ ...r, angles: Array.from(r.angles), fitnesses: Array.from(r.fitnesses) })),
  };
  $('#download-json').disabled = false;
  setState('done', `Done — ${fmt(e.angleDeg, 2)}° CCW`);
}

function clearResult() {
  for (const id of ['fitness', 'confidence', 'symmetry', 'equivalents', 'generations', 'evaluations', 'time', 'mode']) {
    $(`#result-${id}`).textContent = '—';
  }
  $('#result-angle').textContent = '';
  $('#result-truth').textContent = '';
  $('#download-json').disabled = true;
}

/** The seed of the current or last run (given, or drawn by the library), so that it can be replayed. */
function showSeed(seed) {
  $('#result-seed').textContent = seed == null ? '—' : String(seed);
  $('#reuse-seed').disabled = seed == null;
  document.body.dataset.seed = seed == null ? '' : String(seed);
}

function download(name, text, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// ---------------------------------------------------------------------------------------------------------------
// Evaluate: the Fig. 3 table on the current reference.

async function evaluate() {
  clearError();
  const text = $('#eval-angles').value;
  const angles = text.split(/[\s,;]+/).filter(Boolean).map(Number);
  if (!angles.length || angles.some((a) => !Number.isFinite(a) || a < 0 || a > 360)) {
    return showError('Induced angles must be numbers from 0 to 360, separated by commas.');
  }
  if (!state.images.reference) return showError('Choose a reference image first.');
  let options;
  try { options = readOptions(); } catch (err) { return showError(err); }
  resetRun();
  const body = $('#eval-table tbody');
  body.replaceChildren();
  state.evalRows = [];
  const rows = angles.map((a, i) => {
    const tr = document.createElement('tr');
    tr.className = 'pending';
    tr.innerHTML = `<td>${i + 1}</td><td>${fmt(a, 1)}</td><td>…</td><td></td><td></td><td></td><td></td>`;
    body.append(tr);
    return tr;
  });
  $('#eval-summary').textContent = '…';
  $('#download-csv').disabled = true;
  const busy = ['#evaluate', '#run', '#step', '#make-test'].map((id) => $(id));
  for (const b of busy) b.disabled = true;
  setState('running', `Evaluating ${angles.length} induced angles…`);
  try {
    const w = await worker();
    const reference = state.pixels.reference;
    // Each induced angle: the paper's protocol (the reference turned by the library), estimated in the worker.
    for (const [index, induced] of angles.entries()) {
      const test = await w.rotateImage(reference, induced);
      const e = await w.estimatePair(reference, test, options);
      const err = await errorOf(induced, e); // the library's angle error, up to the object's symmetry
      state.evalRows.push({ induced, estimated: e.angleDeg, error: err, fitness: e.fitness, confidence: e.confidence, ms: e.computeMs });
      const tr = rows[index];
      tr.className = '';
      const cells = tr.children;
      cells[2].textContent = fmt(e.angleDeg, 2);
      cells[3].textContent = fmt(err, 2);
      cells[3].className = err <= 1 ? 'err-ok' : 'err-bad';
      cells[4].textContent = fmt(e.fitness, 3);
      cells[5].textContent = fmt(e.confidence, 2);
      cells[6].textContent = `${fmt(e.computeMs, 0)} ms`;
      setState('running', `Evaluating… ${state.evalRows.length} of ${angles.length}`);
    }
    const errs = state.evalRows.map((r) => r.error);
    const mean = errs.reduce((s, v) => s + v, 0) / errs.length;
    $('#eval-summary').textContent = `${fmt(mean, 2)}° / ${fmt(Math.max(...errs), 2)}°`;
    $('#download-csv').disabled = false;
    setState('done', `Evaluated ${angles.length} angles — mean error ${fmt(mean, 2)}°`);
  } catch (err) {
    $('#eval-summary').textContent = '—';
    showError(err);
  } finally {
    for (const b of busy) b.disabled = false;
  }
}

function evalCsv() {
  const head = 'induced_deg,estimated_deg,error_deg,fitness,confidence,time_ms';
  const lines = state.evalRows.map((r) => [r.induced, r.estimated.toFixed(3), r.error.toFixed(3), r.fitness.toFixed(4), r.confidence.toFixed(3), r.ms.toFixed(1)].join(','));
  return `${[head, ...lines].join('\n')}\n`;
}

// ---------------------------------------------------------------------------------------------------------------
// Live camera: frames are the test image, each estimated against a reference prepared once in the worker; one
// estimate in flight at a time, the next frame as soon as it is answered.
// Frames are shrunk to this longest side before they are sent: the library cuts about the object itself, so a tool
// that is a fifth of the frame still gets enough pixels.
const LIVE_SIDE = 640;

function grabFrame(video, maxSide) {
  const s = Math.min(1, maxSide / Math.max(video.videoWidth, video.videoHeight));
  const w = Math.max(1, Math.round(video.videoWidth * s));
  const h = Math.max(1, Math.round(video.videoHeight * s));
  const canvas = new OffscreenCanvas(w, h);
  const g = canvas.getContext('2d', { willReadFrequently: true });
  g.drawImage(video, 0, 0, w, h);
  const d = g.getImageData(0, 0, w, h);
  return { width: w, height: h, data: d.data };
}

async function toggleCamera() {
  if (state.camera) return stopCamera();
  clearError();
  if (!navigator.mediaDevices?.getUserMedia) return showError('This browser offers no camera access (getUserMedia).');
  const video = $('#camera-video');
  try {
    const stream = await navigator.mediaDevices.getUserMedia({ video: { width: { ideal: 640 }, height: { ideal: 480 } }, audio: false });
    state.camera = { stream, count: 0, times: [], started: performance.now() };
    video.srcObject = stream;
    await video.play();
  } catch (err) {
    state.camera = null;
    return showError(`Camera unavailable: ${err.message}`);
  }
  $('#camera-panel').hidden = false;
  $('#camera').textContent = 'Stop camera';
  $('#camera').setAttribute('aria-pressed', 'true');
  $('#camera-reference').disabled = false;
  document.body.dataset.camera = 'on';
  liveLoop(state.camera);
}

function stopCamera() {
  const cam = state.camera;
  if (!cam) return;
  state.camera = null;
  for (const t of cam.stream.getTracks()) t.stop();
  $('#camera-video').srcObject = null;
  $('#camera').textContent = 'Start camera';
  $('#camera').setAttribute('aria-pressed', 'false');
  $('#camera-reference').disabled = true;
  $('#live-status').textContent = 'Camera stopped.';
  document.body.dataset.camera = 'off';
}

// The reference prepared in the worker for the live camera and the scene: made once for the current reference
// image and options, so each frame only segments the frame (the same bits as estimating the pair).
let prepared = null; // { image, key, handle: a promise of the PreparedReference }

function preparedReference(w, options) {
  const image = state.pixels.reference;
  const key = JSON.stringify(options);
  if (!prepared || prepared.image !== image || prepared.key !== key) {
    // The worker runs the calls already sent on the old one before it releases it.
    prepared?.handle.then((h) => w.release(h), () => {});
    const mine = { image, key, handle: w.prepare(image, options) };
    mine.handle.catch(() => { if (prepared === mine) prepared = null; }); // a failed prepare is not kept
    prepared = mine;
  }
  return prepared.handle;
}

async function liveLoop(cam) {
  const video = $('#camera-video');
  while (state.camera === cam) {
    if (!state.images.reference) {
      $('#live-status').textContent = 'Choose a reference image (or press “Frame → reference”).';
    } else if (video.videoWidth) {
      try {
        const w = await worker();
        const reference = await preparedReference(w, readOptions());
        // The frame is fresh: its buffer is handed over, not copied.
        const e = await w.estimate(reference, grabFrame(video, LIVE_SIDE), { transfer: true });
        if (state.camera !== cam) return;
        cam.count++;
        cam.times.push(performance.now());
        cam.times = cam.times.filter((t) => t > performance.now() - 3000);
        $('#live-angle').textContent = fmt(e.angleDeg, 1);
        $('#live-confidence').textContent = fmt(e.confidence, 2);
        $('#live-fitness').textContent = fmt(e.fitness, 3);
        $('#live-count').textContent = String(cam.count);
        const rate = cam.times.length / Math.min(3, Math.max(0.001, (performance.now() - cam.started) / 1000));
        $('#live-rate').textContent = `${rate.toFixed(1)} /s · ${fmt(e.computeMs, 0)} ms`;
        $('#live-status').textContent = `Live: ${e.mode} mode against ${state.images.reference.name}.`;
        document.body.dataset.liveCount = String(cam.count);
        document.body.dataset.liveRate = rate.toFixed(1);
      } catch (err) {
        if (state.camera !== cam) return;
        // A frame without an object is normal on a live feed: say so here, keep going.
        $('#live-status').textContent = err.code === 'NO_OBJECT' ? `Nothing to measure in this frame: ${err.message}` : `No estimate for this frame: ${err.message}`;
      }
    }
    // Yield to the page between frames (and wait a little while there is nothing to estimate).
    await sleep(state.images.reference && video.videoWidth ? 0 : 100);
  }
}

async function frameToReference() {
  if (!state.camera) return;
  clearError();
  const image = grabFrame($('#camera-video'), LIVE_SIDE);
  const token = ++state.loadToken.reference;
  try {
    const result = await (await worker()).threshold(image);
    if (token !== state.loadToken.reference) return;
    setRoi(null);
    showThresholded('reference', { image, result }, 'camera frame');
    state.truth = null;
    afterInputChange();
  } catch (err) {
    showError(err);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Scene: every copy of the reference's object in a frame with many tools (the prepared reference's find(), in the
// worker), each outlined by its oriented box and labelled with its angle and score, best first.

/** Loads a file (or fetched blob) as the scene, then finds the reference's object in it. */
async function loadScene(blob, name) {
  const token = ++state.sceneToken;
  clearError();
  $('#scene-sample').setAttribute('aria-pressed', 'false');
  try {
    const image = await readImage(blob, name, 'scene');
    if (token !== state.sceneToken) return false;
    state.scene = { name, image };
    $('#scene-name').textContent = `${name} · ${image.width} × ${image.height}`;
    $('#scene-drop').classList.add('loaded');
    await findInScene();
    return true;
  } catch (err) {
    if (token === state.sceneToken) showError(err);
    return false;
  }
}

/** Finds every copy of the current reference in the scene shown (a newer call or scene aborts this one). */
async function findInScene() {
  const scene = state.scene;
  if (!scene) return;
  state.sceneFind?.abort();
  const controller = new AbortController();
  state.sceneFind = controller;
  drawOutlines($('#scene-canvas'), scene.image, []);
  $('#scene-list').replaceChildren();
  const body = document.body.dataset;
  if (!state.images.reference) {
    $('#scene-count').textContent = 'no reference yet';
    $('#scene-status').textContent = 'Choose a reference image: its object is looked for in the scene.';
    return;
  }
  body.sceneState = 'finding';
  const reference = state.images.reference.name;
  $('#scene-count').textContent = 'finding…';
  $('#scene-status').textContent = `Looking for every copy of ${reference}…`;
  try {
    const w = await worker();
    const handle = await preparedReference(w, readOptions());
    const found = await w.find(handle, scene.image, undefined, { signal: controller.signal });
    if (state.sceneFind !== controller) return;
    const copies = found.detections;
    drawOutlines($('#scene-canvas'), scene.image, copies.map((d, i) => ({
      corners: d.orientedBox.corners,
      label: `${i + 1} · ${fmt(d.angleDeg, 1)}° · ${fmt(d.score, 2)}`,
    })));
    $('#scene-list').replaceChildren(...copies.map((d) => {
      const li = document.createElement('li');
      li.textContent = `${fmt(d.angleDeg, 2)}° CCW · score ${fmt(d.score, 3)} · at x ${fmt(d.location.centroidX, 0)}, y ${fmt(d.location.centroidY, 0)}`;
      return li;
    }));
    const n = copies.length;
    $('#scene-count').textContent = n === 1 ? '1 copy' : `${n} copies`;
    const what = n === 0 ? `No copy of ${reference} found` : n === 1 ? `One copy of ${reference} found` : `${n} copies of ${reference} found, best first`;
    $('#scene-status').textContent = `${what} (${fmt(found.computeMs, 0)} ms in the worker, seed ${found.seed}).`;
    body.sceneCount = String(n);
    body.sceneAngles = copies.map((d) => d.angleDeg).join(',');
    body.sceneCorners = copies.map((d) => d.orientedBox.corners.map((c) => c.map(Math.round).join(',')).join(' ')).join(';');
    body.sceneMs = String(found.computeMs);
    body.sceneState = 'done';
  } catch (err) {
    if (state.sceneFind !== controller || err.code === 'ABORTED') return;
    $('#scene-count').textContent = 'not searched';
    $('#scene-status').textContent = `No search: ${err.message}`;
    body.sceneState = 'error';
    showError(err);
  }
}

async function loadSceneSample(button) {
  try {
    const [reference, scene] = await Promise.all([SCENE_SAMPLE.reference, SCENE_SAMPLE.scene].map(async (file) => {
      const res = await fetch(`samples/${file}`);
      if (!res.ok) throw new Error(`could not load samples/${file} (HTTP ${res.status})`);
      return res.blob();
    }));
    state.scene = null; // not searched for the new reference before it is replaced
    if (!(await loadImage('reference', reference, SCENE_SAMPLE.reference))) return;
    if (await loadScene(scene, SCENE_SAMPLE.scene)) button.setAttribute('aria-pressed', 'true');
  } catch (err) {
    showError(err);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Region of interest: dragged on the reference; the library looks only inside it (`referenceRoi`).

function setRoi(roi) {
  state.roi = roi;
  $('#clear-roi').hidden = !roi;
  $('#reference-roi').textContent = roi
    ? `Region of interest: x ${roi.x}, y ${roi.y}, ${roi.width} × ${roi.height} px`
    : 'Drag on the image to set a region of interest.';
  document.body.dataset.referenceRoi = roi ? [roi.x, roi.y, roi.width, roi.height].join(',') : '';
}

/** Applies a region of interest (or none): the reference is thresholded again inside it. */
async function applyRoi(roi) {
  clearError();
  const token = ++state.loadToken.reference;
  try {
    const image = state.pixels.reference;
    const result = await (await worker()).threshold(image, roi ? { roi } : undefined);
    if (token !== state.loadToken.reference) return;
    setRoi(roi);
    showThresholded('reference', { image, result }, state.images.reference.name);
    resetRun();
    setState('idle', roi ? 'Region of interest set on the reference' : 'Region of interest cleared');
  } catch (err) {
    if (token !== state.loadToken.reference) return;
    drawOriginal('reference');
    showError(`No object inside that region of the reference: ${err.message}`);
  }
}

function setupRoi() {
  const canvas = $('#reference-original');
  const frame = canvas.closest('.frame');
  let start = null;
  let drag = null;
  const rect = (a, b) => {
    const x = Math.floor(Math.min(a.x, b.x));
    const y = Math.floor(Math.min(a.y, b.y));
    return { x, y, width: Math.ceil(Math.max(a.x, b.x)) - x, height: Math.ceil(Math.max(a.y, b.y)) - y };
  };
  frame.addEventListener('pointerdown', (e) => {
    if (!state.pixels.reference) return;
    start = canvasPoint(canvas, e);
    drag = null;
    frame.setPointerCapture(e.pointerId);
  });
  frame.addEventListener('pointermove', (e) => {
    if (!start) return;
    drag = rect(start, canvasPoint(canvas, e));
    drawOriginal('reference', drag);
  });
  frame.addEventListener('pointerup', () => {
    if (!start) return;
    const r = drag;
    start = null;
    drag = null;
    // A click (or a tiny drag) chooses a file, as on the test panel.
    if (!r || r.width < 8 || r.height < 8) {
      drawOriginal('reference');
      $('#reference-input').click();
      return;
    }
    applyRoi(r);
  });
  frame.addEventListener('click', () => { if (!state.pixels.reference) $('#reference-input').click(); });
  $('#clear-roi').addEventListener('click', () => applyRoi(null));
}

// ---------------------------------------------------------------------------------------------------------------

function setupControls() {
  $('#run').addEventListener('click', run);
  $('#pause').addEventListener('click', togglePause);
  $('#step').addEventListener('click', stepOnce);
  $('#reset').addEventListener('click', () => { clearError(); resetRun(); setState('idle'); });
  $('#evaluate').addEventListener('click', evaluate);
  $('#eval-random').addEventListener('click', () => {
    $('#eval-angles').value = Array.from({ length: 6 }, () => (Math.random() * 360).toFixed(1)).join(', ');
  });
  $('#download-json').addEventListener('click', () => {
    if (state.lastRun) download('ga-orient-run.json', `${JSON.stringify(state.lastRun, null, 2)}\n`, 'application/json');
  });
  $('#download-csv').addEventListener('click', () => download('ga-orient-evaluation.csv', evalCsv(), 'text/csv'));
  $('#camera').addEventListener('click', toggleCamera);
  $('#camera-reference').addEventListener('click', frameToReference);
  $('#mode').addEventListener('change', showDefaults);
  $('#reuse-seed').addEventListener('click', () => {
    if (document.body.dataset.seed) $('#seed').value = document.body.dataset.seed;
  });
  for (const id of ['#mode', '#generations']) $(id).addEventListener('change', () => { if (!state.active && !state.history.length) drawGa(); });
}

/** The library's defaults in the option fields: what a run uses where a field is left empty. */
function showDefaults() {
  const d = state.defaults;
  if (!d) return;
  const mode = $('#mode').value;
  const auto = (v) => (v == null ? 'auto' : `auto (${v})`);
  $('#population').placeholder = auto(d.populationSize[mode]);
  $('#generations').placeholder = auto(d.generations[mode]);
  $('#working-size').placeholder = `${d.workingSize} px`;
  $('#seed').placeholder = d.seed == null ? 'random' : String(d.seed);
}

async function main() {
  setupInputs();
  setupControls();
  drawGa();
  placeholder($('#overlay'), 'Press Run: the overlay follows the best angle');
  try {
    state.defaults = (await library).defaults;
  } catch (err) {
    showError(`The WebAssembly module could not be loaded (${err.message}). Build it with: bash scripts/build-wasm.sh`);
    return;
  }
  $('#mode').value = state.defaults.mode;
  showDefaults();
  drawGa();
  document.body.dataset.wasm = 'ready';
  setState('idle', 'Library ready');
  // Something to look at straight away, unless the user already chose images.
  if (!state.loadToken.reference && !state.loadToken.test) loadSample(SAMPLES[0], document.querySelector('#samples .sample'));
}

main();
