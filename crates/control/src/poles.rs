//! Pole lists: validation (self-conjugate sets), eigenvalues of real matrices, and the matching
//! of achieved poles against requested ones.
//!
//! A pole list for a real system must be closed under complex conjugation, otherwise no real gain
//! places it. [`PoleSet`] checks that once and keeps a canonical order: real poles ascending,
//! then complex pairs by ascending real part, each pair written `a + bi, a − bi` with b > 0
//! (the order the robust placement walks through, after Tits & Yang 1996, §6.2).

use crate::error::{ControlError, Result};
use nalgebra::Complex;
use serde::{Deserialize, Serialize};

/// Relative tolerance under which two poles are taken to be conjugates of each other,
/// `|p − conj(q)| ≤ CONJUGATE_TOL · max(|p|, |q|)`. Pairs found this way are then made exactly
/// conjugate.
pub const CONJUGATE_TOL: f64 = 1e-9;

/// A validated, self-conjugate list of poles in canonical order.
#[derive(Debug, Clone, PartialEq)]
pub struct PoleSet {
    poles: Vec<Complex<f64>>,
}

impl PoleSet {
    /// Validates `poles`: every value finite, every complex pole accompanied by its conjugate.
    pub fn new(poles: &[Complex<f64>]) -> Result<Self> {
        for (i, p) in poles.iter().enumerate() {
            for v in [p.re, p.im] {
                if !v.is_finite() {
                    return Err(ControlError::NonFinite {
                        what: format!("pole {}", i + 1),
                        value: v,
                    });
                }
            }
        }
        let mut reals: Vec<f64> = poles.iter().filter(|p| p.im == 0.0).map(|p| p.re).collect();
        reals.sort_by(f64::total_cmp);
        let mut upper: Vec<Complex<f64>> = poles.iter().filter(|p| p.im > 0.0).copied().collect();
        let mut lower: Vec<Complex<f64>> = poles.iter().filter(|p| p.im < 0.0).copied().collect();
        let mut pairs = Vec::with_capacity(upper.len());
        // Match each upper-half-plane pole with the closest lower one.
        upper.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        for p in upper {
            let best = lower
                .iter()
                .enumerate()
                .map(|(k, q)| (k, (p - q.conj()).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((k, d)) if d <= CONJUGATE_TOL * p.norm().max(lower[k].norm()) => {
                    lower.swap_remove(k);
                    pairs.push(p);
                }
                _ => {
                    return Err(ControlError::UnpairedPole { re: p.re, im: p.im });
                }
            }
        }
        if let Some(q) = lower.first() {
            return Err(ControlError::UnpairedPole { re: q.re, im: q.im });
        }
        let mut out: Vec<Complex<f64>> = reals.into_iter().map(|r| Complex::new(r, 0.0)).collect();
        for p in pairs {
            out.push(p);
            out.push(p.conj());
        }
        Ok(Self { poles: out })
    }

    /// Validates a list of `[re, im]` pairs.
    pub fn from_pairs(pairs: &[[f64; 2]]) -> Result<Self> {
        let v: Vec<Complex<f64>> = pairs.iter().map(|&[r, i]| Complex::new(r, i)).collect();
        Self::new(&v)
    }

    /// Validates a list of real poles.
    pub fn from_real(poles: &[f64]) -> Result<Self> {
        let v: Vec<Complex<f64>> = poles.iter().map(|&r| Complex::new(r, 0.0)).collect();
        Self::new(&v)
    }

    /// The poles in canonical order.
    pub fn as_slice(&self) -> &[Complex<f64>] {
        &self.poles
    }

    /// Number of poles.
    pub fn len(&self) -> usize {
        self.poles.len()
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.poles.is_empty()
    }

    /// Number of real poles (they come first).
    pub fn n_real(&self) -> usize {
        self.poles.iter().take_while(|p| p.im == 0.0).count()
    }

    /// The largest number of times one value occurs (exact equality).
    pub fn max_multiplicity(&self) -> (Complex<f64>, usize) {
        let mut best = (Complex::new(0.0, 0.0), 0);
        for p in &self.poles {
            let m = self.poles.iter().filter(|q| *q == p).count();
            if m > best.1 {
                best = (*p, m);
            }
        }
        best
    }
}

pub use crate::linalg::eigenvalues;

/// How close the achieved poles are to the requested ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoleMatch {
    /// For each requested pole (in the order given), the achieved pole matched to it.
    pub matched: Vec<[f64; 2]>,
    /// Largest `|achieved − requested|` over the matched pairs.
    pub max_abs_error: f64,
    /// Largest `|achieved − requested| / |requested|` (requested poles at 0 use the absolute
    /// error).
    pub max_rel_error: f64,
}

/// Matches every requested pole with one achieved pole (greedy: each requested pole in turn takes
/// the nearest achieved pole not yet taken) and measures the distances.
#[track_caller]
pub fn match_poles(requested: &[Complex<f64>], achieved: &[Complex<f64>]) -> PoleMatch {
    assert_eq!(
        requested.len(),
        achieved.len(),
        "pole lists of different lengths"
    );
    let mut free: Vec<bool> = vec![true; achieved.len()];
    let mut matched = Vec::with_capacity(requested.len());
    let (mut max_abs, mut max_rel) = (0.0_f64, 0.0_f64);
    for r in requested {
        let (k, d) = achieved
            .iter()
            .enumerate()
            .filter(|(k, _)| free[*k])
            .map(|(k, a)| (k, (a - r).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("as many achieved poles as requested");
        free[k] = false;
        matched.push([achieved[k].re, achieved[k].im]);
        max_abs = max_abs.max(d);
        let scale = r.norm();
        max_rel = max_rel.max(if scale > 0.0 { d / scale } else { d });
    }
    PoleMatch {
        matched,
        max_abs_error: max_abs,
        max_rel_error: max_rel,
    }
}

/// Poles as `[re, im]` pairs (for JSON).
pub fn to_pairs(poles: &[Complex<f64>]) -> Vec<[f64; 2]> {
    poles.iter().map(|p| [p.re, p.im]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn canonical_order_and_pairing() {
        let p =
            PoleSet::from_pairs(&[[-1.0, -2.0], [-3.0, 0.0], [-1.0, 2.0], [-5.0, 0.0]]).unwrap();
        let s: Vec<[f64; 2]> = to_pairs(p.as_slice());
        assert_eq!(s, vec![[-5.0, 0.0], [-3.0, 0.0], [-1.0, 2.0], [-1.0, -2.0]]);
        assert_eq!(p.n_real(), 2);
    }

    #[test]
    fn unpaired_and_nan_are_errors() {
        assert!(matches!(
            PoleSet::from_pairs(&[[-1.0, 2.0], [-1.0, 2.0]]),
            Err(ControlError::UnpairedPole { .. })
        ));
        assert!(matches!(
            PoleSet::from_pairs(&[[f64::NAN, 0.0]]),
            Err(ControlError::NonFinite { .. })
        ));
    }

    #[test]
    fn eigenvalues_of_a_rotation_generator() {
        // [[0, 1], [−4, 0]] has eigenvalues ±2i.
        let m = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]);
        let e = eigenvalues(&m).unwrap();
        let pm = match_poles(&[Complex::new(0.0, 2.0), Complex::new(0.0, -2.0)], &e);
        assert!(pm.max_abs_error < 1e-12);
    }
}
