//! The alignment rules: previous sample never reads a later one; linear interpolation is
//! exact on a linear signal and never extrapolates.

use ftarm_log::{Alignment, align};
use proptest::prelude::*;

proptest! {
    #[test]
    fn previous_sample_is_the_latest_at_or_before(
        dts in proptest::collection::vec(1e-4f64..0.01, 1..50),
        at in proptest::collection::vec(0.0f64..0.6, 1..50),
    ) {
        let mut src_t = vec![0.05];
        for d in &dts { src_t.push(src_t.last().unwrap() + d); }
        // Value = index of the sample, two columns.
        let src_v: Vec<f64> = (0..src_t.len()).flat_map(|i| [i as f64, -(i as f64)]).collect();
        let mut at = at;
        at.sort_by(f64::total_cmp);
        let out = align(&src_t, &src_v, 2, &at, Alignment::PreviousSample);
        for (t, v) in at.iter().zip(&out) {
            let want = src_t.iter().rposition(|s| s <= t);
            match (want, v) {
                (None, None) => {}
                (Some(i), Some(v)) => {
                    prop_assert_eq!(v, &vec![i as f64, -(i as f64)]);
                    prop_assert!(src_t[i] <= *t);
                }
                _ => prop_assert!(false, "t {t}: {want:?} vs {v:?}"),
            }
        }
    }

    #[test]
    fn linear_is_exact_on_a_line_and_never_extrapolates(
        dts in proptest::collection::vec(1e-3f64..0.01, 1..50),
        at in proptest::collection::vec(0.0f64..0.6, 1..50),
    ) {
        let mut src_t = vec![0.05];
        for d in &dts { src_t.push(src_t.last().unwrap() + d); }
        let src_v: Vec<f64> = src_t.iter().map(|t| 3.0 * t - 1.0).collect();
        let mut at = at;
        at.sort_by(f64::total_cmp);
        let out = align(&src_t, &src_v, 1, &at, Alignment::Linear);
        let last = *src_t.last().unwrap();
        for (t, v) in at.iter().zip(&out) {
            match v {
                Some(v) => prop_assert!((v[0] - (3.0 * t - 1.0)).abs() < 1e-12),
                None => prop_assert!(*t < src_t[0] || *t > last),
            }
        }
    }
}
