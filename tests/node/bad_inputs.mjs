// The bad-input corpus (tests/fixtures/bad/manifest.csv) through the wasm build in Node, plus the JS-boundary
// validation of issue 7: every failure is a thrown Error with a useful message (naming the field for options and
// image fields), never a trap, and the same module keeps working afterwards.
//
//   node tests/node/bad_inputs.mjs          (needs pkg/ from scripts/build-wasm.sh)
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { dirname, join } from "node:path";
import assert from "node:assert/strict";
import * as ga from "../../pkg/node.js";
import { angleDiff as angleError } from "../support/angles.mjs";

const root = join(dirname(fileURLToPath(import.meta.url)), "..", "..");
const badDir = join(root, "tests", "fixtures", "bad");

/** Splits one CSV line, honouring double quotes (Python's csv module quotes fields with commas). */
function csvFields(line) {
  const out = [];
  let cur = "";
  let quoted = false;
  for (let i = 0; i < line.length; i++) {
    const c = line[i];
    if (c === '"' && quoted && line[i + 1] === '"') {
      cur += '"';
      i++;
    } else if (c === '"') quoted = !quoted;
    else if (c === "," && !quoted) {
      out.push(cur);
      cur = "";
    } else cur += c;
  }
  out.push(cur);
  return out;
}

function manifest() {
  const [header, ...lines] = readFileSync(join(badDir, "manifest.csv"), "utf8").split("\n").filter((l) => l);
  const names = csvFields(header);
  return lines.map((l, i) => {
    const f = csvFields(l);
    const row = Object.fromEntries(names.map((n, k) => [n, f[k]]));
    row.line = i + 2;
    return row;
  });
}


/** Runs `fn`, which must throw an Error whose message contains every needle. */
function throwsWith(fn, needles, what) {
  let thrown;
  try {
    fn();
  } catch (e) {
    thrown = e;
  }
  assert.ok(thrown !== undefined, `${what}: did not throw`);
  assert.ok(thrown instanceof Error, `${what}: threw a non-Error ${String(thrown)}`);
  for (const n of needles) assert.ok(thrown.message.includes(n), `${what}: message ${JSON.stringify(thrown.message)} lacks ${JSON.stringify(n)}`);
  assert.ok(!/unreachable|RuntimeError/.test(thrown.message), `${what}: a trap, not an error: ${thrown.message}`);
  return thrown;
}

const read = (p) => new Uint8Array(readFileSync(p));
/** A Uint8ClampedArray of `n` bytes whose buffer has been transferred away: detached, it reads as empty. */
const detachedArray = (n, Type = Uint8ClampedArray) => {
  const a = new Type(n);
  structuredClone(a.buffer, { transfer: [a.buffer] });
  return a;
};
const failures = [];
let checked = 0;
const rows = manifest();
for (const row of rows) {
  const label = `manifest line ${row.line} (${row.file} as ${row.role}, ${row.mode}: ${row.notes})`;
  try {
    const fixture = read(join(badDir, row.file));
    const partner = read(join(root, row.partner));
    // The fixture on its own decodes to the stated size, or throws.
    if (row.decoded) {
      const img = ga.decodeImage(fixture);
      assert.equal(`${img.width}x${img.height}`, row.decoded, `${label}: decoded size`);
      assert.equal(img.data.length, 4 * img.width * img.height, `${label}: RGBA length`);
    } else {
      throwsWith(() => ga.decodeImage(fixture), [], `${label}: decode`);
    }
    const run = () => {
      const [ref, test] = row.role === "test" ? [partner, fixture] : [fixture, partner];
      return ga.estimate(ga.decodeImage(ref), ga.decodeImage(test), { mode: row.mode, seed: 1 });
    };
    if (row.expected === "ok") {
      const e = run();
      assert.ok(e.angleDeg >= 0 && e.angleDeg < 360, `${label}: angle ${e.angleDeg} out of range`);
      const err = angleError(e.angleDeg, Number(row.angle_deg), Number(row.period_deg));
      assert.ok(err <= Number(row.tolerance_deg), `${label}: ${e.angleDeg.toFixed(3)}° is ${err.toFixed(3)}° from ${row.angle_deg}°`);
    } else {
      throwsWith(run, [row.message], label);
    }
    checked++;
  } catch (e) {
    failures.push(e.message);
  }
}

// --- JS-boundary validation: wrong types, bad sizes, bad options, each naming what is wrong -----------------
const ref = ga.decodeImage(read(join(root, "samples", "sil_key_a.png")));
const test = ga.decodeImage(read(join(root, "samples", "sil_key_a_rot320.png")));
const img = (width, height, data) => ({ width, height, data });
const boundary = [
  ["decodeImage(string)", () => ga.decodeImage("not bytes"), ["decodeImage", "Uint8Array"]],
  ["decodeImage(undefined)", () => ga.decodeImage(undefined), ["decodeImage", "Uint8Array"]],
  ["decodeImage([1, 2, 3])", () => ga.decodeImage([1, 2, 3]), ["decodeImage", "Uint8Array"]],
  ["decodeImage(empty)", () => ga.decodeImage(new Uint8Array()), ["the file is empty"]],
  ["estimate(null, test)", () => ga.estimate(null, test), ["reference"]],
  ["estimate(ref, 42)", () => ga.estimate(ref, 42), ["test"]],
  ["estimate(ref, string)", () => ga.estimate(ref, "image.png"), ["test"]],
  ["data is a plain array", () => ga.estimate(img(100, 100, Array(40000).fill(0)), test), ["reference.data"]],
  ["data missing", () => ga.estimate(img(100, 100, undefined), test), ["reference.data"]],
  ["data is a Float32Array", () => ga.estimate(img(100, 100, new Float32Array(40000)), test), ["reference.data", "got a Float32Array"]],
  ["data is a plain object", () => ga.estimate(img(100, 100, { length: 40000 }), test), ["reference.data", "got an object"]],
  ["RGBA length 4wh - 1", () => ga.estimate(ref, img(100, 100, new Uint8ClampedArray(39999))), ["test", "39999 bytes", "40000"]],
  ["RGBA length 4wh + 4", () => ga.estimate(img(100, 100, new Uint8Array(40004)), test), ["reference", "40004 bytes"]],
  ["width 0", () => ga.estimate(img(0, 100, new Uint8Array(0)), test), ["reference.width"]],
  ["height -5", () => ga.estimate(ref, img(100, -5, new Uint8Array(0))), ["test.height"]],
  ["width 2.5", () => ga.estimate(ref, img(2.5, 100, new Uint8Array(1000))), ["test.width"]],
  ["width NaN", () => ga.estimate(ref, img(NaN, 100, new Uint8Array(0))), ["test.width"]],
  ["width '100'", () => ga.estimate(ref, img("100", 100, ref.data)), ["test.width"]],
  ["width 2^32", () => ga.estimate(ref, img(2 ** 32, 1, new Uint8Array(0))), ["test.width"]],
  ["60000 x 60000 declared", () => ga.estimate(ref, img(60000, 60000, new Uint8Array(16))), ["too large"]],
  ["threshold(1 x 1)", () => ga.threshold(img(1, 1, new Uint8Array(4))), ["too small"]],
  ["threshold(all white)", () => ga.threshold(img(20, 20, new Uint8Array(1600).fill(255))), ["no object found"]],
  ["seed NaN", () => ga.estimate(ref, test, { seed: NaN }), ["seed"]],
  ["seed -1", () => ga.estimate(ref, test, { seed: -1 }), ["seed"]],
  ["seed Infinity", () => ga.estimate(ref, test, { seed: Infinity }), ["seed"]],
  ["seed '7'", () => ga.estimate(ref, test, { seed: "7" }), ["seed"]],
  ["generations 0", () => ga.estimate(ref, test, { generations: 0 }), ["generations"]],
  ["generations Infinity", () => ga.estimate(ref, test, { generations: Infinity }), ["generations"]],
  ["generations -3", () => ga.estimate(ref, test, { generations: -3 }), ["generations"]],
  ["populationSize 1", () => ga.estimate(ref, test, { populationSize: 1 }), ["populationSize"]],
  ["populationSize 0", () => ga.estimate(ref, test, { mode: "paper", populationSize: 0 }), ["populationSize"]],
  ["populationSize NaN", () => ga.estimate(ref, test, { populationSize: NaN }), ["populationSize"]],
  ["populationSize 1.5", () => ga.estimate(ref, test, { populationSize: 1.5 }), ["populationSize"]],
  ["workingSize -1", () => ga.estimate(ref, test, { workingSize: -1 }), ["workingSize"]],
  ["workingSize 3", () => ga.estimate(ref, test, { workingSize: 3 }), ["workingSize"]],
  ["refineSize NaN", () => ga.estimate(ref, test, { refineSize: NaN }), ["refineSize"]],
  ["maxPixels 0", () => ga.estimate(ref, test, { maxPixels: 0 }), ["maxPixels"]],
  ["maxPixels -1", () => ga.estimate(ref, test, { maxPixels: -1 }), ["maxPixels"]],
  ["mode 'nope'", () => ga.estimate(ref, test, { mode: "nope" }), ["mode", "nope"]],
  ["mode 3", () => ga.estimate(ref, test, { mode: 3 }), ["mode"]],
  ["thresholds [1, 2]", () => ga.estimate(ref, test, { thresholds: [1, 2] }), ["thresholds"]],
  ["thresholds [1, 2, 300]", () => ga.estimate(ref, test, { thresholds: [1, 2, 300] }), ["thresholds"]],
  ["unknown option", () => ga.estimate(ref, test, { generation: 5 }), ["unknown option `generation`"]],
  ["options is a number", () => ga.estimate(ref, test, 5), ["options"]],
  ["Estimator with generations 0", () => new ga.Estimator(ref, test, { generations: 0 }), ["generations"]],
  ["Estimator with populationSize 1", () => new ga.Estimator(ref, test, { populationSize: 1 }), ["populationSize"]],
  ["Estimator(ref, undefined)", () => new ga.Estimator(ref, undefined), ["test"]],
  ["threshold unknown option", () => ga.threshold(ref, { seed: 1 }), ["unknown option `seed`"]],
  ["binarize(1 x 1)", () => ga.binarize(img(1, 1, new Uint8Array(4))), ["too small"]],
  ["binarize(all white)", () => ga.binarize(img(20, 20, new Uint8Array(1600).fill(255))), ["no object found"]],
  ["binarize data is a plain array", () => ga.binarize(img(100, 100, Array(40000).fill(0))), ["image.data"]],
  ["binarize RGBA length 4wh - 1", () => ga.binarize(img(100, 100, new Uint8Array(39999))), ["image", "39999 bytes"]],
  ["binarize(undefined)", () => ga.binarize(undefined), ["image"]],
  ["binarize workingSize", () => ga.binarize(ref, { workingSize: 50 }), ["unknown option `workingSize`"]],
  ["binarize thresholds [1, 2]", () => ga.binarize(ref, { thresholds: [1, 2] }), ["thresholds"]],
  ["binarize options is a string", () => ga.binarize(ref, "otsu"), ["options"]],
  ["rotateImage(ref, NaN)", () => ga.rotateImage(ref, NaN), ["angleDeg"]],
  ["rotateImage(ref, Infinity)", () => ga.rotateImage(ref, Infinity), ["angleDeg"]],
  ["rotateImage(ref, '30')", () => ga.rotateImage(ref, "30"), ["angleDeg"]],
  ["rotateImage fill [1, 2]", () => ga.rotateImage(ref, 30, [1, 2]), ["fill"]],
  ["angleError('1', 2)", () => ga.angleError("1", 2), ["angleError", "a must be a finite number"]],
  ["angleError(1, NaN)", () => ga.angleError(1, NaN), ["angleError", "b must be a finite number"]],
  ["angleError(1, 2, 0)", () => ga.angleError(1, 2, 0), ["angleError", "period must be positive"]],
  ["angleError(1, 2, '360')", () => ga.angleError(1, 2, "360"), ["angleError", "period"]],
  // A buffer transferred away (to a worker, say) is detached: an empty array, not a bare TypeError of the glue.
  ["data detached", () => ga.threshold(img(60, 60, detachedArray(60 * 60 * 4))), ["image", "0 bytes", "transferred"], "BAD_PIXELS"],
  ["Uint8Array data detached", () => ga.estimate(ref, img(60, 60, detachedArray(60 * 60 * 4, Uint8Array))), ["test", "transferred"], "BAD_PIXELS"],
  ["decodeImage(detached bytes)", () => ga.decodeImage(detachedArray(100, Uint8Array)), ["the file is empty"], "DECODE_FAILED"],
  ["decodeImage(detached ArrayBuffer)", () => ga.decodeImage(detachedArray(100).buffer), ["the file is empty"], "DECODE_FAILED"],
  // Messages that say what is wrong: the range a check applies, the field inside a region, numbers as JS writes them.
  ["maxObjects -1", () => new ga.Reference(ref).find(test, { maxObjects: -1 }), ["`maxObjects`", "1..=1000", "got -1"], "BAD_OPTION"],
  ["roi without height", () => ga.estimate(ref, test, { testRoi: { x: 0, y: 0, width: 50 } }), ["`testRoi.height`", "got undefined"], "BAD_OPTION"],
  ["roi.x 0.5", () => ga.estimate(ref, test, { testRoi: { x: 0.5, y: 0, width: 50, height: 50 } }), ["`testRoi.x`", "got 0.5"], "BAD_OPTION"],
  ["roi.x 1e-300", () => ga.threshold(ref, { roi: { x: 1e-300, y: 0, width: 50, height: 50 } }), ["`roi.x`", "got 1e-300"], "BAD_OPTION"],
  ["roi with an unknown key", () => ga.estimate(ref, test, { referenceRoi: { x: 0, y: 0, width: 50, heigth: 50 } }), ["`referenceRoi`", "unknown key `heigth`"], "BAD_OPTION"],
  ["minScore NaN", () => new ga.Reference(ref).find(test, { minScore: NaN }), ["`minScore`", "got NaN"], "BAD_OPTION"],
  ["scaleTolerance Infinity", () => new ga.Reference(ref).find(test, { scaleTolerance: Infinity }), ["`scaleTolerance`", "got Infinity"], "BAD_OPTION"],
  ["stepMany(Infinity)", () => new ga.Estimator(ref, test, { seed: 1 }).stepMany(Infinity), ["stepMany", "got Infinity"], "BAD_ARGUMENT"],
  // Node has no ImageData (nor canvases): the browser-only calls say so, with their own code.
  ["edgesImageData in Node", () => ga.edgesImageData(ga.threshold(ref)), ["edgesImageData", "no ImageData"], "NO_IMAGE_DATA"],
  ["drawEdges in Node", () => ga.drawEdges(ga.threshold(ref), {}), ["drawEdges", "no ImageData"], "NO_IMAGE_DATA"],
  ["edgesImageData(42)", () => ga.edgesImageData(42), ["edgesImageData", "threshold()"], "BAD_ARGUMENT"],
  ["overlayImageData in Node", () => new ga.Estimator(ref, test, { seed: 1 }).overlayImageData(), ["overlayImageData", "no ImageData"], "NO_IMAGE_DATA"],
  ["drawOverlay in Node", () => new ga.Estimator(ref, test, { seed: 1 }).drawOverlay(null), ["drawOverlay", "no ImageData"], "NO_IMAGE_DATA"],
  // A method's `this`: the glue would hand another class's object to wasm as it is (a trap), a freed one as null.
  ["Estimator.step on a Reference", () => ga.Estimator.prototype.step.call(new ga.Reference(ref)), ["Estimator.step()", "called on a Reference"], "BAD_ARGUMENT"],
  ["Reference.estimate on an Estimator", () => ga.Reference.prototype.estimate.call(new ga.Estimator(ref, test), test), ["Reference.estimate()", "called on an Estimator"], "BAD_ARGUMENT"],
  ["Estimator.best on a Reference", () => Object.getOwnPropertyDescriptor(ga.Estimator.prototype, "best").get.call(new ga.Reference(ref)), ["Estimator.best", "called on a Reference"], "BAD_ARGUMENT"],
  ["Reference.find on a plain object", () => ga.Reference.prototype.find.call({}, test), ["Reference.find()", "called on an Object"], "BAD_ARGUMENT"],
  ["Reference.free on undefined", () => ga.Reference.prototype.free.call(undefined), ["Reference.free()", "called on undefined"], "BAD_ARGUMENT"],
  ["a freed Reference", () => { const r = new ga.Reference(ref); r.free(); return r.estimate(test); }, ["Reference.estimate()", "has been freed"], "FREED"],
  ["a freed Estimator's getter", () => { const e = new ga.Estimator(ref, test); e.free(); return e.done; }, ["Estimator.done", "has been freed"], "FREED"],
  ["an Estimator not made by its constructor", () => Object.create(ga.Estimator.prototype).step(), ["Estimator.step()", "not made by its constructor"], "FREED"],
];
for (const [what, fn, needles, code] of boundary) {
  try {
    const e = throwsWith(fn, needles, what);
    if (code) assert.equal(e.code, code, `${what}: code`);
    checked++;
  } catch (e) {
    failures.push(e.message);
  }
}

// Every method and accessor of both classes (the glue's list, so a new one is covered too), called on what is not
// a live object of its class: another class's object, a freed one, a plain object, null. Each throws the coded
// Error; none reaches wasm, where another class's object trapped.
{
  const live = { Estimator: () => new ga.Estimator(ref, test, { seed: 1 }), Reference: () => new ga.Reference(ref, { seed: 1 }) };
  let members = 0;
  for (const [name, Class] of Object.entries({ Estimator: ga.Estimator, Reference: ga.Reference })) {
    const other = live[name === "Estimator" ? "Reference" : "Estimator"]();
    const freed = live[name]();
    freed.free();
    for (const key of Object.getOwnPropertyNames(Class.prototype)) {
      if (key === "constructor" || key.startsWith("__")) continue;
      const d = Object.getOwnPropertyDescriptor(Class.prototype, key);
      const member = d.value ?? d.get;
      members++;
      for (const [what, self, code] of [["another class's object", other, "BAD_ARGUMENT"], ["a plain object", {}, "BAD_ARGUMENT"],
        ["null", null, "BAD_ARGUMENT"], ["a freed object", freed, "FREED"]]) {
        if (key === "free" && self === freed) continue; // freeing twice does nothing (below)
        try {
          const e = throwsWith(() => member.call(self, test), [`${name}.${key}`], `${name}.${key} on ${what}`);
          assert.equal(e.code, code, `${name}.${key} on ${what}: code`);
          checked++;
        } catch (e) {
          failures.push(e.message);
        }
      }
    }
    other.free();
  }
  assert.ok(members >= 14, `only ${members} members of the two classes were swept`);
}

// Freeing twice, by hand or by `using` after free(), does nothing, and what was freed stays freed.
{
  const r = new ga.Reference(ref, { seed: 1 });
  const e = r.estimator(test);
  r.free();
  r.free();
  r[Symbol.dispose]?.();
  e.free();
  e[Symbol.dispose]?.();
  assert.equal(ga.Reference.prototype[Symbol.dispose] ?? ga.Reference.prototype.free, ga.Reference.prototype.free);
  assert.equal(r.__wbg_ptr, 0);
  checked++;
}

// What the page reads from the library instead of repeating it: its defaults and its angle difference. Plain
// `{ width, height, data }` objects (all Node has) are the images of every call above.
const d = ga.defaults();
assert.deepEqual(
  { ...d, populationSize: { ...d.populationSize }, generations: { ...d.generations } },
  {
    mode: "robust", seed: null, workingSize: 100, refineSize: 400, thresholds: "otsu", foldSymmetry: false, maxPixels: 40_000_000,
    populationSize: { robust: 24, paper: 10, exhaustive: null, moments: null },
    generations: { robust: 60, paper: 100, exhaustive: null, moments: null },
  },
);
assert.equal(ga.angleError(359, 1), 2);
assert.equal(ga.angleError(10, 185, 180), 5);
assert.equal(ga.angleError(10, 185, undefined), 175);
// Finite angles whose difference overflows are reduced first: 1e308 and −1e308 are a number, not NaN.
assert.ok(Number.isFinite(ga.angleError(1e308, -1e308)) && ga.angleError(1e308, -1e308) <= 180);
assert.equal(ga.angleError(1e308, 1e308), 0);

// --- Random combinations: images good and bad, options of every key with values in and out of range, through
// every entry point (seeded, so a failure replays). Each call returns or throws an Error, never traps.
const frame = ga.decodeImage(read(join(root, "samples", "real_20231102150041.jpg")));
const filled = (w, h, v) => img(w, h, Uint8ClampedArray.from({ length: 4 * w * h }, (_, i) => (i % 4 === 3 ? 255 : v(i >> 2))));
const goodImages = [ref, test, frame, filled(16, 16, (i) => (i * 37) & 255), filled(40, 30, (i) => (i % 40 < 20 ? 30 : 220))];
const badImages = [null, undefined, 5, "img", {}, img(2, 2, new Uint8Array(16)), img(3, 1000, new Uint8Array(12000)),
  img(2 ** 31, 2 ** 31, new Uint8Array(16)), img(-1, 2, new Uint8Array(16)), img(4, 4, [1, 2, 3]), filled(64, 64, () => 0)];
const values = [undefined, null, 0, -1, 1, 0.5, NaN, Infinity, -Infinity, 1e300, 2 ** 53, "", "7", true, {}, [], [1, 2, 3], () => 1, 10n];
const keys = ["mode", "seed", "workingSize", "refineSize", "thresholds", "generations", "populationSize", "roi", "referenceRoi",
  "testRoi", "scaleTolerance", "foldSymmetry", "maxObjects", "minScore", "maxPixels"];
let state = 0x9e3779b9;
const below = (n) => {
  state ^= state << 13; state >>>= 0; state ^= state >>> 17; state ^= state << 5; state >>>= 0;
  return state % n;
};
const pick = (a) => a[below(a.length)];
const anImage = () => (below(5) ? pick(goodImages) : pick(badImages));
const someOptions = () => {
  if (below(2) === 0) return below(2) ? { seed: below(5) } : undefined;
  if (below(5) === 0) return pick(values);
  const o = {};
  for (let k = below(4); k > 0; k--) {
    const key = pick(keys);
    o[key] = below(3) === 0 ? pick(values)
      : key.toLowerCase().endsWith("roi") ? { x: below(300) - 50, y: below(300) - 50, width: below(400) - 20, height: pick([0, 1, 10, 100, 1e9, NaN]) }
      : key === "thresholds" ? pick(["otsu", [1, 2, 3], [0, 0, 0], [255, 255, 255], [256, 0, 0], [-1, 0, 0]])
      : key === "mode" ? pick(["robust", "paper", "exhaustive", "moments", "nope"])
      : pick([0, 1, 16, 100, 400, 0.3, 2, 1e6]);
  }
  return o;
};
const calls = [
  ["estimate", () => ga.estimate(anImage(), anImage(), someOptions())],
  ["threshold", () => ga.threshold(anImage(), someOptions())],
  ["binarize", () => ga.binarize(anImage(), someOptions())],
  ["rotateImage", () => ga.rotateImage(anImage(), pick([0, 45, NaN, -720, "x"]), pick([undefined, [1, 2, 3], [300, 0, 0], "x"]))],
  ["Reference.estimate", () => { const r = new ga.Reference(anImage(), someOptions()); try { return r.estimate(anImage()); } finally { r.free(); } }],
  ["Reference.find", () => { const r = new ga.Reference(anImage(), someOptions()); try { return r.find(anImage(), someOptions()); } finally { r.free(); } }],
  ["Estimator", () => { const e = new ga.Estimator(anImage(), anImage(), someOptions()); try { e.step(); e.stepMany(pick([0, 3, -1, NaN, 1e9])); return e.run(); } finally { e.free(); } }],
];
const RANDOM_CALLS = 500;
let returned = 0;
for (let n = 0; n < RANDOM_CALLS; n++) {
  const [what, call] = pick(calls);
  try {
    call();
    returned++;
  } catch (e) {
    // A TypeError or a RangeError would be the JS glue failing (or this sweep calling what does not exist).
    if (!(e instanceof Error) || /unreachable|RuntimeError|TypeError|RangeError|panicked/.test(`${e.message} ${e.constructor.name}`)) {
      failures.push(`random call ${n} (${what}): ${e instanceof Error ? `${e.constructor.name}: ${e.message}` : `threw ${String(e)}`}`);
    }
  }
}
assert.ok(returned > 20, `only ${returned} of the random calls returned: the sweep must exercise the working paths too`);

// After all of that, the same module still works.
const e = ga.estimate(ref, test, { seed: 1 });
assert.ok(angleError(e.angleDeg, 320, 360) < 1, `after the errors: ${e.angleDeg}`);
const est = new ga.Estimator(ref, test, { mode: "paper", seed: 3 });
let report;
while ((report = est.step()) !== undefined) assert.equal(report.angles.length, 10);
est.free();

if (failures.length) {
  console.error(`${failures.length} failures:\n${failures.join("\n")}`);
  process.exit(1);
}
console.log(`ok: ${rows.length} manifest rows, ${boundary.length} boundary checks (${checked} passed) and ${RANDOM_CALLS} random calls (${returned} returned) through wasm in Node, module still usable`);
