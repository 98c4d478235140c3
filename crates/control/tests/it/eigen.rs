//! Regression tests for the eigenvalue computations (now faer's): the cases that once made the
//! crate carry its own Francis QR because nalgebra's Schur iteration stalled or panicked on them —
//! repeated poles on decoupled joints and clusters of equal eigenvalues — and the degenerate
//! inputs that must be errors, not panics.

use ftarm_control::{
    Arm, ControlError, DesignOptions, Method, PlaceOptions, design, eigenvalues, match_poles,
    operating_point, place,
};
use nalgebra::{Complex, DMatrix};

fn re(v: &[f64]) -> Vec<Complex<f64>> {
    v.iter().map(|&r| Complex::new(r, 0.0)).collect()
}

#[test]
fn companion_matrix_roots() {
    // Companion of (s + 1)(s + 2)(s + 3)(s² + 2s + 5) = s⁵ + 8s⁴ + 28s³ + 58s² + 67s + 30.
    let c = [30.0, 67.0, 58.0, 28.0, 8.0];
    let mut m = DMatrix::zeros(5, 5);
    for i in 0..4 {
        m[(i, i + 1)] = 1.0;
    }
    for j in 0..5 {
        m[(4, j)] = -c[j];
    }
    let e = eigenvalues(&m).unwrap();
    let mut want = re(&[-1.0, -2.0, -3.0]);
    want.extend([Complex::new(-1.0, 2.0), Complex::new(-1.0, -2.0)]);
    assert!(match_poles(&want, &e).max_abs_error < 1e-9);
}

#[test]
fn clustered_decoupled_blocks() {
    // Five copies of one 3×3 companion block (poles −3, −12, −14), mixed by a similarity: every
    // eigenvalue is repeated five times (a non-derogatory cluster per value, the case whose
    // sub-diagonal stalls at the rounding level in a plain double-shift QR).
    let blk = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -504.0, -246.0, -29.0]);
    let mut m = DMatrix::zeros(15, 15);
    for b in 0..5 {
        m.view_mut((3 * b, 3 * b), (3, 3)).copy_from(&blk);
    }
    let t = DMatrix::from_fn(15, 15, |i, j| {
        if i == j {
            1.0
        } else {
            0.1 * ((i * 7 + j * 3) % 5) as f64 - 0.2
        }
    });
    let m = &t * m * t.clone().try_inverse().unwrap();
    let e = eigenvalues(&m).unwrap();
    let mut want = Vec::new();
    for _ in 0..5 {
        want.extend(re(&[-3.0, -12.0, -14.0]));
    }
    // A cluster of multiplicity k (each value here is a semisimple eigenvalue repeated five
    // times) is perturbed by O(u·κ), not O(u^(1/k)): relative 1e-6 is generous.
    assert!(match_poles(&want, &e).max_rel_error < 1e-6);
}

#[test]
fn repeated_poles_on_decoupled_joints_of_the_arm() {
    // The canonical placement decouples the joints; the same pair on every joint makes every
    // closed-loop eigenvalue five-fold. eig(A − B·K) must come back, and match.
    let arm = Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    let op = operating_point::from_joints(&arm, &ftarm_paper::q_e()).unwrap();
    let mut poles = Vec::new();
    for _ in 0..5 {
        poles.extend(re(&[-10.0, -10.0]));
    }
    let opts = DesignOptions {
        controller_poles: poles.clone(),
        ..DesignOptions::default()
    };
    let d = design(&arm, &op, &opts).unwrap();
    // Each joint's (s + 10)² is a Jordan block of size 2: the computed eigenvalues spread by
    // O(√u·‖A‖) around −10, so 1e-6 relative is the honest bound.
    assert!(
        d.controller.achieved.max_rel_error < 1e-6,
        "{:?}",
        d.controller.achieved
    );
    // And directly: ten eigenvalues, all at −10.
    let acl = &d.lin.A - &d.lin.B * d.k();
    let e = eigenvalues(&acl).unwrap();
    assert_eq!(e.len(), 10);
    assert!(match_poles(&poles, &e).max_rel_error < 1e-6);
}

#[test]
fn same_real_pole_repeated_with_the_robust_method() {
    // Robust placement of −2 twice and −5, −7 on a two-input system: the closed loop is
    // diagonalisable with a double eigenvalue.
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, -1.0, 0.0,
        ],
    );
    let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let p = re(&[-2.0, -2.0, -5.0, -7.0]);
    let pl = place(&a, &b, &p, Method::Robust, &PlaceOptions::default()).unwrap();
    let e = eigenvalues(&(&a - &b * &pl.k)).unwrap();
    assert!(match_poles(&p, &e).max_rel_error < 1e-8);
}

#[test]
fn small_and_degenerate_sizes() {
    assert!(eigenvalues(&DMatrix::zeros(0, 0)).unwrap().is_empty());
    assert_eq!(
        eigenvalues(&DMatrix::from_element(1, 1, 4.0)).unwrap(),
        vec![Complex::new(4.0, 0.0)]
    );
    let z = eigenvalues(&DMatrix::zeros(4, 4)).unwrap();
    assert_eq!(z.len(), 4);
    assert!(z.iter().all(|v| v.norm() == 0.0));
    // A nilpotent Jordan block: all eigenvalues 0, no hang.
    let mut j = DMatrix::zeros(6, 6);
    for i in 0..5 {
        j[(i, i + 1)] = 1.0;
    }
    assert!(eigenvalues(&j).unwrap().iter().all(|v| v.norm() < 1e-2));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut m = DMatrix::zeros(2, 2);
        m[(0, 0)] = bad;
        assert!(matches!(
            eigenvalues(&m),
            Err(ControlError::NonFinite { .. })
        ));
    }
}
