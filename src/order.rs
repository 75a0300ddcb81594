//! Stable sorting by one `f64` key, through one instantiation of the standard library's sort for every caller.
//! Each `sort_by` closure is a type of its own and gets its own copy of the sort (about 3.5 KB of wasm before
//! wasm-opt); the module browsers load is held to a size budget (BENCHMARKS.md).

/// Sorts `v` stably by `key`, ascending in [`f64::total_cmp`]'s order (negate the key for descending: negation
/// reverses that order exactly). Equal keys keep their order, as with `sort_by`.
pub(crate) fn sort_by_f64<T: Clone>(v: &mut [T], key: impl Fn(&T) -> f64) {
    let mut order: Vec<(f64, u32)> = v
        .iter()
        .enumerate()
        .map(|(i, x)| (key(x), i as u32))
        .collect();
    sort_keyed(&mut order);
    let sorted: Vec<T> = order.iter().map(|&(_, i)| v[i as usize].clone()).collect();
    v.clone_from_slice(&sorted);
}

/// Keys with their positions: the position breaks ties, so the unstable sort gives the stable order.
#[inline(never)]
fn sort_keyed(order: &mut [(f64, u32)]) {
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorts_as_the_standard_stable_sort_does_both_ways() {
        let v: Vec<(f64, usize)> = [3.0, -0.0, 1.5, 0.0, 3.0, -2.0, 1.5, f64::INFINITY, 3.0]
            .iter()
            .enumerate()
            .map(|(i, &k)| (k, i))
            .collect();
        let (mut up, mut down) = (v.clone(), v.clone());
        sort_by_f64(&mut up, |x| x.0);
        sort_by_f64(&mut down, |x| -x.0);
        let (mut want_up, mut want_down) = (v.clone(), v);
        want_up.sort_by(|a, b| a.0.total_cmp(&b.0));
        want_down.sort_by(|a, b| b.0.total_cmp(&a.0));
        assert_eq!(up, want_up);
        assert_eq!(down, want_down);
    }
}
