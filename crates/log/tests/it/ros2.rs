//! ROS 2 bags of Petrone et al. (../shared/data/ros2, BSD-3-Clause, read in place) against
//! samples read independently by fixtures/logs/reference/ros2_bags.py (Python sqlite3 and a
//! hand decode with `struct`); and the reader's errors on minted bags.

use std::path::{Path, PathBuf};

use ftarm_log::ros2::{JointState, Ros2Options, read_ros2};
use ftarm_log::{InputKind, LogError, NameMap};
use proptest::prelude::*;

fn bag(name: &str) -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/ros2"
    ))
    .join(name)
}

fn reference(bag: &str) -> serde_json::Value {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/logs/reference/ros2_bags.json"
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    v[bag].clone()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Equal to within 2 ulp: serde_json's default float parser (no `float_roundtrip` feature)
/// may land 1 ulp off Python's shortest repr; anything else would be a real misread.
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 2.0 * f64::EPSILON * b.abs()
}

/// Checks the table against the reference samples, joint `j` of the table being the
/// reference's joint named `names[j]`.
fn check(t: &ftarm_log::Table, r: &serde_json::Value, names: &[&str]) {
    assert_eq!(t.len() as u64, r["messages"].as_u64().unwrap());
    for (k, s) in r["samples"].as_object().unwrap() {
        let k: usize = k.parse().unwrap();
        let stamp = s["stamp_sec"].as_f64().unwrap() + s["stamp_nanosec"].as_f64().unwrap() * 1e-9;
        assert_eq!(t.time()[k], stamp, "message {k}");
        let order: Vec<&str> = s["name"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap())
            .collect();
        let (q, qd, e) = (
            floats(&s["position"]),
            floats(&s["velocity"]),
            floats(&s["effort"]),
        );
        for (j, n) in names.iter().enumerate() {
            let i = order.iter().position(|o| o == n).unwrap();
            assert!(same(t.q(k)[j], q[i]), "message {k} joint {n}");
            assert!(same(t.qd(k).unwrap()[j], qd[i]));
            assert!(same(t.input(k).unwrap()[j], e[i]));
        }
    }
}

#[test]
fn ur10_bag_matched_by_name_in_any_order() {
    // The chain order asked for differs from the bag's: values must follow the names.
    let names = [
        "wrist_3_joint",
        "shoulder_pan_joint",
        "elbow_joint",
        "shoulder_lift_joint",
        "wrist_2_joint",
        "wrist_1_joint",
    ];
    let opts = Ros2Options {
        joints: names.iter().map(|s| s.to_string()).collect(),
        effort: Some(InputKind::Torque),
        ..Ros2Options::default()
    };
    let t = read_ros2(&bag("ur10_exciting_trajectory.db3"), &opts).unwrap();
    assert_eq!(t.joints(), names);
    check(&t, &reference("ur10_exciting_trajectory.db3"), &names);
}

#[test]
fn panda_bag_through_the_name_map() {
    let map = NameMap::parse(
        Path::new("map"),
        &(1..=7)
            .map(|k| format!("fer_joint{k}=panda_joint{k}"))
            .collect::<Vec<_>>()
            .join(","),
    )
    .unwrap();
    let model: Vec<String> = (1..=7).map(|k| format!("panda_joint{k}")).collect();
    let opts = Ros2Options {
        joints: model.clone(),
        names: map,
        effort: Some(InputKind::Torque),
        ..Ros2Options::default()
    };
    let t = read_ros2(&bag("panda_exciting_trajectory.db3"), &opts).unwrap();
    assert_eq!(t.joints(), model);
    let log: Vec<String> = (1..=7).map(|k| format!("fer_joint{k}")).collect();
    let log: Vec<&str> = log.iter().map(String::as_str).collect();
    check(&t, &reference("panda_exciting_trajectory.db3"), &log);
    // Without the map, the model's names are not in the log.
    let opts = Ros2Options {
        joints: model,
        ..Ros2Options::default()
    };
    let e = read_ros2(&bag("panda_exciting_trajectory.db3"), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("message 1: joint `panda_joint1` is not in the log (it has: fer_joint1,"),
        "{e}"
    );
}

#[test]
fn a_bag_without_joint_states_names_what_it_holds() {
    let e = read_ros2(&bag("ur10_validation_trajectory"), &Ros2Options::default()).unwrap_err();
    let line = e.to_string();
    assert!(matches!(e, LogError::NoJointStates { .. }));
    assert!(line.ends_with("no sensor_msgs/msg/JointState topic; the bag has: /joint_space_trajectory (trajectory_msgs/msg/JointTrajectory)"), "{line}");
    assert!(!line.contains('\n'));
    let opts = Ros2Options {
        topic: Some("/js".into()),
        ..Ros2Options::default()
    };
    let e = read_ros2(&bag("ur10_exciting_trajectory.db3"), &opts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("topic named `/js`; the bag has: /joint_states (sensor_msgs/msg/JointState)"),
        "{e}"
    );
}

/// One JointState in CDR (little-endian), written by hand for the minted bags.
fn encode(sec: i32, nsec: u32, names: &[&str], q: &[f64]) -> Vec<u8> {
    let mut b: Vec<u8> = Vec::new();
    let pad = |b: &mut Vec<u8>, a: usize| {
        while !b.len().is_multiple_of(a) {
            b.push(0)
        }
    };
    let string = |b: &mut Vec<u8>, s: &str| {
        pad(b, 4);
        b.extend((s.len() as u32 + 1).to_le_bytes());
        b.extend(s.as_bytes());
        b.push(0);
    };
    b.extend(sec.to_le_bytes());
    b.extend(nsec.to_le_bytes());
    string(&mut b, "base");
    pad(&mut b, 4);
    b.extend((names.len() as u32).to_le_bytes());
    for n in names {
        string(&mut b, n);
    }
    for v in [q, q, &[][..]] {
        pad(&mut b, 4);
        b.extend((v.len() as u32).to_le_bytes());
        pad(&mut b, 8);
        for x in v {
            b.extend(x.to_le_bytes());
        }
    }
    let mut out = vec![0, 1, 0, 0];
    out.extend(b);
    out
}

/// A schema-3 bag (no type_description_hash column) holding `msgs` on /joint_states.
fn minted(tag: &str, msgs: &[Vec<u8>]) -> PathBuf {
    let p = std::env::temp_dir().join(format!("ftarm-log-{tag}-{}.db3", std::process::id()));
    let _ = std::fs::remove_file(&p);
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (3, 'humble');
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         INSERT INTO topics VALUES (1, '/joint_states', 'sensor_msgs/msg/JointState', 'cdr', '');
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
           timestamp INTEGER NOT NULL, data BLOB NOT NULL);",
    )
    .unwrap();
    for (k, m) in msgs.iter().enumerate() {
        c.execute(
            "INSERT INTO messages(topic_id, timestamp, data) VALUES (1, ?1, ?2)",
            rusqlite::params![k as i64, m],
        )
        .unwrap();
    }
    p
}

#[test]
fn minted_bags_errors_name_the_message_and_field() {
    let ok = encode(1, 0, &["b", "a"], &[2.0, 1.0]);
    let opts = Ros2Options {
        joints: vec!["a".into(), "b".into()],
        ..Ros2Options::default()
    };
    let t = read_ros2(
        &minted("ok", &[ok.clone(), encode(1, 5, &["a", "b"], &[1.5, 2.5])]),
        &opts,
    )
    .unwrap();
    assert_eq!(
        (t.q(0), t.q(1), t.time()[1]),
        (&[1.0, 2.0][..], &[1.5, 2.5][..], 1.000000005)
    );
    let cases = [
        (
            vec![ok.clone(), ok[..ok.len() - 12].to_vec()],
            "message 2: field `velocity`: bad CDR: message ends early",
        ),
        (
            vec![ok.clone(), encode(0, 0, &["a", "b"], &[1.0, 2.0])],
            "message 2: field `header.stamp`: time goes back",
        ),
        (
            vec![ok.clone(), encode(1, 0, &["a", "b"], &[1.0, 3.0])],
            "message 2: field `header.stamp`: duplicate time stamp",
        ),
        (
            vec![encode(1, 0, &["a", "b"], &[f64::NAN, 1.0])],
            "message 1: field `q[a]`: not finite",
        ),
        (
            vec![encode(1, 0, &["a"], &[1.0])],
            "message 1: joint `b` is not in the log (it has: a)",
        ),
        (
            vec![vec![7, 7, 0, 0]],
            "message 1: field `encapsulation`: bad CDR",
        ),
    ];
    for (i, (msgs, want)) in cases.into_iter().enumerate() {
        let e = read_ros2(&minted(&format!("bad{i}"), &msgs), &opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e:?} lacks {want:?}");
    }
}

proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 512, ..proptest::test_runner::Config::default() })]

    /// A real message from the UR10 bag, cut and with bytes overwritten: a decode error or a
    /// JointState, never a panic or a huge allocation.
    #[test]
    fn mutated_cdr_decodes_or_errs(cut in 0usize..400, edits in proptest::collection::vec((0usize..400, any::<u8>()), 0..6)) {
        let c = rusqlite::Connection::open_with_flags(bag("ur10_exciting_trajectory.db3"), rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
        let mut data: Vec<u8> = c.query_row("SELECT data FROM messages ORDER BY id LIMIT 1", [], |r| r.get(0)).unwrap();
        for (i, v) in edits {
            if let Some(b) = data.get_mut(i) { *b = v; }
        }
        data.truncate(cut.max(1));
        if let Ok(js) = JointState::decode(&data) {
            prop_assert!(js.position.len() * 8 <= data.len());
        }
    }
}

#[test]
fn a_truncated_bag_is_an_error_naming_it() {
    let data = std::fs::read(bag("ur10_exciting_trajectory.db3")).unwrap();
    for (i, keep) in [data.len() / 2, 4096, 100].into_iter().enumerate() {
        let p = std::env::temp_dir().join(format!("ftarm-log-cut{i}-{}.db3", std::process::id()));
        std::fs::write(&p, &data[..keep]).unwrap();
        let e = read_ros2(&p, &Ros2Options::default()).unwrap_err();
        let line = e.to_string();
        assert!(line.starts_with(&p.display().to_string()), "{line}");
        assert!(
            matches!(e, LogError::Sqlite { .. } | LogError::Cdr { .. }),
            "{line}"
        );
    }
}
