//! Campaigns past one machine: disjoint shards of one campaign, and their merge.
//!
//! A campaign's runs are pure functions of the spec and the run id ([`CampaignSpec::run`]), so
//! the K-th of N shards simply runs the ids `i` with `i mod N = K − 1`. Interleaving, rather
//! than contiguous slices, spreads every fault kind, joint and onset over all shards, so that
//! shards of one campaign take about the same time. Whatever N is, the union of the shards is
//! the same set of runs with the same records as the unsharded campaign.
//!
//! Each shard's folder holds `spec.json`, `shard.json` ([`Shard`]) and `runs.jsonl`.
//! [`merge_shards`] reads the folders without changing them and refuses, naming the folder, a
//! set that is not exactly one campaign: another spec, another shard count, a shard given twice
//! or missing, a run outside its shard, a run given twice, a run missing, or a torn last line
//! (a shard that did not finish).
//!
//! ```
//! use ftarm_fdi::Shard;
//!
//! let s: Shard = "2/3".parse()?;
//! assert_eq!((s.index, s.count), (1, 3)); // 0-based index
//! assert_eq!(s.to_string(), "2/3");
//! let ids: Vec<usize> = s.ids(8).collect();
//! assert_eq!(ids, [1, 4, 7]);
//! assert!("0/3".parse::<Shard>().is_err()); // shards are numbered from 1
//! # Ok::<(), ftarm_fdi::FdiError>(())
//! ```

use crate::campaign::CampaignSpec;
use crate::error::{FdiError, Result, invalid};
use crate::layout::{RUNS_FILE, SHARD_FILE, SPEC_FILE};
use crate::record::RunRecord;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// One of `count` disjoint slices of a campaign: the run ids `i` with `i mod count = index`.
///
/// `index` is 0-based in Rust; the command line and [`fmt::Display`] write it from 1 (`K/N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which slice, from 0.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl Shard {
    /// The whole campaign as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` (from 0) of `count`; refused unless `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Self> {
        if count == 0 || index >= count {
            return Err(invalid(
                "shard",
                format!(
                    "{}/{count} is not a shard: write K/N with 1 <= K <= N",
                    index.saturating_add(1)
                ),
            ));
        }
        Ok(Shard { index, count })
    }

    /// Whether run `id` belongs to this shard.
    pub fn contains(&self, id: usize) -> bool {
        id % self.count == self.index
    }

    /// The run ids of this shard in a campaign of `runs` runs, ascending.
    pub fn ids(&self, runs: usize) -> impl Iterator<Item = usize> + use<> {
        (self.index..runs).step_by(self.count)
    }

    /// Number of runs of this shard in a campaign of `runs` runs.
    pub fn len(&self, runs: usize) -> usize {
        runs.saturating_sub(self.index).div_ceil(self.count)
    }

    /// Whether the shard has no run in a campaign of `runs` runs.
    pub fn is_empty(&self, runs: usize) -> bool {
        self.len(runs) == 0
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index + 1, self.count)
    }
}

impl FromStr for Shard {
    type Err = FdiError;
    /// `K/N`, with shards numbered from 1.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            invalid(
                "shard",
                format!("'{s}' is not a shard: write K/N with 1 <= K <= N, e.g. 2/4"),
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 {
            return Err(bad());
        }
        Shard::new(k - 1, n).map_err(|_| bad())
    }
}

/// The shards of one campaign, read and checked by [`merge_shards`].
#[derive(Debug, Clone)]
pub struct MergedCampaign {
    /// The campaign spec (the same in every shard).
    pub spec: CampaignSpec,
    /// Every run record, one per id `0..spec.runs`, sorted by id.
    pub records: Vec<RunRecord>,
    /// The shard folders, in shard order (shard 1 first).
    pub dirs: Vec<PathBuf>,
}

fn mismatch(dir: &Path, reason: impl Into<String>) -> FdiError {
    FdiError::ShardMismatch {
        dir: dir.to_path_buf(),
        reason: reason.into(),
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|source| FdiError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|source| FdiError::Json {
        path: path.to_path_buf(),
        line: source.line(),
        source,
    })
}

/// Reads every record of a finished shard's runs file without changing it. Unlike
/// [`crate::runner::read_runs`], which cuts a torn last line off so that a resumed run can
/// append, a torn or bad line here is an error: the shard did not finish.
fn read_runs_strict(dir: &Path) -> Result<Vec<RunRecord>> {
    let path = dir.join(RUNS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| FdiError::Io {
        path: path.clone(),
        source,
    })?;
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(mismatch(
            dir,
            "runs.jsonl ends in a torn line: the shard did not finish; run it again with --resume",
        ));
    }
    let mut records = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let r: RunRecord = serde_json::from_str(line).map_err(|source| FdiError::Json {
            path: path.clone(),
            line: i + 1,
            source,
        })?;
        records.push(r);
    }
    Ok(records)
}

/// Reads the shard folders `dirs` (in any order) and checks that together they are exactly one
/// campaign: the same spec, the same shard count, every shard once, every run of
/// `0..spec.runs` once and in its own shard. The folders are only read.
///
/// Errors: [`FdiError::ShardMismatch`] naming the folder and the reason; [`FdiError::Io`] /
/// [`FdiError::Json`] for a missing or unreadable file.
pub fn merge_shards(dirs: &[PathBuf]) -> Result<MergedCampaign> {
    let Some(first) = dirs.first() else {
        return Err(invalid("shards", "no shard folder given"));
    };
    let spec_value: serde_json::Value = read_json(&first.join(SPEC_FILE))?;
    let spec: CampaignSpec =
        serde_json::from_value(spec_value.clone()).map_err(|source| FdiError::Json {
            path: first.join(SPEC_FILE),
            line: source.line(),
            source,
        })?;
    let first_shard: Shard = read_json(&first.join(SHARD_FILE))?;
    let count = first_shard.count;
    if count == 0 {
        return Err(mismatch(first, "shard.json has count 0"));
    }
    if dirs.len() != count {
        return Err(invalid(
            "shards",
            format!(
                "the campaign has {count} shards ({} says {first_shard}), {} folders given",
                first.display(),
                dirs.len()
            ),
        ));
    }
    let mut by_index: Vec<Option<PathBuf>> = vec![None; count];
    // Held as read, then sorted: nothing is allocated from the spec's own `runs`, so a spec
    // edited to claim 10^18 runs costs no more memory than the records that exist.
    let mut all: Vec<RunRecord> = Vec::new();
    for dir in dirs {
        let value: serde_json::Value = read_json(&dir.join(SPEC_FILE))?;
        if value != spec_value {
            return Err(mismatch(
                dir,
                format!("its spec.json is not the one in {}", first.display()),
            ));
        }
        let shard: Shard = read_json(&dir.join(SHARD_FILE))?;
        if shard.count != count || shard.index >= count {
            return Err(mismatch(
                dir,
                format!(
                    "shard {}/{} does not belong to a campaign of {count} shards",
                    shard.index.saturating_add(1),
                    shard.count
                ),
            ));
        }
        if let Some(other) = &by_index[shard.index] {
            return Err(mismatch(
                dir,
                format!("shard {shard} is given twice (also {})", other.display()),
            ));
        }
        by_index[shard.index] = Some(dir.clone());
        for r in read_runs_strict(dir)? {
            if r.id >= spec.runs || !shard.contains(r.id) {
                return Err(mismatch(
                    dir,
                    format!("run {} does not belong to shard {shard}", r.id),
                ));
            }
            all.push(r);
        }
    }
    all.sort_by_key(|r| r.id);
    check_complete(&all, spec.runs, &by_index)?;
    Ok(MergedCampaign {
        spec,
        records: all,
        dirs: by_index.into_iter().flatten().collect(),
    })
}

/// The sorted records of all shards are every run of `0..runs` once; a duplicate or a gap is
/// named with the folder of the shard it belongs to (`by_index`, by shard index).
fn check_complete(all: &[RunRecord], runs: usize, by_index: &[Option<PathBuf>]) -> Result<()> {
    let count = by_index.len();
    if let Some(w) = all.windows(2).find(|w| w[0].id == w[1].id) {
        let id = w[0].id;
        let dir = by_index[id % count].clone().unwrap_or_default();
        return Err(mismatch(&dir, format!("run {id} is recorded twice")));
    }
    // Sorted, distinct and all below `runs`: complete exactly when there are `runs` of them,
    // and the first gap is the first id that differs from its position.
    if all.len() != runs {
        let id = all
            .iter()
            .enumerate()
            .find(|(i, r)| r.id != *i)
            .map_or(all.len(), |(i, _)| i);
        let shard = Shard {
            index: id % count,
            count,
        };
        let dir = by_index[shard.index].clone().unwrap_or_default();
        return Err(mismatch(
            &dir,
            format!(
                "{} run(s) missing, the first is run {id} of shard {shard}; finish it with --resume",
                runs - all.len()
            ),
        ));
    }
    Ok(())
}
