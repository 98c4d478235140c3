//! The BDD engine against brute force on random small trees (every assignment of up to 7
//! events): exact probability, minimal cut sets as the minimal true points, prime
//! implicants as the prime cubes, Birnbaum importance as P(top | x) − P(top | ¬x), and the
//! bounds of the approximations on coherent trees. Plus closed forms of the MTTF and the
//! Monte Carlo statistics.

use ftarm_fta::build::Heuristic;
use ftarm_fta::{Analysis, Options};
use proptest::prelude::*;
use std::collections::BTreeSet;

#[derive(Clone, Debug)]
struct G {
    op: &'static str,
    k: u32,
    args: Vec<usize>, // < n: event, else gate (index − n)
}

fn eval(gates: &[G], n: usize, g: usize, x: u32) -> bool {
    let v: Vec<bool> = gates[g]
        .args
        .iter()
        .map(|&a| {
            if a < n {
                x >> a & 1 == 1
            } else {
                eval(gates, n, a - n, x)
            }
        })
        .collect();
    let ones = v.iter().filter(|b| **b).count() as u32;
    match gates[g].op {
        "and" => v.iter().all(|b| *b),
        "or" => v.iter().any(|b| *b),
        "not" => !v[0],
        "xor" => ones % 2 == 1,
        "nand" => !v.iter().all(|b| *b),
        "nor" => !v.iter().any(|b| *b),
        "imply" => !v[0] || v[1],
        "iff" => v[0] == v[1],
        "atleast" => ones >= gates[g].k,
        _ => unreachable!(),
    }
}

fn json(gates: &[G], n: usize, p: &[f64]) -> String {
    let name = |a: usize| {
        if a < n {
            format!("\"e{a}\"")
        } else {
            format!("\"g{}\"", a - n)
        }
    };
    let gs: Vec<String> = gates
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let args: Vec<String> = g.args.iter().map(|&a| name(a)).collect();
            format!(
                r#"{{"name": "g{i}", "op": "{}", "k": {}, "args": [{}]}}"#,
                g.op,
                g.k,
                args.join(", ")
            )
        })
        .collect();
    let es: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"name": "e{i}", "probability": {}}}"#, p[i]))
        .collect();
    format!(
        r#"{{"gates": [{}], "basic_events": [{}]}}"#,
        gs.join(", "),
        es.join(", ")
    )
}

/// Random gates; gate i may use events and gates j > i, so gate 0 is the top (and every
/// other gate is reachable through the last argument chain).
fn trees(coherent: bool) -> impl Strategy<Value = (usize, Vec<G>, Vec<f64>)> {
    (3usize..=7, 1usize..=5).prop_flat_map(move |(n, m)| {
        let ops: Vec<&'static str> = if coherent {
            vec!["and", "or", "atleast"]
        } else {
            vec![
                "and", "or", "atleast", "not", "xor", "nand", "nor", "imply", "iff",
            ]
        };
        let gate = |i: usize, m: usize, n: usize, ops: Vec<&'static str>| {
            let pool = n + m; // events and gates
            (
                prop::sample::select(ops),
                prop::collection::vec(0..pool, 1..=4),
                1u32..=3,
            )
                .prop_map(move |(op, raw, k)| {
                    // Only later gates (no cycle); the next gate always, to reach it.
                    let mut args: Vec<usize> = raw
                        .into_iter()
                        .map(|a| if a < n || a > n + i { a } else { a % n })
                        .collect();
                    if i + 1 < m {
                        args.push(n + i + 1);
                    }
                    let arity = match op {
                        "not" => 1,
                        "imply" | "iff" => 2,
                        _ => args.len(),
                    };
                    while args.len() < arity {
                        args.push(0);
                    }
                    args.truncate(arity);
                    let k = k.min(args.len() as u32);
                    G { op, k, args }
                })
        };
        let gs: Vec<_> = (0..m).map(|i| gate(i, m, n, ops.clone())).collect();
        (Just(n), gs, prop::collection::vec(0.01f64..0.99, n))
    })
}

fn weight(x: u32, p: &[f64]) -> f64 {
    (0..p.len())
        .map(|i| if x >> i & 1 == 1 { p[i] } else { 1.0 - p[i] })
        .product()
}

fn analysis(n: usize, gates: &[G], p: &[f64]) -> Analysis {
    let t = ftarm_fta::load_json_str("random", &json(gates, n, p)).expect("valid tree");
    let o = Options {
        top: Some("g0".into()),
        ..Options::default()
    };
    Analysis::new(t, o).expect("small BDD")
}

/// Minimal true points as sets of event indices.
fn brute_mcs(gates: &[G], n: usize) -> BTreeSet<BTreeSet<usize>> {
    let truth: Vec<u32> = (0..1u32 << n).filter(|&x| eval(gates, n, 0, x)).collect();
    truth
        .iter()
        .filter(|&&x| !truth.iter().any(|&y| y != x && y & x == y))
        .map(|&x| (0..n).filter(|i| x >> i & 1 == 1).collect())
        .collect()
}

/// Prime implicants as sets of (event, negated), from all 3ⁿ cubes.
fn brute_pi(gates: &[G], n: usize) -> BTreeSet<BTreeSet<(usize, bool)>> {
    let implies = |cube: &[Option<bool>]| {
        (0..1u32 << n).all(|x| {
            let fits = (0..n).all(|i| cube[i].is_none_or(|v| (x >> i & 1 == 1) == v));
            !fits || eval(gates, n, 0, x)
        })
    };
    let mut out = BTreeSet::new();
    for code in 0..3usize.pow(n as u32) {
        let cube: Vec<Option<bool>> = (0..n)
            .map(|i| match code / 3usize.pow(i as u32) % 3 {
                0 => None,
                1 => Some(true),
                _ => Some(false),
            })
            .collect();
        if !implies(&cube) {
            continue;
        }
        let prime = (0..n).filter(|&i| cube[i].is_some()).all(|i| {
            let mut c = cube.clone();
            c[i] = None;
            !implies(&c)
        });
        if prime {
            out.insert((0..n).filter_map(|i| cube[i].map(|v| (i, !v))).collect());
        }
    }
    out
}

/// The index i of event `ei`.
fn index(name: &str) -> usize {
    name[1..].parse().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn probability_products_and_birnbaum_match_brute_force((n, gates, p) in trees(false)) {
        let mut a = analysis(n, &gates, &p);
        let exact: f64 = (0..1u32 << n).filter(|&x| eval(&gates, n, 0, x)).map(|x| weight(x, &p)).sum();
        prop_assert!((a.probability() - exact).abs() < 1e-12, "P {} vs {}", a.probability(), exact);
        // The other variable order gives the same function.
        let t = ftarm_fta::load_json_str("random", &json(&gates, n, &p)).unwrap();
        let o = Options { top: Some("g0".into()), order: Heuristic::EventsFirst, ..Options::default() };
        let b = Analysis::new(t, o).unwrap();
        prop_assert!((b.probability() - exact).abs() < 1e-12);
        prop_assert_eq!(b.minimal_cut_sets().unwrap().count(), brute_mcs(&gates, n).len() as u128);

        let mcs = a.minimal_cut_sets().unwrap();
        let got: BTreeSet<BTreeSet<usize>> = mcs.enumerate(10_000).unwrap().iter()
            .map(|s| s.iter().map(|l| index(a.event_name(l.event))).collect()).collect();
        prop_assert_eq!(&got, &brute_mcs(&gates, n));
        prop_assert_eq!(mcs.count(), got.len() as u128);

        let pi = a.prime_implicants().unwrap();
        let got: BTreeSet<BTreeSet<(usize, bool)>> = pi.enumerate(10_000).unwrap().iter()
            .map(|s| s.iter().map(|l| (index(a.event_name(l.event)), l.negated)).collect()).collect();
        prop_assert_eq!(got, brute_pi(&gates, n));

        for imp in a.importance(None) {
            let e = index(&imp.event);
            let cond = |v: bool| -> f64 {
                let mut q = p.clone();
                q[e] = if v { 1.0 } else { 0.0 };
                (0..1u32 << n).filter(|&x| eval(&gates, n, 0, x)).map(|x| weight(x, &q)).sum()
            };
            prop_assert!((imp.birnbaum - (cond(true) - cond(false))).abs() < 1e-12);
        }
    }

    #[test]
    fn approximations_bound_a_coherent_tree((n, gates, p) in trees(true)) {
        let a = analysis(n, &gates, &p);
        let mcs = a.minimal_cut_sets().unwrap();
        let exact = a.probability();
        let mcub = a.mcub(&mcs).unwrap();
        let rare = a.rare_event(&mcs);
        prop_assert!(exact <= mcub + 1e-12 && mcub <= rare + 1e-12, "{exact} {mcub} {rare}");
        // FV over the cut sets lies in [0, 1]; Birnbaum of a coherent tree is ≥ 0.
        for i in a.importance(Some(&mcs)) {
            let fv = i.fussell_vesely.unwrap();
            prop_assert!((-1e-12..=1.0 + 1e-12).contains(&fv));
            prop_assert!(i.birnbaum >= -1e-12);
        }
    }
}

fn exp_tree(op: &str, k: u32, n: usize, lambda: f64) -> Analysis {
    let args: Vec<String> = (0..n).map(|i| format!("\"e{i}\"")).collect();
    let events: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"name": "e{i}", "lambda": {lambda}}}"#))
        .collect();
    let j = format!(
        r#"{{"gates": [{{"name": "top", "op": "{op}", "k": {k}, "args": [{}]}}], "basic_events": [{}]}}"#,
        args.join(", "),
        events.join(", ")
    );
    Analysis::new(
        ftarm_fta::load_json_str("exp", &j).unwrap(),
        Options::default(),
    )
    .unwrap()
}

#[test]
fn mttf_matches_closed_forms() {
    let l = 2e-4;
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    // Series of 3: 1/(3λ). Parallel of 2: 3/(2λ). 2-of-3 (TMR): 5/(6λ) (Barlow & Proschan).
    let series = exp_tree("or", 0, 3, l).mttf().unwrap();
    assert!(rel(series, 1.0 / (3.0 * l)) < 1e-9, "{series}");
    let parallel = exp_tree("and", 0, 2, l).mttf().unwrap();
    assert!(rel(parallel, 1.5 / l) < 1e-9, "{parallel}");
    let tmr = exp_tree("atleast", 2, 3, l).mttf().unwrap();
    assert!(rel(tmr, 5.0 / (6.0 * l)) < 1e-9, "{tmr}");
}

#[test]
fn mttf_of_constant_probabilities_is_refused() {
    let j = r#"{"gates": [{"name": "top", "op": "or", "args": ["a"]}], "basic_events": [{"name": "a", "probability": 0.1}]}"#;
    let a = Analysis::new(
        ftarm_fta::load_json_str("c", j).unwrap(),
        Options::default(),
    )
    .unwrap();
    assert_eq!(
        a.mttf().unwrap_err().to_string(),
        "MTTF needs every basic event to be exponential(λ > 0, t); `a` is not"
    );
}

#[test]
fn monte_carlo_is_seeded_and_centred() {
    // Two-train with a lognormal (EF 3) on each event: E[p] = the point value, so E[P(top)]
    // is the point P(top) for this multilinear function of independent events.
    let j = r#"{"gates": [
        {"name": "top", "op": "and", "args": ["t1", "t2"]},
        {"name": "t1", "op": "or", "args": ["v1", "p1"]},
        {"name": "t2", "op": "or", "args": ["v2", "p2"]}],
      "basic_events": [
        {"name": "v1", "probability": 0.04, "error_factor": 3},
        {"name": "p1", "probability": 0.06, "error_factor": 3},
        {"name": "v2", "probability": 0.05, "error_factor": 3},
        {"name": "p2", "probability": 0.07, "error_factor": 3}]}"#;
    let a = Analysis::new(
        ftarm_fta::load_json_str("mc", j).unwrap(),
        Options::default(),
    )
    .unwrap();
    let u = a.monte_carlo(20_000, 7).unwrap();
    assert_eq!(
        u,
        a.monte_carlo(20_000, 7).unwrap(),
        "same seed, same result"
    );
    let se = u.sigma / (u.trials as f64).sqrt();
    assert!(
        (u.mean - a.probability()).abs() < 4.0 * se,
        "{} vs {}",
        u.mean,
        a.probability()
    );
    assert!(u.quantiles[0].1 < u.quantiles[2].1 && u.quantiles[2].1 < u.quantiles[4].1);
    // The median of P(top) lies below its mean (lognormal skew).
    assert!(u.quantiles[2].1 < u.mean);
}

#[test]
fn duplex_with_imperfect_coverage_matches_dugan_trivedi() {
    // R = e^(−2λt) + 2c·e^(−λt)(1 − e^(−λt)); MTTF = 1/(2λ) + c/λ.
    let l = 1e-3;
    let a = exp_tree("and", 0, 2, l);
    for c in [0.0, 0.5, 0.9, 0.99, 1.0] {
        for t in [0.0, 10.0, 500.0, 3000.0] {
            let p: f64 = (-l * t).exp();
            let r = p * p + 2.0 * c * p * (1.0 - p);
            let q = a.probability_with_coverage(&[c, c], t).unwrap();
            assert!(
                ((1.0 - q) - r).abs() < 1e-14,
                "c {c} t {t}: {} vs {r}",
                1.0 - q
            );
        }
        let m = a.mttf_with_coverage(&[c, c]).unwrap();
        let want = 1.0 / (2.0 * l) + c / l;
        assert!(
            ((m - want) / want).abs() < 1e-9,
            "c {c}: MTTF {m} vs {want}"
        );
    }
    // Perfect coverage is the plain tree.
    let q = a.probability_with_coverage(&[1.0, 1.0], 700.0).unwrap();
    assert!((q - a.probability_at(700.0)).abs() < 1e-15);
    assert!(a.probability_with_coverage(&[1.2, 1.0], 1.0).is_err());
}

#[test]
fn tmr_with_coverage_matches_the_binomial_form() {
    // 2-of-3 with per-failure coverage c: R = p³ + 3c·p²q (one covered failure tolerated).
    let l = 2e-4;
    let a = exp_tree("atleast", 2, 3, l);
    let c = 0.95;
    for t in [100.0, 2000.0, 8000.0] {
        let p: f64 = (-l * t).exp();
        let r = p.powi(3) + 3.0 * c * p * p * (1.0 - p);
        let q = a.probability_with_coverage(&[c; 3], t).unwrap();
        assert!(((1.0 - q) - r).abs() < 1e-14);
    }
}

// The BDD manager itself: canonicity (equal functions are equal indices) through the unique
// table's growth and through a garbage collection, against truth tables.

use ftarm_fta::bdd::{Bdd, ONE, ZERO};

const VARS: u32 = 10;
/// A truth table over VARS variables: bit x of the 2^VARS is f(x).
type Table = [u64; 1 << (VARS - 6)];

fn var_table(v: u32) -> Table {
    std::array::from_fn(|w| {
        (0..64)
            .filter(|b| ((w * 64 + b) >> v) & 1 == 1)
            .fold(0, |t, b| t | 1 << b)
    })
}

/// The truth table of BDD node `f`, walking it once per assignment.
fn bdd_table(bdd: &Bdd, f: u32) -> Table {
    let mut t: Table = [0; 1 << (VARS - 6)];
    for x in 0..1usize << VARS {
        let mut n = f;
        while n > ONE {
            let nd = bdd.t.node(n);
            n = if (x >> nd.var) & 1 == 1 { nd.hi } else { nd.lo };
        }
        if n == ONE {
            t[x / 64] |= 1 << (x % 64);
        }
    }
    t
}

/// Applies op `k` (and, or, xor, not) to pool entries `i`, `j`: the node and its table.
fn apply_op(bdd: &mut Bdd, pool: &[(u32, Table)], k: u8, i: usize, j: usize) -> (u32, Table) {
    let ((f, a), (g, b)) = (pool[i % pool.len()], pool[j % pool.len()]);
    let both = |op: fn(u64, u64) -> u64| -> Table { std::array::from_fn(|w| op(a[w], b[w])) };
    match k % 4 {
        0 => (bdd.and(f, g).unwrap(), both(|x, y| x & y)),
        1 => (bdd.or(f, g).unwrap(), both(|x, y| x | y)),
        2 => (bdd.xor(f, g).unwrap(), both(|x, y| x ^ y)),
        _ => (bdd.not(f).unwrap(), std::array::from_fn(|w| !a[w])),
    }
}

/// Every pool entry's node computes its table, and no two distinct nodes share a table.
fn check_canonical(bdd: &Bdd, pool: &[(u32, Table)]) -> Result<(), TestCaseError> {
    let mut seen = std::collections::HashMap::new();
    for (f, t) in pool {
        prop_assert_eq!(&bdd_table(bdd, *f), t);
        prop_assert_eq!(
            *seen.entry(*t).or_insert(*f),
            *f,
            "two nodes for one function"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random and/or/xor/not sequences over 10 variables, a collection keeping a random
    /// subset, and more operations after it: canonical and correct throughout.
    #[test]
    fn bdd_operations_stay_canonical_through_a_collection(
        ops in prop::collection::vec((0u8..4, 0usize..1000, 0usize..1000), 1..120),
        keep in prop::collection::vec(any::<bool>(), 140),
        more in prop::collection::vec((0u8..4, 0usize..1000, 0usize..1000), 1..60),
    ) {
        let mut bdd = Bdd::new(1 << 20);
        let mut pool: Vec<(u32, Table)> = vec![(ZERO, [0; 16]), (ONE, [!0; 16])];
        for v in 0..VARS {
            pool.push((bdd.var(v).unwrap(), var_table(v)));
        }
        for &(k, i, j) in &ops {
            let r = apply_op(&mut bdd, &pool, k, i, j);
            pool.push(r);
        }
        check_canonical(&bdd, &pool)?;
        let mut pool: Vec<(u32, Table)> = pool.into_iter().zip(&keep).filter(|(_, k)| **k).map(|(p, _)| p).collect();
        let mut roots: Vec<u32> = pool.iter().map(|p| p.0).collect();
        bdd.t.collect(&mut roots);
        pool.iter_mut().zip(&roots).for_each(|(p, r)| p.0 = *r);
        check_canonical(&bdd, &pool)?;
        for v in 0..VARS {
            pool.push((bdd.var(v).unwrap(), var_table(v)));
        }
        for &(k, i, j) in &more {
            let r = apply_op(&mut bdd, &pool, k, i, j);
            pool.push(r);
        }
        check_canonical(&bdd, &pool)?;
    }
}

/// The unique table grows and is rebuilt by a collection without losing a node: 5 000
/// levels of two chained nodes each, and one level of 4 950 nodes (every pair of 100
/// variables under variable 0), re-made, are found at their indices before and after.
#[test]
fn unique_table_keeps_every_node_through_growth_and_collection() {
    let mut bdd = Bdd::new(1 << 20);
    let build = |bdd: &mut Bdd| -> Vec<u32> {
        let (mut f, mut g) = (ONE, ZERO);
        let mut made = Vec::new();
        for v in (1..5_000).rev() {
            f = bdd.mk(v, ZERO, f).unwrap(); // x_v ∧ … (an AND chain)
            g = bdd.mk(v, g, ONE).unwrap(); // x_v ∨ … (an OR chain)
            made.extend([f, g]);
        }
        let xs: Vec<u32> = (1..=100).map(|v| bdd.var(v).unwrap()).collect();
        for (i, &a) in xs.iter().enumerate() {
            for &b in &xs[i + 1..] {
                made.push(bdd.mk(0, a, b).unwrap()); // x_0 ? b : a
            }
        }
        made
    };
    let first = build(&mut bdd);
    // The two chains share their last node, x_4999, their only one-variable node: x_1 … x_100
    // are new.
    let nodes = 2 + (2 * 4_999 - 1) + 100 + 4_950;
    assert_eq!(bdd.t.len(), nodes, "every node made once");
    assert_eq!(
        build(&mut bdd),
        first,
        "re-made nodes are found, not copied"
    );
    let mut roots = first.clone();
    bdd.t.collect(&mut roots);
    assert_eq!(bdd.t.len(), nodes, "every node is live");
    assert_eq!(
        roots, first,
        "a collection that frees nothing moves nothing"
    );
    assert_eq!(build(&mut bdd), first, "found again after the rebuild");
    assert_eq!(bdd.t.len(), nodes);
}
