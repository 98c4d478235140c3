//! Laws of the generic linear-systems machinery, over random systems:
//! pole placement (both methods), observer gains by duality, structure tests, ZOH.

use ftarm_control::{
    ControlError, Method, PlaceOptions, StructureOptions, controllability, place, place_observer,
    zoh,
};
use nalgebra::{Complex, DMatrix};
use proptest::prelude::*;

/// Sorts poles by real part, then imaginary part.
fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    v
}

/// Eigenvalues by an independent route: nalgebra's own `complex_eigenvalues` (no balancing).
fn eig(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    m.complex_eigenvalues().iter().copied().collect()
}

/// Asserts that `got` equals `want` as multisets, each within `rel` of |want| (sorted comparison).
fn assert_same_poles(got: Vec<Complex<f64>>, want: &[Complex<f64>], rel: f64) {
    let g = sorted(got);
    let w = sorted(want.to_vec());
    assert_eq!(g.len(), w.len());
    for (a, b) in g.iter().zip(&w) {
        assert!(
            (a - b).norm() <= rel * b.norm().max(1.0),
            "achieved {a} vs requested {b}\nall achieved {g:?}\nrequested {w:?}"
        );
    }
}

fn matrix(rows: usize, cols: usize, lo: f64, hi: f64) -> impl Strategy<Value = DMatrix<f64>> {
    prop::collection::vec(lo..hi, rows * cols)
        .prop_map(move |v| DMatrix::from_row_slice(rows, cols, &v))
}

/// `n` well-separated stable poles, `pairs` of them as complex-conjugate pairs.
fn poles(n: usize, pairs: usize) -> impl Strategy<Value = Vec<Complex<f64>>> {
    let pairs = pairs.min(n / 2);
    prop::collection::vec(0.0..0.3_f64, n + pairs).prop_map(move |jit| {
        let mut p = Vec::with_capacity(n);
        for k in 0..pairs {
            let re = -(0.6 + 0.9 * k as f64 + jit[k]);
            let im = 0.4 + 1.3 * jit[n + k] + 0.5 * k as f64;
            p.push(Complex::new(re, im));
            p.push(Complex::new(re, -im));
        }
        for k in 0..(n - 2 * pairs) {
            p.push(Complex::new(
                -(0.5 + 0.7 * k as f64 + jit[2 * pairs + k]),
                0.0,
            ));
        }
        p
    })
}

/// A random system (n, m) with its controllability margin checked by the caller.
fn system() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, Vec<Complex<f64>>)> {
    (2usize..=6, 1usize..=3, 0usize..=3).prop_flat_map(|(n, m, pairs)| {
        let m = m.min(n);
        (
            matrix(n, n, -2.0, 2.0),
            matrix(n, m, -2.0, 2.0),
            poles(n, pairs),
        )
    })
}

/// A random second-order system `[[0, I], [A21, A22]]`, `[[0], [B2]]`.
fn second_order() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, Vec<Complex<f64>>)> {
    (1usize..=3, 0usize..=3).prop_flat_map(|(h, pairs)| {
        (
            matrix(h, h, -3.0, 3.0),
            matrix(h, h, -1.0, 1.0),
            matrix(h, h, -1.0, 1.0),
            poles(2 * h, pairs),
        )
            .prop_map(move |(a21, a22, b2p, p)| {
                let n = 2 * h;
                let mut a = DMatrix::zeros(n, n);
                a.view_mut((0, h), (h, h)).fill_with_identity();
                a.view_mut((h, 0), (h, h)).copy_from(&a21);
                a.view_mut((h, h), (h, h)).copy_from(&a22);
                // B2 = 2 I + perturbation: well conditioned.
                let b2 = DMatrix::<f64>::identity(h, h) * 2.0 + b2p;
                let mut b = DMatrix::zeros(n, h);
                b.view_mut((h, 0), (h, h)).copy_from(&b2);
                // Joint i gets the pair (p[2i], p[2i+1]): real-real or conjugate, as generated.
                (a, b, p)
            })
    })
}

fn well_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    let r = controllability(a, b, &StructureOptions::default()).unwrap();
    r.is_full() && r.pbh_margin > 5e-2
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1713), ..ProptestConfig::default() })]

    /// eig(A − B·K) equals the requested poles, robust method, random MIMO systems.
    #[test]
    fn robust_places_requested_poles((a, b, p) in system()) {
        prop_assume!(well_controllable(&a, &b));
        let pl = place(&a, &b, &p, Method::Robust, &PlaceOptions::default()).unwrap();
        assert_same_poles(eig(&(&a - &b * &pl.k)), &p, 1e-6);
        prop_assert!(pl.achieved.max_rel_error < 1e-6);
        prop_assert_eq!(pl.method, Method::Robust);
    }

    /// eig(A − B·K) equals the requested poles, canonical method (Ackermann), single input.
    #[test]
    fn canonical_places_requested_poles_single_input(
        (a, b, p) in (2usize..=5, 0usize..=2).prop_flat_map(|(n, pairs)| {
            (matrix(n, n, -2.0, 2.0), matrix(n, 1, -2.0, 2.0), poles(n, pairs))
        })
    ) {
        prop_assume!(well_controllable(&a, &b));
        let pl = place(&a, &b, &p, Method::Canonical, &PlaceOptions::default()).unwrap();
        prop_assert_eq!(pl.variant, "ackermann");
        assert_same_poles(eig(&(&a - &b * &pl.k)), &p, 1e-6);
    }

    /// Second-order systems: the block form places one pair per coordinate, the robust method
    /// places the same poles with a different K.
    #[test]
    fn second_order_both_methods((a, b, p) in second_order()) {
        let o = PlaceOptions::default();
        let c = place(&a, &b, &p, Method::Canonical, &o).unwrap();
        prop_assert_eq!(c.variant, "second_order_block");
        assert_same_poles(eig(&(&a - &b * &c.k)), &p, 1e-6);
        // The block form decouples: A − B·K = [[0, I], [−diag(p1 p2), diag(p1 + p2)]].
        let h = a.nrows() / 2;
        let acl = &a - &b * &c.k;
        for i in 0..h {
            for j in 0..h {
                let (p1, p2) = (p[2 * i], p[2 * i + 1]);
                let want_p = if i == j { -(p1 * p2).re } else { 0.0 };
                let want_v = if i == j { (p1 + p2).re } else { 0.0 };
                prop_assert!((acl[(h + i, j)] - want_p).abs() < 1e-9);
                prop_assert!((acl[(h + i, h + j)] - want_v).abs() < 1e-9);
            }
        }
        // Robust placement needs every pole at most rank(B) = h times.
        let r = place(&a, &b, &p, Method::Robust, &o).unwrap();
        assert_same_poles(eig(&(&a - &b * &r.k)), &p, 1e-6);
    }

    /// eig(A − L·C) equals the requested observer poles (duality), both methods where they apply.
    #[test]
    fn observer_places_requested_poles((a, bt, p) in system()) {
        let c = bt.transpose();
        prop_assume!(well_controllable(&a.transpose(), &bt));
        let pl = place_observer(&a, &c, &p, Method::Robust, &PlaceOptions::default()).unwrap();
        prop_assert_eq!(pl.k.shape(), (a.nrows(), c.nrows()));
        assert_same_poles(eig(&(&a - &pl.k * &c)), &p, 1e-6);
    }

    /// Positions measured (C = [I, 0]): the observability-form observer places one pair per
    /// coordinate, eig(A − L·C) = the requested poles, for the continuous model and for its
    /// sampled Φ (whose A12 block is not the identity).
    #[test]
    fn canonical_observer_positions_measured((a, b, p) in second_order(), t in 0.001..0.05_f64) {
        let h = a.nrows() / 2;
        let mut c = DMatrix::zeros(h, 2 * h);
        c.view_mut((0, 0), (h, h)).fill_with_identity();
        let o = PlaceOptions::default();
        let l = place_observer(&a, &c, &p, Method::Canonical, &o).unwrap();
        prop_assert_eq!(l.variant, "observability_block");
        assert_same_poles(eig(&(&a - &l.k * &c)), &p, 1e-6);
        let phi = zoh(&a, &b, t).unwrap().phi;
        let z: Vec<Complex<f64>> = p.iter().map(|s| (s * t).exp()).collect();
        let ld = place_observer(&phi, &c, &z, Method::Canonical, &o).unwrap();
        prop_assert_eq!(ld.variant, "observability_block");
        assert_same_poles(eig(&(&phi - &ld.k * &c)), &z, 1e-6);
    }

    /// A system with a block decoupled from the input is reported uncontrollable, with the rank
    /// of its controllable part, after a random orthogonal change of coordinates.
    #[test]
    fn uncontrollable_is_a_typed_error(
        (a11, a12, a22, b1, q, p) in (1usize..=3, 1usize..=3).prop_flat_map(|(n1, n2)| {
            (
                matrix(n1, n1, -2.0, 2.0),
                matrix(n1, n2, -2.0, 2.0),
                matrix(n2, n2, -2.0, 2.0),
                matrix(n1, 1, 0.5, 2.0),
                matrix(n1 + n2, n1 + n2, -1.0, 1.0),
                poles(n1 + n2, 0),
            )
        })
    ) {
        let (n1, n2) = (a11.nrows(), a22.nrows());
        prop_assume!(well_controllable(&a11, &b1));
        let n = n1 + n2;
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&a11);
        a.view_mut((0, n1), (n1, n2)).copy_from(&a12);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&a22);
        let mut b = DMatrix::zeros(n, 1);
        b.view_mut((0, 0), (n1, 1)).copy_from(&b1);
        // Random orthogonal Q from a QR factorisation: A ← Q A Qᵀ, B ← Q B.
        let qm = q.qr().q();
        let a = &qm * a * qm.transpose();
        let b = &qm * b;
        for method in [Method::Canonical, Method::Robust] {
            match place(&a, &b, &p, method, &PlaceOptions::default()) {
                Err(ControlError::NotControllable { rank, n: nn, .. }) => {
                    prop_assert_eq!(rank, n1);
                    prop_assert_eq!(nn, n);
                }
                other => prop_assert!(false, "expected NotControllable, got {:?}", other.map(|p| p.k)),
            }
        }
        // The dual: (Aᵀ, Bᵀ) is unobservable.
        let err = place_observer(&a.transpose(), &b.transpose(), &p, Method::Robust, &PlaceOptions::default());
        let is_unobservable = matches!(err, Err(ControlError::NotObservable { .. }));
        prop_assert!(is_unobservable);
    }

    /// ZOH: Γ = A⁻¹·(Φ − I)·B for invertible A, and Φ(2T) = Φ(T)² (semigroup).
    #[test]
    fn zoh_identities(a in matrix(4, 4, -2.0, 2.0), b in matrix(4, 2, -1.0, 1.0), t in 0.001..0.5_f64) {
        let s = nalgebra::SVD::new(a.clone(), false, false).singular_values;
        prop_assume!(s.min() > 0.1);
        let d = zoh(&a, &b, t).unwrap();
        let gamma = a.clone().lu().solve(&((&d.phi - DMatrix::identity(4, 4)) * &b)).unwrap();
        prop_assert!((&gamma - &d.gamma).abs().max() < 1e-11 * (1.0 + gamma.abs().max()));
        let d2 = zoh(&a, &b, 2.0 * t).unwrap();
        prop_assert!((&d.phi * &d.phi - &d2.phi).abs().max() < 1e-11 * (1.0 + d2.phi.abs().max()));
    }
}

#[test]
fn repeated_pole_beyond_rank_b_is_a_typed_error() {
    // Two inputs: −1 may be placed twice, not three times.
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, -2.0, 0.5]);
    let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let o = PlaceOptions::default();
    let twice = [-1.0, -1.0, -2.0].map(|r| Complex::new(r, 0.0));
    let pl = place(&a, &b, &twice, Method::Robust, &o).unwrap();
    assert_same_poles(eig(&(&a - &b * &pl.k)), &twice, 1e-6);
    let thrice = [Complex::new(-1.0, 0.0); 3];
    match place(&a, &b, &thrice, Method::Robust, &o) {
        Err(ControlError::PoleMultiplicity {
            multiplicity: 3,
            max: 2,
            ..
        }) => {}
        other => panic!("expected PoleMultiplicity, got {:?}", other.map(|p| p.k)),
    }
}

#[test]
fn bad_pole_lists_are_typed_errors() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let o = PlaceOptions::default();
    let one = [Complex::new(-1.0, 0.0)];
    assert!(matches!(
        place(&a, &b, &one, Method::Robust, &o),
        Err(ControlError::PoleCount {
            expected: 2,
            got: 1
        })
    ));
    let unpaired = [Complex::new(-1.0, 1.0), Complex::new(-1.0, 0.0)];
    assert!(matches!(
        place(&a, &b, &unpaired, Method::Canonical, &o),
        Err(ControlError::UnpairedPole { .. })
    ));
    let nan = [Complex::new(f64::NAN, 0.0), Complex::new(-1.0, 0.0)];
    assert!(matches!(
        place(&a, &b, &nan, Method::Canonical, &o),
        Err(ControlError::NonFinite { .. })
    ));
    let mut an = a.clone();
    an[(0, 0)] = f64::NAN;
    assert!(matches!(
        place(
            &an,
            &b,
            &[Complex::new(-1.0, 0.0); 2],
            Method::Canonical,
            &o
        ),
        Err(ControlError::NonFinite { .. })
    ));
}

#[test]
fn canonical_refuses_general_mimo() {
    // A 3-state, 2-input system that is not in second-order form.
    let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 0.0, -1.0, 1.0, 1.0, 0.0, 0.5]);
    let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
    let p = [-1.0, -2.0, -3.0].map(|r| Complex::new(r, 0.0));
    assert!(matches!(
        place(&a, &b, &p, Method::Canonical, &PlaceOptions::default()),
        Err(ControlError::Structure { .. })
    ));
}
