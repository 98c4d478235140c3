//! Threshold calibration on synthetic fault-free residuals with known laws.

use ftarm_fdi::calibrate::{Sequence, count_events, gumbel_fit, rolling_min, scores};
use ftarm_fdi::{CalibrationOptions, FdiError, RuleSpec, calibrate};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = Normal::new(0.0, 1.0).unwrap();
    (0..n).map(|_| d.sample(&mut rng)).collect()
}

#[test]
fn rolling_min_and_events() {
    // min over k = 2 of 1 3 2 5 4 is −∞ 1 2 2 4; rising edges above 1.5: at 2 (one run).
    let z = rolling_min(&[1.0, 3.0, 2.0, 5.0, 4.0], 2);
    assert_eq!(z, vec![f64::NEG_INFINITY, 1.0, 2.0, 2.0, 4.0]);
    assert_eq!(count_events(&z, 1.5), 1);
    assert_eq!(count_events(&[0.0, 2.0, 0.0, 2.0, 2.0], 1.0), 2);
}

#[test]
fn gumbel_moments_recover_known_parameters() {
    // Inverse-CDF samples of Gumbel(μ = 3, β = 0.5): x = μ − β ln(−ln u).
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let u = rand_distr::Uniform::new(1e-12_f64, 1.0).unwrap();
    let xs: Vec<f64> = (0..200_000)
        .map(|_| 3.0 - 0.5 * (-u.sample(&mut rng).ln()).ln())
        .collect();
    let (mu, beta) = gumbel_fit(&xs);
    assert!((mu - 3.0).abs() < 0.01, "mu = {mu}");
    assert!((beta - 0.5).abs() < 0.01, "beta = {beta}");
}

#[test]
fn calibrated_threshold_meets_the_target_on_fresh_data() {
    // White N(0, 1) residuals at 1 kHz, fixed rule, blocks of 0.1 s (100 samples). The target
    // 36 alarms/hour gives p = 36·0.1/3600 = 1e-3 per block, below what 300 calibration blocks
    // can show, so the threshold comes from the Gumbel extrapolation. On 20 000 fresh blocks
    // about 20 should hold an exceedance; the Gumbel law of 100-sample maxima is an
    // approximation, so accept a factor of 3 either way.
    let dt = 1e-3;
    let cal = gaussian(30_000, 1);
    let rule = RuleSpec::Fixed { threshold: 1.0 };
    let opts = CalibrationOptions {
        false_alarms_per_hour: 36.0,
        margin: 0.0,
        ..CalibrationOptions::default()
    };
    let c = calibrate(
        &rule,
        &[Sequence {
            values: &cal,
            schedule: None,
        }],
        dt,
        &opts,
    )
    .unwrap();
    assert_eq!(c.blocks, 300);
    assert!(
        c.threshold > c.max_block_score,
        "extrapolated beyond the data"
    );
    assert_eq!(c.calibration_events, 0);
    let fresh = gaussian(2_000_000, 2);
    let blocks_with_alarm = fresh
        .chunks_exact(100)
        .filter(|b| b.iter().any(|x| x.abs() > c.threshold))
        .count();
    assert!(
        (7..=60).contains(&blocks_with_alarm),
        "{blocks_with_alarm} blocks alarmed at h = {}",
        c.threshold
    );
}

#[test]
fn persistence_lowers_the_threshold() {
    // Requiring 3 consecutive exceedances of white noise makes a given rate reachable with a
    // lower threshold.
    let dt = 1e-3;
    let cal = gaussian(50_000, 3);
    let rule = RuleSpec::Fixed { threshold: 1.0 };
    let seq = [Sequence {
        values: &cal,
        schedule: None,
    }];
    let one = calibrate(&rule, &seq, dt, &CalibrationOptions::default()).unwrap();
    let three = calibrate(
        &rule,
        &seq,
        dt,
        &CalibrationOptions {
            persistence: 3,
            ..CalibrationOptions::default()
        },
    )
    .unwrap();
    assert!(three.threshold < one.threshold);
}

#[test]
fn zero_residual_gets_the_floor() {
    // A noise-free, fault-free residual is exactly zero: the threshold is the floor.
    let zeros = vec![0.0; 5000];
    let c = calibrate(
        &RuleSpec::Fixed { threshold: 1.0 },
        &[Sequence {
            values: &zeros,
            schedule: None,
        }],
        1e-3,
        &CalibrationOptions {
            floor: 1e-6,
            ..CalibrationOptions::default()
        },
    )
    .unwrap();
    assert_eq!(c.threshold, 1e-6);
    assert_eq!(c.predicted_false_alarms_per_hour, 0.0);
}

#[test]
fn calibration_refuses_bad_data() {
    let short = vec![0.0; 100];
    let rule = RuleSpec::Fixed { threshold: 1.0 };
    let e = calibrate(
        &rule,
        &[Sequence {
            values: &short,
            schedule: None,
        }],
        1e-3,
        &CalibrationOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, FdiError::NotEnoughData { got: 1, needed: 20 }));
    let nan = [0.0, f64::NAN];
    let e = scores(
        &rule,
        &Sequence {
            values: &nan,
            schedule: None,
        },
    )
    .unwrap_err();
    assert!(matches!(e, FdiError::NotFinite { index: 1, .. }));
    let e = scores(
        &rule,
        &Sequence {
            values: &nan,
            schedule: Some(&[0.0]),
        },
    )
    .unwrap_err();
    assert!(matches!(e, FdiError::Invalid { .. }));
}
