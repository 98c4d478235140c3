//! Shards of one campaign and their merge, with a synthetic simulator: the union of the shards
//! is the unsharded campaign, whatever the number of shards, and a set of folders that is not
//! exactly one campaign is refused naming the folder.

use crate::common;

use common::*;
use ftarm_fdi::campaign::RunSpec;
use ftarm_fdi::layout::RUNS_FILE;
use ftarm_fdi::{
    CampaignSpec, FdiError, RunRecord, RunnerOptions, Shard, merge_shards, run_campaign, summarise,
};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("fdi_shard")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A deterministic stand-in for a simulation: the record depends on the run spec only.
fn fake(run: &RunSpec) -> ftarm_fdi::Result<RunRecord> {
    let det = run.fault.map(|f| f.onset_s + 1e-3 * (run.id % 7) as f64);
    Ok(RunRecord {
        id: run.id,
        fault: run.fault,
        duration_s: 1.0,
        false_alarms: usize::from(run.id.is_multiple_of(11) && run.fault.is_none()),
        first_false_alarm_s: None,
        detection_s: det,
        delay_s: det.zip(run.fault).map(|(d, f)| d - f.onset_s),
        diagnosis: run.fault.map(|f| f.location()),
        diagnosis_s: det,
        fault_effect: None,
        effective: None,
        model_draw: None,
        error: None,
    })
}

fn quiet(_: usize, _: usize) {}

fn run(spec: &CampaignSpec, dir: &Path, shard: Option<Shard>) -> Vec<RunRecord> {
    let opts = RunnerOptions {
        jobs: Some(2),
        resume: false,
        shard,
    };
    run_campaign(spec, &paper_arm_limits(), dir, &opts, fake, &quiet)
        .unwrap()
        .records
}

fn shards(spec: &CampaignSpec, name: &str, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|k| {
            let d = scratch(&format!("{name}/shard{k}"));
            let recs = run(spec, &d, Some(Shard::new(k, n).unwrap()));
            // Each shard holds exactly its own ids.
            assert!(recs.iter().all(|r| r.id % n == k));
            d
        })
        .collect()
}

#[test]
fn shards_partition_the_ids() {
    for runs in [0usize, 1, 7, 40, 41] {
        for n in 1..6 {
            let mut all: Vec<usize> = (0..n)
                .flat_map(|k| Shard::new(k, n).unwrap().ids(runs))
                .collect();
            let lens: usize = (0..n).map(|k| Shard::new(k, n).unwrap().len(runs)).sum();
            assert_eq!(lens, runs);
            all.sort();
            assert_eq!(all, (0..runs).collect::<Vec<_>>());
        }
    }
}

#[test]
fn shard_parsing_refuses_what_is_not_k_of_n() {
    for bad in ["0/3", "4/3", "1/0", "3", "a/b", "-1/3", "1/3/4", ""] {
        let e = bad.parse::<Shard>().unwrap_err();
        assert!(matches!(e, FdiError::Invalid { .. }), "{bad}: {e}");
    }
    assert_eq!("3/3".parse::<Shard>().unwrap(), Shard::new(2, 3).unwrap());
}

#[test]
fn merged_shards_equal_the_unsharded_campaign() {
    let spec = reference_campaign(60, 3);
    let whole = run(&spec, &scratch("whole/all"), None);
    for n in [1usize, 2, 3, 7] {
        let mut dirs = shards(&spec, &format!("n{n}"), n);
        dirs.reverse(); // any order
        let merged = merge_shards(&dirs).unwrap();
        assert_eq!(merged.records, whole);
        assert_eq!(
            serde_json::to_value(summarise(&merged.records, spec.deadline_s)).unwrap(),
            serde_json::to_value(summarise(&whole, spec.deadline_s)).unwrap()
        );
    }
}

#[test]
fn merge_refuses_sets_that_are_not_one_campaign() {
    let spec = reference_campaign(30, 4);
    let dirs = shards(&spec, "refuse", 3);
    let reason = |dirs: &[PathBuf]| merge_shards(dirs).unwrap_err().to_string();

    // A shard missing.
    assert!(
        reason(&dirs[..2]).contains("3 shards"),
        "{}",
        reason(&dirs[..2])
    );
    // A shard given twice.
    let twice = [dirs[0].clone(), dirs[1].clone(), dirs[1].clone()];
    assert!(reason(&twice).contains("given twice"));
    // A shard of another campaign (another seed).
    let other = reference_campaign(30, 5);
    let d = scratch("refuse/other");
    run(&other, &d, Some(Shard::new(2, 3).unwrap()));
    let e = reason(&[dirs[0].clone(), dirs[1].clone(), d.clone()]);
    assert!(e.contains("spec.json") && e.contains("other"), "{e}");
    // A run lost from a shard.
    let lost = scratch("refuse/lost");
    let recs = run(&spec, &lost, Some(Shard::new(2, 3).unwrap()));
    let text: String = std::fs::read_to_string(lost.join(RUNS_FILE))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(lost.join(RUNS_FILE), text).unwrap();
    let e = reason(&[dirs[0].clone(), dirs[1].clone(), lost.clone()]);
    assert!(e.contains("missing") && e.contains("lost"), "{e}");
    // A run given twice.
    let twice_run = scratch("refuse/dup");
    run(&spec, &twice_run, Some(Shard::new(2, 3).unwrap()));
    let mut text = std::fs::read_to_string(twice_run.join(RUNS_FILE)).unwrap();
    let first = text.lines().next().unwrap().to_string();
    text.push_str(&first);
    text.push('\n');
    std::fs::write(twice_run.join(RUNS_FILE), &text).unwrap();
    let e = reason(&[dirs[0].clone(), dirs[1].clone(), twice_run.clone()]);
    assert!(e.contains("recorded twice"), "{e}");
    // A torn last line: the shard did not finish. The folder is left as it was.
    let torn = scratch("refuse/torn");
    run(&spec, &torn, Some(Shard::new(2, 3).unwrap()));
    let mut text = std::fs::read_to_string(torn.join(RUNS_FILE)).unwrap();
    text.truncate(text.len() - 5);
    std::fs::write(torn.join(RUNS_FILE), &text).unwrap();
    let e = reason(&[dirs[0].clone(), dirs[1].clone(), torn.clone()]);
    assert!(e.contains("torn"), "{e}");
    assert_eq!(std::fs::read_to_string(torn.join(RUNS_FILE)).unwrap(), text);
    assert!(!recs.is_empty());
}

#[test]
fn a_resumed_folder_must_be_the_same_shard() {
    let spec = reference_campaign(12, 1);
    let d = scratch("resume/other");
    run(&spec, &d, Some(Shard::new(0, 2).unwrap()));
    let e = run_campaign(
        &spec,
        &paper_arm_limits(),
        &d,
        &RunnerOptions {
            jobs: Some(1),
            resume: true,
            shard: Some(Shard::new(1, 2).unwrap()),
        },
        fake,
        &quiet,
    )
    .unwrap_err();
    assert!(matches!(e, FdiError::ShardMismatch { .. }), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(14), ..ProptestConfig::default() })]
    /// K/N written and parsed back is the same shard; ids are in exactly one shard.
    #[test]
    fn shard_round_trip(n in 1usize..50, k in 0usize..50, id in 0usize..10_000) {
        let k = k % n;
        let s = Shard::new(k, n).unwrap();
        prop_assert_eq!(s.to_string().parse::<Shard>().unwrap(), s);
        let owners = (0..n).filter(|&j| Shard::new(j, n).unwrap().contains(id)).count();
        prop_assert_eq!(owners, 1);
    }
}
