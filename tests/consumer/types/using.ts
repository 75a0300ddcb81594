// `using` frees a wasm-bindgen object when the block ends (wasm-bindgen declares [Symbol.dispose]() = free() on
// every class). It needs a lib with `Disposable` (esnext.disposable, or @types/node).
import { Estimator, Reference, type ImageLike } from "ga-orient";

export function stepped(reference: ImageLike, test: ImageLike): number {
  using est = new Estimator(reference, test, { seed: 3 });
  while (est.step()) {}
  return est.run().angleDeg;
}

export function againstOne(reference: ImageLike, tests: ImageLike[]): number[] {
  using prepared = new Reference(reference, { seed: 3 });
  return tests.map((t) => prepared.estimate(t).angleDeg);
}
