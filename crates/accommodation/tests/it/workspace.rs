//! The reduced workspace and the fault-tolerance measure on the reference robot.

use ftarm_accommodation::fault_tolerance::{sigma_m, task_jacobian};
use ftarm_accommodation::{
    Lock, ReducedWorkspaceOptions, TaskSpace, fault_tolerance, lock_grid, reduced_workspace,
    sigma_min_locked,
};
use ftarm_kinematics::Robot;
use ftarm_kinematics::workspace::{Sampling, WorkspaceOptions};
use proptest::prelude::*;

fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn rad(d: [f64; 5]) -> Vec<f64> {
    d.iter().map(|x| x.to_radians()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed), ..ProptestConfig::default() })]

    /// Laws: σ_m(ᵏJ)² is the smallest eigenvalue of ᵏJ ᵏJᵀ (independent computation);
    /// removing a column never raises σ_m (interlacing); joint 5's position column is zero, so
    /// its lock changes nothing; joint 1's lock leaves the plane, so σ₃ = 0.
    #[test]
    fn locked_column_singular_values(u in proptest::collection::vec(0.0f64..1.0, 5)) {
        let r = robot();
        let q: Vec<f64> = r.chain().joints().iter().zip(&u).map(|(j, f)| j.limits.min + f * j.limits.width()).collect();
        let ft = fault_tolerance(r.chain(), &q, TaskSpace::Position).unwrap();
        let j = task_jacobian(r.chain(), &q, TaskSpace::Position).unwrap();
        for k in 0..5 {
            let jk = j.clone().remove_column(k);
            let e = (&jk * jk.transpose()).symmetric_eigenvalues();
            let lmin = e.iter().copied().fold(f64::INFINITY, f64::min).max(0.0);
            prop_assert!((ft.per_joint[k] - lmin.sqrt()).abs() < 1e-6);
            prop_assert!(ft.per_joint[k] <= ft.sigma_min_healthy + 1e-12);
            prop_assert!((sigma_min_locked(r.chain(), &q, k, TaskSpace::Position).unwrap() - ft.per_joint[k]).abs() < 1e-15);
        }
        prop_assert!((ft.per_joint[4] - ft.sigma_min_healthy).abs() < 1e-12);
        prop_assert!(ft.per_joint[0] < 1e-9);
        prop_assert_eq!(ft.worst_joint, 0);
    }
}

#[test]
fn paper_configurations_measure() {
    let r = robot();
    // At θe and at the alternative configuration joints 2–4 can each fail with the position
    // still controllable (σ₃ > 0): the structural redundancy of §5.
    for q in [
        rad([60.0, -4.0, 45.0, -31.0, 0.0]),
        rad([60.0, 18.32, 0.0, -8.32, 0.0]),
    ] {
        let ft = fault_tolerance(r.chain(), &q, TaskSpace::Position).unwrap();
        for k in 1..4 {
            assert!(ft.per_joint[k] > 1e-3, "{:?}", ft.per_joint);
        }
        let pose = fault_tolerance(r.chain(), &q, TaskSpace::Pose { length: 0.5 }).unwrap();
        // Six task rows with five joints: no lock keeps the full pose.
        assert_eq!(pose.measure, 0.0);
        assert!(
            sigma_m(&task_jacobian(r.chain(), &q, TaskSpace::Pose { length: 0.5 }).unwrap()) == 0.0
        );
    }
}

#[test]
fn kept_fractions() {
    let r = robot();
    let opts = ReducedWorkspaceOptions {
        workspace: WorkspaceOptions {
            sampling: Sampling::Random {
                samples: 40_000,
                seed: 1,
            },
            voxel_size: 0.05,
        },
        ..ReducedWorkspaceOptions::default()
    };
    let locks = vec![
        Lock {
            joint: 0,
            angle: 1.0,
        },
        Lock {
            joint: 2,
            angle: 0.0,
        },
        Lock {
            joint: 4,
            angle: 0.5,
        },
    ];
    let t = reduced_workspace(r.chain(), &opts, &locks).unwrap();
    assert!(t.full_volume > 0.5, "{}", t.full_volume);
    // Joint 1 locked: a vertical plane, zero volume, flagged by the rank.
    assert_eq!(t.rows[0].position_rank, 2);
    assert_eq!(t.rows[0].kept_fraction, 0.0);
    // Joint 3 locked at 0: a proper subset.
    assert_eq!(t.rows[1].position_rank, 3);
    assert!(
        t.rows[1].kept_fraction > 0.05 && t.rows[1].kept_fraction < 0.95,
        "{:?}",
        t.rows[1]
    );
    // Joint 5 does not move the tool point: (almost) everything kept, sampling aside.
    assert!(t.rows[2].kept_fraction > 0.9, "{:?}", t.rows[2]);
    for row in &t.rows {
        assert!((0.0..=1.0).contains(&row.voxel_ratio));
    }
    assert_eq!(lock_grid(r.chain(), 3).len(), 15);
    assert!(
        reduced_workspace(
            r.chain(),
            &opts,
            &[Lock {
                joint: 1,
                angle: 3.0
            }]
        )
        .is_err()
    );
}

/// `locked_volume` on one healthy sampling shared by every lock gives the figures of the
/// kinematics crate's `compare_locked` (which samples the healthy arm again for each lock), and
/// refuses a healthy sampling taken with a lock or at another voxel size.
#[test]
fn locked_volume_shares_one_healthy_sampling() {
    use ftarm_kinematics::workspace::{self, compare_locked};
    let r = robot();
    let chain = r.chain();
    let opts = WorkspaceOptions {
        sampling: Sampling::Random {
            samples: 20_000,
            seed: 7,
        },
        ..WorkspaceOptions::default()
    };
    let healthy = workspace::sample(chain, &opts, None).unwrap();
    for (joint, angle) in [(1usize, 0.3f64), (2, -0.4), (3, 0.2)] {
        let lock = Lock { joint, angle };
        let v = ftarm_accommodation::locked_volume(chain, &opts, &healthy, lock).unwrap();
        let c = compare_locked(chain, &opts, workspace::Lock { joint, angle }).unwrap();
        assert_eq!(v.locked.voxels, c.locked.voxels, "joint {}", joint + 1);
        assert_eq!(v.kept_fraction, c.kept_fraction);
        assert_eq!(
            v.union_volume,
            c.full_voxels as f64 * opts.voxel_size.powi(3)
        );
        assert_eq!(v.locked_volume, c.locked.volume());
    }
    let locked = workspace::sample(
        chain,
        &opts,
        Some(workspace::Lock {
            joint: 2,
            angle: 0.0,
        }),
    )
    .unwrap();
    let e = ftarm_accommodation::locked_volume(
        chain,
        &opts,
        &locked,
        Lock {
            joint: 1,
            angle: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("healthy workspace"), "{e}");
    let coarse = WorkspaceOptions {
        voxel_size: 0.05,
        ..opts
    };
    let e = ftarm_accommodation::locked_volume(
        chain,
        &coarse,
        &healthy,
        Lock {
            joint: 1,
            angle: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("voxel size"), "{e}");
}
