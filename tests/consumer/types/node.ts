// A Node project: no DOM lib, @types/node. decodeImage takes what fs and fetch give.
import { readFile } from "node:fs/promises";
import init, { decodeImage, estimate, Estimator, type GaOrientError } from "ga-orient";
import { everything } from "./common.js";

await init();
const reference = decodeImage(await readFile("samples/sil_key_a.png")); // a Buffer is a Uint8Array
const test = decodeImage(await (await fetch("http://127.0.0.1:8000/sil_key_a_rot320.png")).arrayBuffer());
const e = estimate(reference, test, { seed: 1 });
console.log(e.angleDeg, e.seed, e.location.bbox);
try {
  new Estimator(reference, test, { populationSize: Number.NaN });
} catch (err) {
  console.log((err as GaOrientError).code, (err as Error).message);
}
console.log(await everything(reference, test, new Uint8Array(await readFile("node_modules/ga-orient/node/ga_orient_bg.wasm"))));

// The Worker API with Node's AbortSignal and a worker_threads Worker of the package's Node thread script.
import { Worker } from "node:worker_threads";
import { inWorker } from "./common.js";
const thread = new Worker(new URL("./node_modules/ga-orient/worker-thread-node.js", import.meta.url));
console.log(await inWorker(reference, test, new AbortController().signal, thread));
