//! Benchmarks of issue 25 on the Aralia trees (../shared/data/fta/aralia/, CC BY-SA 4.0):
//!
//! - `aralia_exact_p/all_but_nus9601`: load, BDD and exact P(top) of the 42 trees other than
//!   nus9601, in one iteration (target ≤ 60 s on one core);
//! - `das9701/exact_p`: the same for das9701 alone (992 negated events, the largest BDD);
//! - `baobab1/mcs_enumerate`: the 46 188 minimal cut sets of SCRAM's Baobab1 listed one by
//!   one from the BDD (target ≤ 1 s);
//! - `cea9601/mcs_count`: cea9601's cut sets counted on the ZBDD, no enumeration.
//!
//! ```text
//! cargo bench -p ftarm-fta --bench fta
//! ```

use criterion::{Criterion, criterion_group, criterion_main};
use ftarm_fta::build::Heuristic;
use ftarm_fta::{Analysis, Budget, Options};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/fta");

fn aralia(name: &str) -> PathBuf {
    Path::new(DATA).join("aralia").join(format!("{name}.xml"))
}

fn analyse(paths: &[&Path]) -> Analysis {
    let tree = ftarm_fta::load_mef_files(paths, &Budget::default()).expect("tree loads");
    // das9701 is built under SCRAM's topological order (docs/fta.md), the others under the
    // default depth-first order.
    let das9701 = paths.iter().any(|p| p.ends_with("das9701.xml"));
    let options = Options {
        order: if das9701 {
            Heuristic::Topological
        } else {
            Heuristic::default()
        },
        ..Options::default()
    };
    Analysis::new(tree, options).expect("BDD within budget")
}

fn all_reached() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(Path::new(DATA).join("aralia"))
        .expect("../shared/data/fta/aralia exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .filter(|p| p.file_stem().is_some_and(|s| s != "nus9601"))
        .collect();
    v.sort();
    v
}

fn exact_probability(c: &mut Criterion) {
    let trees = all_reached();
    let mut g = c.benchmark_group("aralia_exact_p");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("all_but_nus9601", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for t in &trees {
                sum += analyse(&[t.as_path()]).probability();
            }
            black_box(sum)
        })
    });
    g.finish();
}

fn das9701_probability(c: &mut Criterion) {
    let path = aralia("das9701");
    let mut g = c.benchmark_group("das9701");
    g.sample_size(10);
    g.bench_function("exact_p", |b| {
        b.iter(|| black_box(analyse(&[path.as_path()]).probability()))
    });
    g.finish();
}

fn baobab1_enumerate(c: &mut Criterion) {
    let dir = Path::new(DATA).join("scram/baobab");
    let files = [
        dir.join("baobab1.xml"),
        dir.join("baobab1-basic-events.xml"),
    ];
    let paths: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let mut g = c.benchmark_group("baobab1");
    g.sample_size(10);
    g.bench_function("mcs_enumerate", |b| {
        b.iter(|| {
            let a = analyse(&paths);
            let mcs = a.minimal_cut_sets().expect("cut sets");
            let sets = mcs.enumerate(1_000_000).expect("listed");
            assert_eq!(sets.len(), 46_188);
            black_box(sets.len())
        })
    });
    g.finish();
}

fn cea9601_count(c: &mut Criterion) {
    let path = aralia("cea9601");
    let mut g = c.benchmark_group("cea9601");
    g.sample_size(10);
    g.bench_function("mcs_count", |b| {
        b.iter(|| {
            let a = analyse(&[path.as_path()]);
            black_box(a.minimal_cut_sets().expect("cut sets").count())
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    baobab1_enumerate,
    cea9601_count,
    das9701_probability,
    exact_probability
);
criterion_main!(benches);
