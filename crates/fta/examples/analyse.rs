//! Analyses fault trees given as MEF or JSON files: exact probability, BDD size, minimal cut
//! set count and distribution by order, the approximations, and the five most important
//! events.
//!
//! ```text
//! cargo run --release -p ftarm-fta --example analyse -- ../shared/data/fta/aralia/chinese.xml
//! ```
//!
//! With no argument it analyses the two-train system of SCRAM's tests, built in code.

use ftarm_fta::{Analysis, Budget, Options};
use std::path::Path;
use std::time::Instant;

const TWO_TRAIN: &str = r#"{
  "name": "two-train",
  "gates": [
    {"name": "top", "op": "and", "args": ["train1", "train2"]},
    {"name": "train1", "op": "or", "args": ["valve1", "pump1"]},
    {"name": "train2", "op": "or", "args": ["valve2", "pump2"]}
  ],
  "basic_events": [
    {"name": "valve1", "probability": 0.4}, {"name": "pump1", "probability": 0.6},
    {"name": "valve2", "probability": 0.5}, {"name": "pump2", "probability": 0.7}
  ]
}"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        let tree = ftarm_fta::load_json_str("two-train", TWO_TRAIN)?;
        report("two-train (built in)", tree)?;
    }
    for f in &files {
        let tree = ftarm_fta::load_path(Path::new(f), &Budget::default())?;
        report(f, tree)?;
    }
    Ok(())
}

fn report(label: &str, tree: ftarm_fta::FaultTree) -> Result<(), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let mut options = Options::default();
    options.order = match std::env::var("FTA_ORDER").as_deref() {
        Ok("events-first") => ftarm_fta::build::Heuristic::EventsFirst,
        Ok("depth-first") => ftarm_fta::build::Heuristic::DepthFirst,
        Ok("topological") => ftarm_fta::build::Heuristic::Topological,
        _ => options.order,
    };
    let analysis = Analysis::new(tree, options)?;
    let p = analysis.probability();
    let t_bdd = start.elapsed();
    if std::env::var("FTA_P_ONLY").is_ok() {
        println!(
            "{label}: top {} P = {p:.9e} (BDD {} nodes, peak {} held, {:.3} s)",
            analysis.top_name(),
            analysis.bdd_size(),
            analysis.bdd_nodes_allocated(),
            t_bdd.as_secs_f64()
        );
        return Ok(());
    }
    let mcs = analysis.minimal_cut_sets()?;
    let count = mcs.count();
    let t_mcs = start.elapsed();
    println!(
        "{label}: top {} P = {p:.6e} (BDD {} nodes, peak {} held, {:.3} s); {count} minimal cut sets \
         (ZBDD {} nodes, {:.3} s); rare event {:.6e}",
        analysis.top_name(),
        analysis.bdd_size(),
        analysis.bdd_nodes_allocated(),
        t_bdd.as_secs_f64(),
        mcs.zbdd_size(),
        (t_mcs - t_bdd).as_secs_f64(),
        analysis.rare_event(&mcs),
    );
    if count <= 10_000_000 {
        println!("  by order: {:?}", mcs.distribution());
    }
    let mut imp = analysis.importance(Some(&mcs));
    imp.sort_by(|a, b| b.birnbaum.total_cmp(&a.birnbaum));
    for i in imp.iter().take(5) {
        println!(
            "  {:>12}: Birnbaum {:.4e}  criticality {:.4e}  FV {:.4e}  RAW {:.4}  RRW {:.4}",
            i.event,
            i.birnbaum,
            i.criticality,
            i.fussell_vesely.unwrap_or(f64::NAN),
            i.raw,
            i.rrw
        );
    }
    Ok(())
}
