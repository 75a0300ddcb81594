// The Node side of ga-orient/worker: a worker_threads Worker that loads the Node entry and serves the client.
import { parentPort } from "node:worker_threads";
import * as ga from "./node.js";
import { serve } from "./worker-serve.js";

serve(ga, Promise.resolve(), (msg, transfer) => parentPort.postMessage(msg, transfer), (on) => parentPort.on("message", on));
