//! The files of a campaign's output folder, named once for the runner, the shards, their merge
//! and the CLI (so that [`crate::runner`] and [`crate::shard`] need not import each other for
//! them).
//!
//! ```
//! use ftarm_fdi::layout::{RUNS_FILE, SHARD_FILE, SPEC_FILE};
//!
//! let dir = std::path::Path::new("out");
//! assert_eq!(dir.join(RUNS_FILE), std::path::Path::new("out/runs.jsonl"));
//! assert_eq!([SPEC_FILE, SHARD_FILE], ["spec.json", "shard.json"]);
//! ```

/// File name of the campaign spec in the output directory.
pub const SPEC_FILE: &str = "spec.json";
/// File name of the per-run records in the output directory (one JSON line per run).
pub const RUNS_FILE: &str = "runs.jsonl";
/// File name of the shard description in a shard's folder ([`crate::Shard`]).
pub const SHARD_FILE: &str = "shard.json";
