//! The Aralia benchmark trees (Open-PSA MEF, every basic event p = 0.01; openpra-org
//! aralia-fault-tree-dataset, CC BY-SA 4.0, read from ../shared/data/fta/aralia/, never
//! copied here): the exact top-event probability and the number of minimal cut sets, counted
//! on the ZBDD without enumeration, against tests/expected/aralia.json (the published README
//! values, and CUDD's where those disagree; see its `why` fields and docs/fta.md).
//!
//! Every tree whose count is reached has a test of its own, so `cargo test` runs them on all
//! cores, none ignored. The crate is built at opt-level 3 in the dev profile
//! (`[profile.dev.package.ftarm-fta]` in the root Cargo.toml), which keeps the 41 trees within
//! the CI budget (docs/fta.md, "The Aralia trees in CI"). das9701, the one non-coherent tree with
//! hundreds of negations, is also checked against a Monte Carlo simulation of its gates.

mod common;

use common::simulate;
use ftarm_fta::build::Heuristic;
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

/// The options of a tree's analysis: the default, or the variable order its `order` names.
fn options(t: &Value) -> Options {
    let order = match t["order"].as_str() {
        Some("topological") => Heuristic::Topological,
        _ => Heuristic::default(),
    };
    Options {
        order,
        ..Options::default()
    }
}

fn check(name: &str) {
    let all = expected();
    let t = all
        .iter()
        .find(|t| t["tree"] == name)
        .unwrap_or_else(|| panic!("{name} not in expected/aralia.json"));
    assert!(t["not_reached"].is_null(), "{name} is marked not reached");
    let path = Path::new(DATA).join(format!("{name}.xml"));
    let tree = ftarm_fta::load_path(&path, &Budget::default()).expect("loads");
    let a = Analysis::new(tree, options(t)).unwrap_or_else(|e| panic!("{name}: {e}"));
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

macro_rules! trees {
    ($($name:ident),* $(,)?) => {
        $(
            #[test]
            fn $name() {
                check(stringify!($name));
            }
        )*
        const TESTED: &[&str] = &[$(stringify!($name)),*];
    };
}

trees!(
    baobab1, baobab2, baobab3, cea9601, chinese, das9201, das9202, das9203, das9204, das9205,
    das9206, das9207, das9208, das9209, das9601, das9701, edf9201, edf9202, edf9203, edf9204,
    edf9205, edf9206, edfpa14b, edfpa14o, edfpa14p, edfpa14q, edfpa14r, edfpa15b, edfpa15o,
    edfpa15p, edfpa15q, edfpa15r, elf9601, ftr10, isp9601, isp9602, isp9603, isp9604, isp9605,
    isp9606, isp9607, jbd9601,
);

#[test]
fn every_reached_tree_has_a_test() {
    let reached: Vec<String> = expected()
        .iter()
        .filter(|t| t["not_reached"].is_null() && t["p_expected"].is_number())
        .map(|t| t["tree"].as_str().expect("tree").to_string())
        .collect();
    assert_eq!(
        reached, TESTED,
        "one test per reached tree, in the JSON's order"
    );
}

/// das9701 (992 negated events under 2 226 gates): its published P(top), which the tree's own
/// test checks ftarm's BDD against, against an estimate that uses no BDD at all, a seeded Monte
/// Carlo simulation of its gate graph (`common/simulate.rs`): 2²² trials, so
/// σ = √(P(1 − P)/n) ≈ 1.3·10⁻⁴, and the published value must lie within 4σ of the estimate.
/// (The BDD is built once, in the tree's test: the CI's time.)
#[test]
fn das9701_agrees_with_a_simulation_of_its_gates() {
    let path = Path::new(DATA).join("das9701.xml");
    let tree = ftarm_fta::load_path(&path, &Budget::default()).expect("loads");
    let top = tree.top_gate(None).expect("top");
    let trials = 1u64 << 22;
    let hits = simulate::simulate(&tree, top, 8760.0, (trials / 64) as usize, 9701);
    let published = expected()
        .into_iter()
        .find(|t| t["tree"] == "das9701")
        .and_then(|t| t["p_expected"].as_f64())
        .expect("das9701's published P(top)");
    let estimate = hits as f64 / trials as f64;
    let sigma = (estimate * (1.0 - estimate) / trials as f64).sqrt();
    assert!(
        (published - estimate).abs() < 4.0 * sigma,
        "published P(top) = {published}, simulated {estimate} ± {sigma}"
    );
}
