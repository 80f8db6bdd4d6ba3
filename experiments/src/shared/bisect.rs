//! The stability limit of a scheme: the first failure on the amplitude grid,
//! then bisection between the last stable grid amplitude below it and that
//! failure. Pure functions over a verdict closure.

use serde::{Deserialize, Serialize};

use crate::shared::settings::round_nano;

/// What the grid says, before bisection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridScan {
    /// The first unstable amplitude, N (none: every one is stable).
    pub first_failure: Option<f64>,
    /// The last stable amplitude below it, N (none: the first one fails).
    pub last_stable: Option<f64>,
    /// Stable amplitudes above the first failure, N (stability need not be
    /// monotone in the amplitude).
    pub stable_above_failure: Vec<f64>,
}

/// Scans `(amplitude, stable)` pairs sorted by amplitude.
pub fn scan(grid: &[(f64, bool)]) -> GridScan {
    let failure = grid.iter().position(|(_, stable)| !stable);
    match failure {
        None => GridScan {
            first_failure: None,
            last_stable: grid.last().map(|(a, _)| *a),
            stable_above_failure: Vec::new(),
        },
        Some(i) => GridScan {
            first_failure: Some(grid[i].0),
            last_stable: i.checked_sub(1).map(|j| grid[j].0),
            stable_above_failure: grid[i + 1..]
                .iter()
                .filter(|(_, s)| *s)
                .map(|(a, _)| *a)
                .collect(),
        },
    }
}

/// The result of a bisection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bisection {
    /// The largest amplitude found stable, N: `lo + k resolution`.
    pub limit: f64,
    /// The smallest amplitude found unstable, N (`limit + resolution`, or
    /// the upper end when the interval is narrower).
    pub failure: f64,
    /// Every amplitude tried, in order, with its verdict.
    pub probes: Vec<(f64, bool)>,
}

/// Largest number of verdicts [`bisect`] asks for on `[lo, hi]`.
pub fn max_probes(lo: f64, hi: f64, resolution: f64) -> usize {
    let n = steps(lo, hi, resolution);
    if n <= 1 {
        0
    } else {
        (usize::BITS - (n - 1).leading_zeros()) as usize
    }
}

fn steps(lo: f64, hi: f64, resolution: f64) -> usize {
    (((hi - lo) / resolution) - 1e-9).ceil().max(0.0) as usize
}

/// Bisection on the amplitudes `lo + k resolution` between `lo` (stable)
/// and `hi` (unstable), neither evaluated again: `verdict(a)` is true when
/// the run at `a` is stable. Assumes one change of verdict in the interval
/// (the grid scan reports the non-monotone cases it sees). Stops its first
/// error.
pub fn bisect<E>(
    lo: f64,
    hi: f64,
    resolution: f64,
    mut verdict: impl FnMut(f64) -> Result<bool, E>,
) -> Result<Bisection, E> {
    let n = steps(lo, hi, resolution);
    let at = |k: usize| {
        if k >= n {
            hi
        } else {
            round_nano(lo + k as f64 * resolution)
        }
    };
    let (mut good, mut bad) = (0, n);
    let mut probes = Vec::new();
    while bad - good > 1 {
        let mid = good + (bad - good) / 2;
        let a = at(mid);
        let stable = verdict(a)?;
        probes.push((a, stable));
        if stable {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Ok(Bisection {
        limit: at(good),
        failure: at(bad),
        probes,
    })
}

/// A scheme's limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limit {
    /// The grid scan.
    pub scan: GridScan,
    /// The limit, N: bisected when the grid has a failure above a stable
    /// amplitude (or above the floor); the last amplitude when every one is
    /// stable; none when the first fails and there is no floor.
    pub limit: Option<f64>,
    /// The bisection's probes.
    pub probes: Vec<(f64, bool)>,
}

/// The limit from the grid's verdicts, bisecting with `verdict`. When the
/// first amplitude fails and `floor` is given, the bisection runs between
/// `floor` (assumed stable, not run) and that amplitude.
pub fn limit_from_grid<E>(
    grid: &[(f64, bool)],
    resolution: f64,
    floor: Option<f64>,
    verdict: impl FnMut(f64) -> Result<bool, E>,
) -> Result<Limit, E> {
    let scan = scan(grid);
    match (scan.last_stable.or(floor), scan.first_failure) {
        (Some(lo), Some(hi)) => {
            let b = bisect(lo, hi, resolution, verdict)?;
            Ok(Limit {
                scan,
                limit: Some(b.limit),
                probes: b.probes,
            })
        }
        (last, _) => Ok(Limit {
            scan,
            limit: last,
            probes: Vec::new(),
        }),
    }
}

/// The limit over `amplitudes` (increasing), every verdict from `verdict`
/// (`floor`: see [`limit_from_grid`]).
pub fn find_limit<E>(
    amplitudes: &[f64],
    resolution: f64,
    floor: Option<f64>,
    mut verdict: impl FnMut(f64) -> Result<bool, E>,
) -> Result<Limit, E> {
    let grid = amplitudes
        .iter()
        .map(|&a| verdict(a).map(|s| (a, s)))
        .collect::<Result<Vec<_>, E>>()?;
    limit_from_grid(&grid, resolution, floor, verdict)
}
