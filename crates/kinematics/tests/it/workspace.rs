//! Workspace sampling (Fig. 8): reproducible, inside the physical reach, a volume estimate that
//! matches an analytic shell, and a locked joint that keeps the expected subset.

use ftarm_kinematics::workspace::{self, Lock, Sampling, WorkspaceOptions};
use ftarm_kinematics::{Chain, Joint, KinematicsError, Limits, Robot};
use nalgebra::{Isometry3, Vector3};
use std::f64::consts::PI;

const SIRTS: &str = include_str!("../../../../fixtures/sirts.json");

fn robot() -> Robot {
    Robot::from_json_str(SIRTS).unwrap()
}

fn random(samples: usize, seed: u64) -> WorkspaceOptions {
    WorkspaceOptions {
        sampling: Sampling::Random { samples, seed },
        ..WorkspaceOptions::default()
    }
}

/// Base yaw, shoulder pitch, elbow pitch with links l1, l2 and full joint ranges: the tool
/// reaches exactly the spherical shell |l1 − l2| ≤ |p| ≤ l1 + l2.
fn shell_arm(l1: f64, l2: f64) -> Chain {
    let full = Limits { min: -PI, max: PI };
    let j = |name: &str, placement: Isometry3<f64>, axis| Joint {
        name: name.to_owned(),
        placement,
        axis,
        limits: full,
    };
    Chain::new(
        vec![
            j("yaw", Isometry3::identity(), Vector3::z_axis()),
            j("shoulder", Isometry3::identity(), Vector3::y_axis()),
            j(
                "elbow",
                Isometry3::translation(l1, 0.0, 0.0),
                Vector3::y_axis(),
            ),
        ],
        Isometry3::translation(l2, 0.0, 0.0),
    )
}

#[test]
fn same_seed_same_points_and_different_seed_different_points() {
    let c = robot();
    let a = workspace::sample(c.chain(), &random(2000, 7), None).unwrap();
    let b = workspace::sample(c.chain(), &random(2000, 7), None).unwrap();
    let d = workspace::sample(c.chain(), &random(2000, 8), None).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.points, d.points);
}

#[test]
fn points_lie_within_reach_and_inside_the_bounding_box() {
    // |p − (0, 0, R1)| ≤ D3 + D4 + R5 = 0.765 m: nothing is farther from the shoulder.
    let c = robot();
    let w = workspace::sample(c.chain(), &random(20_000, 1), None).unwrap();
    assert_eq!(w.points.len(), 20_000);
    let shoulder = Vector3::new(0.0, 0.0, 0.705);
    for p in &w.points {
        assert!((p - shoulder).norm() <= 0.765 + 1e-12);
        assert!(p.iter().zip(w.bbox_min.iter()).all(|(a, b)| a >= b));
        assert!(p.iter().zip(w.bbox_max.iter()).all(|(a, b)| a <= b));
    }
    // Joint 1 spans [0°, 180°]: the workspace is (nearly) the half space y ≥ 0 plus the reach
    // back over the base, so the box spans both signs of x.
    assert!(w.bbox_min.x < -0.5 && w.bbox_max.x > 0.5);
    assert!(w.volume() > 0.0 && w.volume() <= w.bbox_volume() + 1e-12);
}

#[test]
fn voxel_volume_matches_the_analytic_shell() {
    // Shell 0.1 m ≤ |p| ≤ 0.5 m: V = 4/3·π·(0.5³ − 0.1³) = 0.51941 m³. 300 000 samples in
    // 2.5 cm voxels: the estimate lies within 10 % (boundary voxels vs sparse sampling near
    // the fully stretched arm).
    let chain = shell_arm(0.3, 0.2);
    let opts = WorkspaceOptions {
        sampling: Sampling::Random {
            samples: 300_000,
            seed: 3,
        },
        voxel_size: 0.025,
    };
    let w = workspace::sample(&chain, &opts, None).unwrap();
    let exact = 4.0 / 3.0 * PI * (0.5_f64.powi(3) - 0.1_f64.powi(3));
    let rel = (w.volume() - exact).abs() / exact;
    assert!(rel < 0.10, "estimate {} vs {exact} ({rel})", w.volume());
    for p in &w.points {
        assert!(p.norm() >= 0.1 - 1e-12 && p.norm() <= 0.5 + 1e-12);
    }
}

#[test]
fn grid_sampling_counts_and_covers_the_limits() {
    // 5 values per joint, one joint locked: 5⁴ points; the grid includes the limits, so
    // θ2 = 80°, θ3 = θ4 = 0 … appear: with every joint on a grid the box is reproducible.
    let c = robot();
    let opts = WorkspaceOptions {
        sampling: Sampling::Grid { per_joint: 5 },
        ..WorkspaceOptions::default()
    };
    let lock = Lock {
        joint: 4,
        angle: 0.0,
    };
    let w = workspace::sample(c.chain(), &opts, Some(lock)).unwrap();
    assert_eq!(w.points.len(), 625);
    let q0 = [
        0.0,
        -15f64.to_radians(),
        -105f64.to_radians(),
        -35f64.to_radians(),
        0.0,
    ];
    let p0 = c.chain().forward(&q0).unwrap().translation.vector;
    assert!(w.points.iter().any(|p| (p - p0).norm() < 1e-12));
}

#[test]
fn locking_the_base_keeps_one_vertical_plane() {
    // Joint 1 locked at 60°: every position lies in the vertical plane at azimuth 60°
    // (p · (−sin 60°, cos 60°, 0) = 0), a thin slice of the full workspace.
    let c = robot();
    let lock = Lock {
        joint: 0,
        angle: 60f64.to_radians(),
    };
    let cmp = workspace::compare_locked(c.chain(), &random(50_000, 2), lock).unwrap();
    let normal = Vector3::new(-(60f64.to_radians().sin()), 60f64.to_radians().cos(), 0.0);
    for p in &cmp.locked.points {
        assert!(p.dot(&normal).abs() < 1e-12);
    }
    assert!(
        cmp.kept_fraction > 0.0 && cmp.kept_fraction < 0.2,
        "{}",
        cmp.kept_fraction
    );
    assert!(cmp.full_voxels >= cmp.full.voxels.len());
}

#[test]
fn locking_the_elbow_at_zero_shrinks_the_workspace() {
    // §5.1: joint 3 locked at 0°. The wrist then stays exactly D3 + D4 = 0.665 m from the
    // shoulder, so the tool lies within R5 = 0.1 m of that sphere: a strict subset.
    let c = robot();
    let lock = Lock {
        joint: 2,
        angle: 0.0,
    };
    let cmp = workspace::compare_locked(c.chain(), &random(50_000, 4), lock).unwrap();
    let shoulder = Vector3::new(0.0, 0.0, 0.705);
    for p in &cmp.locked.points {
        let d = (p - shoulder).norm();
        assert!((0.565 - 1e-12..=0.765 + 1e-12).contains(&d), "{d}");
    }
    assert!(
        cmp.kept_fraction > 0.05 && cmp.kept_fraction < 0.9,
        "{}",
        cmp.kept_fraction
    );
}

#[test]
fn bad_requests_are_typed_errors() {
    let c = robot();
    let opts = random(10, 0);
    let out_of_range = Lock {
        joint: 5,
        angle: 0.0,
    };
    assert!(matches!(
        workspace::sample(c.chain(), &opts, Some(out_of_range)),
        Err(KinematicsError::InvalidTarget { .. })
    ));
    let outside = Lock {
        joint: 1,
        angle: 90f64.to_radians(),
    };
    assert!(matches!(
        workspace::sample(c.chain(), &opts, Some(outside)),
        Err(KinematicsError::OutOfLimits { joint: 2, .. })
    ));
    let bad_voxel = WorkspaceOptions {
        voxel_size: 0.0,
        ..opts
    };
    assert!(matches!(
        workspace::sample(c.chain(), &bad_voxel, None),
        Err(KinematicsError::InvalidTarget { .. })
    ));
    let empty_grid = WorkspaceOptions {
        sampling: Sampling::Grid { per_joint: 0 },
        ..opts
    };
    assert!(workspace::sample(c.chain(), &empty_grid, None).is_err());
}

/// The reach bound bounds every tool position (triangle inequality over the placements), and is
/// reached by the straight shell arm (l1 + l2 at the elbow's zero).
#[test]
fn the_reach_bound_bounds_every_tool_position() {
    let r = robot();
    let (bound, _, _) = r.chain().reach_bound();
    let w = workspace::sample(r.chain(), &random(5000, 3), None).unwrap();
    assert!(w.points.iter().all(|p| p.norm() <= bound + 1e-12));
    let shell = shell_arm(0.4, 0.3);
    assert!((shell.reach_bound().0 - 0.7).abs() < 1e-12);
    let straight = shell.forward(&[0.0, 0.0, 0.0]).unwrap();
    assert!((straight.translation.vector.norm() - 0.7).abs() < 1e-12);
}

/// A voxel larger than the reach cube, or so small that the reach ball holds more voxels than
/// MAX_REACH_VOXELS, is refused before sampling; the limits sit where the reach says.
#[test]
fn voxels_that_cannot_give_a_volume_are_refused() {
    let shell = shell_arm(0.4, 0.3);
    let with = |h: f64| WorkspaceOptions {
        sampling: Sampling::Random {
            samples: 10,
            seed: 0,
        },
        voxel_size: h,
    };
    // Side of the reach cube: 1.4 m.
    assert!(workspace::sample(&shell, &with(1.4), None).is_ok());
    let e = workspace::sample(&shell, &with(1.41), None).unwrap_err();
    assert!(
        e.to_string()
            .contains("larger than the workspace's bounding box"),
        "{e}"
    );
    // Smallest voxel: r·(4π/3 / MAX_REACH_VOXELS)^(1/3).
    let h_min = 0.7 * (4.0 / 3.0 * PI / workspace::MAX_REACH_VOXELS).cbrt();
    assert!(workspace::sample(&shell, &with(h_min * 1.001), None).is_ok());
    let e = workspace::sample(&shell, &with(h_min * 0.999), None).unwrap_err();
    assert!(
        e.to_string().contains("too small for the sample budget"),
        "{e}"
    );
}

/// A chain whose placements overflow f64 gives an error naming the joint, not a null volume;
/// so does its FK.
#[test]
fn an_overflowing_chain_is_an_error_naming_the_joint() {
    let mut shell = shell_arm(0.4, 0.3).joints().to_vec();
    shell[1].placement = Isometry3::translation(1.0e308, 0.0, 0.0);
    shell[2].placement = Isometry3::translation(1.7e308, 0.0, 0.0);
    let chain = Chain::new(shell, Isometry3::translation(0.3, 0.0, 0.0));
    let e = workspace::sample(&chain, &random(10, 0), None).unwrap_err();
    assert!(matches!(e, KinematicsError::NotComputable { .. }), "{e}");
    assert!(e.to_string().contains("joint 3 ('elbow')"), "{e}");
    let e = chain.forward(&[0.0, 0.0, 0.0]).unwrap_err();
    assert!(e.to_string().contains("joint 3 ('elbow')"), "{e}");
    assert!(chain.jacobian(&[0.0, 0.0, 0.0]).is_err());
}
