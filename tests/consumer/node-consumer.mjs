// Runs inside a throwaway project that has `npm install`ed the packed ga-orient tarball: imports the package by
// name from Node ESM, exactly as a user would, and prints one JSON line of results for run.mjs to check.
import { readFileSync } from "node:fs";

const [samples, casesJson] = process.argv.slice(2);
const cases = JSON.parse(casesJson);
// Importing the package reads, compiles and instantiates the wasm (the node entry calls initSync).
const t0 = performance.now();
const { default: init, decodeImage, estimate, threshold, binarize, rotateImage, Estimator } = await import("ga-orient");
await init(); // a no-op in Node, there for code shared with browsers
const out = { initMs: performance.now() - t0, estimates: [], errors: [] };

const load = (name) => decodeImage(readFileSync(`${samples}/${name}`));
for (const c of cases) {
  const e = estimate(load(c.reference), load(c.test), { mode: c.mode, seed: c.seed });
  out.estimates.push({ ...c, angleDeg: e.angleDeg, fitness: e.fitness, generations: e.generations });
}

// Errors are JS Errors with useful messages, and the module keeps working afterwards.
const ref = load(cases[0].reference);
// binarize() builds its result in a JS snippet the package ships (snippets/): its levels equal threshold()'s at
// full size, and its mask is a copy, not a view of wasm memory that a later call could overwrite.
const b = binarize(ref);
const maskCopy = Array.from(b.mask);
estimate(ref, rotateImage(ref, 40), { seed: 1 });
out.binarize = {
  levelsMatch: JSON.stringify(b.levels) === JSON.stringify(threshold(ref, { workingSize: 0 }).levels),
  shape: b.mask instanceof Uint8Array && b.mask.length === b.width * b.height && b.used.length === 3,
  stable: b.mask.every((v, i) => v === maskCopy[i]) && maskCopy.some((v) => v === 1),
};
const tryIt = (f) => {
  try {
    f();
    return null;
  } catch (e) {
    return { isError: e instanceof Error, message: String(e.message), code: e.code ?? null };
  }
};
out.errors.push(tryIt(() => estimate(ref, { width: 10, height: 10, data: new Uint8ClampedArray(399) })));
out.errors.push(tryIt(() => estimate(ref, ref, { seed: -1 })));
out.errors.push(tryIt(() => decodeImage(new Uint8Array([1, 2, 3]))));
out.errors.push(tryIt(() => threshold(ref, { wrkingSize: 50 })));
// decodeImage also takes an ArrayBuffer (what fetch's arrayBuffer() gives), as the .d.ts says.
const file = readFileSync(`${samples}/${cases[0].reference}`);
const fromBuffer = decodeImage(file.buffer.slice(file.byteOffset, file.byteOffset + file.byteLength));
out.arrayBuffer = fromBuffer.width === ref.width && fromBuffer.data.every((v, i) => v === ref.data[i]);
const est = new Estimator(ref, rotateImage(ref, 40), { seed: 1 });
// wasm-bindgen makes free() the class's [Symbol.dispose] (for `using`) where the runtime has Symbol.dispose.
out.disposable = typeof Symbol.dispose === "symbol" ? est[Symbol.dispose] === est.free : null;
est.stepMany(3);
out.stepped = { generation: est.generation, best: est.best?.angleDeg, done: est.done };
out.afterErrors = est.run().angleDeg;
est.free();
out.errors.push(tryIt(() => est.step())); // a freed object throws rather than trapping
out.afterFree = estimate(ref, rotateImage(ref, 40), { seed: 1 }).angleDeg;
console.log(JSON.stringify(out));
