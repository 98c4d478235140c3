//! The MuJoCo logs (fixtures/logs/mujoco/, minted by fixtures/logs/mint_mujoco.py): each is
//! read with the column maps stated beside it, and its truth is checked (shape, time, the fault
//! column, the applied torque against the commanded one per case). On the fault-free logs of
//! the robot-file world, the commanded torque is compared with ftarm-dynamics' RNEA on the
//! logged motion: how far MuJoCo's world is from ftarm's model of the same URDF.

use std::path::{Path, PathBuf};

use ftarm_dynamics::{Data, Model, rnea};
use ftarm_kinematics::Robot;
use ftarm_log::columns::{ColumnMap, read_csv};
use ftarm_log::{Budget, InputKind, Table};
use serde_json::Value;

fn dir() -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/logs/mujoco"
    ))
    .to_path_buf()
}

fn meta(robot: &str) -> Value {
    let p = dir().join(format!("mujoco_{robot}.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn read(robot: &str, log: &str, which: &str) -> Table {
    let m = meta(robot);
    let path = dir().join(log);
    let map = ColumnMap::parse(&path, m["columns"][which].as_str().unwrap()).unwrap();
    read_csv(&path, &map, Budget::default()).unwrap()
}

/// The `fault` column, which the table does not carry (read with the csv crate).
fn fault_column(log: &str) -> Vec<u8> {
    let mut r = csv::Reader::from_path(dir().join(log)).unwrap();
    let c = r
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "fault")
        .unwrap();
    r.records()
        .map(|x| x.unwrap()[c].parse().unwrap())
        .collect()
}

#[test]
fn every_minted_log_reads_with_its_column_maps_and_its_truth_holds() {
    for robot in ["ur5", "panda"] {
        let m = meta(robot);
        let joints: Vec<&str> = m["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        let logs = m["logs"].as_object().unwrap();
        assert_eq!(logs.len(), 15, "{robot}");
        for (log, e) in logs {
            let cmd = read(robot, log, "commanded");
            let applied = read(robot, log, "applied");
            assert_eq!(cmd.joints(), joints, "{log}");
            assert_eq!(cmd.input_kind(), Some(InputKind::Torque));
            assert_eq!(cmd.len(), 1001, "{log}: 1 s at 1 kHz");
            // Strictly increasing (the reader's guarantee) and on the 1 ms grid.
            for (k, t) in cmd.time().iter().enumerate() {
                assert!((t - k as f64 * 1e-3).abs() < 1e-12, "{log}: row {k}");
            }
            assert_eq!((cmd.q(500), cmd.qd(500)), (applied.q(500), applied.qd(500)));
            let fault = fault_column(log);
            let onset = e["onset"].as_f64();
            let j = e["joint"].as_str().map(|n| cmd.joint_index(n).unwrap());
            for k in 0..cmd.len() {
                let active = onset.is_some_and(|o| cmd.time()[k] >= o - 1e-12);
                assert_eq!(fault[k], active as u8, "{log}: fault column, row {k}");
                let (c, a) = (cmd.input(k).unwrap(), applied.input(k).unwrap());
                for i in 0..cmd.n() {
                    let want = match (e["case"].as_str().unwrap(), active && Some(i) == j) {
                        ("torque_loss", true) => 0.0,
                        ("stuck_torque", true) => e["stuck_at"].as_f64().unwrap(),
                        _ => c[i],
                    };
                    assert_eq!(a[i], want, "{log}: row {k}, joint {i}");
                }
            }
        }
    }
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.1e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Per joint RMS and max |τ_cmd − RNEA(q, q̇, q̈)| [N·m] over a log, q̈ by the forward
/// difference of the logged q̇ and RNEA at the midpoint of each 1 ms step: the torque computed
/// at t_k is held over [t_k, t_k+1), so this is second-order accurate.
fn rnea_gap(robot_file: &str, robot: &str, log: &str) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let rf = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots"
    ))
    .join(robot_file);
    let robot_model = Robot::from_file(&rf).unwrap();
    let names: Vec<&str> = robot_model
        .chain()
        .joints()
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    let t = read(robot, log, "commanded")
        .select(Path::new(log), &Default::default(), &names)
        .unwrap();
    let model = Model::new(&robot_model).unwrap();
    let mut data = Data::new(&model);
    let n = t.n();
    let (mut sq, mut max, mut peak) = (vec![0.0; n], vec![0.0f64; n], vec![0.0f64; n]);
    let steps = t.len() - 1;
    for k in 0..steps {
        let dt = t.time()[k + 1] - t.time()[k];
        let (q0, q1) = (t.q(k), t.q(k + 1));
        let (v0, v1) = (t.qd(k).unwrap(), t.qd(k + 1).unwrap());
        let q: Vec<f64> = (0..n).map(|i| 0.5 * (q0[i] + q1[i])).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.5 * (v0[i] + v1[i])).collect();
        let qdd: Vec<f64> = (0..n).map(|i| (v1[i] - v0[i]) / dt).collect();
        let tau = rnea(&model, &mut data, &q, &qd, &qdd);
        for i in 0..n {
            let c = t.input(k).unwrap()[i];
            let d = (c - tau[i]).abs();
            sq[i] += d * d;
            max[i] = max[i].max(d);
            peak[i] = peak[i].max(c.abs());
        }
    }
    let rms = sq.iter().map(|s| (s / steps as f64).sqrt()).collect();
    (rms, max, peak)
}

#[test]
fn fault_free_commanded_torque_matches_ftarm_rnea_on_the_logged_motion() {
    // In the robot-file world the command is what MuJoCo applied, so the gap is MuJoCo's model
    // of the URDF against ftarm's (plus the finite difference and the CSV's rounding).
    for (file, robot, tol) in [("ur5.json", "ur5", 0.006), ("panda.json", "panda", 0.012)] {
        for log in ["nominal_a", "nominal_b"] {
            let log = format!("{robot}_{log}.csv");
            let (rms, max, peak) = rnea_gap(file, robot, &log);
            eprintln!(
                "{log}: |tau_cmd - rnea| rms [{}] max [{}] N·m (peak |tau_cmd| [{}])",
                fmt(&rms),
                fmt(&max),
                fmt(&peak)
            );
            for i in 0..rms.len() {
                assert!(max[i] < tol, "{log}: joint {i}: max gap {} N·m", max[i]);
            }
        }
    }
}

#[test]
fn the_mismatched_worlds_are_visible_to_rnea() {
    // The same comparison on a friction or payload mismatch shows the mismatch: the gap is
    // well over the robot-file world's.
    for (file, robot) in [("ur5.json", "ur5"), ("panda.json", "panda")] {
        let (nominal, _, _) = rnea_gap(file, robot, &format!("{robot}_nominal_a.csv"));
        for case in ["friction_a", "payload_a"] {
            let log = format!("{robot}_{case}.csv");
            let (rms, max, _) = rnea_gap(file, robot, &log);
            eprintln!(
                "{log}: |tau_cmd - rnea| rms [{}] max [{}] N·m",
                fmt(&rms),
                fmt(&max)
            );
            let worst = rms
                .iter()
                .zip(&nominal)
                .map(|(a, b)| a / b.max(1e-6))
                .fold(0.0, f64::max);
            assert!(
                worst > 10.0,
                "{log}: rms gap only {worst}× the nominal world's"
            );
        }
    }
}

#[test]
fn mujocos_import_of_the_urdf_has_ftarms_masses_and_inertias() {
    // What MuJoCo's URDF import made of each link (mujoco_<robot>.json, written by the script)
    // against ftarm's import of the same URDF: mass, centre of mass in the link frame, principal
    // moments (MuJoCo stores the inertia diagonalized); the Panda's hand and fingers are lumped
    // into link 7 by both.
    for (file, robot) in [("ur5.json", "ur5"), ("panda.json", "panda")] {
        let rf = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/robots"
        ))
        .join(file);
        let r = Robot::from_file(&rf).unwrap();
        let m = meta(robot);
        let bodies = m["mujoco_model"]["bodies"].as_array().unwrap();
        assert_eq!(bodies.len(), r.dof());
        for (j, b) in bodies.iter().enumerate() {
            let l = r.link(j).unwrap();
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(
                close(b["mass"].as_f64().unwrap(), l.mass),
                "{robot} link {j} mass"
            );
            for k in 0..3 {
                assert!(
                    close(b["com"][k].as_f64().unwrap(), l.com[k]),
                    "{robot} link {j} com"
                );
            }
            let mut ev: Vec<f64> = l.inertia.symmetric_eigenvalues().iter().copied().collect();
            let mut mj: Vec<f64> = (0..3)
                .map(|k| b["principal_inertia"][k].as_f64().unwrap())
                .collect();
            ev.sort_by(f64::total_cmp);
            mj.sort_by(f64::total_cmp);
            for k in 0..3 {
                assert!(
                    (ev[k] - mj[k]).abs() <= 1e-9,
                    "{robot} link {j} inertia {ev:?} {mj:?}"
                );
            }
        }
        let mm = &m["mujoco_model"];
        assert!(
            mm["dof_armature"]
                .as_array()
                .unwrap()
                .iter()
                .all(|x| x.as_f64() == Some(0.0))
        );
        assert_eq!(mm["gravity"][2].as_f64(), Some(r.gravity()[2]));
    }
}
