//! Properties over random analyses: the ranking is a stable permutation sorted by RPN, it
//! equals an independent selection-sort ranking, and every export loads back.

use ftarm_fmea::{Analysis, FaultLink, Format, ReportOptions, Row, Scale, rank};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn config() -> Config {
    Config {
        cases: 128,
        rng_seed: RngSeed::Fixed(0x0F3E_A2009),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Text that survives CSV trimming: no leading or trailing blank, but commas, quotes, pipes,
/// hashes and accents inside.
fn text() -> impl Strategy<Value = String> {
    "[A-Za-z0-9é]([A-Za-z0-9 ,;'\"|#()é-]{0,12}[A-Za-z0-9)])?"
}

/// Magnitudes as files write them, with a few decimals (serde_json, built without its
/// `float_roundtrip` feature, may misread a 17-digit float by one ulp).
fn link() -> impl Strategy<Value = Option<FaultLink>> {
    prop_oneof![
        Just(None),
        (0usize..5).prop_map(|joint| Some(FaultLink::TorqueLoss { joint })),
        (0usize..5, -2400i32..2400).prop_map(|(joint, cv)| Some(FaultLink::AmplifierStuck {
            joint,
            voltage: cv as f64 / 100.0
        })),
        (0usize..5, 0u32..1000).prop_map(|(joint, per_mille)| Some(FaultLink::GainLoss {
            joint,
            factor: per_mille as f64 / 1000.0
        })),
    ]
}

fn row(max: u8) -> impl Strategy<Value = Row> {
    (
        (
            prop::sample::select(vec![
                "controller",
                "arm/mechanical",
                "arm/actuators",
                "arm/sensors",
            ]),
            text(),
            text(),
            text(),
            text(),
        ),
        (1..=max, 1..=max, 1..=max, any::<bool>(), link()),
    )
        .prop_map(
            |(
                (subsystem, component, function, failure_mode, causes),
                (o, s, d, assumed, fault),
            )| Row {
                id: String::new(),
                subsystem: subsystem.to_string(),
                component,
                function,
                characteristics: String::new(),
                failure_mode,
                causes,
                local_effect: "local".to_string(),
                global_effect: String::new(),
                occurrence: o,
                severity: s,
                detection: d,
                assumed,
                fault,
            },
        )
}

fn analysis() -> impl Strategy<Value = Analysis> {
    prop_oneof![Just(Scale::OneToFour), Just(Scale::OneToTen)].prop_flat_map(|scale| {
        prop::collection::vec(row(scale.max()), 1..30).prop_map(move |mut rows| {
            for (i, r) in rows.iter_mut().enumerate() {
                r.id = format!("fm-{i}");
            }
            Analysis {
                system: "Random robot".to_string(),
                scale,
                critical_threshold: None,
                rows,
            }
        })
    })
}

/// An independent ranking: repeatedly take the best remaining row, comparing RPN, then S,
/// then O, and on a complete tie the earliest position.
fn selection_rank(rows: &[Row]) -> Vec<usize> {
    let mut left: Vec<usize> = (0..rows.len()).collect();
    let mut out = Vec::new();
    while !left.is_empty() {
        let mut best = 0;
        for k in 1..left.len() {
            let (a, b) = (&rows[left[k]], &rows[left[best]]);
            let ka = (
                a.occurrence as u32 * a.severity as u32 * a.detection as u32,
                a.severity,
                a.occurrence,
            );
            let kb = (
                b.occurrence as u32 * b.severity as u32 * b.detection as u32,
                b.severity,
                b.occurrence,
            );
            if ka > kb {
                best = k;
            }
        }
        out.push(left.remove(best));
    }
    out
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn ranking_is_a_stable_permutation_sorted_by_rpn(a in analysis()) {
        let order = rank(&a.rows);
        // A permutation of 0..n.
        let mut sorted = order.clone();
        sorted.sort_unstable();
        prop_assert_eq!(sorted, (0..a.rows.len()).collect::<Vec<_>>());
        for w in order.windows(2) {
            let (x, y) = (&a.rows[w[0]], &a.rows[w[1]]);
            // RPN never increases down the ranking.
            prop_assert!(x.rpn() >= y.rpn());
            // Equal RPN: S never increases; equal RPN and S: O never increases.
            if x.rpn() == y.rpn() {
                prop_assert!(x.severity >= y.severity);
                if x.severity == y.severity {
                    prop_assert!(x.occurrence >= y.occurrence);
                    // Complete tie (D equal too): file order kept (stability).
                    if x.occurrence == y.occurrence {
                        prop_assert_eq!(x.detection, y.detection);
                        prop_assert!(w[0] < w[1]);
                    }
                }
            }
        }
        // Same as an independent selection sort.
        prop_assert_eq!(order, selection_rank(&a.rows));
    }

    #[test]
    fn ranking_a_ranked_analysis_changes_nothing(a in analysis()) {
        // Idempotence: this is why an exported report reloads with the same ranking.
        let order = rank(&a.rows);
        let ranked: Vec<Row> = order.iter().map(|&i| a.rows[i].clone()).collect();
        prop_assert_eq!(rank(&ranked), (0..ranked.len()).collect::<Vec<_>>());
    }

    #[test]
    fn exports_load_back(a in analysis(), threshold in proptest::option::of(0u32..=64)) {
        let report = a.report(&ReportOptions { threshold }).unwrap();
        let ranked: Vec<Row> = report.rows.iter().map(|r| r.row.clone()).collect();
        for format in [Format::Json, Format::Csv] {
            let text = report.render(format);
            let back = match format {
                Format::Json => Analysis::from_json_str(&text),
                _ => Analysis::from_csv_str(&text),
            }
            .unwrap();
            prop_assert_eq!(&back.rows, &ranked);
            prop_assert_eq!(back.scale, a.scale);
            prop_assert_eq!(back.threshold(), report.threshold);
            let again = back.report(&ReportOptions::default()).unwrap();
            let flags: Vec<bool> = again.rows.iter().map(|r| r.critical).collect();
            let want: Vec<bool> = report.rows.iter().map(|r| r.critical).collect();
            prop_assert_eq!(flags, want);
        }
        // Markdown: one ranked-table line per row.
        let md = report.render(Format::Markdown);
        for r in &report.rows {
            let start = format!("| {} | {} |", r.rank, r.row.id);
            prop_assert_eq!(md.lines().filter(|l| l.starts_with(&start)).count(), 1);
        }
    }

    #[test]
    fn critical_means_rpn_above_threshold(a in analysis(), t in 0u32..=64) {
        let report = a.report(&ReportOptions { threshold: Some(t) }).unwrap();
        for r in &report.rows {
            prop_assert_eq!(r.critical, r.row.occurrence as u32 * r.row.severity as u32 * r.row.detection as u32 > t);
        }
    }
}
