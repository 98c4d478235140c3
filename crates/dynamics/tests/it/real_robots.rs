//! Real robots against independent references (fixtures/reference/real_robots.json, minted by
//! fixtures/reference/mint_real_robots.py): the URDFs of fixtures/robots/ against Pinocchio
//! (chain reduced with `buildReducedModel`, off-chain joints locked at 0), and Corke's Puma 560
//! table against the Robotics Toolbox. Tolerance 1e-9, relative to the size of each quantity.

use ftarm_dynamics::{
    Data, DynamicsError, Model, coriolis_matrix, coriolis_torque, crba, forward_dynamics, gravity,
    rnea,
};
use ftarm_kinematics::{ChainSelection, Robot, load};
use nalgebra::{DMatrix, DVector, Matrix4};
use serde_json::Value;
use std::path::PathBuf;

const TOL: f64 = 1e-9;

fn fixtures() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures"))
}

fn reference() -> Value {
    let text = std::fs::read_to_string(fixtures().join("reference/real_robots.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn v(x: &Value) -> Vec<f64> {
    x.as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect()
}

fn m(x: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = x.as_array().unwrap().iter().map(v).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// |a − b| ≤ TOL·max(1, |b|) entrywise, with a message naming what differs.
fn close(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = b.iter().fold(1.0_f64, |s, x| s.max(x.abs()));
    let err = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        err <= TOL * scale,
        "{what}: off by {err:e} (scale {scale})\n ours {a:?}\n  ref {b:?}"
    );
}

fn check_states(name: &str, robot: &Robot, r: &Value) {
    let model = Model::new(robot).unwrap();
    let mut d = Data::new(&model);
    for (k, s) in r["states"].as_array().unwrap().iter().enumerate() {
        let what = |t: &str| format!("{name} state {k}: {t}");
        let (q, qd, qdd) = (v(&s["q"]), v(&s["qd"]), v(&s["qdd"]));
        // Tool pose X_0E (4×4).
        let x: Matrix4<f64> = robot.chain().forward(&q).unwrap().to_homogeneous();
        close(
            &what("X_0E"),
            x.transpose().as_slice(),
            m(&s["X_0E"]).transpose().as_slice(),
        );
        // H(θ), C(θ, θ̇), C·θ̇, g(θ) and τ = RNEA(θ, θ̇, θ̈).
        let h = crba(&model, &mut d, &q).clone();
        close(&what("H"), h.as_slice(), m(&s["H"]).as_slice());
        let c = coriolis_matrix(&model, &mut d, &q, &qd).clone();
        close(&what("C"), c.as_slice(), m(&s["C"]).as_slice());
        let cqd = coriolis_torque(&model, &mut d, &q, &qd).clone();
        close(&what("C·qd"), cqd.as_slice(), &v(&s["Cqd"]));
        close(
            &what("C from the matrix"),
            (&c * DVector::from_vec(qd.clone())).as_slice(),
            &v(&s["Cqd"]),
        );
        let g = gravity(&model, &mut d, &q).clone();
        close(&what("g"), g.as_slice(), &v(&s["g"]));
        let tau = rnea(&model, &mut d, &q, &qd, &qdd).clone();
        close(&what("tau"), tau.as_slice(), &v(&s["tau"]));
        // Rigid forward dynamics θ̈ = H⁻¹(τ − C·θ̇ − g).
        let fd = forward_dynamics(&model, &mut d, &q, &qd, &v(&s["tau_fd"]))
            .unwrap()
            .clone();
        close(&what("qdd_fd"), fd.as_slice(), &v(&s["qdd_fd"]));
    }
}

/// Each URDF robot: the chain (joint names), FK and every rigid term against Pinocchio. The
/// UR5, UR10 and Panda are loaded through their robot files over the URDF (tip given there), the
/// others as bare URDFs with the default tip.
#[test]
fn urdf_robots_agree_with_pinocchio() {
    let r = reference();
    let via_file = [
        ("ur5", "ur5.json"),
        ("ur10", "ur10.json"),
        ("panda", "panda.json"),
    ];
    for (key, rr) in r["robots"].as_object().unwrap() {
        let path = match via_file.iter().find(|(k, _)| k == key) {
            Some((_, f)) => fixtures().join("robots").join(f),
            None => fixtures().join("robots").join(rr["urdf"].as_str().unwrap()),
        };
        let loaded =
            load(&path, &ChainSelection::default()).unwrap_or_else(|e| panic!("{key}: {e}"));
        let summary = loaded.import.expect("a URDF import");
        assert_eq!(summary.tip, rr["tip"].as_str().unwrap(), "{key}: tip");
        let names: Vec<&str> = loaded
            .robot
            .chain()
            .joints()
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        let want: Vec<&str> = rr["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        assert_eq!(names, want, "{key}: chain joints");
        let welded: Vec<&str> = summary.welded.iter().map(|w| w.name.as_str()).collect();
        let want_welded: Vec<&str> = rr["welded"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        assert_eq!(welded, want_welded, "{key}: welded joints");
        check_states(key, &loaded.robot, rr);
    }
}

/// The Panda's import names the fingers it welded and the links it lumped into link 7.
#[test]
fn panda_import_line_names_the_welded_fingers() {
    let loaded = load(
        fixtures().join("robots/panda.json"),
        &ChainSelection::default(),
    )
    .unwrap();
    let line = loaded.import.unwrap().line();
    assert!(line.contains("panda_finger_joint1 at 0"), "{line}");
    assert!(
        line.contains("panda_finger_joint2 at 0 (mimics panda_finger_joint1)"),
        "{line}"
    );
    assert!(
        line.contains("panda_hand, panda_leftfinger, panda_rightfinger into panda_link7"),
        "{line}"
    );
}

/// Corke's Puma 560 typed as published (standard DH, link frames distal, link 1 massless):
/// rigid terms against the Toolbox with Jm = 0 and no friction, to 1e-9.
#[test]
fn puma560_agrees_with_the_robotics_toolbox() {
    let r = reference();
    let p = &r["puma560"];
    let robot = Robot::from_file(fixtures().join("robots/puma560.json")).unwrap();
    assert_eq!(robot.link(0).unwrap().mass, 0.0);
    check_states("puma560", &robot, p);
    // With the armature: the Toolbox's inertia() is H + diag(Jm·G²) (ftarm's Ia·N²).
    let model = Model::new(&robot).unwrap();
    let mut d = Data::new(&model);
    let arm = DMatrix::from_diagonal(&DVector::from_vec(v(&p["armature"])));
    for s in p["states"].as_array().unwrap() {
        let h = crba(&model, &mut d, &v(&s["q"])) + &arm;
        close(
            "puma560 H + Jm·G²",
            h.as_slice(),
            m(&s["inertia_with_armature"]).as_slice(),
        );
    }
}

/// The Toolbox's own published test values (tests/test_DHRobot.py, 4 decimals, at qn).
#[test]
fn puma560_matches_the_toolbox_published_test_values() {
    let r = reference();
    let p = &r["puma560"]["published"];
    let robot = Robot::from_file(fixtures().join("robots/puma560.json")).unwrap();
    let model = Model::new(&robot).unwrap();
    let mut d = Data::new(&model);
    let arm = DMatrix::from_diagonal(&DVector::from_vec(v(&r["puma560"]["armature"])));
    let (q, qd) = (v(&p["q"]), v(&p["qd"]));
    // Published to 4 decimals: agreement to half a unit of the last place.
    let four = |what: &str, a: &[f64], b: &[f64]| {
        let err = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            err <= 0.5e-4 + 1e-12,
            "{what}: off by {err:e}\n ours {a:?}\n  ref {b:?}"
        );
    };
    let h = crba(&model, &mut d, &q) + &arm;
    four("inertia", h.as_slice(), m(&p["inertia"]).as_slice());
    let c = coriolis_matrix(&model, &mut d, &q, &qd).clone();
    four("coriolis", c.as_slice(), m(&p["coriolis"]).as_slice());
    // The Toolbox's gravload is the torque that holds the arm, g(θ) in ftarm's sign.
    let g = gravity(&model, &mut d, &q).clone();
    four("gravload", g.as_slice(), &v(&p["gravload"]));
}

/// A robot without motor data has the rigid terms and no actuated model: the error names the
/// first joint without an actuator.
#[test]
fn urdf_without_motor_data_refuses_the_actuated_model_by_name() {
    let robot = Robot::from_file(fixtures().join("robots/ur5.json")).unwrap();
    let model = Model::new(&robot).unwrap();
    assert!(!model.is_actuated());
    match model.check_actuated() {
        Err(DynamicsError::MissingActuator { joint: 1, name }) => {
            assert_eq!(name, "shoulder_pan_joint")
        }
        other => panic!("{other:?}"),
    }
}
