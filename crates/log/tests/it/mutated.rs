//! Seeded mutations of each format's fixture: every loader returns a typed error or a valid
//! table (finite values, time strictly increasing), never a panic.

use crate::common;

use std::path::Path;

use common::mutate::{config, edits, mutate, mutate_bytes};
use ftarm_log::columns::{ColumnMap, read_csv_from};
use ftarm_log::ros2::{Ros2Options, read_mcap_from};
use ftarm_log::rtde::{RtdeInput, read_rtde_from};
use ftarm_log::{Budget, Table};
use proptest::prelude::*;

fn bytes(name: &str) -> Vec<u8> {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/logs")).join(name);
    std::fs::read(p).unwrap()
}

fn fixture(name: &str) -> String {
    let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/logs")).join(name);
    std::fs::read_to_string(p).unwrap()
}

/// What every table must satisfy, whatever it was read from.
fn valid(t: &Table) {
    assert!(!t.is_empty());
    assert!(t.time().windows(2).all(|w| w[0] < w[1]));
    for k in 0..t.len() {
        assert!(t.time()[k].is_finite());
        assert_eq!(t.q(k).len(), t.n());
        assert!(t.q(k).iter().all(|v| v.is_finite()));
        assert!(t.qd(k).is_none_or(|v| v.iter().all(|x| x.is_finite())));
        assert!(t.input(k).is_none_or(|v| v.iter().all(|x| x.is_finite())));
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn rtde_comma(e in edits()) {
        let text = mutate(&fixture("ur_rtde_recording.csv"), &e);
        if let Ok(t) = read_rtde_from(Path::new("m.csv"), text.as_bytes(),
                                      RtdeInput::TargetMoment, Budget::default()) {
            valid(&t);
        }
    }

    #[test]
    fn rtde_space(e in edits()) {
        let text = mutate(&fixture("ur_record_py.txt"), &e);
        if let Ok(t) = read_rtde_from(Path::new("m.txt"), text.as_bytes(),
                                      RtdeInput::ActualCurrent, Budget::default()) {
            valid(&t);
        }
    }

    #[test]
    fn csv_with_map(e in edits()) {
        let text = mutate(&fixture("generic_deg_ms.csv"), &e);
        let map = ColumnMap::parse(Path::new("m.csv"),
            "time=time_ms[ms]; joints=1..3; q=pos_{j}[deg]; qd=vel_{j}[deg/s]; input=tau_{j}[A]")
            .unwrap();
        if let Ok(t) = read_csv_from(Path::new("m.csv"), text.as_bytes(), &map, Budget::default()) {
            valid(&t);
        }
    }

    #[test]
    fn mcap_uncompressed(e in edits()) {
        let b = mutate_bytes(&bytes("mcap/ur10_head/ur10_head.mcap"), &e);
        if let Ok(t) = read_mcap_from(Path::new("m.mcap"), &b, &Ros2Options::default()) {
            valid(&t);
        }
    }

    #[test]
    fn mcap_zstd(e in edits()) {
        let b = mutate_bytes(&bytes("mcap/ur10_head_zstd.mcap"), &e);
        if let Ok(t) = read_mcap_from(Path::new("m.mcap"), &b, &Ros2Options::default()) {
            valid(&t);
        }
    }
}
