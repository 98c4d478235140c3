//! Small helpers on angles [rad] and on lexicographic (primary, secondary) comparisons.

use std::f64::consts::TAU;

pub(crate) use ftarm_kinematics::wrap_pi;

/// A representative `a + 2πk` inside `[lo, hi]` (the one nearest to `a`), if any.
pub(crate) fn representative_in(a: f64, lo: f64, hi: f64) -> Option<f64> {
    if a >= lo && a <= hi {
        return Some(a);
    }
    let k_lo = ((lo - a) / TAU).ceil();
    let k_hi = ((hi - a) / TAU).floor();
    if k_lo > k_hi {
        return None;
    }
    // Nearest to a: smallest |k|.
    let k = if k_lo > 0.0 { k_lo } else { k_hi };
    Some((a + k * TAU).clamp(lo, hi))
}

/// The angle of `[lo, hi]` nearest to `a` on the circle: `a` itself (up to 2π) if inside, else
/// the bound at the smaller wrapped distance. For a distance that grows with the wrapped gap
/// `|a − t|` (a rotating rigid body's distance to a point), this is the constrained minimiser.
pub(crate) fn clamp_on_circle(a: f64, lo: f64, hi: f64) -> f64 {
    if let Some(r) = representative_in(a, lo, hi) {
        return r;
    }
    if wrap_pi(a - lo).abs() <= wrap_pi(a - hi).abs() {
        lo
    } else {
        hi
    }
}

/// Whether `(p1, s1)` is lexicographically better than `(p2, s2)`: a smaller primary by more
/// than `tie1`, or primaries within `tie1` of each other and a secondary smaller by more than
/// `tie2` (so that ties keep the incumbent).
pub(crate) fn lex_better(p1: f64, s1: f64, p2: f64, s2: f64, tie1: f64, tie2: f64) -> bool {
    if p1 < p2 - tie1 {
        true
    } else if p1 <= p2 + tie1 {
        s1 < s2 - tie2
    } else {
        false
    }
}

/// The representative `a + 2πk` within `[lo, hi]` nearest to `reference` (`a` itself if no
/// other representative is inside).
pub(crate) fn nearest_turn(a: f64, lo: f64, hi: f64, reference: f64) -> f64 {
    let mut best = a;
    for k in -3..=3 {
        let c = a + f64::from(k) * TAU;
        if c >= lo && c <= hi && (c - reference).abs() < (best - reference).abs() {
            best = c;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn representative_and_clamp() {
        // 350° is −10° on the circle, inside [−35°, 195°].
        let r = representative_in(
            350f64.to_radians(),
            (-35f64).to_radians(),
            195f64.to_radians(),
        );
        assert!((r.unwrap() - (-10f64).to_radians()).abs() < 1e-12);
        assert!(representative_in(3.0, -1.0, 1.0).is_none());
        // 3 rad is nearer (on the circle) to 1 than to −1: gaps 2 and 2π − 4 ≈ 2.28.
        assert_eq!(clamp_on_circle(3.0, -1.0, 1.0), 1.0);
        assert_eq!(clamp_on_circle(-3.0, -1.0, 1.0), -1.0);
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!(lex_better(1.0, 5.0, 2.0, 0.0, 1e-9, 0.0));
        assert!(lex_better(1.0, 0.0, 1.0 + 1e-12, 5.0, 1e-9, 0.0));
        assert!(!lex_better(1.0, 5.0, 1.0, 0.0, 1e-9, 0.0));
        assert!(!lex_better(1.0, 1.0 - 1e-12, 1.0, 1.0, 1e-9, 1e-9));
        let t = nearest_turn(TAU, -2.0 * TAU, 2.0 * TAU, 0.1);
        assert!(t.abs() < 1e-15);
    }
}
