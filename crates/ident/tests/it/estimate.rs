//! Base parameters and their estimates: the base regressor reproduces the torques at states it
//! was not built from; its rank agrees with an SVD's; torques simulated by ftarm's RNEA give the
//! base parameters back, exactly without noise and within the stated deviations with it.

use ftarm_dynamics::{Data, Model};
use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::estimate::{Weighting, estimate};
use ftarm_ident::{Columns, IdentError, Regressor};
use ftarm_kinematics::Robot;
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::path::PathBuf;

fn robot(file: &str) -> Robot {
    Robot::from_file(
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures")).join(file),
    )
    .unwrap()
}

const ARMS: [&str; 4] = [
    "sirts.json",
    "robots/ur5_assumed_motors.json",
    "robots/panda_assumed_motors.json",
    "robots/puma560.json",
];

/// Torques of `robot` at the states of a seeded stack, from ftarm's RNEA plus the actuators'
/// friction and armature: what a log would hold.
fn simulated(robot: &Robot, opts: &BaseOptions) -> (DMatrix<f64>, DVector<f64>) {
    let reg = Regressor::new(
        robot,
        Columns {
            offset: false,
            ..Columns::default()
        },
    );
    let w = base::random_stack(&reg, robot, opts).unwrap();
    // The same states again, to compute τ independently of the regressor.
    let pi = reg.parameters_of(robot).unwrap();
    let model = Model::new(robot).unwrap();
    let mut data = Data::new(&model);
    let n = reg.dof();
    let mut tau = DVector::zeros(w.nrows());
    let states = base::random_states(robot, opts);
    for (s, (q, qd, qdd)) in states.iter().enumerate() {
        let t = ftarm_dynamics::rnea(&model, &mut data, q, qd, qdd);
        for i in 0..n {
            let (fv, fc, ia) = robot.actuator(i).map_or((0.0, 0.0, 0.0), |a| {
                let g = a.gear_ratio;
                (a.viscous * g * g, a.coulomb * g, a.rotor_inertia * g * g)
            });
            tau[s * n + i] = t[i] + ia * qdd[i] + fv * qd[i] + fc * qd[i].signum();
        }
    }
    assert!(
        ((&w * &pi) - &tau).amax() < 1e-8,
        "the stack and the states agree"
    );
    (w, tau)
}

#[test]
fn the_base_regressor_reproduces_the_torques_at_new_states_and_its_rank_is_the_svds() {
    for file in ARMS {
        let robot = robot(file);
        let reg = Regressor::new(&robot, Columns::default());
        let opts = BaseOptions::default();
        let b = base::base_parameters(&reg, &robot, &opts).unwrap();
        let pi = reg.parameters_of(&robot).unwrap();
        let fresh = base::random_stack(&reg, &robot, &BaseOptions { seed: 99, ..opts }).unwrap();
        let full = &fresh * &pi;
        let reduced = b.reduce(&fresh) * b.of(&pi);
        let err = (&full - &reduced).amax() / full.amax();
        assert!(err < 1e-9, "{file}: W·π vs W₁·π_b, relative {err:e}");
        // An independent rank: the singular values of the same stack at the same tolerance.
        let w = base::random_stack(&reg, &robot, &opts).unwrap();
        let sv = w.svd(false, false).singular_values;
        let svd_rank = sv.iter().filter(|s| **s > sv.max() * 1e-9).count();
        assert_eq!(b.rank(), svd_rank, "{file}");
        assert!(
            b.largest_dropped < 1e-12 && b.smallest_kept > 1e-7,
            "{file}: a clear gap"
        );
    }
}

#[test]
fn noise_free_torques_give_the_base_parameters_back() {
    for file in ARMS {
        let robot = robot(file);
        let reg = Regressor::new(
            &robot,
            Columns {
                offset: false,
                ..Columns::default()
            },
        );
        let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
        let truth = b.of(&reg.parameters_of(&robot).unwrap());
        let (w, tau) = simulated(
            &robot,
            &BaseOptions {
                seed: 5,
                ..BaseOptions::default()
            },
        );
        let e = estimate(&b.reduce(&w), &tau, reg.dof(), Weighting::Ordinary, 1e-12).unwrap();
        let err = (&e.beta - &truth).amax() / truth.amax();
        assert!(err < 1e-6, "{file}: relative error {err:e}");
    }
}

#[test]
fn with_noise_the_estimates_fall_within_their_standard_deviations() {
    let robot = robot("robots/ur5_assumed_motors.json");
    let reg = Regressor::new(
        &robot,
        Columns {
            offset: false,
            ..Columns::default()
        },
    );
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
    let truth = b.of(&reg.parameters_of(&robot).unwrap());
    let n = reg.dof();
    let (mut inside, mut total) = (0usize, 0usize);
    for seed in [11, 12, 13] {
        let (w, mut tau) = simulated(
            &robot,
            &BaseOptions {
                seed,
                states: 2000,
                ..BaseOptions::default()
            },
        );
        // Joint-dependent noise: 0.5 N·m on the three big joints, 0.05 on the wrist.
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for (k, t) in tau.iter_mut().enumerate() {
            let sd = if k % n < 3 { 0.5 } else { 0.05 };
            *t += Normal::new(0.0, sd).unwrap().sample(&mut rng);
        }
        for weighting in [Weighting::Ordinary, Weighting::JointVariance] {
            let e = estimate(&b.reduce(&w), &tau, n, weighting, 1e-12).unwrap();
            for k in 0..b.rank() {
                let z = (e.beta[k] - truth[k]).abs() / e.std[k];
                assert!(
                    z < 5.0,
                    "seed {seed} {weighting:?}: parameter {k} off by {z:.1} σ"
                );
                inside += usize::from(z < 2.0);
                total += 1;
            }
            if weighting == Weighting::JointVariance {
                // The weights found the noise levels.
                assert!(
                    (e.sigma[0] - 0.5).abs() < 0.05 && (e.sigma[5] - 0.05).abs() < 0.01,
                    "{:?}",
                    e.sigma
                );
            }
        }
    }
    // About 95 % of the estimates within 2σ if the deviations are right.
    let share = inside as f64 / total as f64;
    assert!(share > 0.88, "{inside}/{total} within 2σ");
}

#[test]
fn joints_that_never_move_are_not_exciting() {
    let robot = robot("robots/ur5_assumed_motors.json");
    let reg = Regressor::new(&robot, Columns::default());
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
    let n = reg.dof();
    let mut w = DMatrix::zeros(200 * n, reg.parameters());
    for s in 0..200 {
        let y = reg
            .compute(&[0.1, -1.0, 1.2, 0.3, 0.5, 0.0], &[0.0; 6], &[0.0; 6])
            .unwrap();
        w.view_mut((s * n, 0), (n, reg.parameters())).copy_from(&y);
    }
    let tau = DVector::from_element(w.nrows(), 1.0);
    match estimate(&b.reduce(&w), &tau, n, Weighting::Ordinary, 1e-9) {
        Err(e @ IdentError::NotExciting { .. }) => {
            let m = e.to_string();
            assert!(m.contains("rank") && m.contains("condition number"), "{m}");
        }
        other => panic!("expected NotExciting, got {other:?}"),
    }
}
