// The Vite recipe (README): Vite's `?url` import gives the .wasm's URL, in the dev server and in `vite build`
// alike, and init() fetches it. (The package's own default, `new URL(…, import.meta.url)`, does not survive the dev
// server's dependency pre-bundling: it fetches index.html instead.)
import init, { estimate } from "ga-orient";
import wasmUrl from "ga-orient/ga_orient_bg.wasm?url";
import { report } from "./app.js";

report(() => init({ module_or_path: wasmUrl }), estimate);
