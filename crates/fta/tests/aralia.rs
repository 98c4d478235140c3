//! The Aralia benchmark trees (Open-PSA MEF, every basic event p = 0.01; openpra-org
//! aralia-fault-tree-dataset, CC BY-SA 4.0, read from ../shared/data/fta/aralia/, never
//! copied here): the exact top-event probability and the number of minimal cut sets, counted
//! on the ZBDD without enumeration, against tests/expected/aralia.json (the published README
//! values, and CUDD's where those disagree; see its `why` fields and docs/fta.md).
//!
//! The trees that take more than about a second in a release build are `#[ignore]`d here
//! (`slow` in the JSON); run them with
//! `cargo test --release -p ftarm-fta --test aralia -- --ignored`.

use ftarm_fta::{Analysis, Budget, Options};
use serde_json::Value;
use std::path::Path;

const DATA: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/data/fta/aralia"
);

fn expected() -> Vec<Value> {
    let v: Value = serde_json::from_str(include_str!("expected/aralia.json")).expect("JSON");
    v["trees"].as_array().expect("trees").clone()
}

fn check(t: &Value) {
    let name = t["tree"].as_str().expect("tree");
    let path = Path::new(DATA).join(format!("{name}.xml"));
    let tree = ftarm_fta::load_path(&path, &Budget::default()).expect("loads");
    let a = Analysis::new(tree, Options::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let p = a.probability();
    let want = t["p_expected"].as_f64().expect("p_expected");
    // The README gives 6 significant digits.
    assert!(
        ((p - want) / want).abs() < 1e-5,
        "{name}: P(top) = {p:e}, expected {want:e}"
    );
    let count = a.minimal_cut_sets().expect("cut sets").count();
    let want = t["mcs_expected"].as_u64().expect("mcs_expected") as u128;
    assert_eq!(count, want, "{name}: number of minimal cut sets");
}

fn run(slow: bool) {
    let mut checked = 0;
    for t in expected() {
        if !t["not_reached"].is_null() || t["slow"].as_bool().unwrap_or(false) != slow {
            continue;
        }
        check(&t);
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn quick_aralia_trees_match() {
    run(false);
}

#[test]
#[ignore = "slow in a debug build: run with --release -- --ignored"]
fn slow_aralia_trees_match() {
    run(true);
}

#[test]
fn das9701_is_refused_by_the_node_budget_not_by_memory() {
    // Not reached (see the JSON): with a small budget the refusal is immediate and clean.
    let path = Path::new(DATA).join("das9701.xml");
    let tree = ftarm_fta::load_path(&path, &Budget::default()).expect("loads");
    let o = Options {
        budget: Budget {
            max_bdd_nodes: 200_000,
            ..Budget::default()
        },
        ..Options::default()
    };
    let e = Analysis::new(tree, o).unwrap_err();
    assert!(
        e.to_string().starts_with("budget exceeded: BDD nodes"),
        "{e}"
    );
}
