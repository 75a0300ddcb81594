// Runs worker-api-scenario.mjs in Node from the project that installed the tarball: `ga-orient/worker` there is the
// worker_threads client. Prints one JSON line for run.mjs.
import { readFileSync } from "node:fs";
import { Worker } from "node:worker_threads";
import * as ga from "ga-orient";
import { createWorker } from "ga-orient/worker";
import { scenario } from "./worker-api-scenario.mjs";

const samples = process.argv[2];
const file = (name) => readFileSync(`${samples}/${name}`);
const out = await scenario({ ga, createWorker, load: async (name) => ga.decodeImage(file(name)),
  bytes: async (name) => new Uint8Array(file(name)).buffer,
  makeWorker: () => new Worker(new URL("./node_modules/ga-orient/worker-thread-node.js", import.meta.url)),
});
console.log(JSON.stringify(out));
