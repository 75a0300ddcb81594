// The Vite recipe in TypeScript: the `?url` import is typed by vite/client (as in Vite's templates).
/// <reference types="vite/client" />
import init from "ga-orient";
import wasmUrl from "ga-orient/ga_orient_bg.wasm?url";

await init({ module_or_path: wasmUrl });
