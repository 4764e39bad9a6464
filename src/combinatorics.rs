//! k-subsets of `0..n`: the one enumeration behind the vertex and basis searches
//! (`closure::polar`'s polar vertices, `regions::lp`'s boundary cases of thesis §2.3.4, the
//! brute-force hull reference of `closure::hull`'s tests).

/// The largest `k` [`for_each_subset`] enumerates (its index buffer lives on the stack).
pub(crate) const MAX_SUBSET: usize = 8;

/// Calls `f` with every increasing `k`-subset of `0..n`, in lexicographic order: `0..k` first,
/// `n−k..n` last, `C(n, k)` calls in all (none when `k > n`, one empty subset when `k = 0`).
///
/// Callers depend on the order (ties between equally good subsets go to the first one), so it
/// is fixed here. No allocation: the current subset sits in a stack buffer, and each step costs
/// `O(k)`.
///
/// # Panics
/// If `k > MAX_SUBSET`.
pub(crate) fn for_each_subset(n: usize, k: usize, mut f: impl FnMut(&[usize])) {
    assert!(k <= MAX_SUBSET, "subsets of size {k} > {MAX_SUBSET}");
    if k > n {
        return;
    }
    let mut idx = [0usize; MAX_SUBSET];
    for (j, slot) in idx.iter_mut().enumerate().take(k) {
        *slot = j;
    }
    loop {
        f(&idx[..k]);
        // Advance the last index that can still move, and reset the ones after it.
        let mut i = k;
        loop {
            if i == 0 {
                return;
            }
            i -= 1;
            if idx[i] < n - k + i {
                idx[i] += 1;
                for j in i + 1..k {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

/// The binomial coefficient `C(n, k)` (0 when `k > n`), saturating at `usize::MAX`.
pub(crate) fn n_choose_k(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    (0..k).fold(1usize, |acc, i| acc.saturating_mul(n - i) / (i + 1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// `C(n, k)` distinct, strictly increasing subsets of `0..n`, in strictly increasing
        /// lexicographic order (hence distinct), the first `0..k` and the last `n−k..n`.
        #[test]
        fn subsets_are_all_sorted_and_lexicographic(n in 0usize..11, k in 0usize..=MAX_SUBSET) {
            let mut all: Vec<Vec<usize>> = Vec::new();
            for_each_subset(n, k, |s| all.push(s.to_vec()));
            prop_assert_eq!(all.len(), n_choose_k(n, k), "n = {}, k = {}", n, k);
            for s in &all {
                prop_assert_eq!(s.len(), k);
                prop_assert!(s.windows(2).all(|w| w[0] < w[1]), "not increasing: {:?}", s);
                prop_assert!(s.iter().all(|&i| i < n), "out of range: {:?}", s);
            }
            prop_assert!(all.windows(2).all(|w| w[0] < w[1]), "not lexicographic");
            if k <= n {
                prop_assert_eq!(all.first().cloned(), Some((0..k).collect::<Vec<_>>()));
                prop_assert_eq!(all.last().cloned(), Some((n - k..n).collect::<Vec<_>>()));
            }
        }
    }

    #[test]
    fn binomials() {
        // Pascal's rule against the closed form, and the edges.
        for n in 1..30 {
            for k in 1..n {
                assert_eq!(
                    n_choose_k(n, k),
                    n_choose_k(n - 1, k - 1) + n_choose_k(n - 1, k),
                    "C({n}, {k})"
                );
            }
            assert_eq!(n_choose_k(n, 0), 1);
            assert_eq!(n_choose_k(n, n), 1);
            assert_eq!(n_choose_k(n, n + 1), 0);
        }
        assert_eq!(n_choose_k(12, 5), 792);
    }
}
