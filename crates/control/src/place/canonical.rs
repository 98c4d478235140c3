//! Pole placement through the controllability canonical form (the paper's route, §4.2).
//!
//! **Second-order systems** `A = [[0, I], [A21, A22]]`, `B = [[0], [B2]]` (n/2 × n/2 blocks) with
//! B2 invertible — the arm's linear model, where B2 = M⁻¹·N·Kc·K — are already in block
//! controllability (Brunovsky) form up to the input transformation u = B2⁻¹·w. With
//! u = −K_p·x1 − K_v·x2 the closed loop is
//!
//! ```text
//! ẍ1 = (A21 − B2·K_p)·x1 + (A22 − B2·K_v)·ẋ1
//! ```
//!
//! and choosing `A21 − B2·K_p = −diag(p1·p2)`, `A22 − B2·K_v = diag(p1 + p2)` makes every
//! coordinate i an independent `s² − (p1+p2)·s + p1·p2 = (s − p1)(s − p2)`:
//!
//! ```text
//! K_p = B2⁻¹·(A21 + diag(p1·p2)),    K_v = B2⁻¹·(A22 − diag(p1 + p2)).
//! ```
//!
//! Joint i gets the pole pair `(poles[2i], poles[2i+1])`: two real poles or a conjugate pair.
//!
//! **Single-input systems**: Ackermann's formula `K = e_nᵀ·𝒞⁻¹·φ(A)` with 𝒞 the controllability
//! matrix and φ the desired characteristic polynomial (Ackermann 1972; Franklin, Powell &
//! Emami-Naeini, §7.5). It is the companion-form design written without the transformation;
//! its accuracy degrades with the conditioning of 𝒞 (use the robust method for larger systems).
//!
//! Other multi-input structures (the general Luenberger canonical form) are refused: use the
//! robust method.

use crate::error::{ControlError, Result};
use crate::poles::CONJUGATE_TOL;
use crate::structure::StructureOptions;
use nalgebra::{Complex, DMatrix};

/// The blocks of a second-order system, if (A, B) has that form within `rel_tol · scale`.
pub struct SecondOrder {
    /// A21 (n2×n2).
    pub a21: DMatrix<f64>,
    /// A22 (n2×n2).
    pub a22: DMatrix<f64>,
    /// B2 (n2×m).
    pub b2: DMatrix<f64>,
}

/// Recognises `A = [[0, I], [A21, A22]]`, `B = [[0], [B2]]` (entries within
/// `rel_tol · max(‖A‖_F, ‖B‖_F)` of the pattern).
pub fn second_order_form(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    opts: &StructureOptions,
) -> Option<SecondOrder> {
    let n = a.nrows();
    if n == 0 || !n.is_multiple_of(2) {
        return None;
    }
    let h = n / 2;
    let tol = opts.rel_tol * a.norm().max(b.norm());
    let a11 = a.view((0, 0), (h, h));
    let a12 = a.view((0, h), (h, h));
    let b1 = b.rows(0, h);
    let ok = a11.iter().all(|v| v.abs() <= tol)
        && (a12 - DMatrix::<f64>::identity(h, h))
            .iter()
            .all(|v| v.abs() <= tol)
        && b1.iter().all(|v| v.abs() <= tol);
    ok.then(|| SecondOrder {
        a21: a.view((h, 0), (h, h)).into_owned(),
        a22: a.view((h, h), (h, h)).into_owned(),
        b2: b.rows(h, h).into_owned(),
    })
}

/// The sum and product of a pole pair, which must be two real poles or a conjugate pair.
fn pair_coefficients(i: usize, p1: Complex<f64>, p2: Complex<f64>) -> Result<(f64, f64)> {
    let real = p1.im == 0.0 && p2.im == 0.0;
    let conj = p1.im != 0.0 && (p1 - p2.conj()).norm() <= CONJUGATE_TOL * p1.norm().max(p2.norm());
    if !(real || conj) {
        return Err(ControlError::Structure {
            method: "canonical".to_owned(),
            reason: format!(
                "coordinate {} gets the poles {p1} and {p2}, which are neither both real nor a \
                 conjugate pair (list the poles pair by pair)",
                i + 1
            ),
        });
    }
    Ok(((p1 + p2).re, (p1 * p2).re))
}

/// Gain of the second-order block form: `K = [K_p, K_v]` (see the module docs).
pub fn place_second_order(
    so: &SecondOrder,
    poles: &[Complex<f64>],
    opts: &StructureOptions,
) -> Result<DMatrix<f64>> {
    let h = so.a21.nrows();
    assert_eq!(poles.len(), 2 * h, "one pole pair per coordinate");
    if so.b2.ncols() != h {
        return Err(ControlError::Structure {
            method: "canonical".to_owned(),
            reason: format!("the input block B2 is {}×{}, not square", h, so.b2.ncols()),
        });
    }
    let sv = crate::linalg::singular_values("input block B2", &so.b2)?;
    let rcond = sv.last().copied().unwrap_or(0.0) / sv[0].max(f64::MIN_POSITIVE);
    if rcond <= opts.rel_tol {
        return Err(ControlError::Singular {
            what: "input block B2 of the second-order form".to_owned(),
            rcond,
        });
    }
    let mut rhs_p = so.a21.clone();
    let mut rhs_v = so.a22.clone();
    for i in 0..h {
        let (sum, prod) = pair_coefficients(i, poles[2 * i], poles[2 * i + 1])?;
        rhs_p[(i, i)] += prod;
        rhs_v[(i, i)] -= sum;
    }
    let lu = so.b2.clone().lu();
    let kp = lu.solve(&rhs_p).ok_or(ControlError::Singular {
        what: "input block B2".to_owned(),
        rcond: 0.0,
    })?;
    let kv = lu.solve(&rhs_v).ok_or(ControlError::Singular {
        what: "input block B2".to_owned(),
        rcond: 0.0,
    })?;
    let mut k = DMatrix::zeros(h, 2 * h);
    k.view_mut((0, 0), (h, h)).copy_from(&kp);
    k.view_mut((0, h), (h, h)).copy_from(&kv);
    Ok(k)
}

/// Ackermann's formula for a single-input system: `K = e_nᵀ·𝒞⁻¹·φ(A)`.
pub fn ackermann(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poles: &[Complex<f64>],
) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    assert_eq!(
        b.ncols(),
        1,
        "Ackermann's formula is for single-input systems"
    );
    assert_eq!(poles.len(), n, "one pole per state");
    let mut ctrb = DMatrix::zeros(n, n);
    let mut col = b.clone();
    for i in 0..n {
        ctrb.set_column(i, &col.column(0));
        col = a * &col;
    }
    // φ(A) = Π (A − p I) over real poles, Π (A² − 2 Re p A + |p|² I) over conjugate pairs.
    let id = DMatrix::<f64>::identity(n, n);
    let mut phi = id.clone();
    let mut used = vec![false; n];
    for i in 0..n {
        if used[i] {
            continue;
        }
        used[i] = true;
        let p = poles[i];
        if p.im == 0.0 {
            phi = &phi * (a - &id * p.re);
        } else {
            let j = (0..n)
                .filter(|&j| !used[j])
                .min_by(|&x, &y| {
                    (poles[x] - p.conj())
                        .norm()
                        .total_cmp(&(poles[y] - p.conj()).norm())
                })
                .ok_or(ControlError::UnpairedPole { re: p.re, im: p.im })?;
            used[j] = true;
            phi = &phi * (a * a - a * (2.0 * p.re) + &id * p.norm_sqr());
        }
    }
    // w solves 𝒞ᵀ w = e_n, so wᵀ = e_nᵀ 𝒞⁻¹.
    let mut en = DMatrix::zeros(n, 1);
    en[(n - 1, 0)] = 1.0;
    let w = ctrb
        .transpose()
        .lu()
        .solve(&en)
        .ok_or(ControlError::Singular {
            what: "controllability matrix".to_owned(),
            rcond: 0.0,
        })?;
    Ok(w.transpose() * phi)
}

/// The canonical-form placement: second-order block form, else Ackermann for one input, else a
/// [`ControlError::Structure`] error. Returns the gain and the variant used.
pub fn place(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    poles: &[Complex<f64>],
    opts: &StructureOptions,
) -> Result<(DMatrix<f64>, &'static str)> {
    if let Some(so) = second_order_form(a, b, opts)
        && so.b2.ncols() == so.b2.nrows()
    {
        return Ok((place_second_order(&so, poles, opts)?, "second_order_block"));
    }
    if b.ncols() == 1 {
        return Ok((ackermann(a, b, poles)?, "ackermann"));
    }
    Err(ControlError::Structure {
        method: "canonical".to_owned(),
        reason: format!(
            "the system is neither second-order with a square input block nor single-input \
             ({} states, {} inputs); use the robust method",
            a.nrows(),
            b.ncols()
        ),
    })
}

/// Whether `c` is `[I, 0]` (n/2 × n) within `rel_tol · max(1, ‖C‖_F)`.
fn positions_measured(c: &DMatrix<f64>, n: usize, opts: &StructureOptions) -> bool {
    let h = n / 2;
    if n == 0 || !n.is_multiple_of(2) || c.nrows() != h || c.ncols() != n {
        return false;
    }
    let tol = opts.rel_tol * c.norm().max(1.0);
    (c.columns(0, h) - DMatrix::<f64>::identity(h, h))
        .iter()
        .all(|v| v.abs() <= tol)
        && c.columns(h, h).iter().all(|v| v.abs() <= tol)
}

/// The observer gain L of the observability canonical form (the paper's route for the
/// observer, §4.2), for positions measured, `C = [I, 0]`, and `A = [[A11, A12], [A21, A22]]`
/// with A12 invertible — the continuous linear model (A11 = 0, A12 = I) and its ZOH
/// discretisation Φ (A12 = Φ12 ≈ T·I) alike. Returns `None` when the structure does not apply.
///
/// With f = A12·e2 the error dynamics e⁺ = (A − L·C)·e (e⁺ = ė or e[k+1]) become
/// `e1⁺ = (A11 − L1)·e1 + f`, `f⁺ = (Ā21 − L̄2)·e1 + Ā22·f` with Ā21 = A12·A21,
/// Ā22 = A12·A22·A12⁻¹, L̄2 = A12·L2. Choosing
///
/// ```text
/// L1 = A11 + Ā22 − diag(s),   L̄2 = Ā21 + diag(π) + Ā22·(Ā22 − diag(s))
/// ```
///
/// (s = p1 + p2, π = p1·p2 per coordinate) and g = f − Ā22·e1 gives `e1⁺ = diag(s)·e1 + g`,
/// `g⁺ = −diag(π)·e1`: every coordinate decouples into λ² − s·λ + π = (λ − p1)(λ − p2).
pub fn observer_positions_measured(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    poles: &[Complex<f64>],
    opts: &StructureOptions,
) -> Result<Option<DMatrix<f64>>> {
    let n = a.nrows();
    if !positions_measured(c, n, opts) {
        return Ok(None);
    }
    let h = n / 2;
    assert_eq!(poles.len(), n, "one pole per state");
    let a11 = a.view((0, 0), (h, h)).into_owned();
    let a12 = a.view((0, h), (h, h)).into_owned();
    let a21 = a.view((h, 0), (h, h)).into_owned();
    let a22 = a.view((h, h), (h, h)).into_owned();
    let sv = crate::linalg::singular_values("block A12", &a12)?;
    let rcond = sv.last().copied().unwrap_or(0.0) / sv[0].max(f64::MIN_POSITIVE);
    if rcond <= opts.rel_tol {
        return Ok(None);
    }
    let lu = a12.clone().lu();
    let singular = || ControlError::Singular {
        what: "block A12 of the observability form".to_owned(),
        rcond,
    };
    let a12_inv = lu.try_inverse().ok_or_else(singular)?;
    let ab21 = &a12 * &a21;
    let ab22 = &a12 * &a22 * &a12_inv;
    let mut ds = DMatrix::zeros(h, h);
    let mut dp = DMatrix::zeros(h, h);
    for i in 0..h {
        let (sum, prod) = pair_coefficients(i, poles[2 * i], poles[2 * i + 1])?;
        ds[(i, i)] = sum;
        dp[(i, i)] = prod;
    }
    let l1 = &a11 + &ab22 - &ds;
    let lb2 = &ab21 + &dp + &ab22 * (&ab22 - &ds);
    let l2 = &a12_inv * lb2;
    let mut l = DMatrix::zeros(n, h);
    l.view_mut((0, 0), (h, h)).copy_from(&l1);
    l.view_mut((h, 0), (h, h)).copy_from(&l2);
    Ok(Some(l))
}
