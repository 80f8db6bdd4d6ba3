//! Deterministic thinning of long series: the figure stays small and every
//! extreme stays visible.

/// Indices of the points kept of a series of `y` values: all of them when
/// there are at most `max_points`; otherwise, over `max_points / 2` equal
/// runs of indices, the first and last point and each run's minimum and
/// maximum, in index order.
pub fn min_max_indices(y: &[f64], max_points: usize) -> Vec<usize> {
    let n = y.len();
    let buckets = max_points / 2;
    if n <= max_points || buckets == 0 {
        return (0..n).collect();
    }
    let mut keep = Vec::with_capacity(2 * buckets + 2);
    keep.push(0);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        let (mut min, mut max) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[min] {
                min = i;
            }
            if y[i] > y[max] {
                max = i;
            }
        }
        let (first, second) = if min <= max { (min, max) } else { (max, min) };
        for i in [first, second] {
            if keep.last() != Some(&i) {
                keep.push(i);
            }
        }
    }
    if keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    keep
}

/// Indices of every `k`-th point, with the last, so that at most about
/// `max_points` remain (for paths, where no coordinate is the one to keep
/// the extremes of).
pub fn every_kth_indices(n: usize, max_points: usize) -> Vec<usize> {
    if n <= max_points || max_points < 2 {
        return (0..n).collect();
    }
    let k = n.div_ceil(max_points - 1);
    let mut keep: Vec<usize> = (0..n).step_by(k).collect();
    if keep.last() != Some(&(n - 1)) {
        keep.push(n - 1);
    }
    keep
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_max_keeps_the_extremes_and_the_ends() {
        let y: Vec<f64> = (0..10_000).map(|i| ((i as f64) * 0.01).sin()).collect();
        let mut y = y;
        y[4321] = 7.0;
        y[777] = -7.0;
        let keep = min_max_indices(&y, 200);
        assert!(keep.len() <= 202, "{}", keep.len());
        assert!(keep.windows(2).all(|w| w[0] < w[1]));
        for i in [0, 777, 4321, 9999] {
            assert!(keep.contains(&i), "{i}");
        }
    }

    #[test]
    fn short_series_are_kept_whole() {
        assert_eq!(min_max_indices(&[1.0, 2.0, 3.0], 2000), vec![0, 1, 2]);
        assert_eq!(every_kth_indices(3, 2000), vec![0, 1, 2]);
    }

    #[test]
    fn every_kth_keeps_the_last_point_and_the_bound() {
        let keep = every_kth_indices(10_001, 100);
        assert!(keep.len() <= 101, "{}", keep.len());
        assert_eq!(keep.first(), Some(&0));
        assert_eq!(keep.last(), Some(&10_000));
    }
}
