// The one angle difference of the JS tests and benchmarks.

/** The smallest turn between angles `a` and `b` in degrees, modulo `period` (360; 360 / k for k-fold symmetry). */
export function angleDiff(a, b, period = 360) {
  const d = (((a - b) % period) + period) % period;
  return Math.min(d, period - d);
}
