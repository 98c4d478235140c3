//! Decision rules and alarms on synthetic residuals with known answers.

use ftarm_fdi::{
    AdaptiveThreshold, AlarmBank, ChannelOutput, Cusum, DecisionRule, FixedThreshold, Glr,
    PersistentAlarm, RuleSpec,
};
use proptest::prelude::*;

#[test]
fn fixed_threshold_is_abs_against_h() {
    // exceeded ⇔ |x| > h, for either sign.
    let mut r = FixedThreshold::new(0.5).unwrap();
    assert!(!r.step(0.5, 0.0).exceeded);
    assert!(r.step(0.5001, 0.0).exceeded);
    assert!(r.step(-0.6, 0.0).exceeded);
    assert!(!r.step(-0.4, 0.0).exceeded);
    // A NaN residual must not silence the detector.
    assert!(r.step(f64::NAN, 0.0).exceeded);
}

#[test]
fn rules_refuse_bad_parameters() {
    assert!(FixedThreshold::new(0.0).is_err());
    assert!(FixedThreshold::new(f64::NAN).is_err());
    assert!(AdaptiveThreshold::new(1.0, -1.0, 0.0, 10).is_err());
    assert!(AdaptiveThreshold::new(1.0, 0.0, 0.0, 0).is_err());
    assert!(Cusum::new(1.0, 0.0, 0.0, 1.0).is_err());
    assert!(Cusum::new(1.0, 0.0, 1.0, -1.0).is_err());
    assert!(Glr::new(1.0, 0.0, 1.0, 0).is_err());
    assert!(PersistentAlarm::new(0).is_err());
    assert!(AlarmBank::new(&[], 1).is_err());
}

#[test]
fn adaptive_threshold_opens_with_the_schedule() {
    // threshold = h·(1 + a·s): h = 1, a = 2, s = 0.5 → 2.
    let mut r = AdaptiveThreshold::new(1.0, 2.0, 0.0, 10).unwrap();
    let d = r.step(1.9, 0.5);
    assert!((d.threshold - 2.0).abs() < 1e-15);
    assert!(!d.exceeded);
    assert!(r.step(2.1, 0.5).exceeded);
    // Back at the operating point (s = 0) the same residual is far above the threshold.
    let d = r.step(1.9, 0.0);
    assert!(d.exceeded && (d.threshold - 1.0).abs() < 1e-15);
}

#[test]
fn adaptive_threshold_adds_the_moving_rms() {
    // Samples ±0.3 alternately have RMS 0.3, so with b = 2 the threshold becomes h + 0.6.
    let mut r = AdaptiveThreshold::new(1.0, 0.0, 2.0, 50).unwrap();
    for k in 0..400 {
        let x = if k % 2 == 0 { 0.3 } else { -0.3 };
        r.step(x, 0.0);
    }
    assert!((r.noise_rms() - 0.3).abs() < 1e-9);
    let d = r.step(1.55, 0.0);
    assert!((d.threshold - 1.6).abs() < 1e-9 && !d.exceeded);
    // A fault does not raise its own threshold: exceeding samples are not folded into σ̂
    // (the 1.55 sample, below the threshold, was).
    let before = r.noise_rms();
    assert!(before > 0.3);
    for _ in 0..1000 {
        assert!(r.step(5.0, 0.0).exceeded);
    }
    assert_eq!(r.noise_rms(), before);
}

#[test]
fn cusum_known_sums() {
    // μ0 = 0, σ = 1, ν = 1: each sample adds x − 1/2 upward and −x − 1/2 downward.
    let mut r = Cusum::new(4.0, 0.0, 1.0, 1.0).unwrap();
    let xs = [0.0, 0.0, 0.0, 2.0, 2.0, 2.0];
    let g: Vec<f64> = xs.iter().map(|&x| r.step(x, 0.0).statistic).collect();
    assert_eq!(g, vec![0.0, 0.0, 0.0, 1.5, 3.0, 4.5]);
    // x = −10: upward 4.5 − 10.5 → 0; downward 0 + 10 − 0.5 = 9.5.
    assert!(r.step(-10.0, 0.0).exceeded);
    assert_eq!(r.sums(), (0.0, 9.5));
    r.reset();
    // Downward: x = −2 → 1.5 per sample.
    for k in 1..=3 {
        let d = r.step(-2.0, 0.0);
        assert!((d.statistic - 1.5 * k as f64).abs() < 1e-12);
        assert_eq!(d.exceeded, k == 3);
    }
}

#[test]
fn glr_known_values() {
    // After a step of δ with no noise, the best age is the step's age m and
    // g = (m·δ)² / (2σ² m) = m·δ² / (2σ²).
    let mut r = Glr::new(10.0, 0.0, 1.0, 50).unwrap();
    for _ in 0..20 {
        assert_eq!(r.step(0.0, 0.0).statistic, 0.0);
    }
    for m in 1..=30 {
        let g = r.step(1.0, 0.0).statistic;
        assert!((g - m as f64 / 2.0).abs() < 1e-12, "m = {m}: g = {g}");
    }
}

/// Brute-force GLR: max over ages 1..=min(W, k) of (Σ x)² / (2σ² m), recomputed from scratch.
fn glr_brute(xs: &[f64], sigma: f64, window: usize) -> Vec<f64> {
    (0..xs.len())
        .map(|k| {
            (1..=window.min(k + 1))
                .map(|m| {
                    let s: f64 = xs[k + 1 - m..=k].iter().sum();
                    s * s / (2.0 * sigma * sigma * m as f64)
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn glr_ring_buffer_matches_brute_force(
        xs in prop::collection::vec(-3.0..3.0f64, 1..120),
        window in 1usize..40,
        sigma in 0.1..2.0f64,
    ) {
        // The O(W) ring-buffer recursion equals the definition evaluated directly.
        let mut r = Glr::new(1.0, 0.0, sigma, window).unwrap();
        let fast: Vec<f64> = xs.iter().map(|&x| r.step(x, 0.0).statistic).collect();
        for (a, b) in fast.iter().zip(glr_brute(&xs, sigma, window)) {
            prop_assert!((a - b).abs() <= 1e-9 * (1.0 + b));
        }
    }

    #[test]
    fn cusum_alarm_time_for_a_step(
        h in 0.5..50.0f64, shift in 0.1..2.0f64, excess in 0.05..3.0f64, sigma in 0.2..2.0f64,
    ) {
        // A noise-free step of δ = ν/2 + excess adds (ν/σ²)·excess per sample, so the alarm
        // comes at the first n with n·(ν/σ²)·excess > h.
        let mut r = Cusum::new(h, 0.0, sigma, shift).unwrap();
        let delta = shift / 2.0 + excess;
        let inc = shift / (sigma * sigma) * excess;
        let n = (1..100_000).position(|_| r.step(delta, 0.0).exceeded).unwrap() + 1;
        let expected = (h / inc).floor() as usize + 1;
        // Rounding of the running sum can move the crossing by one sample when h/inc is an integer.
        prop_assert!(n == expected || n + 1 == expected, "n = {}, expected {}", n, expected);
    }

    #[test]
    fn score_above_threshold_iff_exceeded(
        xs in prop::collection::vec(-5.0..5.0f64, 1..60),
        ss in prop::collection::vec(0.0..2.0f64, 60),
        which in 0usize..4,
    ) {
        // For every rule: exceeded ⇔ score > h.
        let spec = match which {
            0 => RuleSpec::Fixed { threshold: 1.0 },
            1 => RuleSpec::Adaptive { threshold: 1.0, schedule_gain: 0.7, noise_gain: 1.5, noise_window: 8 },
            2 => RuleSpec::Cusum { threshold: 2.0, mean: 0.0, sigma: 1.0, shift: 1.0 },
            _ => RuleSpec::Glr { threshold: 2.0, mean: 0.0, sigma: 1.0, window: 10 },
        };
        let mut r = spec.build().unwrap();
        let h = r.threshold();
        for (x, s) in xs.iter().zip(&ss) {
            let d = r.step(*x, *s);
            prop_assert_eq!(d.exceeded, d.score > h);
            prop_assert_eq!(d.exceeded, d.statistic > d.threshold);
        }
    }
}

#[test]
fn persistence_needs_k_consecutive_samples() {
    // k = 3: the pattern 1 1 0 1 1 1 1 0 1 1 1 raises at samples 5 and 10 (0-based), two events.
    let mut a = PersistentAlarm::new(3).unwrap();
    let pattern = [1, 1, 0, 1, 1, 1, 1, 0, 1, 1, 1];
    let raised: Vec<usize> = pattern
        .iter()
        .enumerate()
        .filter_map(|(i, &p)| a.update(i as f64, p == 1).map(|_| i))
        .collect();
    assert_eq!(raised, vec![5, 10]);
    assert_eq!(a.events(), 2);
    let first = a.first().unwrap();
    assert_eq!((first.first_exceeded, first.time), (3.0, 5.0));
    assert_eq!(a.last().unwrap().first_exceeded, 8.0);
    assert!(a.active());
}

#[test]
fn alarm_bank_reports_the_first_channel() {
    // Channel 2 exceeds from sample 4, channel 0 from sample 6: the first alarm is channel 2's.
    let rules = vec![RuleSpec::Fixed { threshold: 1.0 }; 3];
    let mut bank = AlarmBank::new(&rules, 2).unwrap();
    let mut out = [ChannelOutput::default(); 3];
    for k in 0..10 {
        let x = [
            if k >= 6 { 2.0 } else { 0.0 },
            0.0,
            if k >= 4 { -2.0 } else { 0.0 },
        ];
        bank.step(k as f64, &x, 0.0, &mut out);
    }
    let (j, e) = bank.first().unwrap();
    assert_eq!(j, 2);
    assert_eq!((e.first_exceeded, e.time), (4.0, 5.0));
    assert_eq!(bank.events(), 2);
    bank.reset();
    assert!(bank.first().is_none() && bank.events() == 0);
}
