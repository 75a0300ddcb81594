// The library from Node as a program would use it: two image files in, the turn of the object and where it is.
//
//   bash scripts/build-wasm.sh
//   node examples/estimate.mjs samples/real_20231102150041.jpg samples/real_20231102150047.jpg
//
// From an installed package the import is `from "ga-orient"`; here it is the package built into pkg/.
import { readFileSync } from "node:fs";
import { decodeImage, estimate } from "../pkg/node.js";

const [referencePath, testPath] = process.argv.slice(2);
if (!testPath) {
  console.error("usage: node examples/estimate.mjs REFERENCE TEST");
  process.exit(2);
}
try {
  const reference = decodeImage(readFileSync(referencePath));
  const test = decodeImage(readFileSync(testPath));
  // Defaults: robust mode and a drawn seed, reported in the result (pass it back as `seed` to replay the run).
  const e = estimate(reference, test);
  console.log(`${e.angleDeg.toFixed(2)}° counter-clockwise (confidence ${e.confidence.toFixed(2)}${e.ambiguous ? ", ambiguous" : ""})`);
  const { x, y, width, height } = e.location.bbox;
  console.log(`test object at x ${x.toFixed(0)}, y ${y.toFixed(0)}, ${width.toFixed(0)} × ${height.toFixed(0)} px (seed ${e.seed})`);
} catch (err) {
  // Every failure is an Error with a stable code: NO_OBJECT (nothing found), DECODE_FAILED, TOO_LARGE, …
  console.error(`error: ${err.message} [${err.code}]`);
  process.exit(2);
}
