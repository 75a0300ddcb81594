#!/usr/bin/env bash
# Builds the npm package in pkg/: two wasm modules of one API (profile wasm-release: LTO, one codegen unit, opt-level 3) —
# the browsers' without an image decoder, Node's (pkg/node/) with it — their JS bindings (wasm-bindgen --target web
# --weak-refs), wasm-opt from npm binaryen, a Node entry point and package.json.
#   bash scripts/build-wasm.sh            # → pkg/
#   bash scripts/build-wasm.sh --pack     # … and `npm pack` → pkg/ga-orient-<version>.tgz (path printed last)
# Environment: WASM_PROFILE (default wasm-release), WASM_OPT (default -O3; "none" to skip), OUT (default pkg).
set -euo pipefail
cd "$(dirname "$0")/.."

PROFILE=${WASM_PROFILE:-wasm-release}
WASM_OPT=${WASM_OPT:--O3}
OUT=${OUT:-pkg}
PACK=0
[ "${1:-}" = "--pack" ] && PACK=1

version=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -n1)
target=${CARGO_TARGET_DIR:-target}

# wasm-bindgen's text for init() and initSync() names types that only the DOM lib declares (RequestInfo,
# BufferSource, WebAssembly.*), so a TypeScript project without it (Node) could not compile the .d.ts. Those lines
# are rewritten with the same types spelled through IfDeclared (src/wasm/mod.rs): the DOM's own where the program
# declares them, stand-ins where not. The build fails if the generator's text changes, rather than ship it.
# tests/consumer/types/ compiles the installed .d.ts with and without the DOM lib.
portable_dts() { # .d.ts file
  sed -i \
    -e 's/^export type InitInput = RequestInfo | URL | Response | BufferSource | WebAssembly\.Module;$/export type InitInput = string | IfDeclared<"URL"> | IfDeclared<"Request"> | IfDeclared<"Response"> | SyncInitInput;/' \
    -e 's/^export type SyncInitInput = BufferSource | WebAssembly\.Module;$/export type SyncInitInput = ArrayBuffer | ArrayBufferView | WasmClass<"Module">;/' \
    -e 's/^\(    readonly [a-z_]*\): WebAssembly\.Memory;$/\1: WasmClass<"Memory", { readonly buffer: ArrayBuffer; grow(delta: number): number }>;/' \
    -e 's/^\(    readonly [a-z_]*\): WebAssembly\.Table;$/\1: WasmClass<"Table", unknown>;/' \
    "$1"
  if grep -n 'RequestInfo\|BufferSource\|WebAssembly\.' "$1" | grep -v '^[0-9]*: \+\*'; then
    echo "build-wasm.sh: wasm-bindgen's .d.ts names DOM-only types on the lines above; update portable_dts()" >&2
    exit 1
  fi
  cat >>"$1" <<'EOF'

/** `WebAssembly.K`'s instance type where the program's libs declare it (the DOM lib), else `Else`. */
export type WasmClass<K extends string, Else = never> =
  typeof globalThis extends { WebAssembly: { [P in K]: { prototype: infer T } } } ? T : Else;
EOF
}

# wasm-bindgen's glue hands `this.__wbg_ptr` to wasm as it is: a method called on an object of the other class
# (`Estimator.prototype.step.call(reference)`) reads memory of another type there and traps, and one called on a
# freed object throws a bare "null pointer passed to rust". So every method and accessor of the two classes checks
# its `this` first and throws the library's coded Error (BAD_ARGUMENT, FREED), and a second free() does nothing.
# The build fails if the glue stops keeping the handle in __wbg_ptr. tests/node/bad_inputs.mjs holds each case.
guard_glue() { # ga_orient.js file
  grep -q 'wasm\.reference_estimate(this\.__wbg_ptr' "$1" || {
    echo "build-wasm.sh: wasm-bindgen's glue no longer passes this.__wbg_ptr; update guard_glue()" >&2
    exit 1
  }
  cat >>"$1" <<'EOF'

// ga-orient (scripts/build-wasm.sh): each method and accessor checks its `this` before the glue passes it on.
function guardThis(Class, name) {
    const proto = Class.prototype;
    const fault = (code, message) => Object.assign(new Error(message), { code });
    const a = (noun) => `${/^[AEIOUaeiou]/.test(noun) ? "an" : "a"} ${noun}`;
    const kind = (v) => v === null || v === undefined ? String(v)
        : a(typeof v === "object" || typeof v === "function" ? v.constructor?.name || "object" : typeof v);
    const check = (self, what) => {
        if (!(self instanceof Class)) {
            throw fault("BAD_ARGUMENT", `${name}.${what} was called on ${kind(self)}, not on ${a(name)}`);
        }
        if (!self.__wbg_ptr) {
            throw fault("FREED", `${name}.${what}: this ${name} has been freed (free() or \`using\`), or was not made by its constructor`);
        }
    };
    for (const key of Object.getOwnPropertyNames(proto)) {
        if (key === "constructor" || key.startsWith("__")) continue;
        const d = Object.getOwnPropertyDescriptor(proto, key);
        if (key === "free") {
            const free = d.value;
            // Freeing twice is harmless, as `finally` blocks and `using` expect.
            d.value = function free_() { if (!(this instanceof Class)) check(this, "free()"); if (this.__wbg_ptr) free.call(this); };
        } else if (typeof d.value === "function") {
            const f = d.value;
            d.value = function (...args) { check(this, `${key}()`); return f.apply(this, args); };
        }
        if (d.get) { const get = d.get; d.get = function () { check(this, key); return get.call(this); }; }
        if (d.set) { const set = d.set; d.set = function (v) { check(this, key); set.call(this, v); }; }
        Object.defineProperty(proto, key, d);
    }
    if (Symbol.dispose) proto[Symbol.dispose] = proto.free;
}
guardThis(Estimator, "Estimator");
guardThis(Reference, "Reference");
EOF
}

# Two modules of one API: browsers decode images themselves, so theirs is built without the `decode` feature
# (`decodeImage` then throws NO_DECODER) and stays small; Node's has it. Separate target folders, so that neither
# build invalidates the other.
build() { # feature-flags, target dir, out dir
  cargo build --quiet --lib --target wasm32-unknown-unknown --profile "$PROFILE" $1 --target-dir "$2"
  mkdir -p "$3"
  wasm-bindgen --target web --weak-refs --out-dir "$3" --out-name ga_orient \
    "$2/wasm32-unknown-unknown/$PROFILE/ga_orient.wasm"
  portable_dts "$3/ga_orient.d.ts"
  guard_glue "$3/ga_orient.js"
  if [ "$WASM_OPT" != none ]; then
    [ -x node_modules/.bin/wasm-opt ] || npm install --no-audit --no-fund
    # wasm-opt is slow (20–60 s): reuse its output while the bindgen output is byte-identical.
    local key cache
    key=$(cat "$3/ga_orient_bg.wasm" <(echo "$WASM_OPT") | sha256sum | cut -c1-16)
    cache=target/wasm-opt-cache/$key.wasm
    if [ ! -f "$cache" ]; then
      mkdir -p target/wasm-opt-cache
      # shellcheck disable=SC2086
      node_modules/.bin/wasm-opt $WASM_OPT "$3/ga_orient_bg.wasm" -o "$cache.tmp"
      mv "$cache.tmp" "$cache"
    fi
    cp "$cache" "$3/ga_orient_bg.wasm"
  fi
}

rm -rf "$OUT"
build --no-default-features "$target" "$OUT"
build "" "$target/wasm-node" "$OUT/node"
rm -f "$OUT/node/package.json" "$OUT/node/.gitignore"

# The types name typed arrays with their buffer (`Uint8ClampedArray<ArrayBuffer>`, what `new ImageData()` wants
# since TypeScript 5.7); before 5.7 typed arrays are not generic and that is an error. TypeScript before 5.7
# gets this copy without the type arguments instead (the "types@<5.7" condition and typesVersions below).
mkdir -p "$OUT/ts5.6"
sed 's/\b\(Uint8ClampedArray\|Uint8Array\|Float64Array\|ArrayBufferView\)<ArrayBuffer>/\1/g' "$OUT/ga_orient.d.ts" >"$OUT/ts5.6/ga_orient.d.ts"

# ga-orient/worker (hand-written, js/): a promise client (worker.js; worker-node.js in Node) of the library run in a
# worker thread (worker-thread.js, worker-thread-node.js; both serve through worker-serve.js). Its .d.ts imports
# ./ga_orient.js, so the ts5.6/ copy next to that folder's types serves TypeScript before 5.7.
cp js/worker.js js/worker-node.js js/worker-thread.js js/worker-thread-node.js js/worker-serve.js js/worker.d.ts "$OUT/"
cp js/worker.d.ts "$OUT/ts5.6/"

# Node: load the bytes with fs and instantiate synchronously, so `import { estimate } from 'ga-orient'` just works;
# the default export is a no-op `init()` so code written for browsers (`await init()`) runs unchanged.
cat >"$OUT/node.js" <<'EOF'
import { readFileSync } from "node:fs";
import { initSync } from "./node/ga_orient.js";

// Node's module carries the image decoder (decodeImage); the browsers' one does not.
const exports = initSync({ module: readFileSync(new URL("./node/ga_orient_bg.wasm", import.meta.url)) });

export * from "./node/ga_orient.js";

/** Already initialised in Node; returns the wasm exports like the browser's `init()`. */
export default async function init() {
  return exports;
}
EOF

cat >"$OUT/package.json" <<EOF
{
  "name": "ga-orient",
  "version": "$version",
  "description": "In-plane orientation of an industrial object in a test image relative to a reference image: per-channel thresholding and a genetic algorithm, in WebAssembly",
  "license": "MIT OR Apache-2.0",
  "type": "module",
  "main": "./node.js",
  "module": "./ga_orient.js",
  "browser": "./ga_orient.js",
  "types": "./ga_orient.d.ts",
  "typesVersions": { "<5.7": { "*": ["ts5.6/*"] } },
  "exports": {
    ".": {
      "types@<5.7": "./ts5.6/ga_orient.d.ts",
      "types": "./ga_orient.d.ts",
      "node": "./node.js",
      "browser": "./ga_orient.js",
      "default": "./ga_orient.js"
    },
    "./worker": {
      "types@<5.7": "./ts5.6/worker.d.ts",
      "types": "./worker.d.ts",
      "node": "./worker-node.js",
      "default": "./worker.js"
    },
    "./worker-thread": "./worker-thread.js",
    "./ga_orient_bg.wasm": "./ga_orient_bg.wasm",
    "./package.json": "./package.json"
  },
  "files": ["ga_orient.js", "ga_orient.d.ts", "ts5.6/", "ga_orient_bg.wasm", "ga_orient_bg.wasm.d.ts", "snippets/", "node/", "node.js", "worker.js", "worker.d.ts", "worker-node.js", "worker-thread.js", "worker-thread-node.js", "worker-serve.js", "README.md"],
  "sideEffects": false,
  "keywords": ["orientation", "genetic-algorithm", "image", "webassembly", "wasm"]
}
EOF

cat >"$OUT/README.md" <<'EOF'
# ga-orient (WebAssembly)

Estimates the in-plane orientation (0–360°, counter-clockwise on screen) of an object in a test image relative to
a reference image: per-channel gray-level thresholding and a genetic algorithm.

```js
import init, { estimate, Estimator } from "ga-orient";
await init(); // fetches ga_orient_bg.wasm in browsers; a no-op in Node
const pixels = async (url) => {
  const bitmap = await createImageBitmap(await (await fetch(url)).blob());
  const g = new OffscreenCanvas(bitmap.width, bitmap.height).getContext("2d");
  g.drawImage(bitmap, 0, 0);
  return g.getImageData(0, 0, bitmap.width, bitmap.height);
};
console.log(estimate(await pixels("ref.png"), await pixels("test.png"), { seed: 1 }).angleDeg);
```

Images are `ImageData` or `{ width, height, data }` RGBA objects. Browsers decode image files themselves, so the
browser module has no decoder (`decodeImage` throws `NO_DECODER`); in Node, `decodeImage(bytes)` reads PNG, JPEG,
BMP and TIFF. Every failure is a thrown `Error` whose message names the bad field and whose `code` says what kind
of failure it is. With a bundler, serve `ga-orient/ga_orient_bg.wasm` and pass its URL to `init()`.

`import { createWorker } from "ga-orient/worker"` runs it in a worker thread behind promises (`prepare`,
`estimate` and `estimatePair` with `{ signal, onProgress, overlay }`, `threshold`, `rotateImage`, `decodeImage`,
`defaults`, `angleError`, `release`, `terminate`); the pixel buffers passed are transferred (detached) unless
`{ transfer: false }`.
EOF

size() { echo "$(stat -c %s "$1") bytes, $(gzip -9 -c "$1" | wc -c) gzipped"; }
echo "built $OUT/ (profile $PROFILE, wasm-opt $WASM_OPT): ga_orient_bg.wasm (browsers) $(size "$OUT/ga_orient_bg.wasm"); node/ga_orient_bg.wasm (Node, with the decoder) $(size "$OUT/node/ga_orient_bg.wasm")" >&2
# The size promise (README, BENCHMARKS.md): the browsers' module at most a twentieth of opencv.js's 3 523 122 B,
# gzipped. A warning, not a failure: wasm-opt's output moves by a kilobyte between toolchains.
budget=$((3523122 / 20))
gz=$(gzip -9 -c "$OUT/ga_orient_bg.wasm" | wc -c)
if [ "$PROFILE" = wasm-release ] && [ "$WASM_OPT" = -O3 ] && [ "$gz" -gt "$budget" ]; then
  echo "build-wasm.sh: warning: the browsers' module is $gz B gzipped, over a twentieth of opencv.js's ($budget B)" >&2
fi

if [ "$PACK" = 1 ]; then
  (cd "$OUT" && npm pack --silent >/dev/null)
  echo "$(cd "$OUT" && pwd)/ga-orient-$version.tgz"
fi
