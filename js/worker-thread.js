// The browser side of ga-orient/worker: a module Web Worker that loads the browser module (it fetches
// ga_orient_bg.wasm next to this file, or next to the bundle a bundler put it in) and serves the client.
import init, * as ga from "./ga_orient.js";
import { serve } from "./worker-serve.js";

serve(ga, init(), (msg, transfer) => self.postMessage(msg, transfer), (on) => self.addEventListener("message", (e) => on(e.data)));
