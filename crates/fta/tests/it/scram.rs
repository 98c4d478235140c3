//! SCRAM's own test inputs against the values its tests assert (tests/expected/scram.json,
//! which cites each test). The inputs are read from ../shared/data/fta/scram/ (never copied
//! into this repository).

use ftarm_fta::{Analysis, Budget, Literal, Options, Products};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::PathBuf;

const DATA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/fta/scram"
);

fn expected() -> Value {
    let text = include_str!("../expected/scram.json");
    serde_json::from_str(text).expect("tests/expected/scram.json parses")
}

fn load(case: &Value, options: Options) -> Analysis {
    let paths: Vec<PathBuf> = case["inputs"]
        .as_array()
        .expect("inputs")
        .iter()
        .map(|p| PathBuf::from(DATA).join(p.as_str().expect("path")))
        .collect();
    let refs: Vec<&std::path::Path> = paths.iter().map(PathBuf::as_path).collect();
    let tree = ftarm_fta::load_mef_files(&refs, &Budget::default())
        .unwrap_or_else(|e| panic!("{}: {e}", case["name"]));
    Analysis::new(tree, options).unwrap_or_else(|e| panic!("{}: {e}", case["name"]))
}

fn close(what: &str, got: f64, want: f64, rel: Option<f64>, abs: Option<f64>) {
    let ok = match (rel, abs) {
        (Some(r), _) => (got - want).abs() <= r * want.abs().max(f64::MIN_POSITIVE),
        (None, Some(a)) => (got - want).abs() <= a,
        (None, None) => unreachable!("a tolerance is given"),
    };
    assert!(
        ok,
        "{what}: got {got:e}, SCRAM asserts {want:e} (rel {rel:?}, abs {abs:?})"
    );
}

fn names(a: &Analysis, p: &Products) -> BTreeSet<BTreeSet<String>> {
    p.enumerate(1_000_000)
        .expect("small family")
        .into_iter()
        .map(|s| s.iter().map(|l: &Literal| literal(a, l)).collect())
        .collect()
}

fn literal(a: &Analysis, l: &Literal) -> String {
    let n = a.event_name(l.event);
    if l.negated {
        format!("not {n}")
    } else {
        n.to_string()
    }
}

fn sets(v: &Value) -> BTreeSet<BTreeSet<String>> {
    v.as_array()
        .expect("list of sets")
        .iter()
        .map(|s| {
            s.as_array()
                .expect("set")
                .iter()
                .map(|x| x.as_str().expect("name").to_string())
                .collect()
        })
        .collect()
}

fn check_probability(case: &Value, a: &Analysis, name: &str) {
    if let Some(p) = case["p"].as_f64() {
        close(
            &format!("{name}: P(top)"),
            a.probability(),
            p,
            case["p_rel"].as_f64(),
            case["p_abs"].as_f64(),
        );
    }
}

fn check_products(case: &Value, a: &mut Analysis, name: &str) {
    let mcs = a.minimal_cut_sets().expect("cut sets");
    if let Some(r) = case["rare_event"].as_f64() {
        // SCRAM caps its rare-event p_total at 1.
        let got = a.rare_event(&mcs).min(1.0);
        let abs = case["rare_abs"].as_f64();
        close(
            &format!("{name}: rare event"),
            got,
            r,
            abs.is_none().then_some(1e-12),
            abs,
        );
    }
    if let Some(m) = case["mcub"].as_f64() {
        close(
            &format!("{name}: MCUB"),
            a.mcub(&mcs).expect("mcub"),
            m,
            Some(1.19e-5),
            None,
        );
    }
    if !case["mcs"].is_null() {
        assert_eq!(
            names(a, &mcs),
            sets(&case["mcs"]),
            "{name}: minimal cut sets"
        );
    }
    if let Some(c) = case["count"].as_u64() {
        assert_eq!(mcs.count(), c as u128, "{name}: number of minimal cut sets");
    }
    if !case["distribution"].is_null() {
        let want: Vec<u128> = case["distribution"]
            .as_array()
            .expect("distribution")
            .iter()
            .map(|x| x.as_u64().expect("count") as u128)
            .collect();
        // SCRAM's distribution starts at order 1; ours at order 0 (the empty set).
        let ours = mcs.distribution();
        assert_eq!(ours[0], 0, "{name}: no empty cut set");
        assert_eq!(ours[1..], want[..], "{name}: cut sets by order");
    }
    if !case["pi"].is_null() {
        let pi = a.prime_implicants().expect("prime implicants");
        assert_eq!(names(a, &pi), sets(&case["pi"]), "{name}: prime implicants");
    }
}

fn check_importance(case: &Value, a: &mut Analysis, name: &str) {
    let Some(table) = case["importance"].as_object() else {
        return;
    };
    let products = if case["prime_implicants"].as_bool() == Some(true) {
        a.prime_implicants().expect("prime implicants")
    } else {
        a.minimal_cut_sets().expect("cut sets")
    };
    let rel = case["importance_rel"].as_f64();
    let imp = a.importance(Some(&products));
    for (event, row) in table {
        let i = imp
            .iter()
            .find(|i| &i.event == event)
            .unwrap_or_else(|| panic!("{name}: no importance for {event}"));
        let v: Vec<f64> = row
            .as_array()
            .expect("row")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        assert_eq!(
            i.occurrence,
            Some(v[0] as u128),
            "{name}: {event} occurrence"
        );
        let got = [i.birnbaum, i.criticality, i.diagnostic, i.raw, i.rrw];
        for (k, label) in [
            "Birnbaum (MIF)",
            "criticality (CIF)",
            "P(x|top) (DIF)",
            "RAW",
            "RRW",
        ]
        .iter()
        .enumerate()
        {
            close(
                &format!("{name}: {event} {label}"),
                got[k],
                v[k + 1],
                rel,
                None,
            );
        }
    }
}

#[test]
fn scram_cases_match_the_values_scram_asserts() {
    let e = expected();
    for case in e["cases"].as_array().expect("cases") {
        let name = case["name"].as_str().expect("name");
        let mut a = load(case, Options::default());
        check_probability(case, &a, name);
        check_products(case, &mut a, name);
        check_importance(case, &mut a, name);
    }
}

#[test]
fn single_exponential_unavailability_over_the_mission() {
    let e = expected();
    let c = &e["curve"];
    let a = load(c, Options::default());
    let times: Vec<f64> = c["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let want: Vec<f64> = c["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let rel = c["rel"].as_f64();
    for ((t, q), w) in a.unavailability(&times).into_iter().zip(want) {
        if w == 0.0 {
            assert_eq!(q, 0.0);
        } else {
            close(&format!("Q({t})"), q, w, rel, None);
        }
    }
    // And the closed form 1 − e^(−λt), λ = 1e-5, to machine precision.
    let q = a.probability_at(120.0);
    assert!((q - (-(-1e-5f64 * 120.0).exp_m1())).abs() < 1e-18);
    // MTTF of one exponential event is 1/λ.
    let mttf = a.mttf().unwrap();
    assert!((mttf - 1e5).abs() < 1e-6 * 1e5, "MTTF {mttf}");
}
