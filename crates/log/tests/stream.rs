//! The streamed CSV reader (`CsvSamples`) against the table reader (`read_csv`): the same
//! samples to the bit, the same joint selection by name, the same checks and errors.

use ftarm_log::columns::{ColumnMap, CsvSamples, read_csv, read_csv_from};
use ftarm_log::{Budget, LogError, NameMap, Samples, Table, TableSamples};
use std::path::Path;

fn mujoco(log: &str) -> (std::path::PathBuf, ColumnMap) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/logs/mujoco");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("mujoco_ur5.json")).unwrap())
            .unwrap();
    let path = dir.join(log);
    let map = ColumnMap::parse(&path, meta["columns"]["commanded"].as_str().unwrap()).unwrap();
    (path, map)
}

/// Every sample of `s`, checked equal to row k of `t`.
fn same(s: &mut dyn Samples, t: &Table) {
    assert_eq!(s.joints(), t.joints());
    assert_eq!(s.input_kind(), t.input_kind());
    let mut k = 0;
    while let Some(row) = s.next_sample().unwrap() {
        assert_eq!(row.t, t.time()[k], "row {k}");
        assert_eq!(row.q, t.q(k), "row {k}");
        assert_eq!(row.qd, t.qd(k).unwrap(), "row {k}");
        assert_eq!(row.input, t.input(k).unwrap(), "row {k}");
        k += 1;
    }
    assert_eq!(k, t.len());
    assert_eq!(s.repeats_dropped(), t.repeats_dropped());
}

#[test]
fn a_streamed_csv_is_the_table_sample_by_sample_and_selects_by_name() {
    let (path, map) = mujoco("ur5_stuck_torque.csv");
    let table = read_csv(&path, &map, Budget::default()).unwrap();
    same(&mut CsvSamples::open(&path, &map).unwrap(), &table);
    same(&mut TableSamples::new(&path, &table), &table);
    // Reversed and one joint renamed: as Table::select.
    let mut names = NameMap::new();
    names.insert("elbow_joint", "elbow");
    let mut order: Vec<String> = table.joints().iter().rev().cloned().collect();
    order[3] = "elbow".into();
    let order: Vec<&str> = order.iter().map(String::as_str).collect();
    let selected = table.select(&path, &names, &order).unwrap();
    let mut s = CsvSamples::open(&path, &map)
        .unwrap()
        .select(&names, &order)
        .unwrap();
    same(&mut s, &selected);
    let missing = CsvSamples::open(&path, &map)
        .unwrap()
        .select(&NameMap::new(), &["no_such_joint"]);
    assert!(matches!(missing, Err(LogError::MissingJoint { .. })));
}

#[test]
fn a_streamed_csv_drops_repeats_and_refuses_what_the_table_refuses() {
    let map = ColumnMap::parse(Path::new("x.csv"), "time=t[s]; joints=a; q=q_{j}[rad]").unwrap();
    let good = "t,q_a\n0.0,1\n0.1,2\n0.1,2\n0.2,3\n";
    let table =
        read_csv_from(Path::new("x.csv"), good.as_bytes(), &map, Budget::default()).unwrap();
    let mut s = CsvSamples::from_reader(Path::new("x.csv"), good.as_bytes(), &map).unwrap();
    assert!(!s.has_qd());
    let mut k = 0;
    while let Some(row) = s.next_sample().unwrap() {
        assert_eq!((row.t, row.q[0]), (table.time()[k], table.q(k)[0]));
        k += 1;
    }
    assert_eq!((k, s.repeats_dropped(), table.repeats_dropped()), (3, 1, 1));
    for (text, line) in [
        ("t,q_a\n0.0,1\n0.2,2\n0.1,3\n", "line 4"),
        ("t,q_a\n0.0,1\n0.0,2\n", "line 3"),
        ("t,q_a\n0.0,1\n0.1,NaN\n", "line 3"),
        ("t,q_a\n0.0,1\n0.1\n", "line 3"),
    ] {
        let table = read_csv_from(Path::new("x.csv"), text.as_bytes(), &map, Budget::default())
            .unwrap_err()
            .to_string();
        let mut s = CsvSamples::from_reader(Path::new("x.csv"), text.as_bytes(), &map).unwrap();
        let streamed = loop {
            match s.next_sample() {
                Ok(Some(_)) => {}
                Ok(None) => panic!("{text:?}: read to the end"),
                Err(e) => break e.to_string(),
            }
        };
        assert_eq!(streamed, table, "{text:?}");
        assert!(streamed.contains(line), "{streamed}");
    }
}

/// Every sample of `s` equal to row k of `t` (q̇ and input where the table has them).
fn same_any(s: &mut dyn Samples, t: &Table) {
    assert_eq!(s.joints(), t.joints());
    assert_eq!(s.input_kind(), t.input_kind());
    assert_eq!(s.has_qd(), t.qd(0).is_some());
    let mut k = 0;
    while let Some(row) = s.next_sample().unwrap() {
        assert_eq!(row.t, t.time()[k], "row {k}");
        assert_eq!(row.q, t.q(k), "row {k}");
        assert_eq!(row.qd, t.qd(k).unwrap_or(&[]), "row {k}");
        assert_eq!(row.input, t.input(k).unwrap_or(&[]), "row {k}");
        k += 1;
    }
    assert_eq!(k, t.len());
    assert_eq!(s.repeats_dropped(), t.repeats_dropped());
}

fn logs(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/logs")
        .join(rel)
}

fn shared(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel)
}

/// The streamed RTDE, Franka and ROS 2 readers give their table readers' samples bit for bit:
/// the RTDE fixtures of both recorders (a repeat dropped), Gaz et al.'s Franka log, the UR10
/// sqlite bag of Petrone et al. (read a page at a time: 3441 messages, two pages), the MCAP
/// fixture, and the Panda bag through the name map.
#[test]
fn every_streamed_reader_is_its_table_sample_by_sample() {
    use ftarm_log::franka::{FrankaFiles, FrankaSamples, read_franka};
    use ftarm_log::ros2::{Ros2Options, Ros2Samples, read_ros2};
    use ftarm_log::rtde::{RtdeInput, RtdeSamples, read_rtde};
    use ftarm_log::{InputKind, Selected};
    for (file, input) in [
        ("ur_rtde_recording.csv", RtdeInput::TargetMoment),
        ("ur_record_py.txt", RtdeInput::ActualCurrent),
    ] {
        let p = logs(file);
        let t = read_rtde(&p, input, Budget::default()).unwrap();
        same_any(&mut RtdeSamples::open(&p, input).unwrap(), &t);
        // Selected by name, reversed: as Table::select.
        let order: Vec<String> = t.joints().iter().rev().cloned().collect();
        let order: Vec<&str> = order.iter().map(String::as_str).collect();
        let sel = t.select(&p, &NameMap::new(), &order).unwrap();
        let s = RtdeSamples::open(&p, input).unwrap();
        same_any(
            &mut Selected::new(s, &NameMap::new(), &order).unwrap(),
            &sel,
        );
    }
    let files = FrankaFiles::gaz(&shared("franka-panda-gaz2019"), "exciting_traj");
    let t = read_franka(&files, Budget::default()).unwrap();
    same_any(&mut FrankaSamples::open(&files).unwrap(), &t);
    let torque = Ros2Options {
        effort: Some(InputKind::Torque),
        ..Ros2Options::default()
    };
    for bag in [
        shared("ros2/ur10_exciting_trajectory.db3"),
        logs("mcap/ur10_head"),
        logs("mcap/ur10_head_zstd.mcap"),
    ] {
        let t = read_ros2(&bag, &torque).unwrap();
        same_any(&mut Ros2Samples::open(&bag, &torque).unwrap(), &t);
    }
    let map = (1..=7)
        .map(|k| format!("fer_joint{k}=panda_joint{k}"))
        .collect::<Vec<_>>()
        .join(",");
    let panda = Ros2Options {
        joints: (1..=7).rev().map(|k| format!("panda_joint{k}")).collect(),
        names: NameMap::parse(Path::new("map"), &map).unwrap(),
        ..torque
    };
    let bag = shared("ros2/panda_exciting_trajectory.db3");
    let t = read_ros2(&bag, &panda).unwrap();
    same_any(&mut Ros2Samples::open(&bag, &panda).unwrap(), &t);
}
