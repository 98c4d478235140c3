//! Identities of the rigid-body terms H, C, g over random states, and independent derivations.

use crate::common;

use common::*;
use ftarm_dynamics::{
    Data, coriolis_matrix, coriolis_torque, crba, forward_dynamics, gravity, kinetic_energy,
    nonlinear_effects, potential_energy, rnea,
};
use nalgebra::{DMatrix, DVector, Matrix3, Point3, Vector3};
use proptest::prelude::*;

const N: usize = 5;

/// Link Jacobians (linear velocity of the COM, angular velocity) from the kinematics crate's
/// frames: column k ≤ j = [z_k × (c_j − p_k); z_k].
fn link_jacobians(q: &[f64]) -> Vec<(DMatrix<f64>, DMatrix<f64>, Matrix3<f64>)> {
    let robot = robot();
    let frames = robot.chain().frames(q).unwrap();
    let axes: Vec<Vector3<f64>> = frames
        .iter()
        .zip(robot.chain().joints())
        .map(|(x, j)| x.rotation * j.axis.into_inner())
        .collect();
    (0..N)
        .map(|j| {
            let link = robot.link(j).unwrap();
            let c = frames[j] * Point3::from(link.com);
            let mut jv = DMatrix::zeros(3, N);
            let mut jw = DMatrix::zeros(3, N);
            for k in 0..=j {
                let pk = frames[k] * Point3::origin();
                let v = axes[k].cross(&(c - pk));
                jv.fixed_view_mut::<3, 1>(0, k).copy_from(&v);
                jw.fixed_view_mut::<3, 1>(0, k).copy_from(&axes[k]);
            }
            let r = frames[j].rotation.to_rotation_matrix().into_inner();
            (jv, jw, r * link.inertia * r.transpose())
        })
        .collect()
}

/// H = Σ m J_vᵀ J_v + J_ωᵀ R I Rᵀ J_ω (Lagrangian, independent of the recursions).
fn lagrangian_h(q: &[f64]) -> DMatrix<f64> {
    let robot = robot();
    let mut h = DMatrix::zeros(N, N);
    for (j, (jv, jw, i_world)) in link_jacobians(q).into_iter().enumerate() {
        let m = robot.link(j).unwrap().mass;
        h += jv.transpose() * &jv * m
            + jw.transpose() * DMatrix::from_column_slice(3, 3, i_world.as_slice()) * &jw;
    }
    h
}

/// g = −Σ m J_vᵀ g₀ (Lagrangian).
fn lagrangian_g(q: &[f64]) -> DVector<f64> {
    let robot = robot();
    let g0 = robot.gravity();
    let g0 = DVector::from_column_slice(g0.as_slice());
    let mut g = DVector::zeros(N);
    for (j, (jv, _, _)) in link_jacobians(q).into_iter().enumerate() {
        g -= jv.transpose() * &g0 * robot.link(j).unwrap().mass;
    }
    g
}

fn h_at(model: &ftarm_dynamics::Model, data: &mut Data, q: &[f64]) -> DMatrix<f64> {
    crba(model, data, q).clone()
}

#[test]
fn lagrangian_derivation_matches_at_fixed_states() {
    // H and g from the recursions equal the Lagrangian ones built from link Jacobians.
    let model = model();
    let mut data = Data::new(&model);
    for q in [
        [0.0; 5],
        [
            60f64.to_radians(),
            -4f64.to_radians(),
            45f64.to_radians(),
            -31f64.to_radians(),
            0.0,
        ],
        [0.3, -1.2, 2.0, 0.7, -2.5],
        [-2.0, 1.5, -0.4, 2.9, 1.1],
    ] {
        let h = h_at(&model, &mut data, &q);
        let hl = lagrangian_h(&q);
        assert!((&h - &hl).abs().max() < 1e-12, "H differs: {h} vs {hl}");
        let g = gravity(&model, &mut data, &q).clone();
        let gl = lagrangian_g(&q);
        assert!((&g - &gl).abs().max() < 1e-11, "g differs: {g} vs {gl}");
    }
}

#[test]
fn gravity_at_rest_pose_is_the_moment_of_the_reach() {
    // At θ = 0 the arm is stretched horizontally along x1 and y2 = y3 = y4 = z0 is vertical,
    // z5 points down: joint 2 carries g·Σ m·x_com of links 2…5 (x_com = 0.1675, 0.335 + 0.165,
    // 0.665, 0.665 m; link 4's COM offset along y4 and link 5's along z5 are vertical), about
    // 29.3 N·m, the figure of §3.2's stick limit.
    let model = model();
    let mut data = Data::new(&model);
    let g = gravity(&model, &mut data, &[0.0; 5]).clone();
    let hand = 9.81 * (4.0 * 0.1675 + 2.5 * (0.335 + 0.165) + 1.0 * 0.665 + 0.6 * 0.665);
    assert!((g[1] - hand).abs() < 1e-9, "g2 = {} vs hand {hand}", g[1]);
    assert!((hand - 29.27).abs() < 0.01);
    assert!(g[0].abs() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn h_is_symmetric_positive_definite(q in angles(N)) {
        // H = Hᵀ ≻ 0
        let model = model();
        let mut data = Data::new(&model);
        let h = h_at(&model, &mut data, &q);
        prop_assert!((&h - h.transpose()).abs().max() < 1e-14);
        let eig = h.symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {eig}");
    }

    #[test]
    fn crba_equals_rnea_column_by_column(q in angles(N)) {
        // H e_k = rnea(q, 0, e_k) − g(q)
        let model = model();
        let mut data = Data::new(&model);
        let h = h_at(&model, &mut data, &q);
        let g = gravity(&model, &mut data, &q).clone();
        for k in 0..N {
            let mut e = [0.0; N];
            e[k] = 1.0;
            let col = rnea(&model, &mut data, &q, &[0.0; N], &e).clone() - &g;
            prop_assert!((col - h.column(k)).abs().max() < 1e-12);
        }
    }

    #[test]
    fn fast_and_general_paths_agree(q in angles(N), qd in speeds(N), qdd in speeds(N)) {
        // The fixed-size path and the general-n path compute the same τ, H, g, C·θ̇ + g.
        let fast = model();
        let general = general_model();
        prop_assert!(fast.has_fast_path() && !general.has_fast_path());
        let mut df = Data::new(&fast);
        let mut dg = Data::new(&general);
        let t1 = rnea(&fast, &mut df, &q, &qd, &qdd).clone();
        let t2 = rnea(&general, &mut dg, &q, &qd, &qdd).clone();
        prop_assert!((t1 - t2).abs().max() < 1e-11);
        let h1 = crba(&fast, &mut df, &q).clone();
        let h2 = crba(&general, &mut dg, &q).clone();
        prop_assert!((h1 - h2).abs().max() < 1e-13);
        let b1 = nonlinear_effects(&fast, &mut df, &q, &qd).clone();
        let b2 = nonlinear_effects(&general, &mut dg, &q, &qd).clone();
        prop_assert!((b1 - b2).abs().max() < 1e-11);
        let g1 = gravity(&fast, &mut df, &q).clone();
        let g2 = gravity(&general, &mut dg, &q).clone();
        prop_assert!((g1 - g2).abs().max() < 1e-12);
        // The signed-permutation shortcut and dense rotations agree too.
        let fixed = fast.fixed5().unwrap();
        prop_assert!(fixed.uses_permutations());
        let dense = fixed.clone().dense();
        let mut fd = ftarm_dynamics::FixedData::<5>::default();
        let (qs, qds) = (nalgebra::SVector::<f64, 5>::from_column_slice(&q), nalgebra::SVector::<f64, 5>::from_column_slice(&qd));
        let (ha, ba) = fixed.terms(&mut fd, &qs, &qds);
        let (hb, bb) = dense.terms(&mut fd, &qs, &qds);
        prop_assert!((ha - hb).abs().max() < 1e-13 && (ba - bb).abs().max() < 1e-11);
        let a1 = forward_dynamics(&fast, &mut df, &q, &qd, &qdd).unwrap().clone();
        let a2 = forward_dynamics(&general, &mut dg, &q, &qd, &qdd).unwrap().clone();
        prop_assert!((a1 - a2).abs().max() < 1e-9);
    }

    #[test]
    fn crba_matches_lagrangian(q in angles(N)) {
        // H = Σ m J_vᵀJ_v + J_ωᵀ R I Rᵀ J_ω
        let model = model();
        let mut data = Data::new(&model);
        let h = h_at(&model, &mut data, &q);
        prop_assert!((h - lagrangian_h(&q)).abs().max() < 1e-12);
    }

    #[test]
    fn hdot_equals_c_plus_ct(q in angles(N), qd in speeds(N)) {
        // Ḣ = C + Cᵀ (Christoffel form), Ḣ by central differences along θ̇:
        // Ḣ ≈ (H(θ + εθ̇) − H(θ − εθ̇)) / 2ε
        let model = model();
        let mut data = Data::new(&model);
        let eps = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + eps * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - eps * b).collect();
        let hdot = (h_at(&model, &mut data, &qp) - h_at(&model, &mut data, &qm)) / (2.0 * eps);
        let c = coriolis_matrix(&model, &mut data, &q, &qd).clone();
        let err = (&hdot - (&c + c.transpose())).abs().max();
        prop_assert!(err < 1e-7 * (1.0 + hdot.abs().max()), "err {err}");
        // Ḣ − 2C is skew-symmetric.
        let s = &hdot - 2.0 * &c;
        prop_assert!((&s + s.transpose()).abs().max() < 1e-7 * (1.0 + hdot.abs().max()));
    }

    #[test]
    fn c_times_qd_equals_rnea_velocity_terms(q in angles(N), qd in speeds(N)) {
        // C(θ, θ̇)·θ̇ = rnea(θ, θ̇, 0) − g(θ), and C(θ, 0) = 0
        let model = model();
        let mut data = Data::new(&model);
        let c = coriolis_matrix(&model, &mut data, &q, &qd).clone();
        let cqd = &c * DVector::from_column_slice(&qd);
        let b = coriolis_torque(&model, &mut data, &q, &qd).clone();
        prop_assert!((&cqd - &b).abs().max() < 1e-10 * (1.0 + b.abs().max()));
        let c0 = coriolis_matrix(&model, &mut data, &q, &[0.0; N]).clone();
        prop_assert!(c0.abs().max() == 0.0);
    }

    #[test]
    fn gravity_is_gradient_of_potential(q in angles(N)) {
        // g = ∂V/∂θ with V = −Σ m gᵀ c (central differences, step 1e-6)
        let model = model();
        let mut data = Data::new(&model);
        let g = gravity(&model, &mut data, &q).clone();
        let eps = 1e-6;
        for k in 0..N {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[k] += eps;
            qm[k] -= eps;
            let dv = (potential_energy(&model, &qp) - potential_energy(&model, &qm)) / (2.0 * eps);
            prop_assert!((dv - g[k]).abs() < 1e-6, "joint {k}: {dv} vs {}", g[k]);
        }
    }

    #[test]
    fn kinetic_energy_from_link_velocities(q in angles(N), qd in speeds(N)) {
        // ½θ̇ᵀHθ̇ = Σ ½ m |v_c|² + ½ ωᵀ R I Rᵀ ω, link velocities from the kinematics frames
        // (rotor energy ½ θ̇ᵀ Ia N² θ̇ added on both sides).
        let model = model();
        let mut data = Data::new(&model);
        let robot = robot();
        let qdv = DVector::from_column_slice(&qd);
        let mut t = 0.0;
        for (j, (jv, jw, i_world)) in link_jacobians(&q).into_iter().enumerate() {
            let v = &jv * &qdv;
            let w = &jw * &qdv;
            let w3 = Vector3::new(w[0], w[1], w[2]);
            t += 0.5 * robot.link(j).unwrap().mass * v.norm_squared() + 0.5 * w3.dot(&(i_world * w3));
        }
        for j in 0..N {
            t += 0.5 * model.reflected_inertia()[j] * qd[j] * qd[j];
        }
        let ke = kinetic_energy(&model, &mut data, &q, &qd);
        prop_assert!((ke - t).abs() < 1e-12 * (1.0 + t));
    }

    #[test]
    fn forward_after_inverse_is_identity(q in angles(N), qd in speeds(N), qdd in speeds(N)) {
        // FD(θ, θ̇, ID(θ, θ̇, θ̈)) = θ̈
        for model in [model(), general_model()] {
            let mut data = Data::new(&model);
            let tau = rnea(&model, &mut data, &q, &qd, &qdd).clone();
            let a = forward_dynamics(&model, &mut data, &q, &qd, tau.as_slice()).unwrap().clone();
            prop_assert!(max_abs_diff(a.as_slice(), &qdd) < 1e-8);
        }
    }
}

/// `actuated_terms` is `mass_matrix_actuated` and `nonlinear_effects` in one pass, to the bit
/// (the same recursions on the same rotations), on the paper arm's `Const<5>` and `Dyn`
/// instances; `solve_mass_matrix` solves M·x = b (the residual M·x − b is at
/// rounding) and leaves M untouched.
#[test]
fn actuated_terms_and_the_mass_solve_agree_with_the_separate_calls() {
    use ftarm_dynamics::{actuated_terms, mass_matrix_actuated, solve_mass_matrix};
    for model in [model(), general_model()] {
        let n = model.dof();
        let mut a = Data::new(&model);
        let mut b = Data::new(&model);
        for k in 0..6 {
            let t = k as f64;
            let q: Vec<f64> = (0..n)
                .map(|j| (1.1 * t + 0.6 * j as f64).sin() * 2.0)
                .collect();
            let qd: Vec<f64> = (0..n).map(|j| (0.8 * t - 0.3 * j as f64).cos()).collect();
            actuated_terms(&model, &mut a, &q, &qd);
            let m = mass_matrix_actuated(&model, &mut b, &q).clone();
            let nle = nonlinear_effects(&model, &mut b, &q, &qd).clone();
            assert_eq!(a.M, m, "M at state {k}");
            assert_eq!(a.nle, nle, "C·θ̇ + g at state {k}");
            let rhs: Vec<f64> = (0..n).map(|j| (t + j as f64).cos() * 5.0).collect();
            let mut x = rhs.clone();
            solve_mass_matrix(&model, &mut a, &mut x).unwrap();
            assert_eq!(a.M, m, "M kept");
            let r = &m * nalgebra::DVector::from_column_slice(&x);
            let scale = 1.0 + rhs.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for j in 0..n {
                assert!(
                    (r[j] - rhs[j]).abs() < 1e-12 * scale,
                    "residual {j}: {}",
                    r[j] - rhs[j]
                );
            }
        }
    }
}
