//! A cheaper limit search than Table I's full grid, for sweeps that need
//! one limit per direction (or per weighting): a coarse bracket rising
//! from the first amplitude in growing steps (`first_step`, then times
//! `growth`) up to the first failure, then Table I's bisection
//! ([`crate::shared::bisect`]) between the last stable bracket amplitude and that
//! failure.
//!
//! Assumption: the verdict changes once inside the final bracket (stable
//! below the limit, unstable above it). Table I's grid assumes the same of
//! its 1 N steps; the bracket assumes it of wider steps, so a band of
//! failures between two stable bracket amplitudes is missed (see the test
//! `a_failure_band_between_bracket_amplitudes_is_missed`). With a first
//! step of Table I's grid step, the bracket's first two amplitudes are the
//! grid's, and the search gives Table I's limit whenever Table I's first
//! failure is the first failure of the bracket too: along +x_W that holds
//! for every scheme of the envelope (PSFL's island of stability at 9 N
//! lies above its first failure at 8 N, which the bracket meets first).

use serde::{Deserialize, Serialize};

use crate::shared::bisect::bisect;
use crate::shared::settings::round_nano;

/// The search: bracket amplitudes `from, from + s, from + s + g s, ...`
/// (`s` the first step, `g` the growth), capped at `to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Search {
    /// First amplitude, N.
    pub from: f64,
    /// Largest amplitude, N: stable there means the limit is at least it.
    pub to: f64,
    /// First bracket step, N.
    pub first_step: f64,
    /// Each step is this times the previous one (>= 1).
    pub growth: f64,
    /// The bisection's resolution, N.
    pub resolution: f64,
    /// When the first amplitude fails, bisect between this (assumed
    /// stable, not run) and it, N.
    pub floor: Option<f64>,
}

impl Search {
    /// The search of `bracket` over Table I's amplitudes (from the plan's
    /// first, or the settings' `amplitudes.from`, to `amplitudes.to`) with
    /// the plan's resolution and floor.
    pub fn from_plan(
        plan: &crate::studies::table1::settings::Plan,
        table1: &crate::studies::table1::settings::Table1Settings,
        bracket: &super::settings::Bracket,
    ) -> Self {
        Self {
            from: plan
                .amplitudes
                .first()
                .copied()
                .unwrap_or(table1.amplitudes.from),
            to: table1.amplitudes.to,
            first_step: bracket.first_step,
            growth: bracket.growth,
            resolution: plan.resolution,
            floor: plan.floor,
        }
    }
}

/// What the search found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Found {
    /// The limit, N: the largest amplitude found stable (`to` when no
    /// bracket amplitude fails; none when the first fails and there is no
    /// floor).
    pub limit: Option<f64>,
    /// The smallest amplitude found unstable, N (none: no failure up to `to`).
    pub failure: Option<f64>,
    /// The bracket's first failure, N.
    pub bracket_failure: Option<f64>,
    /// Every amplitude tried, in order, with its verdict: the bracket's,
    /// then the bisection's.
    pub probes: Vec<(f64, bool)>,
}

impl Search {
    /// The bracket's amplitudes, N, increasing, ending at `to`.
    pub fn bracket(&self) -> Vec<f64> {
        let mut out = vec![round_nano(self.from.min(self.to))];
        let mut step = self.first_step;
        while let Some(&last) = out.last() {
            if last >= self.to {
                break;
            }
            out.push(round_nano((last + step).min(self.to)));
            step *= self.growth;
        }
        out
    }

    /// Largest number of verdicts the search asks for.
    pub fn max_probes(&self) -> usize {
        let bracket = self.bracket();
        let mut lows: Vec<(f64, f64)> = bracket.windows(2).map(|w| (w[0], w[1])).collect();
        if let (Some(f), Some(&a)) = (self.floor, bracket.first()) {
            lows.push((f, a));
        }
        bracket.len()
            + lows
                .iter()
                .map(|&(lo, hi)| crate::shared::bisect::max_probes(lo, hi, self.resolution))
                .max()
                .unwrap_or(0)
    }

    /// Runs the search; `verdict(a)` is true when the run at `a` N is
    /// stable. Stops at its first error.
    pub fn run<E>(&self, mut verdict: impl FnMut(f64) -> Result<bool, E>) -> Result<Found, E> {
        let mut probes = Vec::new();
        let mut last_stable = None;
        let mut bracket_failure = None;
        for a in self.bracket() {
            let stable = verdict(a)?;
            probes.push((a, stable));
            if !stable {
                bracket_failure = Some(a);
                break;
            }
            last_stable = Some(a);
        }
        let Some(hi) = bracket_failure else {
            return Ok(Found {
                limit: last_stable,
                failure: None,
                bracket_failure: None,
                probes,
            });
        };
        let Some(lo) = last_stable.or(self.floor) else {
            return Ok(Found {
                limit: None,
                failure: Some(hi),
                bracket_failure,
                probes,
            });
        };
        let b = bisect(lo, hi, self.resolution, |a| {
            let stable = verdict(a)?;
            probes.push((a, stable));
            Ok(stable)
        })?;
        Ok(Found {
            limit: Some(b.limit),
            failure: Some(b.failure),
            bracket_failure,
            probes,
        })
    }
}

#[cfg(test)]
mod tests {
    use std::convert::Infallible;

    use super::*;
    use crate::shared::bisect::find_limit;

    /// Table I's search: `from..=to` in 1 N steps, bisection to 0.1 N, floor 0.
    const TABLE1: Search = Search {
        from: 5.0,
        to: 30.0,
        first_step: 1.0,
        growth: 2.0,
        resolution: 0.1,
        floor: Some(0.0),
    };

    fn table1_limit(stable: impl Fn(f64) -> bool) -> Option<f64> {
        let grid: Vec<f64> = (5..=30).map(f64::from).collect();
        find_limit(&grid, 0.1, Some(0.0), |a| Ok::<_, Infallible>(stable(a)))
            .unwrap()
            .limit
    }

    fn limit(stable: impl Fn(f64) -> bool) -> Found {
        TABLE1.run(|a| Ok::<_, Infallible>(stable(a))).unwrap()
    }

    #[test]
    fn the_bracket_grows_from_the_first_amplitude_to_the_cap() {
        assert_eq!(TABLE1.bracket(), [5.0, 6.0, 8.0, 12.0, 20.0, 30.0]);
        let flat = Search {
            growth: 1.0,
            to: 8.5,
            ..TABLE1
        };
        assert_eq!(flat.bracket(), [5.0, 6.0, 7.0, 8.0, 8.5]);
        // 6 bracket runs, then at most 7 bisection probes (12..20 at 0.1 N).
        assert_eq!(TABLE1.max_probes(), 13);
    }

    #[test]
    fn a_single_change_of_verdict_gives_table1s_limit() {
        for k in 0..=330 {
            let threshold = 0.1 * f64::from(k) + 0.05;
            let stable = |a: f64| a < threshold;
            let found = limit(stable);
            assert_eq!(found.limit, table1_limit(stable), "threshold {threshold}");
            if threshold > 30.0 {
                assert_eq!(found.failure, None);
            } else {
                let f = found.failure.unwrap();
                assert!(!stable(f) && found.limit.is_some_and(stable));
            }
        }
    }

    #[test]
    fn psfl_along_x_stable_again_above_its_first_failure_gives_table1s_limit() {
        // Table I's PSFL: stable to 7.8 N, unstable at 8, stable at 9, unstable above.
        let stable = |a: f64| a < 7.85 || (8.5..9.5).contains(&a);
        assert_eq!(table1_limit(stable), Some(7.8));
        let found = limit(stable);
        assert_eq!(found.limit, Some(7.8));
        assert_eq!(found.bracket_failure, Some(8.0));
        assert_eq!(found.failure, Some(7.9));
    }

    #[test]
    fn a_failure_band_between_bracket_amplitudes_is_missed() {
        // Unstable on [10.5, 11.5) only, below 25 N: the bracket steps over it.
        let stable = |a: f64| a < 25.0 && !(10.5..11.5).contains(&a);
        assert_eq!(table1_limit(stable), Some(10.4));
        assert_eq!(limit(stable).limit, Some(24.9));
    }

    #[test]
    fn a_failure_at_the_first_amplitude_bisects_down_to_the_floor() {
        let found = limit(|a| a < 2.15);
        assert_eq!(found.limit, Some(2.1));
        assert_eq!(found.bracket_failure, Some(5.0));
        let no_floor = Search {
            floor: None,
            ..TABLE1
        };
        let found = no_floor.run(|a| Ok::<_, Infallible>(a < 2.0)).unwrap();
        assert_eq!((found.limit, found.failure), (None, Some(5.0)));
        assert_eq!(found.probes.len(), 1);
    }
}
