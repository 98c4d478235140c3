//! The physically consistent fit (Wensing, Kim & Slotine 2017): the pseudo-inertia against a
//! body's second moments computed by hand, and the constrained fit on data where plain least
//! squares is, and is not, consistent.

use ftarm_ident::base::{self, BaseOptions};
use ftarm_ident::consistent::{
    self, ConsistencyOptions, Quadratic, link_margins, null_projector, pseudo_inertia,
};
use ftarm_ident::estimate::{Weighting, estimate};
use ftarm_ident::fit::{self, Samples};
use ftarm_ident::{Columns, Regressor};
use ftarm_kinematics::Robot;
use nalgebra::{DVector, Matrix3, Matrix4, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn sirts() -> Robot {
    Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

/// Ten parameters of a uniform box of mass `m`, half-sizes `s`, centred at `c` (axes aligned).
fn box_parameters(m: f64, s: Vector3<f64>, c: Vector3<f64>) -> ([f64; 10], Matrix4<f64>) {
    let ic = Matrix3::from_diagonal(&Vector3::new(
        s.y * s.y + s.z * s.z,
        s.x * s.x + s.z * s.z,
        s.x * s.x + s.y * s.y,
    )) * (m / 3.0);
    let io = ic + m * (c.dot(&c) * Matrix3::identity() - c * c.transpose());
    let h = c * m;
    let p = [
        m,
        h.x,
        h.y,
        h.z,
        io[(0, 0)],
        io[(0, 1)],
        io[(1, 1)],
        io[(0, 2)],
        io[(1, 2)],
        io[(2, 2)],
    ];
    // ∫ [x; 1][x; 1]ᵀ dm by hand: Σ = m(diag(s²)/3 + c·cᵀ).
    let sigma = Matrix3::from_diagonal(&s.component_mul(&s)) * (m / 3.0) + c * c.transpose() * m;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    j.fixed_view_mut::<3, 1>(0, 3).copy_from(&h);
    j.fixed_view_mut::<1, 3>(3, 0).copy_from(&h.transpose());
    j[(3, 3)] = m;
    (p, j)
}

#[test]
fn the_pseudo_inertia_is_the_bodys_second_moment_matrix() {
    let (p, j) = box_parameters(
        2.5,
        Vector3::new(0.1, 0.2, 0.05),
        Vector3::new(0.3, -0.1, 0.2),
    );
    assert!((pseudo_inertia(&p) - j).abs().max() < 1e-14);
    assert!(link_margins(&DVector::from_row_slice(&p), 1)[0] > 0.0);
    // A negative mass, and a rod whose inertia breaks the triangle inequality, are not bodies.
    let mut neg = p;
    for v in &mut neg {
        *v = -*v;
    }
    assert!(link_margins(&DVector::from_row_slice(&neg), 1)[0] < 0.0);
    let rod = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.1, 0.0, 0.0, 0.1];
    assert!(link_margins(&DVector::from_row_slice(&rod), 1)[0] < 0.0);
}

/// `count` seeded random states of `robot`, with torques τ = Y·π + noise (σ per joint).
fn samples(reg: &Regressor, robot: &Robot, count: usize, noise: f64, seed: u64) -> Samples {
    let states = base::random_states(
        robot,
        &BaseOptions {
            states: count,
            seed,
            ..BaseOptions::default()
        },
    );
    let pi = reg.parameters_of(robot).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let normal = Normal::new(0.0, 1.0).unwrap();
    let n = reg.dof();
    let mut s = Samples {
        n,
        time: (0..count).map(|k| k as f64).collect(),
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
    };
    for (q, qd, qdd) in &states {
        let t = reg.compute(q, qd, qdd).unwrap() * &pi;
        s.tau
            .extend(t.iter().map(|v| v + noise * normal.sample(&mut rng)));
        s.q.extend(q);
        s.qd.extend(qd);
        s.qdd.extend(qdd);
    }
    s
}

fn setup() -> (Robot, Regressor, ftarm_ident::BaseParameters) {
    let robot = sirts();
    let cols = Columns {
        coulomb: false,
        offset: false,
        ..Columns::default()
    };
    let reg = Regressor::new(&robot, cols);
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default()).unwrap();
    (robot, reg, b)
}

#[test]
fn noise_free_least_squares_is_consistent_and_the_constraint_costs_nothing() {
    let (robot, reg, b) = setup();
    let s = samples(&reg, &robot, 300, 0.0, 7);
    let (w, tau) = fit::stack(&reg, &b, &s).unwrap();
    let e = estimate(&w, &tau, reg.dof(), Weighting::Ordinary, 1e-12).unwrap();
    let truth = reg.parameters_of(&robot).unwrap();
    let opts = ConsistencyOptions::default();
    let c = consistent::fit(&reg, &b, &w, &tau, &truth, &opts).unwrap();
    assert!(c.margins.iter().all(|m| *m > 0.0), "{:?}", c.margins);
    let rel = (&c.beta - &e.beta).norm() / e.beta.norm();
    eprintln!(
        "noise-free: constrained β − OLS β = {rel:.2e} relative, {} Newton steps",
        c.newton_steps
    );
    assert!(rel < 1e-6, "{rel:e}");
    // Least squares was consistent, so it is returned as it is (normal equations against the
    // QR: only rounding between them).
    assert!(c.least_squares);
    let (distance, pi) =
        consistent::nearest_consistent(&reg, &b, &e.beta, &e.std, &truth, &opts).unwrap();
    assert_eq!(distance, 0.0);
    let back = b.of(&pi);
    assert!((&back - &e.beta).norm() <= 1e-12 * e.beta.norm());
    assert!(link_margins(&pi, reg.dof()).iter().all(|m| *m > 0.0));
}

/// The ridge acts on the null space of P only: whatever its weight and however far the prior,
/// the unconstrained minimiser of the fit's quadratic has the least-squares base parameters,
/// and its null-space part is the prior's.
#[test]
fn the_ridge_moves_no_base_parameter() {
    let (robot, reg, b) = setup();
    let s = samples(&reg, &robot, 300, 0.5, 3);
    let (w, tau) = fit::stack(&reg, &b, &s).unwrap();
    let rows = w.nrows() as f64;
    let gram = w.transpose() * &w / rows;
    let rhs = w.transpose() * &tau / rows;
    let p = consistent::base_map(&b, reg.parameters());
    let beta = gram.clone().cholesky().unwrap().solve(&rhs);
    let null = null_projector(&p);
    // A projector on P's null space.
    assert!((&p * &null).amax() < 1e-12);
    assert!((&null * &null - &null).amax() < 1e-12);
    let prior = DVector::from_element(reg.parameters(), 3.0);
    let mean = gram.trace() / gram.nrows() as f64;
    for weight in [1e-3, 1.0, 1e3] {
        let f = Quadratic::from_base(&p, &gram, &rhs, &prior, weight * mean);
        let pi = f.h.clone().cholesky().unwrap().solve(&f.g);
        let rel = (&p * &pi - &beta).norm() / beta.norm();
        let off = (&null * (&pi - &prior)).norm() / prior.norm();
        eprintln!("ridge {weight:e}: base parameters {rel:.1e} off, null-space part {off:.1e}");
        assert!(rel < 1e-9 && off < 1e-9, "{weight}: {rel:e}, {off:e}");
    }
}

#[test]
fn where_least_squares_is_inconsistent_the_constrained_fit_is_consistent_at_a_small_cost() {
    let (robot, reg, b) = setup();
    // Few samples, heavy noise: the estimate wanders out of the consistent set.
    let s = samples(&reg, &robot, 60, 2.0, 11);
    let (w, tau) = fit::stack(&reg, &b, &s).unwrap();
    let e = estimate(&w, &tau, reg.dof(), Weighting::Ordinary, 1e-12).unwrap();
    let nominal = reg.parameters_of(&robot).unwrap();
    let opts = ConsistencyOptions::default();
    let (distance, _) =
        consistent::nearest_consistent(&reg, &b, &e.beta, &e.std, &nominal, &opts).unwrap();
    let c = consistent::fit(&reg, &b, &w, &tau, &nominal, &opts).unwrap();
    let ols = fit::rms(&s, &fit::predict(&reg, &b, &e.beta, &s).unwrap());
    let con = fit::rms(&s, &fit::predict(&reg, &b, &c.beta, &s).unwrap());
    let total = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>().sqrt();
    eprintln!(
        "OLS {distance:.2} σ from the consistent set; fit RMS OLS {:.4}, constrained {:.4} N·m; margins {:?}",
        total(&ols),
        total(&con),
        c.margins
    );
    assert!(
        distance > 1.0,
        "least squares was consistent here: {distance}"
    );
    assert!(!c.least_squares);
    assert!(c.margins.iter().all(|m| *m > 0.0), "{:?}", c.margins);
    // The constraint costs fit (OLS is the least residual), but not much.
    assert!(total(&con) >= total(&ols) * (1.0 - 1e-9));
    assert!(total(&con) <= 1.2 * total(&ols));
    // And it lands nearer the truth than least squares on the base parameters.
    let truth = b.of(&nominal);
    let err = |beta: &DVector<f64>| (beta - &truth).norm();
    eprintln!(
        "‖β − β_true‖: OLS {:.3}, constrained {:.3}",
        err(&e.beta),
        err(&c.beta)
    );
}
