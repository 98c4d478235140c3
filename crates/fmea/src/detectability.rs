//! The detection index D implied by a measured detection rate, and whether a stated D agrees
//! with it — what a simulated FMEA check (the xtask's `fmea-check`) compares.
//!
//! Bands on the 1–4 scale (the paper's, §2, with D = 1 the easiest to detect): rate ≥ 95 % → 1,
//! ≥ 80 % → 2, ≥ 50 % → 3, below → 4. On 1–10: D = 1 + ⌈9·(1 − rate)⌉, at most 10 (a linear
//! reading of the AIAG & VDA handbook's detection classes from "almost certain" to "almost
//! impossible"). A stated D is *optimistic* when the implied D exceeds it by 2 or more, or when a
//! stated D ≤ 2 ("high detectability") meets a rate below 50 %; *pessimistic* when the implied D
//! is 2 or more below it; otherwise *consistent*.
//!
//! ```
//! use ftarm_fmea::Scale;
//! use ftarm_fmea::detectability::{implied_detection, verdict};
//! assert_eq!(implied_detection(0.9, Scale::OneToFour), 2);
//! assert_eq!(implied_detection(0.0, Scale::OneToTen), 10);
//! assert_eq!(verdict(2, 4, 0.25), "optimistic");
//! ```

use crate::scale::Scale;

/// D implied by a detection rate in [0, 1] on `scale` (bands in the module docs).
pub fn implied_detection(rate: f64, scale: Scale) -> u8 {
    if scale.max() == 4 {
        if rate >= 0.95 {
            1
        } else if rate >= 0.8 {
            2
        } else if rate >= 0.5 {
            3
        } else {
            4
        }
    } else {
        let max = scale.max();
        (1 + (9.0 * (1.0 - rate.clamp(0.0, 1.0))).ceil() as u8).min(max)
    }
}

/// The verdict on a `stated` D against the `implied` one and the measured `rate`:
/// `optimistic`, `pessimistic` or `consistent` (rules in the module docs).
pub fn verdict(stated: u8, implied: u8, rate: f64) -> &'static str {
    if implied >= stated.saturating_add(2) || (stated <= 2 && rate < 0.5) {
        "optimistic"
    } else if implied.saturating_add(2) <= stated {
        "pessimistic"
    } else {
        "consistent"
    }
}
