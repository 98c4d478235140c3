//! The fault-tree model: basic and house events, gates with their connectives, parameters and
//! probability expressions, and the checks every loaded tree passes (no cycle, no undefined
//! reference, arities that fit, probabilities in [0, 1]).

use crate::FtaError;
use rand::{Rng, RngExt};
use rand_distr::Distribution;

/// A gate's connective (Open-PSA MEF §5.2, "Boolean formulae").
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Op {
    /// All arguments.
    And,
    /// Any argument.
    Or,
    /// The complement of its single argument.
    Not,
    /// At least k of the n arguments (k-of-n, `<atleast min="k">`).
    Atleast(u32),
    /// Between `min` and `max` arguments, inclusive (`<cardinality>`).
    Cardinality(u32, u32),
    /// An odd number of arguments (n-ary exclusive or; for two, exactly one).
    Xor,
    /// Not all arguments.
    Nand,
    /// No argument.
    Nor,
    /// `a → b` = ¬a ∨ b, two arguments.
    Imply,
    /// `a ↔ b`, two arguments.
    Iff,
    /// Its single argument (a gate that is a plain reference).
    Null,
}

impl Op {
    /// The MEF element name of the connective.
    pub fn tag(self) -> &'static str {
        match self {
            Op::And => "and",
            Op::Or => "or",
            Op::Not => "not",
            Op::Atleast(_) => "atleast",
            Op::Cardinality(..) => "cardinality",
            Op::Xor => "xor",
            Op::Nand => "nand",
            Op::Nor => "nor",
            Op::Imply => "imply",
            Op::Iff => "iff",
            Op::Null => "null",
        }
    }
}

/// One argument of a formula.
#[derive(Clone, Debug, PartialEq)]
pub enum Arg {
    /// A basic event, by index into [`FaultTree::basic_events`].
    Basic(usize),
    /// A house event, by index into [`FaultTree::house_events`].
    House(usize),
    /// A gate, by index into [`FaultTree::gates`].
    Gate(usize),
    /// A Boolean constant (`<constant value="true"/>`).
    Const(bool),
    /// A nested formula.
    Formula(Box<Formula>),
}

/// A connective applied to arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct Formula {
    /// The connective.
    pub op: Op,
    /// Its arguments.
    pub args: Vec<Arg>,
}

/// A gate: a named formula.
#[derive(Clone, Debug, PartialEq)]
pub struct Gate {
    /// Its name.
    pub name: String,
    /// Its formula.
    pub formula: Formula,
}

/// A probability expression (MEF §6: constants, parameters, the mission time, the built-in
/// `exponential` and `GLM`, arithmetic, and the deviates drawn by Monte Carlo).
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A constant.
    Const(f64),
    /// A parameter, by index into [`FaultTree::parameters`].
    Param(usize),
    /// The mission time t.
    MissionTime,
    /// `exponential(λ, t)` = 1 − e^(−λt): a non-repairable component of constant rate λ.
    Exponential(Box<Expr>, Box<Expr>),
    /// `GLM(γ, λ, μ, t)` = (λ − (λ − γ(λ+μ))·e^(−(λ+μ)t)) / (λ+μ): probability γ of failure on
    /// demand, rate λ, repair rate μ (MEF §6.4.2).
    Glm(Box<[Expr; 4]>),
    /// Sum of the arguments.
    Add(Vec<Expr>),
    /// First argument minus the others.
    Sub(Vec<Expr>),
    /// Product of the arguments.
    Mul(Vec<Expr>),
    /// First argument divided by the others.
    Div(Vec<Expr>),
    /// `uniform-deviate(a, b)`: value (a + b)/2, sampled uniformly on [a, b].
    Uniform(Box<Expr>, Box<Expr>),
    /// `normal-deviate(μ, σ)`: value μ.
    Normal(Box<Expr>, Box<Expr>),
    /// `lognormal-deviate(mean, EF, level)`: value `mean`; EF is the ratio of the `level`
    /// quantile to the median (MEF §6.5), so σ = ln EF / z_level and μ = ln mean − σ²/2.
    Lognormal(Box<[Expr; 3]>),
    /// `beta-deviate(α, β)`: value α/(α+β).
    Beta(Box<Expr>, Box<Expr>),
    /// `gamma-deviate(k, θ)`: value kθ.
    Gamma(Box<Expr>, Box<Expr>),
}

/// How an expression is evaluated: at its point value, or drawing each deviate once.
pub(crate) enum Eval<'a, R: Rng> {
    /// Deviates give their point value (mean).
    Point,
    /// Deviates are sampled from this generator; each parameter is drawn once per trial and
    /// kept in the cache (so events sharing a parameter share its draw).
    Sample(&'a mut R, &'a mut Vec<Option<f64>>),
}

impl Expr {
    /// The expression's point value at mission time `t` (deviates give their mean).
    pub fn value(&self, params: &[Parameter], t: f64) -> f64 {
        self.eval(params, t, &mut Eval::<rand_chacha::ChaCha8Rng>::Point)
    }

    pub(crate) fn eval<R: Rng>(&self, params: &[Parameter], t: f64, mode: &mut Eval<R>) -> f64 {
        let mut e = |x: &Expr| x.eval(params, t, mode);
        match self {
            Expr::Const(v) => *v,
            Expr::Param(i) => {
                if let Eval::Sample(_, cache) = mode
                    && let Some(v) = cache[*i]
                {
                    return v;
                }
                let v = params[*i].expr.eval(params, t, mode);
                if let Eval::Sample(_, cache) = mode {
                    cache[*i] = Some(v);
                }
                v
            }
            Expr::MissionTime => t,
            Expr::Exponential(l, tt) => {
                let (l, tt) = (e(l), e(tt));
                -(-l * tt).exp_m1()
            }
            Expr::Glm(a) => {
                let [g, l, m, tt] = [e(&a[0]), e(&a[1]), e(&a[2]), e(&a[3])];
                let s = l + m;
                if s == 0.0 {
                    g
                } else {
                    (l - (l - g * s) * (-s * tt).exp()) / s
                }
            }
            Expr::Add(v) => v.iter().map(e).sum(),
            Expr::Mul(v) => v.iter().map(e).product(),
            Expr::Sub(v) => fold_first(v, e, |a, b| a - b),
            Expr::Div(v) => fold_first(v, e, |a, b| a / b),
            Expr::Uniform(a, b) => {
                let (a, b) = (e(a), e(b));
                sample_or(mode, 0.5 * (a + b), |r| a + (b - a) * r.random::<f64>())
            }
            Expr::Normal(m, s) => {
                let (m, s) = (e(m), e(s));
                sample_or(mode, m, |r| {
                    let z: f64 = rand_distr::StandardNormal.sample(r);
                    m + s * z
                })
            }
            Expr::Lognormal(a) => {
                let [mean, ef, level] = [e(&a[0]), e(&a[1]), e(&a[2])];
                let sigma = ef.ln() / normal_quantile(level);
                let mu = mean.ln() - 0.5 * sigma * sigma;
                sample_or(mode, mean, |r| {
                    let z: f64 = rand_distr::StandardNormal.sample(r);
                    (mu + sigma * z).exp()
                })
            }
            Expr::Beta(a, b) => {
                let (a, b) = (e(a), e(b));
                sample_or(mode, a / (a + b), |r| {
                    rand_distr::Beta::new(a, b).map_or(f64::NAN, |d| d.sample(r))
                })
            }
            Expr::Gamma(k, th) => {
                let (k, th) = (e(k), e(th));
                sample_or(mode, k * th, |r| {
                    rand_distr::Gamma::new(k, th).map_or(f64::NAN, |d| d.sample(r))
                })
            }
        }
    }

    /// True when the expression holds a deviate (Monte Carlo draws it).
    pub fn is_uncertain(&self, params: &[Parameter]) -> bool {
        let any = |v: &[Expr]| v.iter().any(|x| x.is_uncertain(params));
        match self {
            Expr::Const(_) | Expr::MissionTime => false,
            Expr::Param(i) => params[*i].expr.is_uncertain(params),
            Expr::Exponential(a, b) => a.is_uncertain(params) || b.is_uncertain(params),
            Expr::Glm(a) => any(&a[..]),
            Expr::Add(v) | Expr::Sub(v) | Expr::Mul(v) | Expr::Div(v) => any(v),
            Expr::Uniform(..)
            | Expr::Normal(..)
            | Expr::Lognormal(..)
            | Expr::Beta(..)
            | Expr::Gamma(..) => true,
        }
    }

    /// True when the expression depends on the mission time.
    pub fn depends_on_time(&self, params: &[Parameter]) -> bool {
        let any = |v: &[&Expr]| v.iter().any(|x| x.depends_on_time(params));
        match self {
            Expr::Const(_) => false,
            Expr::MissionTime => true,
            Expr::Param(i) => params[*i].expr.depends_on_time(params),
            Expr::Exponential(a, b)
            | Expr::Uniform(a, b)
            | Expr::Normal(a, b)
            | Expr::Beta(a, b)
            | Expr::Gamma(a, b) => any(&[a, b]),
            Expr::Glm(a) => any(&a.iter().collect::<Vec<_>>()),
            Expr::Lognormal(a) => any(&a.iter().collect::<Vec<_>>()),
            Expr::Add(v) | Expr::Sub(v) | Expr::Mul(v) | Expr::Div(v) => {
                any(&v.iter().collect::<Vec<_>>())
            }
        }
    }

    /// The parameters this expression refers to directly or through nested expressions.
    fn params_used(&self, out: &mut Vec<usize>) {
        match self {
            Expr::Const(_) | Expr::MissionTime => {}
            Expr::Param(i) => out.push(*i),
            Expr::Exponential(a, b)
            | Expr::Uniform(a, b)
            | Expr::Normal(a, b)
            | Expr::Beta(a, b)
            | Expr::Gamma(a, b) => {
                a.params_used(out);
                b.params_used(out);
            }
            Expr::Glm(a) => a.iter().for_each(|x| x.params_used(out)),
            Expr::Lognormal(a) => a.iter().for_each(|x| x.params_used(out)),
            Expr::Add(v) | Expr::Sub(v) | Expr::Mul(v) | Expr::Div(v) => {
                v.iter().for_each(|x| x.params_used(out))
            }
        }
    }

    /// The rate λ when the expression is `exponential(λ, t)` with a constant λ.
    pub fn exponential_rate(&self, params: &[Parameter]) -> Option<f64> {
        match self {
            Expr::Exponential(l, t) if **t == Expr::MissionTime && !l.depends_on_time(params) => {
                Some(l.value(params, 0.0))
            }
            Expr::Param(i) => params[*i].expr.exponential_rate(params),
            _ => None,
        }
    }
}

fn fold_first(v: &[Expr], mut e: impl FnMut(&Expr) -> f64, f: impl Fn(f64, f64) -> f64) -> f64 {
    let mut it = v.iter();
    let first = it.next().map_or(0.0, &mut e);
    it.fold(first, |acc, x| f(acc, e(x)))
}

fn sample_or<R: Rng>(mode: &mut Eval<R>, point: f64, draw: impl FnOnce(&mut R) -> f64) -> f64 {
    match mode {
        Eval::Point => point,
        Eval::Sample(r, _) => draw(r),
    }
}

/// The standard normal quantile z_p = Φ⁻¹(p), by Acklam's rational approximation (relative
/// error below 1.15·10⁻⁹ on (0, 1)). Written here because the
/// workspace's crates (rand_distr) sample distributions but give no inverse CDF; only the
/// lognormal deviate's error factor needs it.
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// A named parameter (`<define-parameter>`).
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// Its name.
    pub name: String,
    /// Its expression.
    pub expr: Expr,
}

/// A basic event with its probability expression.
#[derive(Clone, Debug, PartialEq)]
pub struct BasicEvent {
    /// Its name.
    pub name: String,
    /// Its probability, as a function of the mission time.
    pub expr: Expr,
}

/// A house event: a Boolean constant, true or false for the whole analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct HouseEvent {
    /// Its name.
    pub name: String,
    /// Its state.
    pub state: bool,
}

/// A loaded and validated fault tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultTree {
    /// The model's name (the first `define-fault-tree`'s, or the JSON's `name`).
    pub name: String,
    /// Basic events, in definition order.
    pub basic_events: Vec<BasicEvent>,
    /// House events.
    pub house_events: Vec<HouseEvent>,
    /// Gates.
    pub gates: Vec<Gate>,
    /// Parameters.
    pub parameters: Vec<Parameter>,
}

impl FaultTree {
    /// The gates no other gate refers to: the candidates for the top event.
    pub fn top_candidates(&self) -> Vec<usize> {
        let mut used = vec![false; self.gates.len()];
        fn mark(f: &Formula, used: &mut [bool]) {
            for a in &f.args {
                match a {
                    Arg::Gate(g) => used[*g] = true,
                    Arg::Formula(sub) => mark(sub, used),
                    _ => {}
                }
            }
        }
        self.gates.iter().for_each(|g| mark(&g.formula, &mut used));
        (0..self.gates.len()).filter(|&i| !used[i]).collect()
    }

    /// The index of the top gate: `name` if given, else the one gate no other gate uses.
    pub fn top_gate(&self, name: Option<&str>) -> Result<usize, FtaError> {
        if let Some(n) = name {
            return self
                .gates
                .iter()
                .position(|g| g.name == n)
                .ok_or_else(|| FtaError::Top(format!("no gate named `{n}`")));
        }
        match self.top_candidates()[..] {
            [one] => Ok(one),
            [] => Err(FtaError::Top("the model has no gate".into())),
            ref many => {
                let names: Vec<_> = many.iter().map(|&i| self.gates[i].name.as_str()).collect();
                Err(FtaError::Top(format!(
                    "{} gates are used by no other ({}): name one",
                    names.len(),
                    names.join(", ")
                )))
            }
        }
    }

    /// Index of the basic event called `name`.
    pub fn basic_event(&self, name: &str) -> Option<usize> {
        self.basic_events.iter().position(|e| e.name == name)
    }

    /// Point probabilities of all basic events at mission time `t`.
    pub fn probabilities(&self, t: f64) -> Vec<f64> {
        self.basic_events
            .iter()
            .map(|e| e.expr.value(&self.parameters, t))
            .collect()
    }

    /// Runs every check of a loaded tree: no gate or parameter cycle, arities that fit the
    /// connectives, and basic-event probabilities in [0, 1] at mission time `t`.
    pub fn validate(&self, t: f64) -> Result<(), FtaError> {
        self.check_parameter_cycles()?;
        self.check_gate_cycles()?;
        for g in &self.gates {
            check_arity(&g.name, &g.formula)?;
        }
        self.check_probabilities(t)
    }

    fn check_probabilities(&self, t: f64) -> Result<(), FtaError> {
        for e in &self.basic_events {
            check_rates(&e.name, &e.expr, &self.parameters)?;
            let p = e.expr.value(&self.parameters, t);
            if !(0.0..=1.0).contains(&p) {
                return Err(FtaError::Value {
                    event: e.name.clone(),
                    what: format!("probability at t = {t}"),
                    value: p,
                    range: "[0, 1]",
                });
            }
        }
        Ok(())
    }

    fn check_parameter_cycles(&self) -> Result<(), FtaError> {
        let edges: Vec<Vec<usize>> = self
            .parameters
            .iter()
            .map(|p| {
                let mut v = Vec::new();
                p.expr.params_used(&mut v);
                v
            })
            .collect();
        if let Some(c) = find_cycle(&edges) {
            return Err(FtaError::Cycle {
                kind: "parameter",
                path: c.iter().map(|&i| self.parameters[i].name.clone()).collect(),
            });
        }
        // Expressions are evaluated recursively: bound the depth of parameter chains.
        let depth = chain_depth(&edges);
        match depth.iter().position(|&d| d > MAX_PARAMETER_DEPTH) {
            Some(i) => Err(FtaError::Unsupported(format!(
                "parameter `{}` is defined through a chain of more than {MAX_PARAMETER_DEPTH} parameters",
                self.parameters[i].name
            ))),
            None => Ok(()),
        }
    }

    fn check_gate_cycles(&self) -> Result<(), FtaError> {
        fn gates_of(f: &Formula, out: &mut Vec<usize>) {
            for a in &f.args {
                match a {
                    Arg::Gate(g) => out.push(*g),
                    Arg::Formula(sub) => gates_of(sub, out),
                    _ => {}
                }
            }
        }
        let edges: Vec<Vec<usize>> = self
            .gates
            .iter()
            .map(|g| {
                let mut v = Vec::new();
                gates_of(&g.formula, &mut v);
                v
            })
            .collect();
        find_cycle(&edges).map_or(Ok(()), |c| {
            Err(FtaError::Cycle {
                kind: "gate",
                path: c.iter().map(|&i| self.gates[i].name.clone()).collect(),
            })
        })
    }
}

/// λ, μ ≥ 0 and γ ∈ [0, 1] in the built-in reliability functions.
fn check_rates(event: &str, e: &Expr, params: &[Parameter]) -> Result<(), FtaError> {
    let bad = |what: &str, value: f64, range: &'static str| FtaError::Value {
        event: event.to_string(),
        what: what.to_string(),
        value,
        range,
    };
    match e {
        Expr::Exponential(l, _) => {
            let l = l.value(params, 0.0);
            if !(l >= 0.0 && l.is_finite()) {
                return Err(bad("rate λ of exponential", l, "[0, ∞)"));
            }
        }
        Expr::Glm(a) => {
            let g = a[0].value(params, 0.0);
            if !(0.0..=1.0).contains(&g) {
                return Err(bad("γ of GLM", g, "[0, 1]"));
            }
            for (i, what) in [(1, "rate λ of GLM"), (2, "repair rate μ of GLM")] {
                let v = a[i].value(params, 0.0);
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(bad(what, v, "[0, ∞)"));
                }
            }
        }
        _ => {}
    }
    Ok(())
}

fn check_arity(gate: &str, f: &Formula) -> Result<(), FtaError> {
    let n = f.args.len();
    let fail = |reason: String| {
        Err(FtaError::Arity {
            gate: gate.to_string(),
            reason,
        })
    };
    match f.op {
        Op::Not | Op::Null if n != 1 => {
            return fail(format!("<{}> takes one argument, got {n}", f.op.tag()));
        }
        Op::Imply | Op::Iff if n != 2 => {
            return fail(format!("<{}> takes two arguments, got {n}", f.op.tag()));
        }
        Op::Atleast(k) if k as usize > n || k == 0 => {
            return fail(format!(
                "<atleast min=\"{k}\"> needs 1 ≤ k ≤ n, with n = {n} arguments"
            ));
        }
        Op::Cardinality(lo, hi) if lo > hi || hi as usize > n => {
            return fail(format!(
                "<cardinality min=\"{lo}\" max=\"{hi}\"> needs min ≤ max ≤ n, with n = {n} arguments"
            ));
        }
        Op::And | Op::Or | Op::Xor | Op::Nand | Op::Nor if n == 0 => {
            return fail(format!("<{}> has no argument", f.op.tag()));
        }
        _ => {}
    }
    for a in &f.args {
        if let Arg::Formula(sub) = a {
            check_arity(gate, sub)?;
        }
    }
    Ok(())
}

/// The longest chain of parameter references accepted (evaluation recurses along it).
pub const MAX_PARAMETER_DEPTH: usize = 1000;

/// The length of the longest path from each node of an acyclic graph, iteratively.
fn chain_depth(edges: &[Vec<usize>]) -> Vec<usize> {
    let mut depth: Vec<Option<usize>> = vec![None; edges.len()];
    for root in 0..edges.len() {
        let mut stack = vec![root];
        while let Some(&v) = stack.last() {
            if depth[v].is_some() {
                stack.pop();
                continue;
            }
            match edges[v].iter().find(|&&w| depth[w].is_none()) {
                Some(&w) => stack.push(w),
                None => {
                    let d = edges[v]
                        .iter()
                        .filter_map(|&w| depth[w])
                        .max()
                        .map_or(0, |m| m + 1);
                    depth[v] = Some(d);
                    stack.pop();
                }
            }
        }
    }
    depth.into_iter().map(|d| d.unwrap_or(0)).collect()
}

/// A cycle in a directed graph given as adjacency lists, as the list of its nodes with the
/// first repeated at the end; iterative DFS (a deep tree must not overflow the stack).
fn find_cycle(edges: &[Vec<usize>]) -> Option<Vec<usize>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    let mut mark = vec![Mark::New; edges.len()];
    for root in 0..edges.len() {
        if mark[root] != Mark::New {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        mark[root] = Mark::Open;
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if let Some(&w) = edges[v].get(*next) {
                *next += 1;
                match mark[w] {
                    Mark::New => {
                        mark[w] = Mark::Open;
                        stack.push((w, 0));
                    }
                    Mark::Open => {
                        let start = stack.iter().position(|&(u, _)| u == w).unwrap_or(0);
                        let mut path: Vec<usize> = stack[start..].iter().map(|&(u, _)| u).collect();
                        path.push(w);
                        return Some(path);
                    }
                    Mark::Done => {}
                }
            } else {
                mark[v] = Mark::Done;
                stack.pop();
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_matches_tables() {
        // Φ⁻¹(0.95) = 1.6448536269514722, Φ⁻¹(0.975) = 1.959963984540054 (Abramowitz & Stegun 26.2).
        // Acklam's stated bound is 1.15e-9 relative.
        let rel = |x: f64, want: f64| ((x - want) / want).abs();
        assert!(rel(normal_quantile(0.95), 1.6448536269514722) < 1.2e-9);
        assert!(rel(normal_quantile(0.975), 1.959963984540054) < 1.2e-9);
        assert!(normal_quantile(0.5).abs() < 1e-15);
        assert!(rel(normal_quantile(1e-6), -4.753424308822899) < 1.2e-9);
        assert!(normal_quantile(0.0).is_nan() && normal_quantile(1.0).is_nan());
    }

    #[test]
    fn glm_limits() {
        let glm = |t: f64| {
            Expr::Glm(Box::new([
                Expr::Const(0.1),
                Expr::Const(1e-3),
                Expr::Const(1e-2),
                Expr::Const(t),
            ]))
            .value(&[], 0.0)
        };
        assert!((glm(0.0) - 0.1).abs() < 1e-15);
        assert!((glm(1e6) - 1e-3 / 1.1e-2).abs() < 1e-12);
    }

    #[test]
    fn cycle_is_found_with_its_path() {
        let edges = vec![vec![1], vec![2], vec![0], vec![]];
        assert_eq!(find_cycle(&edges), Some(vec![0, 1, 2, 0]));
        assert_eq!(find_cycle(&[vec![1], vec![]]), None);
    }
}
