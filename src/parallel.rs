//! The two sides of an estimate side by side. A one-shot estimate on camera frames does the same work for the
//! reference and the test (locating, the square cuts, the edge images) before its search, and neither side reads
//! the other's: natively, with the `parallel` feature, the two run on two threads of rayon's pool (the calling
//! pool, so `eval --jobs 1` keeps to one thread). In wasm and without the feature they run one after the other.
//! Either way each side computes the same values, so the same seed gives the same bits.

/// Pixels (reference and test together) below which the two sides run one after the other: handing one side to
/// another thread wakes it, and on a pair of 100-px images that costs about what it saves (BENCHMARKS.md).
pub(crate) const SIDE_BY_SIDE_PIXELS: usize = 1 << 17;

/// `(a(), b())`, the two run side by side when `worth` it and the target has threads.
pub(crate) fn join<A: Send, B: Send>(
    worth: bool,
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    #[cfg(all(feature = "parallel", not(target_arch = "wasm32")))]
    if worth {
        return rayon::join(a, b);
    }
    let _ = worth;
    (a(), b())
}

/// `items.iter().map(f)` in order, halves side by side when `worth` it ([`join`]).
pub(crate) fn map<T: Sync, R: Send>(
    worth: bool,
    items: &[T],
    f: &(impl Fn(&T) -> R + Sync),
) -> Vec<R> {
    #[cfg(all(feature = "parallel", not(target_arch = "wasm32")))]
    if worth && items.len() >= 2 {
        let (a, b) = items.split_at(items.len() / 2);
        let (mut front, back) = join(true, || map(true, a, f), || map(true, b, f));
        front.extend(back);
        return front;
    }
    let _ = worth;
    items.iter().map(f).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_keeps_the_order_and_join_gives_both_sides_whether_or_not_side_by_side() {
        let items: Vec<u64> = (0..13).collect();
        let square = |v: &u64| v * v;
        let expected: Vec<u64> = items.iter().map(square).collect();
        for worth in [false, true] {
            assert_eq!(map(worth, &items, &square), expected, "worth {worth}");
            assert_eq!(map(worth, &items[..1], &square), [0]);
            assert!(map(worth, &items[..0], &square).is_empty());
            assert_eq!(join(worth, || "a", || 2), ("a", 2));
        }
    }
}
