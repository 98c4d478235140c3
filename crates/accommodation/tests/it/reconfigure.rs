//! The reduced arm is the full arm with the locked joint held: kinematics and dynamics agree,
//! and the redesigned controller places the requested poles.

use ftarm_accommodation::reconfigure::{expand, free_joints, reduce, reduced_poles};
use ftarm_accommodation::{Lock, ReducedArm, reduced_robot};
use ftarm_control::DesignOptions;
use ftarm_dynamics::{Data, Model, mass_matrix_actuated, rnea};
use ftarm_kinematics::Robot;
use nalgebra::{Complex, DMatrix};
use proptest::prelude::*;

fn robot() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

fn in_limits(r: &Robot, u: &[f64]) -> Vec<f64> {
    r.chain()
        .joints()
        .iter()
        .zip(u)
        .map(|(j, f)| j.limits.min + f * j.limits.width())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed), ..ProptestConfig::default() })]

    /// Law: with θ_k = c, θ̇_k = θ̈_k = 0, the full arm's inverse dynamics on the free joints
    /// equals the reduced arm's (H, C, g restricted), and so do the tool poses.
    #[test]
    fn reduced_arm_is_the_full_arm_held(
        u in proptest::collection::vec(0.0f64..1.0, 5),
        qd in proptest::collection::vec(-2.0f64..2.0, 4),
        qdd in proptest::collection::vec(-5.0f64..5.0, 4),
        joint in 0usize..5,
    ) {
        let r = robot();
        let q = in_limits(&r, &u);
        let lock = Lock { joint, angle: q[joint] };
        let red = reduced_robot(&r, lock).unwrap();
        prop_assert_eq!(red.dof(), 4);
        let qf = reduce(&q, lock);
        let x_full = r.chain().forward(&q).unwrap();
        let x_red = red.chain().forward(&qf).unwrap();
        prop_assert!((x_full.translation.vector - x_red.translation.vector).norm() < 1e-12);
        prop_assert!(x_full.rotation.angle_to(&x_red.rotation) < 1e-12);

        let (mf, mr) = (Model::new(&r).unwrap(), Model::new(&red).unwrap());
        let (mut df, mut dr) = (Data::new(&mf), Data::new(&mr));
        let qd_full = expand(&qd, Lock { joint, angle: 0.0 });
        let qdd_full = expand(&qdd, Lock { joint, angle: 0.0 });
        let tf = rnea(&mf, &mut df, &q, &qd_full, &qdd_full).clone();
        let tr = rnea(&mr, &mut dr, &qf, &qd, &qdd).clone();
        for (i, &j) in free_joints(5, lock).iter().enumerate() {
            prop_assert!((tf[j] - tr[i]).abs() < 1e-9 * (1.0 + tf[j].abs()), "joint {}: {} vs {}", j + 1, tf[j], tr[i]);
        }
        // The actuated mass matrix (with Ia·N²) restricted to the free joints.
        let hf = mass_matrix_actuated(&mf, &mut df, &q).clone();
        let hr = mass_matrix_actuated(&mr, &mut dr, &qf).clone();
        let fj = free_joints(5, lock);
        for (a, &i) in fj.iter().enumerate() {
            for (b, &j) in fj.iter().enumerate() {
                prop_assert!((hf[(i, j)] - hr[(a, b)]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn redesigned_controller_places_the_remaining_poles() {
    // Law: eig(A_r − B_r K_r) = the full arm's default poles without joint 3's pair, for the
    // 8-state reduced model linearised at the alternative configuration.
    let r = robot();
    let lock = Lock {
        joint: 2,
        angle: 0.0,
    };
    let red = ReducedArm::new(&r, lock).unwrap();
    let q_alt: Vec<f64> = [60.0f64, 18.32, 0.0, -8.32, 0.0]
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let d = red.redesign(&q_alt, &DesignOptions::default()).unwrap();
    assert_eq!(d.lin.A.nrows(), 8);
    let want = reduced_poles(&ftarm_paper::controller_poles(), lock);
    assert_eq!(want.len(), 8);
    let acl: DMatrix<f64> = &d.lin.A - &d.lin.B * d.k();
    let mut got: Vec<Complex<f64>> = acl.complex_eigenvalues().iter().copied().collect();
    let mut want = want.clone();
    let key = |c: &Complex<f64>| (c.re, c.im);
    got.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
    want.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).norm() < 1e-6 * w.norm(), "{g} vs {w}");
    }
    // The held configuration needs voltages within the amplifier range.
    assert!(
        d.op.v_e
            .iter()
            .zip(d.op.v_limit.iter())
            .all(|(v, l)| v.abs() <= *l)
    );
}

#[test]
fn a_lock_angle_outside_the_limits_is_refused() {
    let r = robot();
    assert!(
        reduced_robot(
            &r,
            Lock {
                joint: 3,
                angle: -1.0
            }
        )
        .is_err()
    );
    assert!(
        reduced_robot(
            &r,
            Lock {
                joint: 7,
                angle: 0.0
            }
        )
        .is_err()
    );
}
