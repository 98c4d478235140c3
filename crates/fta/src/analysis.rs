//! The analyses of one top event: exact probability, products, importance, time and
//! uncertainty, all on the top event's BDD.

use crate::FtaError;
use crate::bdd::{Bdd, Compiled, Zdd};
use crate::build::{self, Order};
use crate::model::{Arg, Eval, FaultTree, Formula, Op};
use crate::products::{self, Products};
use rand::SeedableRng;

/// Resource limits, checked before the memory is taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Largest input file read [bytes].
    pub max_input_bytes: u64,
    /// Most BDD nodes held (about 50 bytes each with the unique table and the cache).
    pub max_bdd_nodes: usize,
    /// Most ZBDD nodes held for the products (about 50 bytes each).
    pub max_zbdd_nodes: usize,
    /// Most products listed one by one (enumeration, MCUB).
    pub max_products: usize,
    /// Most basic events under the top (the BDD operations recurse once per level, so this
    /// also bounds their stack depth).
    pub max_events: usize,
}

impl Default for Budget {
    /// 256 MiB of input, 2·10⁷ BDD and ZBDD nodes (about 1 GB each), 10⁷ listed products,
    /// 10⁴ basic events.
    fn default() -> Self {
        Budget {
            max_input_bytes: 256 << 20,
            max_bdd_nodes: 20_000_000,
            max_zbdd_nodes: 20_000_000,
            max_products: 10_000_000,
            max_events: 10_000,
        }
    }
}

/// What to analyse.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The top gate's name; default: the one gate no other gate uses.
    pub top: Option<String>,
    /// The mission time t at which probabilities are evaluated (default 8760, one year in
    /// hours, SCRAM's default).
    pub mission_time: f64,
    /// Resource limits.
    pub budget: Budget,
    /// The variable-order heuristic.
    pub order: build::Heuristic,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            top: None,
            mission_time: 8760.0,
            budget: Budget::default(),
            order: build::Heuristic::default(),
        }
    }
}

/// The importance factors of one basic event (definitions in [`Analysis::importance`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Importance {
    /// The basic event's name.
    pub event: String,
    /// Its probability p.
    pub probability: f64,
    /// Number of products holding it (when products were given).
    pub occurrence: Option<u128>,
    /// Birnbaum's I_B = P(top | x) − P(top | ¬x) = ∂P(top)/∂p.
    pub birnbaum: f64,
    /// Criticality I_C = p·I_B / P(top).
    pub criticality: f64,
    /// Fussell–Vesely FV = Σ_{C ∋ x} P(C) / Σ_C P(C), over the products (when given).
    pub fussell_vesely: Option<f64>,
    /// Diagnostic importance P(x | top) = p·P(top | x) / P(top): SCRAM's "DIF".
    pub diagnostic: f64,
    /// Risk achievement worth RAW = P(top | x) / P(top).
    pub raw: f64,
    /// Risk reduction worth RRW = P(top) / P(top | ¬x) (∞ when P(top | ¬x) = 0).
    pub rrw: f64,
}

/// Monte Carlo statistics of P(top).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Uncertainty {
    /// Number of trials.
    pub trials: usize,
    /// The seed of the ChaCha8 generator.
    pub seed: u64,
    /// Sample mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 denominator).
    pub sigma: f64,
    /// Quantiles (p, value) for p = 0.05, 0.25, 0.5, 0.75, 0.95 (linear interpolation
    /// between order statistics).
    pub quantiles: Vec<(f64, f64)>,
}

/// A fault tree's top event compiled to its BDD, with the analyses on it.
#[derive(Debug)]
pub struct Analysis {
    tree: FaultTree,
    top: usize,
    order: Order,
    bdd: Bdd,
    root: u32,
    compiled: Compiled,
    options: Options,
}

impl Analysis {
    /// Validates `tree` and builds the BDD of its top event. Refused with
    /// [`FtaError::Budget`] when the BDD would exceed `options.budget.max_bdd_nodes`.
    pub fn new(tree: FaultTree, options: Options) -> Result<Self, FtaError> {
        if !(options.mission_time >= 0.0 && options.mission_time.is_finite()) {
            return Err(FtaError::Unsupported(format!(
                "mission time {} must be finite and ≥ 0",
                options.mission_time
            )));
        }
        tree.validate(options.mission_time)?;
        let top = tree.top_gate(options.top.as_deref())?;
        let order = build::order(&tree, top, options.order);
        if order.event.len() > options.budget.max_events {
            return Err(FtaError::Budget {
                what: "basic events under the top",
                limit: options.budget.max_events as u64,
            });
        }
        let mut bdd = Bdd::new(options.budget.max_bdd_nodes);
        let root = build::build(&mut bdd, &tree, top, &order)?;
        let compiled = Compiled::new(&bdd, root);
        Ok(Analysis {
            tree,
            top,
            order,
            bdd,
            root,
            compiled,
            options,
        })
    }

    /// The tree.
    pub fn tree(&self) -> &FaultTree {
        &self.tree
    }

    /// The top gate's name.
    pub fn top_name(&self) -> &str {
        &self.tree.gates[self.top].name
    }

    /// The mission time of the analysis.
    pub fn mission_time(&self) -> f64 {
        self.options.mission_time
    }

    /// Decision nodes of the top event's BDD.
    pub fn bdd_size(&self) -> usize {
        self.compiled.size()
    }

    /// The most nodes the BDD manager held at once while building (intermediate results
    /// not yet garbage-collected included): what the node budget bounds.
    pub fn bdd_nodes_allocated(&self) -> usize {
        self.bdd.t.peak()
    }

    /// The basic events the top event depends on, in BDD order.
    pub fn events_in_order(&self) -> &[usize] {
        &self.order.event
    }

    fn level_probs(&self, p_event: &[f64]) -> Vec<f64> {
        self.order.event.iter().map(|&e| p_event[e]).collect()
    }

    /// The exact top-event probability at the mission time (Shannon decomposition on the
    /// BDD).
    pub fn probability(&self) -> f64 {
        self.probability_at(self.options.mission_time)
    }

    /// The exact top-event probability at time t: the unavailability Q(t) when the events
    /// are time-dependent.
    pub fn probability_at(&self, t: f64) -> f64 {
        let p = self.tree.probabilities(t);
        self.compiled.probability(&self.level_probs(&p))
    }

    /// The exact top-event probability for the given basic-event probabilities (indexed as
    /// [`FaultTree::basic_events`]).
    pub fn probability_with(&self, p_event: &[f64]) -> f64 {
        self.compiled.probability(&self.level_probs(p_event))
    }

    /// True when no negation reaches the top (the tree is coherent: its minimal cut sets
    /// are its prime implicants).
    pub fn is_coherent(&self) -> bool {
        // Each reachable gate once (post-order is iterative: a long gate chain cannot
        // overflow the stack); nested formulas are shallow (the XML parser bounds nesting).
        fn ops_ok(f: &Formula) -> bool {
            matches!(f.op, Op::And | Op::Or | Op::Atleast(_) | Op::Null)
                && f.args.iter().all(|a| match a {
                    Arg::Formula(s) => ops_ok(s),
                    _ => true,
                })
        }
        build::post_order(&self.tree, self.top)
            .iter()
            .all(|&g| ops_ok(&self.tree.gates[g].formula))
    }

    /// The minimal cut sets (Rauzy's minimal solutions of the BDD; for a non-coherent tree,
    /// those of its coherent approximation, see [`crate::products`]).
    pub fn minimal_cut_sets(&self) -> Result<Products, FtaError> {
        let mut zdd = Zdd::new(self.options.budget.max_zbdd_nodes);
        let root = products::minsol(&self.bdd, self.root, &mut zdd)?;
        Ok(self.products(zdd, root, false))
    }

    /// The prime implicants (literals of both polarities).
    pub fn prime_implicants(&mut self) -> Result<Products, FtaError> {
        let mut zdd = Zdd::new(self.options.budget.max_zbdd_nodes);
        let root = products::prime_implicants(&mut self.bdd, self.root, &mut zdd)?;
        Ok(self.products(zdd, root, true))
    }

    fn products(&self, zdd: Zdd, root: u32, prime_implicants: bool) -> Products {
        Products {
            zdd,
            root,
            event_of_level: self.order.event.clone(),
            prime_implicants,
        }
    }

    /// The names of a product's literals (`"¬x"` style is left to the caller).
    pub fn event_name(&self, event: usize) -> &str {
        &self.tree.basic_events[event].name
    }

    /// The rare-event approximation Σ_C P(C) at the mission time.
    pub fn rare_event(&self, products: &Products) -> f64 {
        products.rare_event(&self.tree.probabilities(self.options.mission_time))
    }

    /// The min-cut upper bound at the mission time (refused past the products budget).
    pub fn mcub(&self, products: &Products) -> Result<f64, FtaError> {
        let p = self.tree.probabilities(self.options.mission_time);
        products.mcub(&p, self.options.budget.max_products)
    }

    /// The importance factors of every basic event the top depends on, at the mission time,
    /// from the exact BDD probabilities. With p = P(x), P = P(top), I_B = ∂P/∂p (one
    /// gradient pass over the BDD), P(top | x) = P + (1 − p)·I_B and P(top | ¬x) = P − p·I_B:
    ///
    /// - Birnbaum I_B = P(top | x) − P(top | ¬x);
    /// - criticality I_C = p·I_B / P, which is also the exact "P − P(top | ¬x) over P" form
    ///   of Fussell–Vesely;
    /// - Fussell–Vesely FV = Σ_{C ∋ x} P(C) / Σ_C P(C) over the minimal cut sets (its usual,
    ///   cut-set definition, Vesely et al. NUREG-0492 / NUREG/CR-3385), given `products`;
    /// - diagnostic P(x | top) = p·P(top | x)/P, which SCRAM reports as "Fussell–Vesely
    ///   diagnosis importance factor" (DIF);
    /// - RAW = P(top | x)/P and RRW = P/P(top | ¬x).
    ///
    /// When P = 0 the ratios are reported as 0.
    pub fn importance(&self, products: Option<&Products>) -> Vec<Importance> {
        let p_event = self.tree.probabilities(self.options.mission_time);
        let p = self.level_probs(&p_event);
        let (top, grad) = self.compiled.gradient(&p);
        let per = products.map(|pr| (pr.per_event(&p_event), pr.rare_event(&p_event)));
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        self.order
            .event
            .iter()
            .enumerate()
            .map(|(v, &e)| {
                let (pv, ib) = (p[v], grad[v]);
                let p1 = top + (1.0 - pv) * ib;
                let p0 = (top - pv * ib).max(0.0);
                Importance {
                    event: self.tree.basic_events[e].name.clone(),
                    probability: pv,
                    occurrence: per.as_ref().map(|(pe, _)| pe[e].0),
                    birnbaum: ib,
                    criticality: ratio(pv * ib, top),
                    fussell_vesely: per.as_ref().map(|(pe, total)| ratio(pe[e].1, *total)),
                    diagnostic: ratio(pv * p1, top),
                    raw: ratio(p1, top),
                    rrw: if top == 0.0 {
                        0.0
                    } else if p0 > 0.0 {
                        top / p0
                    } else {
                        f64::INFINITY
                    },
                }
            })
            .collect()
    }

    /// Q(t) at each of `times`: the top event's unavailability over a mission.
    pub fn unavailability(&self, times: &[f64]) -> Vec<(f64, f64)> {
        times.iter().map(|&t| (t, self.probability_at(t))).collect()
    }

    /// The mean time to failure of the top event, MTTF = ∫₀^∞ (1 − Q(t)) dt, for a tree
    /// whose basic events are all non-repairable, `exponential(λ, t)` with constant λ > 0.
    /// The integral is taken by composite Simpson's rule on intervals that double in length
    /// from τ/64, τ = 1/Σλ, until 1 − Q(t) < 10⁻¹⁴; an unreliability that does not tend to 1
    /// (the top may never fail) is an error.
    pub fn mttf(&self) -> Result<f64, FtaError> {
        let tau = self.exponential_scale()?;
        self.integrate_reliability(tau, |t| 1.0 - self.probability_at(t))
    }

    /// τ = 1/Σλ when every event under the top is `exponential(λ > 0, t)`.
    fn exponential_scale(&self) -> Result<f64, FtaError> {
        let mut total_rate = 0.0;
        for &e in &self.order.event {
            let ev = &self.tree.basic_events[e];
            match ev.expr.exponential_rate(&self.tree.parameters) {
                Some(l) if l > 0.0 => total_rate += l,
                _ => {
                    return Err(FtaError::Unsupported(format!(
                        "MTTF needs every basic event to be exponential(λ > 0, t); `{}` is not",
                        ev.name
                    )));
                }
            }
        }
        if total_rate == 0.0 {
            return Err(FtaError::Unsupported(
                "MTTF: the top event depends on no basic event".into(),
            ));
        }
        Ok(1.0 / total_rate)
    }

    /// ∫₀^∞ r(t) dt by composite Simpson on intervals doubling from τ/64 until r < 10⁻¹⁴.
    fn integrate_reliability(&self, tau: f64, r: impl Fn(f64) -> f64) -> Result<f64, FtaError> {
        let mut a = 0.0;
        let mut b = tau / 64.0;
        let mut sum = 0.0;
        for _ in 0..80 {
            sum += simpson(&r, a, b, 128);
            if r(b) < 1e-14 {
                return Ok(sum);
            }
            a = b;
            b *= 2.0;
        }
        Err(FtaError::Unsupported(format!(
            "MTTF is infinite: the top event's unreliability tends to {:.6} < 1",
            1.0 - r(a)
        )))
    }

    /// The top event's probability at time t with **imperfect fault coverage**: each basic
    /// event e fails with probability q_e(t), and a failure is covered (detected, isolated
    /// and accommodated) with probability c_e; an uncovered failure brings the system down
    /// by itself. By the separable method of Amari, Dugan & Misra (IEEE Trans. Rel. 48(3),
    /// 1999), with u_e = (1 − c_e)·q_e the probability of an uncovered failure,
    ///
    ///   Q_sys = 1 − Π_e (1 − u_e) + Π_e (1 − u_e) · Q_tree(q̃),  q̃_e = c_e q_e / (1 − u_e),
    ///
    /// Q_tree the exact BDD probability of the (coherent) tree. For a duplex of rate λ this
    /// gives R = e^(−2λt) + 2c·e^(−λt)(1 − e^(−λt)) (Dugan & Trivedi 1989). `coverage` is
    /// indexed as [`FaultTree::basic_events`].
    pub fn probability_with_coverage(&self, coverage: &[f64], t: f64) -> Result<f64, FtaError> {
        if coverage.len() != self.tree.basic_events.len() {
            return Err(FtaError::Unsupported(format!(
                "coverage: {} values for {} basic events",
                coverage.len(),
                self.tree.basic_events.len()
            )));
        }
        let q = self.tree.probabilities(t);
        let mut ok = 1.0;
        let mut q_tilde = q.clone();
        for &e in &self.order.event {
            let c = coverage[e];
            if !(0.0..=1.0).contains(&c) {
                return Err(FtaError::Value {
                    event: self.tree.basic_events[e].name.clone(),
                    what: "coverage c".into(),
                    value: c,
                    range: "[0, 1]",
                });
            }
            let u = (1.0 - c) * q[e];
            ok *= 1.0 - u;
            q_tilde[e] = if u < 1.0 { c * q[e] / (1.0 - u) } else { 0.0 };
        }
        Ok(1.0 - ok + ok * self.probability_with(&q_tilde))
    }

    /// The MTTF with imperfect coverage, ∫₀^∞ (1 − Q_sys(t)) dt (see
    /// [`Analysis::probability_with_coverage`]; every event exponential).
    pub fn mttf_with_coverage(&self, coverage: &[f64]) -> Result<f64, FtaError> {
        let tau = self.exponential_scale()?;
        self.probability_with_coverage(coverage, 0.0)?;
        self.integrate_reliability(tau, |t| {
            1.0 - self.probability_with_coverage(coverage, t).unwrap_or(1.0)
        })
    }

    /// Seeded Monte Carlo on the basic-event probabilities: each trial draws every deviate
    /// of the events' expressions (each parameter once), evaluates P(top) exactly on the
    /// BDD, and the statistics of the `trials` values are returned.
    pub fn monte_carlo(&self, trials: usize, seed: u64) -> Result<Uncertainty, FtaError> {
        if trials < 2 {
            return Err(FtaError::Unsupported(
                "Monte Carlo needs at least 2 trials".into(),
            ));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let t = self.options.mission_time;
        let mut values = Vec::with_capacity(trials);
        let mut p = vec![0.0; self.order.event.len()];
        for _ in 0..trials {
            let mut cache = vec![None; self.tree.parameters.len()];
            for (v, &e) in self.order.event.iter().enumerate() {
                let ev = &self.tree.basic_events[e];
                let x = ev.expr.eval(
                    &self.tree.parameters,
                    t,
                    &mut Eval::Sample(&mut rng, &mut cache),
                );
                if !(0.0..=1.0).contains(&x) {
                    return Err(FtaError::Value {
                        event: ev.name.clone(),
                        what: "sampled probability".into(),
                        value: x,
                        range: "[0, 1]",
                    });
                }
                p[v] = x;
            }
            values.push(self.compiled.probability(&p));
        }
        Ok(statistics(values, seed))
    }
}

fn simpson(f: &impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

fn statistics(mut v: Vec<f64>, seed: u64) -> Uncertainty {
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    v.sort_by(f64::total_cmp);
    let quantile = |q: f64| {
        let pos = q * (n - 1) as f64;
        let (i, frac) = (pos.floor() as usize, pos.fract());
        let j = (i + 1).min(n - 1);
        v[i] + frac * (v[j] - v[i])
    };
    Uncertainty {
        trials: n,
        seed,
        mean,
        sigma: var.sqrt(),
        quantiles: [0.05, 0.25, 0.5, 0.75, 0.95]
            .iter()
            .map(|&q| (q, quantile(q)))
            .collect(),
    }
}
