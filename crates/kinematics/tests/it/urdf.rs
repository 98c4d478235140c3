//! URDF in and out: robot file → URDF → robot keeps the forward kinematics and the inertial
//! parameters; inertial frames, fixed joints and unsupported structures are handled as the
//! URDF specification says.

use crate::common;

use ftarm_kinematics::robot::{GeneralPlacement, JointFile, JointKind, LinkFile, Placement};
use ftarm_kinematics::{KinematicsError, Robot, RobotFile};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use std::f64::consts::PI;

const SIRTS: &str = include_str!("../../../../fixtures/sirts.json");
const SIRTS_URDF: &str = include_str!("../../../../fixtures/sirts.urdf");

fn robot() -> Robot {
    Robot::from_json_str(SIRTS).unwrap()
}

fn assert_same_robot(a: &Robot, b: &Robot, qs: &[Vec<f64>]) {
    assert_eq!(a.dof(), b.dof());
    for q in qs {
        let xa = a.chain().forward(q).unwrap();
        let xb = b.chain().forward(q).unwrap();
        assert!(
            (xa.translation.vector - xb.translation.vector).norm() < 1e-12,
            "q = {q:?}"
        );
        assert!(xa.rotation.angle_to(&xb.rotation) < 1e-12, "q = {q:?}");
    }
    for i in 0..a.dof() {
        let (ja, jb) = (&a.chain().joints()[i], &b.chain().joints()[i]);
        assert_eq!(ja.name, jb.name);
        assert!((ja.limits.min - jb.limits.min).abs() < 1e-12);
        assert!((ja.limits.max - jb.limits.max).abs() < 1e-12);
        match (a.link(i), b.link(i)) {
            (Some(la), Some(lb)) => {
                assert!((la.mass - lb.mass).abs() < 1e-12);
                assert!((la.com - lb.com).norm() < 1e-12);
                assert!((la.inertia - lb.inertia).norm() < 1e-12);
            }
            (None, None) => {}
            other => panic!("link {i}: {other:?}"),
        }
    }
}

#[test]
fn sirts_round_trips_through_urdf() {
    let r = robot();
    let back = Robot::from_urdf_str(&r.to_urdf()).unwrap();
    let q: Vec<f64> = [60.0_f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    assert_same_robot(
        &r,
        &back,
        &[q, vec![0.0; 5], vec![1.0, -2.0, 3.0, -0.5, 2.5]],
    );
    assert_eq!(back.name(), "sirts");
    // URDF carries no motors.
    assert!(back.actuator(0).is_none());
}

#[test]
fn committed_fixture_is_fresh_and_loads() {
    // fixtures/sirts.urdf is the writer's output for fixtures/sirts.json.
    let r = robot();
    assert!(
        SIRTS_URDF == r.to_urdf(),
        "fixtures/sirts.urdf is stale: re-mint it with \
         `cargo xtask urdf --robot fixtures/sirts.json --out fixtures/sirts.urdf`"
    );
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.urdf");
    let u = Robot::from_urdf_file(path).unwrap();
    let q: Vec<f64> = [60.0_f64, -4.0, 45.0, -31.0, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let p = u.chain().forward(&q).unwrap().translation.vector;
    // robot.md: P = (0.30030, 0.52014, 0.79965) m.
    assert!((p - Vector3::new(0.30030, 0.52014, 0.79965)).abs().max() < 5e-6);
    assert_same_robot(&r, &u, &[q]);
}

#[test]
fn inertial_origin_rotation_is_applied() {
    // <inertial> rotated 90° about z: principal moments (1, 2, 2.5) along the inertial axes
    // become Ixx = 2, Iyy = 1 in the link frame (I = R·I'·Rᵀ); the COM is the origin's xyz.
    let doc = r#"<robot name="one">
      <link name="base"/>
      <link name="l1"><inertial>
        <origin xyz="0.1 0.2 0.3" rpy="0 0 1.5707963267948966"/>
        <mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="2.5"/>
      </inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let r = Robot::from_urdf_str(doc).unwrap();
    let l = r.link(0).unwrap();
    assert_eq!(l.mass, 2.0);
    assert!((l.com - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-15);
    let want = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 2.5));
    assert!((l.inertia - want).norm() < 1e-12, "{}", l.inertia);
    assert!((r.chain().joints()[0].limits.max - 1.0).abs() < 1e-15);
}

#[test]
fn fixed_joints_fold_into_placements_and_merge_masses() {
    // l1 (1 kg at its origin) carries l1b (1 kg) through a fixed joint 0.2 m along x: one body
    // of 2 kg, COM at x = 0.1, and each half adds m·d² = 1·0.1² = 0.01 to Iyy and Izz.
    // The fixed joint's offset also moves joint 2, and a trailing fixed joint is the tool.
    let doc = r#"<robot name="two">
      <link name="base"/>
      <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="l1b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="l2"/>
      <link name="tip"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="fix" type="fixed"><parent link="l1"/><child link="l1b"/><origin xyz="0.2 0 0"/></joint>
      <joint name="j2" type="continuous"><parent link="l1b"/><child link="l2"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/></joint>
      <joint name="tipj" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.05 0 0"/></joint>
    </robot>"#;
    let r = Robot::from_urdf_str(doc).unwrap();
    assert_eq!(r.dof(), 2);
    let l = r.link(0).unwrap();
    assert!((l.mass - 2.0).abs() < 1e-15);
    assert!((l.com - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
    let want = Matrix3::from_diagonal(&Vector3::new(0.02, 0.04, 0.04));
    assert!((l.inertia - want).norm() < 1e-15, "{}", l.inertia);
    // l2 has no <inertial>: massless, not missing.
    assert_eq!(r.link(1).unwrap().mass, 0.0);
    // Tool at 0.2 + 0.1 + 0.05 = 0.35 m along x at q = 0; continuous joint → limits ±∞.
    let p = r.chain().forward(&[0.0, 0.0]).unwrap().translation.vector;
    assert!((p - Vector3::new(0.35, 0.0, 0.0)).norm() < 1e-15);
    let l = r.chain().joints()[1].limits;
    assert_eq!((l.min, l.max), (f64::NEG_INFINITY, f64::INFINITY));
}

#[test]
fn prismatic_joint_is_a_typed_error() {
    let doc = r#"<robot name="p"><link name="a"/><link name="b"/>
      <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
      <limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    match Robot::from_urdf_str(doc) {
        Err(KinematicsError::UrdfUnsupportedJoint { joint, kind, .. }) => {
            assert_eq!((joint.as_str(), kind.as_str()), ("slide", "prismatic"))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn two_equal_tips_are_an_ambiguous_tip_listing_both() {
    let doc = r#"<robot name="tree"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="ac" type="revolute"><parent link="a"/><child link="c"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    match Robot::from_urdf_str(doc) {
        Err(KinematicsError::UrdfAmbiguousTip { joints, candidates }) => {
            assert_eq!(
                (joints, candidates),
                (1, vec!["b".to_owned(), "c".to_owned()])
            )
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn malformed_urdf_is_a_parse_error() {
    assert!(matches!(
        Robot::from_urdf_str("<robot name=\"x\"><link name=\"a\">"),
        Err(KinematicsError::UrdfParse { .. })
    ));
    assert!(matches!(
        Robot::from_urdf_file("/nonexistent/robot.urdf"),
        Err(KinematicsError::Io { .. })
    ));
}

/// A robot file of `n` joints with general placements and full (rotated) inertia tensors.
fn general_robot(v: &[f64]) -> RobotFile {
    let n = v.len() / 12;
    let joints = (0..n)
        .map(|i| {
            let w = &v[12 * i..12 * i + 12];
            // Principal moments satisfying the triangle inequality, rotated arbitrarily.
            let (a, b) = (0.01 + 0.01 * w[6].abs(), 0.01 + 0.01 * w[7].abs());
            let c = (a + b) * (0.5 + 0.4 * w[8].abs());
            let rot = Rotation3::from_euler_angles(w[9], w[10], w[11]);
            let t = rot.matrix()
                * Matrix3::from_diagonal(&Vector3::new(a, b, c))
                * rot.matrix().transpose();
            let t = 0.5 * (t + t.transpose());
            JointFile {
                name: Some(format!("j{}", i + 1)),
                kind: JointKind::Revolute,
                placement: Placement::General(GeneralPlacement {
                    xyz: [0.3 * w[0], 0.3 * w[1], 0.3 * w[2]],
                    rpy_deg: [170.0 * w[3], 85.0 * w[4], 170.0 * w[5]],
                    axis: [w[6], w[7] + 0.1, 1.0],
                }),
                limits_deg: [-150.0, 120.0],
                link: Some(LinkFile {
                    mass: 1.0 + w[8].abs(),
                    com: [0.1 * w[9], 0.1 * w[10], 0.1 * w[11]],
                    inertia: [
                        [t[(0, 0)], t[(0, 1)], t[(0, 2)]],
                        [t[(1, 0)], t[(1, 1)], t[(1, 2)]],
                        [t[(2, 0)], t[(2, 1)], t[(2, 2)]],
                    ],
                    triangle_inequality: true,
                }),
                actuator: None,
                servo_poles_rad_s: None,
            }
        })
        .collect();
    RobotFile {
        name: "general".to_owned(),
        note: None,
        gravity: [0.0, 0.0, -9.81],
        joints,
        tool: Some(GeneralPlacement {
            xyz: [0.0, 0.05, 0.1],
            rpy_deg: [10.0, -20.0, 30.0],
            axis: [0.0, 0.0, 1.0],
        }),
    }
}

proptest! {
    #![proptest_config(common::seeded(64))]

    /// Robot file → URDF → robot: the same FK at random angles and the same inertial
    /// parameters, for the reference arm and for arbitrary general chains.
    #[test]
    fn round_trip_keeps_fk_and_inertia(
        v in proptest::collection::vec(-1.0..1.0f64, 72),
        q in proptest::collection::vec(-PI..PI, 6),
    ) {
        let r = robot();
        let back = Robot::from_urdf_str(&r.to_urdf()).unwrap();
        assert_same_robot(&r, &back, &[q[..5].to_vec()]);
        let g = Robot::new(general_robot(&v)).unwrap();
        let back = Robot::from_urdf_str(&g.to_urdf()).unwrap();
        assert_same_robot(&g, &back, std::slice::from_ref(&q));
    }
}

/// A branch off the chain is welded at its <mimic> position and its mass lumped into the link it
/// hangs from: here a revolute "finger" f2 mimics f1 (welded at 0) with offset 0.5 rad, so f2
/// sits turned by 0.5 rad about z, and its 1 kg point mass 0.2 m along its x lands at
/// 0.2·(cos 0.5, sin 0.5, 0) + (0.1, 0, 0) in l1's frame, merged with l1's own 1 kg at the origin.
#[test]
fn off_chain_branches_are_welded_at_their_mimic_position_and_lumped() {
    let doc = r#"<robot name="tree">
      <link name="base"/>
      <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="tip"/>
      <link name="f1"/>
      <link name="f2"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="tip"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="f1j" type="prismatic"><parent link="l1"/><child link="f1"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="1" velocity="1"/></joint>
      <joint name="f2j" type="revolute"><parent link="l1"/><child link="f2"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="f1j" multiplier="3" offset="0.5"/></joint>
    </robot>"#;
    let sel = ftarm_kinematics::ChainSelection {
        base: None,
        tip: Some("tip".to_owned()),
    };
    let imp = ftarm_kinematics::urdf::import_str(doc, &sel).unwrap();
    let s = &imp.summary;
    assert_eq!(s.joints, ["j1", "j2"]);
    let welded: Vec<(&str, f64)> = s
        .welded
        .iter()
        .map(|w| (w.name.as_str(), w.value))
        .collect();
    assert_eq!(welded, [("f1j", 0.0), ("f2j", 0.5)]);
    assert_eq!(s.lumped, [("f2".to_owned(), "l1".to_owned())]);
    let r = Robot::new(imp.file).unwrap();
    let l = r.link(0).unwrap();
    let p2 = Vector3::new(0.1 + 0.2 * 0.5f64.cos(), 0.2 * 0.5f64.sin(), 0.0);
    assert!((l.mass - 2.0).abs() < 1e-15);
    assert!((l.com - p2 / 2.0).norm() < 1e-15, "{}", l.com);
    // Parallel axis: each 1 kg body at distance |p2|/2 from the joint COM.
    let d = p2 / 2.0;
    let want = Matrix3::identity() * 0.01
        + 2.0 * (Matrix3::identity() * d.norm_squared() - d * d.transpose());
    assert!((l.inertia - want).norm() < 1e-15, "{}", l.inertia);
    // Without a tip: 'tip' and 'f2' are both reached through two revolute joints (j1 then j2
    // or f2j), so the import asks for one and lists both.
    match ftarm_kinematics::urdf::import_str(doc, &Default::default()) {
        Err(KinematicsError::UrdfAmbiguousTip {
            joints: 2,
            candidates,
        }) => {
            assert_eq!(candidates, ["tip", "f2"])
        }
        other => panic!("{other:?}"),
    }
}

/// A base below the root makes what lies above it the fixed world.
#[test]
fn a_base_below_the_root_starts_the_chain_there() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/ur5_robot.urdf"
    );
    let sel = ftarm_kinematics::ChainSelection {
        base: Some("upper_arm_link".to_owned()),
        tip: Some("tool0".to_owned()),
    };
    let imp = ftarm_kinematics::urdf::import_file(path, &sel).unwrap();
    assert_eq!(
        imp.summary.joints,
        [
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert!(
        imp.summary
            .line()
            .contains("links above upper_arm_link are the fixed world")
    );
}

/// Directed cycles (every link has one parent, yet no root) are a typed error.
#[test]
fn a_parent_cycle_is_a_typed_error() {
    let doc = r#"<robot name="c"><link name="a"/><link name="b"/>
      <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="ba" type="revolute"><parent link="b"/><child link="a"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    assert!(matches!(
        Robot::from_urdf_str(doc),
        Err(KinematicsError::UrdfCycle { .. })
    ));
}

/// A continuous joint is written as URDF `continuous` (no lower/upper) and read back with ±∞.
#[test]
fn continuous_joint_round_trips_through_urdf() {
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../../../../fixtures/sirts.json")).unwrap();
    v["joints"][4]["kind"] = serde_json::json!("continuous");
    v["joints"][4].as_object_mut().unwrap().remove("limits_deg");
    let r = Robot::from_json_str(&v.to_string()).unwrap();
    let text = r.to_urdf();
    assert!(text.contains(r#"type="continuous""#), "{text}");
    let back = Robot::from_urdf_str(&text).unwrap();
    let l = back.chain().joints()[4].limits;
    assert_eq!((l.min, l.max), (f64::NEG_INFINITY, f64::INFINITY));
}

/// URDF names links and joints uniquely: a repeated name is refused with the name (it used to
/// index past the chain).
#[test]
fn a_repeated_link_or_joint_name_is_refused_naming_it() {
    let limit = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;
    let doc = |j2: &str, l3: &str| {
        format!(
            r#"<robot name="d"><link name="a"/><link name="b"/><link name="{l3}"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>{limit}</joint>
      <joint name="{j2}" type="revolute"><parent link="b"/><child link="{l3}"/>{limit}</joint>
    </robot>"#
        )
    };
    assert!(Robot::from_urdf_str(&doc("j2", "c")).is_ok());
    for (text, element, name) in [
        (doc("j1", "c"), "joint", "j1"),
        (doc("j2", "b"), "link", "b"),
    ] {
        match Robot::from_urdf_str(&text) {
            Err(KinematicsError::UrdfDuplicateName {
                element: e,
                name: n,
            }) => {
                assert_eq!((e, n.as_str()), (element, name));
            }
            other => panic!("expected a duplicate-name error, got {other:?}"),
        }
    }
}
