//! The robot file: the reference fixture loads with robot.md's figures, and each invalid field is
//! a typed error naming the joint and the field.

use ftarm_kinematics::{KinematicsError, Robot, RobotFile};

const SIRTS: &str = include_str!("../../../../fixtures/sirts.json");

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|d| d.to_radians()).collect()
}

#[test]
fn reference_robot_reaches_the_printed_operating_point() {
    // robot.md: FK(60°, −4°, 45°, −31°, 0°) → P = (0.30030, 0.52014, 0.79965) m.
    let robot = Robot::from_json_str(SIRTS).unwrap();
    assert_eq!(robot.dof(), 5);
    let p = robot
        .chain()
        .forward(&deg(&[60.0, -4.0, 45.0, -31.0, 0.0]))
        .unwrap()
        .translation
        .vector;
    assert!((p.x - 0.30030).abs() < 5e-6, "{p}");
    assert!((p.y - 0.52014).abs() < 5e-6, "{p}");
    assert!((p.z - 0.79965).abs() < 5e-6, "{p}");
}

#[test]
fn reference_robot_carries_robot_md_parameters() {
    let robot = Robot::from_json_str(SIRTS).unwrap();
    let l2 = robot.link(1).unwrap();
    assert_eq!(l2.mass, 4.0);
    assert_eq!(l2.com.x, 0.1675);
    let a3 = robot.actuator(2).unwrap();
    assert_eq!(a3.rotor_inertia, 1.5e-5);
    assert_eq!(a3.gear_ratio, 120.0);
    assert!(a3.brake);
    assert!(!robot.actuator(3).unwrap().brake);
    let lim = robot.chain().joints()[3].limits;
    assert!((lim.min.to_degrees() + 35.0).abs() < 1e-12);
    assert!((lim.max.to_degrees() - 195.0).abs() < 1e-12);
}

/// Edits the fixture with `f`, loads it and returns the error.
fn load_edited(f: impl FnOnce(&mut serde_json::Value)) -> KinematicsError {
    let mut v: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    f(&mut v);
    Robot::from_json_str(&v.to_string()).unwrap_err()
}

fn assert_field(e: KinematicsError, joint: usize, field: &str) {
    match e {
        KinematicsError::InvalidField {
            joint: j, field: f, ..
        } => {
            assert_eq!((j, f.as_str()), (joint, field))
        }
        other => panic!("expected InvalidField on joint {joint} {field}, got {other:?}"),
    }
}

#[test]
fn limits_min_above_max_names_the_joint() {
    let e = load_edited(|v| v["joints"][1]["limits_deg"] = serde_json::json!([80, -15]));
    assert_field(e, 2, "limits_deg");
}

#[test]
fn negative_mass_is_rejected_and_zero_mass_accepted() {
    let e = load_edited(|v| v["joints"][2]["link"]["mass"] = serde_json::json!(-1.0));
    assert_field(e, 3, "link.mass");
    // A massless link (Corke's Puma link 1, a URDF link without <inertial>) is valid.
    let mut v: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    v["joints"][2]["link"]["mass"] = serde_json::json!(0.0);
    let r = Robot::from_json_str(&v.to_string()).unwrap();
    assert_eq!(r.link(2).unwrap().mass, 0.0);
}

#[test]
fn asymmetric_inertia_is_rejected() {
    let e = load_edited(|v| v["joints"][0]["link"]["inertia"][0][1] = serde_json::json!(0.01));
    assert_field(e, 1, "link.inertia");
}

#[test]
fn indefinite_inertia_is_rejected() {
    let e = load_edited(|v| v["joints"][4]["link"]["inertia"][2][2] = serde_json::json!(-0.001));
    assert_field(e, 5, "link.inertia");
}

#[test]
fn triangle_inequality_is_enforced() {
    // Principal moments 0.001, 0.001, 0.01: 0.001 + 0.001 < 0.01 is no rigid body.
    let e = load_edited(|v| {
        v["joints"][3]["link"]["inertia"] =
            serde_json::json!([[0.001, 0, 0], [0, 0.001, 0], [0, 0, 0.01]])
    });
    assert_field(e.clone(), 4, "link.inertia");
    // The message names the fix: the two smaller moments must sum to the largest.
    assert!(
        e.to_string().contains("Fix: raise the two smaller moments"),
        "{e}"
    );
}

#[test]
fn a_brake_holding_torque_must_be_positive_and_belong_to_a_brake() {
    // Joint 2 of the paper's arm has a brake, joint 1 has none.
    let ok = load_edited_ok(|v| v["joints"][1]["actuator"]["brake_holding_torque"] = 50.0.into());
    assert_eq!(ok.actuator(1).unwrap().brake_holding_torque, Some(50.0));
    let e = load_edited(|v| v["joints"][1]["actuator"]["brake_holding_torque"] = (-1.0).into());
    assert_field(e, 2, "actuator.brake_holding_torque");
    let e = load_edited(|v| v["joints"][0]["actuator"]["brake_holding_torque"] = 50.0.into());
    assert!(e.to_string().contains("without a brake"), "{e}");
    assert_field(e, 1, "actuator.brake_holding_torque");
}

#[test]
fn negative_gear_ratio_asks_for_its_magnitude() {
    let e = load_edited(|v| v["joints"][1]["actuator"]["gear_ratio"] = serde_json::json!(-120));
    assert!(e.to_string().contains("give |G| = 120"), "{e}");
    assert_field(e, 2, "actuator.gear_ratio");
    let e = load_edited(|v| v["joints"][1]["actuator"]["gear_ratio"] = serde_json::json!(0));
    assert_field(e, 2, "actuator.gear_ratio");
}

#[test]
fn unknown_field_is_a_parse_error() {
    let e = load_edited(|v| v["joints"][0]["colour"] = serde_json::json!("red"));
    assert!(
        matches!(e, KinematicsError::Parse { ref reason } if reason.contains("colour")),
        "{e:?}"
    );
}

#[test]
fn prismatic_joint_is_rejected() {
    let e = load_edited(|v| v["joints"][0]["kind"] = serde_json::json!("prismatic"));
    assert_field(e, 1, "kind");
}

#[test]
fn description_round_trips() {
    let robot = Robot::from_json_str(SIRTS).unwrap();
    let again: RobotFile = serde_json::from_str(&robot.to_json_string()).unwrap();
    assert_eq!(&again, robot.description());
}

/// A standard-DH link's com and inertia are read in DH frame j (the distal frame, Corke's and
/// Spong's convention) and turned into the joint frame by the row's Rz(offset)·Tz(d)·Tx(a)·Rx(α):
/// with d = 0.3, a = 0.5, α = 90°, the distal origin sits at (0.5, 0, 0.3) in the joint frame and
/// Rx(90°) swaps y and z, so diag(1, 2, 3) becomes diag(1, 3, 2).
#[test]
fn standard_dh_link_is_read_in_the_distal_frame() {
    let doc = serde_json::json!({
        "name": "one dh link", "gravity": [0, 0, -9.81],
        "joints": [{
            "placement": {"dh": {"d": 0.3, "a": 0.5, "alpha_deg": 90.0}},
            "limits_deg": [-90, 90],
            "link": {"mass": 2.0, "com": [0.0, 0.0, 0.0],
                     "inertia": [[1.0, 0, 0], [0, 2.0, 0], [0, 0, 3.0]]}
        }]
    });
    let r = Robot::from_json_str(&doc.to_string()).unwrap();
    let l = r.link(0).unwrap();
    assert!(
        (l.com - nalgebra::Vector3::new(0.5, 0.0, 0.3)).norm() < 1e-15,
        "{}",
        l.com
    );
    let want = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 3.0, 2.0));
    assert!((l.inertia - want).norm() < 1e-12, "{}", l.inertia);
    // The COM in the base follows the tool frame (DH frame 1) for every θ.
    for q in [-1.0, 0.0, 0.7] {
        let x = r.chain().frames(&[q]).unwrap()[0];
        let tool = r.chain().forward(&[q]).unwrap();
        let com = x * nalgebra::Point3::from(l.com);
        assert!((com - tool * nalgebra::Point3::origin()).norm() < 1e-15);
    }
}

/// MDH keeps frame j (Khalil–Kleinfinger): the link is read as given.
#[test]
fn modified_dh_link_is_read_in_frame_j() {
    let robot = Robot::from_json_str(SIRTS).unwrap();
    let com = robot.link(1).unwrap().com;
    assert!((com - nalgebra::Vector3::new(0.1675, 0.0, 0.0)).norm() < 1e-15);
}

/// Published inertias that violate the triangle inequality are kept when the link says so.
#[test]
fn triangle_inequality_can_be_waived_for_published_figures() {
    let mut v: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    v["joints"][3]["link"]["inertia"] =
        serde_json::json!([[0.001, 0, 0], [0, 0.001, 0], [0, 0, 0.01]]);
    v["joints"][3]["link"]["triangle_inequality"] = serde_json::json!(false);
    assert!(Robot::from_json_str(&v.to_string()).is_ok());
    // Positive semi-definiteness is never waived.
    v["joints"][3]["link"]["inertia"][2][2] = serde_json::json!(-0.01);
    assert!(Robot::from_json_str(&v.to_string()).is_err());
}

/// A continuous joint has no limits_deg and ±∞ limits; a revolute joint without limits_deg is
/// refused with the fix.
#[test]
fn continuous_joints_have_no_limits() {
    let mut v: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    v["joints"][4]["kind"] = serde_json::json!("continuous");
    v["joints"][4].as_object_mut().unwrap().remove("limits_deg");
    let r = Robot::from_json_str(&v.to_string()).unwrap();
    let l = r.chain().joints()[4].limits;
    assert_eq!((l.min, l.max), (f64::NEG_INFINITY, f64::INFINITY));
    // Written back without limits, read back the same.
    let back = Robot::from_json_str(&r.to_json_string()).unwrap();
    assert_eq!(back.chain().joints()[4].limits, l);
    v["joints"][4]["kind"] = serde_json::json!("revolute");
    let e = Robot::from_json_str(&v.to_string()).unwrap_err();
    assert!(e.to_string().contains("continuous"), "{e}");
}

/// A robot file over a URDF adds actuators and limits by joint name; a name off the chain is an
/// error listing the chain's joints.
#[test]
fn robot_file_over_a_urdf_adds_actuators_by_joint_name() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/xarm7.urdf"
    );
    let sirts: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    let act = sirts["joints"][0]["actuator"].clone();
    let actuators: serde_json::Map<String, serde_json::Value> = (1..=7)
        .map(|j| (format!("joint{j}"), act.clone()))
        .collect();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("over_urdf");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("xarm7.json");
    let doc = serde_json::json!({"urdf": urdf, "actuators": actuators,
                                 "limits_deg": {"joint2": [-100.0, 100.0]}});
    std::fs::write(&path, doc.to_string()).unwrap();
    let r = Robot::from_file(&path).unwrap();
    assert_eq!(r.dof(), 7);
    assert!((0..7).all(|j| r.actuator(j).is_some()));
    let l = r.chain().joints()[1].limits;
    assert!((l.max - 100f64.to_radians()).abs() < 1e-15);
    // Same geometry as the bare URDF.
    let bare = Robot::from_urdf_file(urdf).unwrap();
    let q = [0.3, -0.2, 0.5, 1.0, -0.4, 0.8, 0.1];
    assert_eq!(
        r.chain().forward(&q).unwrap(),
        bare.chain().forward(&q).unwrap()
    );
    // A joint that is not on the chain.
    let doc = serde_json::json!({"urdf": urdf, "actuators": {"joint8": act}});
    std::fs::write(&path, doc.to_string()).unwrap();
    match Robot::from_file(&path).unwrap_err() {
        KinematicsError::InvalidRobot { field, reason } => {
            assert_eq!(field, "actuators.joint8");
            assert!(reason.contains("joint1, joint2"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn servo_poles_are_all_or_nothing_and_stable() {
    let robot = Robot::from_json_str(SIRTS).unwrap();
    assert_eq!(
        robot.servo_poles().unwrap(),
        vec![
            [-7.0, -9.0],
            [-14.0, -16.0],
            [-13.0, -15.0],
            [-30.0, -40.0],
            [-30.0, -40.0]
        ]
    );
    let e = load_edited(|v| {
        v["joints"][2]
            .as_object_mut()
            .unwrap()
            .remove("servo_poles_rad_s");
    });
    assert_field(e, 3, "servo_poles_rad_s");
    let e = load_edited(|v| v["joints"][1]["servo_poles_rad_s"] = serde_json::json!([-3.0, 2.0]));
    assert_field(e, 2, "servo_poles_rad_s");
    let none = load_edited_ok(|v| {
        for j in v["joints"].as_array_mut().unwrap() {
            j.as_object_mut().unwrap().remove("servo_poles_rad_s");
        }
    });
    assert!(none.servo_poles().is_none());
}

fn load_edited_ok(f: impl FnOnce(&mut serde_json::Value)) -> Robot {
    let mut v: serde_json::Value = serde_json::from_str(SIRTS).unwrap();
    f(&mut v);
    Robot::new(serde_json::from_value::<RobotFile>(v).unwrap()).unwrap()
}
