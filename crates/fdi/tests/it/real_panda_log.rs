//! The momentum observer on a real arm's log: Gaz et al.'s Panda excitation log (RA-L 2019;
//! ../shared/data/franka-panda-gaz2019/, read in place, never copied: q, q̇ and the measured
//! joint torque τ_J at ≈ 1 kHz, 20.5 s), with the URDF's rigid body (fixtures/robots/panda.json)
//! and Gaz et al.'s published friction (fixtures/torque/panda_gaz2019_friction.json). No fault
//! was injected in that run, so the residual is the model's error on it, per joint; the test
//! prints it and checks what must hold whatever the rigid model's quality: the residual is
//! finite and below the torque it is computed from, and the published friction (an independent
//! identification, typed not fitted here) shrinks it overall and on joint 7, the joint whose
//! torque is mostly friction. The calibration's fit report names the joints the URDF's
//! inertial parameters fit badly (docs/fdi.md gives the figures).

use ftarm_dynamics::{Model, TorqueModel};
use ftarm_fdi::{
    InputLevel, MomentumObserver, MomentumOptions, ThresholdOptions, calibrate_on_tables,
};
use ftarm_kinematics::Robot;
use ftarm_log::Budget;
use ftarm_log::franka::{FrankaFiles, read_franka};
use std::path::Path;
use std::sync::Arc;

fn rms_residuals(obs: &mut MomentumObserver, table: &ftarm_log::Table) -> (Vec<f64>, Vec<f64>) {
    let n = table.n();
    let (mut r2, mut t2) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..table.len() {
        let tau = table.input(k).unwrap();
        obs.step(table.time()[k], table.q(k), table.qd(k).unwrap(), tau)
            .unwrap();
        for j in 0..n {
            r2[j] += obs.residual()[j].powi(2);
            t2[j] += tau[j].powi(2);
        }
    }
    let m = table.len() as f64;
    (
        r2.iter().map(|s| (s / m).sqrt()).collect(),
        t2.iter().map(|s| (s / m).sqrt()).collect(),
    )
}

#[test]
fn fault_free_residual_on_gaz_et_al_panda_log() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = root.join("../shared/data/franka-panda-gaz2019");
    let table = read_franka(&FrankaFiles::gaz(&dir, "exciting_traj"), Budget::default()).unwrap();
    let model = Arc::new(
        Model::new(&Robot::from_file(root.join("fixtures/robots/panda.json")).unwrap()).unwrap(),
    );
    let names: Vec<&str> = model.joint_names().iter().map(String::as_str).collect();
    assert_eq!(table.joints(), names.as_slice());
    let n = model.dof();
    let opts = MomentumOptions::uniform(n, 50.0);
    let gaz = TorqueModel::from_file(
        &model,
        root.join("fixtures/torque/panda_gaz2019_friction.json"),
    )
    .unwrap();
    let mut with = MomentumObserver::new(model.clone(), gaz, InputLevel::Torque, &opts).unwrap();
    let mut without = MomentumObserver::new(
        model.clone(),
        TorqueModel::rigid(n),
        InputLevel::Torque,
        &opts,
    )
    .unwrap();
    let (r_f, tau_rms) = rms_residuals(&mut with, &table);
    let (r_0, _) = rms_residuals(&mut without, &table);
    for j in 0..n {
        eprintln!(
            "{}: residual RMS {:.3} N·m with Gaz friction, {:.3} N·m without; τ_J RMS {:.3} N·m",
            names[j], r_f[j], r_0[j], tau_rms[j]
        );
        assert!(r_f[j].is_finite() && r_f[j] < tau_rms[j]);
    }
    assert!(r_f.iter().sum::<f64>() < r_0.iter().sum::<f64>());
    assert!(r_f[6] < 0.5 * r_0[6], "joint 7: {} vs {}", r_f[6], r_0[6]);
    let th = calibrate_on_tables(&[&table], &mut with, &ThresholdOptions::default()).unwrap();
    for line in th.report.as_ref().unwrap().lines() {
        eprintln!("{line}");
    }
    eprintln!("thresholds [N·m]: {:.3?}", th.torque);
    // Worst first, each above the stated fraction of its torque RMS, and the thresholds at
    // least the residual's RMS (a threshold under the fault-free RMS would alarm all along).
    let rep = th.report.as_ref().unwrap();
    let rel: Vec<f64> = rep
        .bad_joints
        .iter()
        .map(|&j| rep.joints[j].relative_residual.unwrap())
        .collect();
    assert!(
        rel.windows(2).all(|w| w[0] >= w[1]) && rel.iter().all(|&r| r > 0.1),
        "{rel:?}"
    );
    for j in 0..n {
        assert!(th.torque[j] > r_f[j]);
    }
}

/// With Gaz et al.'s own rigid-body parameters (fixtures/robots/panda_gaz2019.json, in Franka's
/// DH frames) beside their friction, the fault-free residual shrinks against the URDF's
/// inertias on every joint that carries gravity and inertia (1–6) and overall: the published
/// identification fits the arm that made the log better than the URDF's CAD figures do.
#[test]
fn gaz_et_al_inertias_shrink_the_residual_against_the_urdfs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = root.join("../shared/data/franka-panda-gaz2019");
    let table = read_franka(&FrankaFiles::gaz(&dir, "exciting_traj"), Budget::default()).unwrap();
    let residual = |robot: &str| {
        let model = Arc::new(Model::new(&Robot::from_file(root.join(robot)).unwrap()).unwrap());
        let n = model.dof();
        let gaz = TorqueModel::from_file(
            &model,
            root.join("fixtures/torque/panda_gaz2019_friction.json"),
        )
        .unwrap();
        let opts = MomentumOptions::uniform(n, 50.0);
        let mut obs = MomentumObserver::new(model, gaz, InputLevel::Torque, &opts).unwrap();
        rms_residuals(&mut obs, &table).0
    };
    let urdf = residual("fixtures/robots/panda.json");
    let theirs = residual("fixtures/robots/panda_gaz2019.json");
    for j in 0..7 {
        eprintln!(
            "joint {}: residual RMS {:.3} N·m with their inertias, {:.3} N·m with the URDF's",
            j + 1,
            theirs[j],
            urdf[j]
        );
    }
    for j in 0..6 {
        assert!(
            theirs[j] < urdf[j],
            "joint {}: {} vs {}",
            j + 1,
            theirs[j],
            urdf[j]
        );
    }
    assert!(theirs.iter().sum::<f64>() < 0.5 * urdf.iter().sum::<f64>());
}
