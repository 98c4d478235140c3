//! ROS 2 MCAP bags: the project's fixtures minted with rosbags (fixtures/logs/mint_mcap.py)
//! from the shared UR10 sqlite bag of Petrone et al. (../shared/data/ros2, read in place) agree
//! with the sqlite reading sample for sample; the bag's schema text is followed; bad bags give
//! one line naming the file, the message and the field.

use crate::common;

use std::path::{Path, PathBuf};

use common::cdr::{Enc, JOINT_STATE_MSG, joint_state, mcap_of};
use ftarm_log::ros2::{Ros2Options, read_mcap_from, read_ros2};
use ftarm_log::{InputKind, LogError, Table};

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/logs/mcap"
    ))
    .join(name)
}

fn shared(name: &str) -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/ros2"
    ))
    .join(name)
}

/// The chain order asked for differs from the bag's (alphabetical-ish driver order): values
/// must follow the names.
const ORDER: [&str; 6] = [
    "wrist_3_joint",
    "shoulder_pan_joint",
    "elbow_joint",
    "shoulder_lift_joint",
    "wrist_2_joint",
    "wrist_1_joint",
];

fn opts() -> Ros2Options {
    Ros2Options {
        joints: ORDER.iter().map(|s| s.to_string()).collect(),
        effort: Some(InputKind::Torque),
        ..Ros2Options::default()
    }
}

/// Sample `k` of `a` and `b` are the same bits: time, q, q̇, input.
fn same_sample(a: &Table, b: &Table, k: usize) {
    assert_eq!(
        a.time()[k].to_bits(),
        b.time()[k].to_bits(),
        "time of sample {k}"
    );
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a.q(k)), bits(b.q(k)), "q of sample {k}");
    assert_eq!(
        bits(a.qd(k).unwrap()),
        bits(b.qd(k).unwrap()),
        "qd of sample {k}"
    );
    assert_eq!(
        bits(a.input(k).unwrap()),
        bits(b.input(k).unwrap()),
        "input of sample {k}"
    );
}

#[test]
fn mcap_bags_agree_with_the_sqlite_bag_sample_for_sample() {
    let sqlite = read_ros2(&shared("ur10_exciting_trajectory.db3"), &opts()).unwrap();
    // The folder (metadata.yaml + uncompressed chunks) and the bare zstd-chunked file.
    for bag in ["ur10_head", "ur10_head_zstd.mcap"] {
        let t = read_ros2(&fixture(bag), &opts()).unwrap();
        assert_eq!(t.len(), 500, "{bag}");
        assert_eq!(t.joints(), ORDER);
        assert_eq!(t.input_kind(), Some(InputKind::Torque));
        assert_eq!(t.repeats_dropped(), sqlite.repeats_dropped());
        for k in 0..t.len() {
            same_sample(&t, &sqlite, k);
        }
    }
    // In memory, the same table.
    let bytes = std::fs::read(fixture("ur10_head_zstd.mcap")).unwrap();
    let t = read_mcap_from(Path::new("m.mcap"), &bytes, &opts()).unwrap();
    assert_eq!(t, read_ros2(&fixture("ur10_head"), &opts()).unwrap());
}

#[test]
fn mcap_sample_100_equals_the_independent_python_decode() {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/logs/reference/ros2_bags.json"
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    let s = &v["ur10_exciting_trajectory.db3"]["samples"]["100"];
    let t = read_ros2(&fixture("ur10_head"), &opts()).unwrap();
    let stamp = s["stamp_sec"].as_f64().unwrap() + s["stamp_nanosec"].as_f64().unwrap() * 1e-9;
    assert_eq!(t.time()[100], stamp);
    let names: Vec<&str> = s["name"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    for (j, n) in ORDER.iter().enumerate() {
        let i = names.iter().position(|m| m == n).unwrap();
        let q = s["position"][i].as_f64().unwrap();
        assert!(
            (t.q(100)[j] - q).abs() <= 2.0 * f64::EPSILON * q.abs(),
            "joint {n}"
        );
    }
}

#[test]
fn an_empty_velocity_is_read_as_rosbags_serialized_it() {
    // 3 messages serialized by rosbags (mint_mcap.py): velocity empty, names of 1..3 bytes.
    let o = Ros2Options {
        effort: Some(InputKind::Torque),
        ..Ros2Options::default()
    };
    let t = read_ros2(&fixture("empty_velocity.mcap"), &o).unwrap();
    assert_eq!(t.joints(), ["a", "bb", "ccc"]);
    assert_eq!(t.len(), 3);
    assert!(t.qd(0).is_none());
    for k in 0..3 {
        assert_eq!(t.time()[k], (100 + k) as f64 + 0.25 * k as f64);
        for j in 0..3 {
            assert_eq!(t.q(k)[j], 0.5 * k as f64 + j as f64);
            assert_eq!(t.input(k).unwrap()[j], k as f64 - 1.25 * (j + 1) as f64);
        }
    }
}

#[test]
fn a_bag_without_joint_states_names_the_types_it_holds() {
    let e = read_ros2(&fixture("trajectory_only.mcap"), &Ros2Options::default()).unwrap_err();
    let line = e.to_string();
    assert!(matches!(e, LogError::NoJointStates { .. }), "{line}");
    assert!(
        line.ends_with("trajectory_only.mcap: no sensor_msgs/msg/JointState topic; the bag has: /joint_space_trajectory (trajectory_msgs/msg/JointTrajectory)"),
        "{line}"
    );
    assert!(!line.contains('\n'));
    let o = Ros2Options {
        topic: Some("/js".into()),
        ..opts()
    };
    let line = read_ros2(&fixture("ur10_head"), &o)
        .unwrap_err()
        .to_string();
    assert!(line.ends_with("no sensor_msgs/msg/JointState topic named `/js`; the bag has: /joint_states (sensor_msgs/msg/JointState)"), "{line}");
}

#[test]
fn a_truncated_mcap_names_the_byte_and_the_last_message() {
    for bag in ["ur10_head/ur10_head.mcap", "ur10_head_zstd.mcap"] {
        let data = std::fs::read(fixture(bag)).unwrap();
        for keep in [
            data.len() - 1,
            data.len() - 200,
            data.len() / 2,
            4096,
            100,
            9,
        ] {
            let e = read_mcap_from(Path::new("cut.mcap"), &data[..keep], &opts()).unwrap_err();
            let line = e.to_string();
            assert!(
                matches!(e, LogError::Truncated { .. }),
                "{bag} cut at {keep}: {line}"
            );
            assert!(line.starts_with("cut.mcap: "), "{line}");
            assert!(
                line.contains(&format!(
                    "truncated: the MCAP file ends inside a record at byte {keep}"
                )),
                "{line}"
            );
            assert!(!line.contains('\n'));
        }
    }
    // The folder's file cut on disk: the same error, naming that file.
    let data = std::fs::read(fixture("ur10_head/ur10_head.mcap")).unwrap();
    let dir = std::env::temp_dir().join(format!("ftarm-log-mcap-cut-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("cut.mcap");
    std::fs::write(&p, &data[..data.len() / 2]).unwrap();
    let line = read_ros2(&dir, &opts()).unwrap_err().to_string();
    assert!(
        line.starts_with(&format!("{}: after message ", p.display())),
        "{line}"
    );
}

fn ab() -> Ros2Options {
    Ros2Options {
        joints: vec!["a".into(), "b".into()],
        ..Ros2Options::default()
    }
}

#[test]
fn bad_cdr_in_an_mcap_names_the_message_and_the_field() {
    let ok = joint_state(1, 0, &["b", "a"], &[2.0, 1.0]);
    let cases = [
        (
            ok[..ok.len() - 12].to_vec(),
            "message 2: field `velocity`: bad CDR: sequence of 2 longer than the message",
        ),
        (
            vec![7, 7, 0, 0],
            "message 2: field `encapsulation`: bad CDR: not a CDR header",
        ),
        (
            Enc::default()
                .u32(1)
                .u32(5)
                .string("base")
                .u32(1_000_000)
                .bytes(),
            "message 2: field `name`: bad CDR: sequence of 1000000 longer than the message",
        ),
    ];
    for (bad, want) in cases {
        let m = mcap_of(&[(
            "/joint_states",
            "sensor_msgs/msg/JointState",
            JOINT_STATE_MSG,
            vec![ok.clone(), bad],
        )]);
        let e = read_mcap_from(Path::new("bad.mcap"), &m, &ab()).unwrap_err();
        assert!(matches!(e, LogError::Cdr { .. }));
        let line = e.to_string();
        assert!(
            line.starts_with("bad.mcap: ") && line.contains(want),
            "{line:?} lacks {want:?}"
        );
    }
}

#[test]
fn the_bags_schema_text_is_followed() {
    // A JointState whose definition adds a field and reorders two: read by the schema, the
    // values land where they were written; the standard layout would misread them.
    let text = JOINT_STATE_MSG.replace(
        "string[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        "uint8 flags\nstring[] name\nfloat64[3] gains\nfloat64[] velocity\nfloat64[] position\n",
    );
    let msg = |sec: u32, q: [f64; 2]| {
        let mut b = Enc::default();
        b.u32(sec).u32(0).string("base").u8(9).strings(&["a", "b"]);
        let mut bytes = b.bytes();
        // A fixed array has no length: three float64 aligned to 8.
        while !(bytes.len() - 4).is_multiple_of(8) {
            bytes.push(0);
        }
        for g in [0.1, 0.2, 0.3] {
            bytes.extend(f64::to_le_bytes(g));
        }
        let tail = Enc::default().f64s(&[-q[0], -q[1]]).f64s(&q).bytes();
        // The tail starts 8-aligned in both encodings, so it can be appended as is.
        bytes.extend(&tail[4..]);
        bytes
    };
    let m = mcap_of(&[(
        "/joint_states",
        "sensor_msgs/msg/JointState",
        &text,
        vec![msg(1, [1.0, 2.0]), msg(2, [3.0, 4.0])],
    )]);
    let t = read_mcap_from(Path::new("own.mcap"), &m, &ab()).unwrap();
    assert_eq!((t.q(0), t.q(1)), (&[1.0, 2.0][..], &[3.0, 4.0][..]));
    assert_eq!(t.qd(1).unwrap(), [-3.0, -4.0]);
    assert_eq!(t.time(), [1.0, 2.0]);
    // A kept field of another type is refused before any message, naming topic and field.
    let text = JOINT_STATE_MSG.replace("float64[] position", "float32[] position");
    let m = mcap_of(&[(
        "/js",
        "sensor_msgs/msg/JointState",
        &text,
        vec![joint_state(1, 0, &["a", "b"], &[1.0, 2.0])],
    )]);
    let line = read_mcap_from(Path::new("f32.mcap"), &m, &ab())
        .unwrap_err()
        .to_string();
    assert_eq!(
        line,
        "f32.mcap: topic `/js`: schema: field `position` is `float32[]`, expected `float64[]`"
    );
}

#[test]
fn other_topics_are_passed_over_and_two_joint_state_topics_need_a_name() {
    let js = |s| joint_state(s, 0, &["a", "b"], &[s as f64, 0.0]);
    let other = Enc::default().u32(3).bytes();
    let m = mcap_of(&[
        (
            "/count",
            "std_msgs/msg/UInt32",
            "uint32 data\n",
            vec![other.clone()],
        ),
        (
            "/joint_states",
            "sensor_msgs/msg/JointState",
            JOINT_STATE_MSG,
            vec![js(1), js(2)],
        ),
        (
            "/joint_states_2",
            "sensor_msgs/msg/JointState",
            JOINT_STATE_MSG,
            vec![js(5)],
        ),
    ]);
    let line = read_mcap_from(Path::new("two.mcap"), &m, &ab())
        .unwrap_err()
        .to_string();
    assert!(line.ends_with("no sensor_msgs/msg/JointState topic chosen (several: name one); the bag has: /count (std_msgs/msg/UInt32), /joint_states (sensor_msgs/msg/JointState), /joint_states_2 (sensor_msgs/msg/JointState)"), "{line}");
    let o = Ros2Options {
        topic: Some("/joint_states_2".into()),
        ..ab()
    };
    let t = read_mcap_from(Path::new("two.mcap"), &m, &o).unwrap();
    assert_eq!((t.len(), t.q(0)), (1, &[5.0, 0.0][..]));
}

#[test]
fn lz4_chunks_are_refused_naming_the_compression() {
    // Written by the mcap package with lz4 chunks (mint_mcap.py): only zstd is built in.
    let e = read_ros2(&fixture("lz4.mcap"), &Ros2Options::default()).unwrap_err();
    let line = e.to_string();
    assert!(matches!(e, LogError::Mcap { .. }), "{line}");
    assert!(
        line.ends_with(
            "lz4.mcap: before the first message: mcap: Unsupported compression format `lz4`"
        ),
        "{line}"
    );
}

#[test]
fn the_schema_path_and_the_standard_layout_agree_on_every_ur10_message() {
    // The UR10 bag carries its definition (schema 4), so read_ros2 follows it; the standard
    // decoder on the raw rows must give the same values for all 3441 messages.
    use ftarm_log::ros2::JointState;
    let o = Ros2Options {
        effort: Some(InputKind::Torque),
        ..Ros2Options::default()
    };
    let t = read_ros2(&shared("ur10_exciting_trajectory.db3"), &o).unwrap();
    let c = rusqlite::Connection::open_with_flags(
        shared("ur10_exciting_trajectory.db3"),
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY,
    )
    .unwrap();
    let mut stmt = c
        .prepare("SELECT data FROM messages ORDER BY timestamp, id")
        .unwrap();
    let rows: Vec<Vec<u8>> = stmt
        .query_map([], |r| r.get(0))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(rows.len(), t.len());
    for (k, data) in rows.iter().enumerate() {
        let js = JointState::decode(data).unwrap();
        assert_eq!(js.stamp, t.time()[k]);
        assert_eq!(js.name, t.joints());
        assert_eq!(
            (&js.position[..], &js.velocity[..], &js.effort[..]),
            (t.q(k), t.qd(k).unwrap(), t.input(k).unwrap())
        );
    }
}

#[test]
fn the_budget_is_checked_before_a_sample_is_stored() {
    let o = Ros2Options {
        budget: ftarm_log::Budget { max_samples: 100 },
        ..opts()
    };
    let line = read_ros2(&fixture("ur10_head_zstd.mcap"), &o)
        .unwrap_err()
        .to_string();
    assert!(
        line.contains("message 101: over the budget of 100 samples"),
        "{line}"
    );
}
