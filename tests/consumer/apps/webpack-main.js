// The webpack 5 recipe (README): no loader and no option needed. webpack emits ga_orient_bg.wasm as an asset
// from the package's `new URL("ga_orient_bg.wasm", import.meta.url)`, so the default init() finds it.
import init, { estimate } from "ga-orient";
import { report } from "./app.js";

report(() => init(), estimate);
