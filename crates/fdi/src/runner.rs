//! The parallel campaign runner: one JSON line per run as it finishes, resumable.
//!
//! `DIR/spec.json` holds the campaign spec; `DIR/runs.jsonl` gets one [`RunRecord`] per line,
//! appended and flushed as each run finishes (rayon workers, any order), so an interrupted
//! campaign keeps every run it completed. With `resume`, the runs already in `runs.jsonl` are
//! skipped (a torn last line, from an interruption in the middle of a write, is cut off first)
//! and the spec must be the same as the one in `spec.json`.

use crate::campaign::{ArmLimits, CampaignSpec, RunSpec};
use crate::error::{FdiError, Result};
use crate::layout::{RUNS_FILE, SHARD_FILE, SPEC_FILE};
use crate::record::RunRecord;
use crate::shard::Shard;
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most worker threads a campaign starts (each holds a simulated arm and its residual
/// buffers); a larger `jobs` is refused with the number and the limit.
pub const MAX_JOBS: usize = 256;

/// Tunables of [`run_campaign`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunnerOptions {
    /// Worker threads; `None` uses rayon's default (one per core).
    pub jobs: Option<usize>,
    /// Continue a campaign already started in the directory. Default false (a directory that
    /// already holds runs is then an error).
    pub resume: bool,
    /// Run only this slice of the campaign ([`Shard`]); `None` runs all of it. The folder's
    /// `shard.json` records it, and a resumed folder must be the same shard.
    pub shard: Option<Shard>,
}

/// What [`run_campaign`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignOutcome {
    /// Every record of the campaign (the resumed ones and the new ones), sorted by id.
    pub records: Vec<RunRecord>,
    /// Runs simulated by this call.
    pub executed: usize,
    /// Runs found already done and skipped.
    pub skipped: usize,
    /// The runs file.
    pub runs_path: PathBuf,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FdiError + '_ {
    move |source| FdiError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads the complete records of a runs file, cutting off a torn last line (no final newline,
/// or not valid JSON) so that appending continues on a clean line. A bad line elsewhere is an
/// error naming it.
pub fn read_runs(path: &Path) -> Result<Vec<RunRecord>> {
    let mut text = String::new();
    let mut file = match OpenOptions::new().read(true).write(true).open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io(path)(e)),
    };
    file.read_to_string(&mut text).map_err(io(path))?;
    let mut records = Vec::new();
    let mut good_len = 0usize;
    let mut offset = 0usize;
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    for (i, line) in lines.iter().enumerate() {
        let last = i + 1 == lines.len();
        let complete = line.ends_with('\n');
        let body = line.trim_end();
        offset += line.len();
        if body.is_empty() {
            if complete {
                good_len = offset;
            }
            continue;
        }
        match serde_json::from_str::<RunRecord>(body) {
            Ok(r) if complete => {
                records.push(r);
                good_len = offset;
            }
            // A last line without its newline, or one that does not parse: a torn write.
            Ok(_) | Err(_) if last => break,
            Ok(_) => unreachable!("only the last line can lack its newline"),
            Err(source) => {
                return Err(FdiError::Json {
                    path: path.to_path_buf(),
                    line: i + 1,
                    source,
                });
            }
        }
    }
    if good_len < text.len() {
        file.set_len(good_len as u64).map_err(io(path))?;
    }
    Ok(records)
}

/// Checks a worker count: at least 1, at most [`MAX_JOBS`].
pub fn check_jobs(jobs: Option<usize>) -> Result<()> {
    match jobs {
        Some(0) => Err(crate::error::invalid("jobs", "must be at least 1")),
        Some(j) if j > MAX_JOBS => Err(crate::error::invalid(
            "jobs",
            format!("{j} is over the limit of {MAX_JOBS} worker threads"),
        )),
        _ => Ok(()),
    }
}

/// Writes `bytes` to `path` whole or not at all (temporary file, then rename; the temporary
/// file is removed when the rename fails). An existing `path` that is not a regular file is
/// refused.
pub fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Ok(m) = std::fs::metadata(path)
        && !m.is_file()
    {
        return Err(FdiError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "exists and is not a regular file",
            ),
        });
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.unwrap_or_default(),
        std::process::id()
    ));
    let r = std::fs::write(&tmp, bytes)
        .map_err(io(&tmp))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(io(path)));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

/// How many complete runs the runs file of `dir` holds, without touching it (a torn last line
/// is not counted). 0 when there is no file.
pub fn count_runs(dir: &Path) -> Result<usize> {
    let path = dir.join(RUNS_FILE);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(io(&path)(e)),
    };
    Ok(text
        .split_inclusive('\n')
        .filter(|l| l.ends_with('\n') && serde_json::from_str::<RunRecord>(l.trim_end()).is_ok())
        .count())
}

/// Runs (or resumes) the campaign `spec` in `dir`, calling `simulate` once per pending run on
/// rayon's workers and `progress(done, total)` after each. `simulate`'s errors become failed
/// records (the campaign goes on); an I/O error stops it.
pub fn run_campaign<F>(
    spec: &CampaignSpec,
    arm: &ArmLimits,
    dir: &Path,
    opts: &RunnerOptions,
    simulate: F,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<CampaignOutcome>
where
    F: Fn(&RunSpec) -> Result<RunRecord> + Sync,
{
    spec.validate(arm)?;
    check_jobs(opts.jobs)?;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let runs_path = dir.join(RUNS_FILE);
    let shard = opts.shard.unwrap_or(Shard::WHOLE);
    let mut done = prepare_folder(spec, dir, shard, opts.resume)?;
    // Keep one record per id (the first), and only ids of this campaign and shard.
    let mut seen = BTreeSet::new();
    done.retain(|r| r.id < spec.runs && shard.contains(r.id) && seen.insert(r.id));
    let pending: Vec<usize> = shard.ids(spec.runs).filter(|i| !seen.contains(i)).collect();
    let skipped = done.len();

    let mut file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&runs_path)
        .map_err(io(&runs_path))?;
    file.seek(SeekFrom::End(0)).map_err(io(&runs_path))?;
    let file = Mutex::new(file);
    let counter = AtomicUsize::new(skipped);
    let total = shard.len(spec.runs);
    progress(skipped, total);

    let work = || -> Result<Vec<RunRecord>> {
        pending
            .par_iter()
            .map(|&id| {
                let run = spec.run_for(id, arm.dof);
                let record = match simulate(&run) {
                    Ok(r) => r,
                    Err(e) => RunRecord::failed(id, run.fault, e.to_string()),
                };
                let mut line = serde_json::to_string(&record).expect("a record serialises");
                line.push('\n');
                {
                    let mut f = file.lock().unwrap_or_else(|p| p.into_inner());
                    f.write_all(line.as_bytes()).map_err(io(&runs_path))?;
                    f.flush().map_err(io(&runs_path))?;
                }
                progress(counter.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok(record)
            })
            .collect()
    };
    let new = match opts.jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j)
            .build()
            .map_err(|e| FdiError::ThreadPool {
                jobs: j,
                reason: e.to_string(),
            })?
            .install(work)?,
        None => work()?,
    };
    let executed = new.len();
    done.extend(new);
    done.sort_by_key(|r| r.id);
    Ok(CampaignOutcome {
        records: done,
        executed,
        skipped,
        runs_path,
    })
}

/// Makes `dir` hold the campaign `spec` (its shard `shard`): on a resume, checks that its
/// `spec.json` and `shard.json` are this campaign's (writing those missing) and returns the
/// records already there; else refuses a folder with runs, writes both files and an empty
/// `runs.jsonl`.
fn prepare_folder(
    spec: &CampaignSpec,
    dir: &Path,
    shard: Shard,
    resume: bool,
) -> Result<Vec<RunRecord>> {
    let spec_path = dir.join(SPEC_FILE);
    let runs_path = dir.join(RUNS_FILE);
    let spec_json = serde_json::to_string_pretty(spec).expect("a spec serialises");
    let shard_path = dir.join(SHARD_FILE);
    let shard_json = serde_json::to_string_pretty(&shard).expect("a shard serialises");

    if resume {
        match std::fs::read_to_string(&spec_path) {
            Ok(text) => {
                let old: serde_json::Value =
                    serde_json::from_str(&text).map_err(|source| FdiError::Json {
                        path: spec_path.clone(),
                        line: source.line(),
                        source,
                    })?;
                let new = serde_json::to_value(spec).expect("a spec serialises");
                if old != new {
                    return Err(FdiError::SpecMismatch { path: spec_path });
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                write_whole(&spec_path, spec_json.as_bytes())?
            }
            Err(e) => return Err(io(&spec_path)(e)),
        }
        match std::fs::read_to_string(&shard_path) {
            Ok(text) => {
                let old: Shard = serde_json::from_str(&text).map_err(|source| FdiError::Json {
                    path: shard_path.clone(),
                    line: source.line(),
                    source,
                })?;
                if old != shard {
                    return Err(FdiError::ShardMismatch {
                        dir: dir.to_path_buf(),
                        reason: format!("it holds shard {old}, not {shard}"),
                    });
                }
            }
            // A folder from before shards existed holds the whole campaign.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                if shard != Shard::WHOLE && !read_runs(&runs_path)?.is_empty() {
                    return Err(FdiError::ShardMismatch {
                        dir: dir.to_path_buf(),
                        reason: format!("it holds the whole campaign, not shard {shard}"),
                    });
                }
                write_whole(&shard_path, shard_json.as_bytes())?
            }
            Err(e) => return Err(io(&shard_path)(e)),
        }
        read_runs(&runs_path)
    } else {
        let existing = read_runs(&runs_path)?;
        if !existing.is_empty() {
            return Err(FdiError::AlreadyStarted {
                path: runs_path,
                runs: existing.len(),
            });
        }
        write_whole(&spec_path, spec_json.as_bytes())?;
        write_whole(&shard_path, shard_json.as_bytes())?;
        File::create(&runs_path).map_err(io(&runs_path))?;
        Ok(Vec::new())
    }
}
