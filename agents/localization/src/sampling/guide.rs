//! The guide table of the particle filters' resamplings (Chen & Asau's index search):
//! the first particle whose cumulative weight reaches a uniform draw, in a few
//! branch-free steps instead of a binary search or a merge.

use super::particles::{ROUND, floor_small};
use crate::fastmath::vectorized;

/// A guide table over cumulative weights (Chen & Asau's index search): bucket `g` of the
/// `G` equal parts of `[0, total)` holds the number of weights whose cumulative weight
/// falls in an earlier bucket (`⌊cum·G/total⌋ < g`), which is at or just before the first
/// `j` with `cum[j] ≥ u` for the `u` of that bucket; the search steps forward from there
/// and checks its answer (`cum[j − 1] < u ≤ cum[j]`), scanning when the check fails, so
/// its answer is exactly `partition_point(c < u)` whatever the rounding of the bucket
/// computations and of the bucket guess (the table only makes the search short). Built
/// without branches that depend on the data: each weight's bucket in one vector pass,
/// then a histogram of them and its running sum.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Guide {
    /// Buckets per unit of `u`.
    scale: f64,
    /// The last bucket, as a float.
    last: f64,
    /// The number of buckets `G`.
    buckets: u64,
}

/// A float that is an exact integer in `[0, 2³²)` as that integer ([`ROUND`]'s low bits).
#[inline(always)]
pub(crate) fn small_int(v: f64) -> u32 {
    (v + ROUND).to_bits() as u32
}

impl Guide {
    /// Fills `table` (one bucket per weight) for `cum` (non-decreasing, last = `total`),
    /// with `bucket` (as long as `cum`) and `hist` as scratch.
    pub fn build(
        cum: &[f64],
        total: f64,
        table: &mut Vec<u32>,
        bucket: &mut [u32],
        hist: &mut Vec<u32>,
    ) -> Guide {
        let n = cum.len();
        let buckets = n.max(1);
        let scale = if total > 0.0 && total.is_finite() {
            buckets as f64 / total
        } else {
            0.0
        };
        // each weight's bucket, in 0..=G (the total itself lands in G)
        let top = buckets as f64;
        let bucket = &mut bucket[..n];
        vectorized(
            #[inline(always)]
            || {
                for (b, &c) in bucket.iter_mut().zip(cum) {
                    *b = small_int(floor_small((c * scale).max(0.0).min(top)));
                }
            },
        );
        hist.clear();
        hist.resize(buckets + 1, 0);
        for &b in &*bucket {
            hist[b as usize] += 1;
        }
        table.clear();
        table.resize(buckets, 0);
        let mut before = 0;
        for (t, &h) in table.iter_mut().zip(&*hist) {
            *t = before;
            before += h;
        }
        Guide {
            scale,
            last: (buckets - 1) as f64,
            buckets: buckets as u64,
        }
    }

    /// The bucket of `u` (a cumulative weight in `[0, total]`).
    #[inline(always)]
    pub fn bucket(&self, u: f64) -> usize {
        small_int(floor_small((u * self.scale).max(0.0).min(self.last))) as usize
    }

    /// The bucket of `u·total` for the uniform `u` of [`uniform_of`]`(_, hi)` (as long
    /// as `total` is positive and finite), or one short of it: `⌊hi·G/2³²⌋`, an integer
    /// product instead of the float chain of [`Guide::bucket`] (the search does not need
    /// the exact bucket, only a near one).
    #[inline(always)]
    pub fn bucket_of_word(&self, hi: u32) -> usize {
        ((hi as u64 * self.buckets) >> 32) as usize
    }

    /// The first `j` with `cum[j] ≥ u` (`n` when there is none), from bucket `g` (any,
    /// though a near one is fast), where `bounded` is `−∞`, the `n` cumulative weights of
    /// the table, then `+∞` three times. In the common case without branches that depend
    /// on the data: from the bucket's entry `j₀`, the four values around it are loaded at
    /// once, and when `cum[j₀ − 1] < u ≤ cum[j₀ + 2]` the answer is `j₀` plus the number
    /// of `cum[j₀]` and `cum[j₀ + 1]` below `u` (`cum` is non-decreasing); [`Guide::scan`]
    /// otherwise (the buckets' rounding, or more than two light particles in one bucket).
    #[inline(always)]
    pub fn find(&self, table: &[u32], bounded: &[f64], u: f64, g: usize) -> usize {
        let n = bounded.len() - 4;
        let j0 = (table[g.min(table.len() - 1)] as usize).min(n);
        // bounded[j0 + k] is cum[j0 + k − 1]
        let q = &bounded[j0..j0 + 4];
        let j = j0 + usize::from(q[1] < u) + usize::from(q[2] < u);
        if (q[0] < u) & (q[3] >= u) {
            return j;
        }
        Guide::scan(&bounded[1..n + 1], n, u, j)
    }

    /// The first `j` with `cum[j] ≥ u` in `cum[..n]` (`n` when there is none), scanning
    /// back and then forward from `j` (`cum` non-decreasing).
    #[cold]
    #[inline(never)]
    fn scan(cum: &[f64], n: usize, u: f64, mut j: usize) -> usize {
        while j > 0 && cum[j - 1] >= u {
            j -= 1;
        }
        while j < n && cum[j] < u {
            j += 1;
        }
        j
    }
}

#[cfg(test)]
mod tests {
    //! The guide-table search must pick exactly the particle a binary search picks.
    use super::*;

    #[test]
    fn guide_table_search_is_the_binary_search() {
        let mut s = super::super::stream::Stream::new([9; 32]);
        let (mut table, mut bucket, mut hist) = (Vec::new(), vec![0; 300], Vec::new());
        for case in 0..200 {
            let n = 1 + s.range(0, 300);
            // weights with zeros, ties and a few heavy ones
            let w: Vec<f64> = (0..n)
                .map(|_| match s.range(0, 4) {
                    0 => 0.0,
                    1 => 1.0 / n as f64,
                    2 => s.uniform() * 50.0,
                    _ => s.uniform(),
                })
                .collect();
            let mut acc = 0.0;
            let cum: Vec<f64> = w
                .iter()
                .map(|x| {
                    acc += x;
                    acc
                })
                .collect();
            let g = Guide::build(&cum, acc, &mut table, &mut bucket, &mut hist);
            let bounded: Vec<f64> = [f64::NEG_INFINITY]
                .into_iter()
                .chain(cum.iter().copied())
                .chain([f64::INFINITY; 3])
                .collect();
            for k in 0..500 {
                let u = match k {
                    0 => 0.0,
                    1 => acc,
                    2 => cum[s.range(0, n)],
                    _ => s.uniform() * acc,
                };
                let want = cum.partition_point(|&c| c < u);
                assert_eq!(
                    g.find(&table, &bounded, u, g.bucket(u)),
                    want,
                    "case {case}, u {u}"
                );
                // any bucket gives the answer (the word's guess may be one off)
                let any = s.range(0, table.len());
                assert_eq!(
                    g.find(&table, &bounded, u, any),
                    want,
                    "case {case}, u {u}, bucket {any}"
                );
            }
        }
    }
}
