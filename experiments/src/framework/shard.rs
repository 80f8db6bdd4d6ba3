//! Sweeps past one machine: `--shard K/N` runs the K-th of N deterministic
//! slices of a study's units and writes a partial result; `merge` checks
//! that the partial results are exactly the N slices of one study with one
//! settings text, puts the results back in the units' order and writes the
//! outputs an unsharded run writes, byte for byte.
//!
//! Slice K (1-based) holds the units whose index i has i mod N = K - 1:
//! round robin, so that the costly units of a sweep (the bisections of the
//! strongest schemes, which sit together in the units' order) spread over
//! the slices.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::{Study, run_units, write_all};

/// One slice of N: `K/N` with 1 <= K <= N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// K, 1-based.
    pub index: usize,
    /// N.
    pub count: usize,
}

impl Shard {
    /// Whether unit `i` belongs to this slice.
    pub fn holds(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }

    /// The indices of this slice among `units` units.
    pub fn indices(&self, units: usize) -> Vec<usize> {
        (0..units).filter(|&i| self.holds(i)).collect()
    }

    /// The partial file's name for `study`: `<study>.shard-K-of-N.json`.
    pub fn file_name(&self, study: &str) -> String {
        format!("{study}.shard-{}-of-{}.json", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why a `K/N` text is not a shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("shard `{text}`: {reason} (expected K/N with 1 <= K <= N, e.g. 2/8)")]
pub struct ShardParseError {
    text: String,
    reason: &'static str,
}

impl FromStr for Shard {
    type Err = ShardParseError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let err = |reason| ShardParseError {
            text: text.to_owned(),
            reason,
        };
        let (k, n) = text.split_once('/').ok_or_else(|| err("no `/`"))?;
        let index: usize = k.trim().parse().map_err(|_| err("K is not a number"))?;
        let count: usize = n.trim().parse().map_err(|_| err("N is not a number"))?;
        if count == 0 {
            return Err(err("N is 0"));
        }
        if index == 0 || index > count {
            return Err(err("K is outside 1..=N"));
        }
        Ok(Self { index, count })
    }
}

/// A partial result as written by `--shard K/N`.
#[derive(Debug, Serialize, Deserialize)]
pub struct Partial<R> {
    /// The study's name.
    pub study: String,
    /// FNV-1a 64 of the settings text, hexadecimal.
    pub settings: String,
    /// K.
    pub shard: usize,
    /// N.
    pub shards: usize,
    /// The study's number of units (all slices).
    pub units: usize,
    /// This slice's results with their unit indices, in increasing order.
    pub results: Vec<(usize, R)>,
}

/// FNV-1a 64 of `text`, as 16 hex digits: the settings' fingerprint (a
/// guard against merging shards of different settings, not a security
/// hash).
pub fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Runs slice `shard` of `study` and writes its partial result into
/// `out/<study>.shard-K-of-N.json`; returns that path.
///
/// The text written is checked to read back to the same results (the
/// serialization of the read-back results must equal it): a result type
/// that loses information in JSON (a non-finite `f64` becomes `null`) is
/// an error here, at the shard, rather than a silently different table at
/// the merge.
pub fn run_shard<S: Study>(
    study: &S,
    shard: Shard,
    out: &Path,
    progress: bool,
) -> Result<PathBuf, ExperimentError> {
    let units = study.units();
    let indices = shard.indices(units.len());
    let results = run_units(study, &units, &indices, progress)?;
    let partial = Partial {
        study: S::NAME.to_owned(),
        settings: fingerprint(study.settings_text()),
        shard: shard.index,
        shards: shard.count,
        units: units.len(),
        results: indices.into_iter().zip(results).collect(),
    };
    let path = out.join(shard.file_name(S::NAME));
    let text = serde_json::to_string(&partial).map_err(|e| ExperimentError::io(&path, e))?;
    let back: Partial<S::Result> =
        serde_json::from_str(&text).map_err(|e| lossy(&path, &e.to_string()))?;
    let again = serde_json::to_string(&back).map_err(|e| ExperimentError::io(&path, e))?;
    if again != text {
        return Err(lossy(
            &path,
            "the results read back differ from those written",
        ));
    }
    crate::shared::files::write(&path, &(text + "\n"))?;
    Ok(path)
}

fn lossy(path: &Path, why: &str) -> ExperimentError {
    ExperimentError::Shard {
        file: path.to_path_buf(),
        reason: format!("the partial result does not survive JSON: {why}"),
    }
}

/// Reads the partial results `files` of `study`, checks that they are the
/// N slices of one run of these settings, each exactly once, and writes
/// the study's outputs into `out` as an unsharded run would.
pub fn merge<S: Study>(
    study: &S,
    files: &[PathBuf],
    out: &Path,
) -> Result<Section, ExperimentError> {
    let units = study.units();
    let expected = fingerprint(study.settings_text());
    let mut slots: Vec<Option<S::Result>> = (0..units.len()).map(|_| None).collect();
    let mut seen: Vec<Option<PathBuf>> = Vec::new();
    let mut shards = None;
    if files.is_empty() {
        return Err(ExperimentError::Shard {
            file: out.to_path_buf(),
            reason: "no partial results to merge".into(),
        });
    }
    for file in files {
        let bad = |reason: String| ExperimentError::Shard {
            file: file.clone(),
            reason,
        };
        let text = std::fs::read_to_string(file).map_err(|e| ExperimentError::io(file, e))?;
        let partial: Partial<S::Result> =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a partial result: {e}")))?;
        if partial.study != S::NAME {
            return Err(bad(format!(
                "a partial result of `{}`, not of `{}`",
                partial.study,
                S::NAME
            )));
        }
        if partial.settings != expected {
            return Err(bad(format!(
                "made with other settings (fingerprint {}, these settings give {expected})",
                partial.settings
            )));
        }
        if partial.units != units.len() {
            return Err(bad(format!(
                "made for {} units, these settings give {}",
                partial.units,
                units.len()
            )));
        }
        let n = *shards.get_or_insert(partial.shards);
        if partial.shards != n {
            return Err(bad(format!(
                "slice {}/{} among slices of {n}",
                partial.shard, partial.shards
            )));
        }
        if seen.len() < n {
            seen.resize(n, None);
        }
        let shard = Shard {
            index: partial.shard,
            count: n,
        };
        if partial.shard == 0 || partial.shard > n {
            return Err(bad(format!("slice {shard} is outside 1..={n}")));
        }
        if let Some(first) = &seen[partial.shard - 1] {
            return Err(bad(format!(
                "slice {shard} is given twice (also {})",
                first.display()
            )));
        }
        seen[partial.shard - 1] = Some(file.clone());
        let indices: Vec<usize> = partial.results.iter().map(|(i, _)| *i).collect();
        if indices != shard.indices(units.len()) {
            return Err(bad(format!(
                "slice {shard} does not hold exactly its units ({} results)",
                indices.len()
            )));
        }
        for (i, r) in partial.results {
            slots[i] = Some(r);
        }
    }
    let n = shards.unwrap_or(0);
    let missing: Vec<String> = (1..=n)
        .filter(|k| seen[k - 1].is_none())
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(ExperimentError::Shard {
            file: out.to_path_buf(),
            reason: format!("missing slice(s) {}", missing.join(", ")),
        });
    }
    let results: Vec<S::Result> = slots.into_iter().flatten().collect();
    write_all(study, &units, &results, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!(s.indices(7), vec![1, 4]);
        let all: Vec<usize> = {
            let mut v: Vec<usize> = (1..=3)
                .flat_map(|k| Shard { index: k, count: 3 }.indices(7))
                .collect();
            v.sort_unstable();
            v
        };
        assert_eq!(all, (0..7).collect::<Vec<_>>());
        for bad in ["0/3", "4/3", "1/0", "x/3", "3", "1/y"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(s.to_string(), "2/3");
        assert_eq!(s.file_name("envelope"), "envelope.shard-2-of-3.json");
    }

    #[test]
    fn fingerprints_differ_with_the_text() {
        assert_ne!(fingerprint("a = 1\n"), fingerprint("a = 2\n"));
        assert_eq!(fingerprint(""), "cbf29ce484222325");
    }
}
