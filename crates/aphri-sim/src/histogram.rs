//! [`DurationHistogram`]: counts of durations in nanoseconds in a fixed
//! table, for quantiles of a run's solve times with bounded memory whatever
//! the run's length.

/// Durations below this are counted exactly.
const EXACT: usize = 128;
/// Buckets per power of two above [`EXACT`]: a bucket spans 1/64 of its
/// lower bound or less.
const PER_OCTAVE: usize = 64;
/// Every `u64`: the exact range, then `2^7 .. 2^64` in 57 octaves.
const BUCKETS: usize = EXACT + (64 - 7) * PER_OCTAVE;

/// A histogram of `u64` durations (ns): exact below 128 ns, above in
/// buckets no wider than 1/64 of their lower bound. A quantile is the
/// midpoint of its bucket, within 0.8 % of the exact order statistic.
/// Allocated once (30 KB); adding allocates nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct DurationHistogram {
    counts: Vec<u64>,
    total: u64,
}

impl Default for DurationHistogram {
    fn default() -> Self {
        Self {
            counts: vec![0; BUCKETS],
            total: 0,
        }
    }
}

/// The bucket of `v`.
fn bucket(v: u64) -> usize {
    if v < EXACT as u64 {
        return v as usize;
    }
    let octave = 63 - v.leading_zeros() as usize; // 7 ..= 63
    let offset = ((v >> (octave - 6)) & (PER_OCTAVE as u64 - 1)) as usize;
    EXACT + (octave - 7) * PER_OCTAVE + offset
}

/// The midpoint of bucket `i`'s integers.
fn midpoint(i: usize) -> f64 {
    if i < EXACT {
        return i as f64;
    }
    let octave = (i - EXACT) / PER_OCTAVE + 7;
    let offset = (i - EXACT) % PER_OCTAVE;
    let shift = octave - 6;
    let lower = ((PER_OCTAVE + offset) as u64) << shift;
    lower as f64 + ((1u64 << shift) - 1) as f64 / 2.0
}

impl DurationHistogram {
    /// Counts `v`.
    pub fn add(&mut self, v: u64) {
        self.counts[bucket(v)] += 1;
        self.total += 1;
    }

    /// Durations counted.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// Whether none was counted.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The `p` quantile (`p` in `[0, 1]`): the value of the sorted
    /// durations' entry `round((n - 1) p)`, to the bucket's midpoint; 0 when
    /// empty.
    pub fn quantile(&self, p: f64) -> f64 {
        if self.total == 0 {
            return 0.0;
        }
        let rank = ((self.total - 1) as f64 * p.clamp(0.0, 1.0)).round() as u64;
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen > rank {
                return midpoint(i);
            }
        }
        midpoint(BUCKETS - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_cover_every_u64_in_order_within_a_64th() {
        let mut last = 0;
        for v in (0..4096).chain([u64::MAX / 3, u64::MAX - 1, u64::MAX]) {
            let i = bucket(v);
            assert!(i >= last && i < BUCKETS, "{v}");
            last = i;
            let m = midpoint(i);
            assert!((m - v as f64).abs() <= v as f64 / 128.0 + 0.5, "{v}: {m}");
        }
    }

    #[test]
    fn quantiles_match_the_sorted_values_to_the_resolution() {
        let mut h = DurationHistogram::default();
        assert_eq!(h.quantile(0.5), 0.0);
        let values: Vec<u64> = (1..=1000).map(|k| k * 37 % 1000 * 1000 + 5).collect();
        for &v in &values {
            h.add(v);
        }
        let mut sorted = values.clone();
        sorted.sort_unstable();
        for p in [0.0, 0.5, 0.99, 1.0] {
            let exact = sorted[((sorted.len() - 1) as f64 * p).round() as usize] as f64;
            let q = h.quantile(p);
            assert!(
                (q - exact).abs() <= exact / 128.0 + 0.5,
                "{p}: {q} vs {exact}"
            );
        }
        let mut small = DurationHistogram::default();
        for v in [3, 1, 2] {
            small.add(v);
        }
        assert_eq!(small.quantile(0.5), 2.0);
        assert_eq!(small.len(), 3);
    }
}
