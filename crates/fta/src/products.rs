//! Minimal cut sets and prime implicants, as a ZBDD over literals built from the BDD.
//!
//! Literals are numbered 2v (event v failed) and 2v + 1 (event v not failed), so the ZBDD's
//! order follows the BDD's.
//!
//! - **Minimal cut sets** (Rauzy 1993, "New algorithms for fault trees analysis", RESS 40):
//!   for F = v ? F₁ : F₀, minsol(F) = minsol(F₀) ∪ v·without(minsol(F₁), minsol(F₀)), the
//!   minimal sets of failed events that make the top true. On a non-coherent tree this is
//!   the minimal elements of its true points, i.e. the cut sets of the coherent approximation
//!   that drops negative literals (SCRAM's default products).
//! - **Prime implicants** (Coudert & Madre 1992; Rauzy & Dutuit 1997 for fault trees):
//!   PI(F) = PI(F₀ ∧ F₁) ∪ v·(PI(F₁) ∖ PI(F₀ ∧ F₁)) ∪ ¬v·(PI(F₀) ∖ PI(F₀ ∧ F₁)).
//!
//! The family is then counted, split by order, weighed and enumerated on the ZBDD: counting
//! needs no enumeration.

use crate::FtaError;
use crate::bdd::{Bdd, ONE, ZERO, Zdd};
use rustc_hash::FxHashMap;

/// One literal of a product: a basic event (by index in the tree) and its polarity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Literal {
    /// The basic event's index in [`crate::FaultTree::basic_events`].
    pub event: usize,
    /// True for "not failed" (¬x), only in prime implicants.
    pub negated: bool,
}

/// A family of products (minimal cut sets or prime implicants) held as a ZBDD.
#[derive(Debug)]
pub struct Products {
    pub(crate) zdd: Zdd,
    pub(crate) root: u32,
    /// The basic event at each BDD level.
    pub(crate) event_of_level: Vec<usize>,
    /// Prime implicants (literals of both polarities) rather than minimal cut sets.
    pub prime_implicants: bool,
}

/// Rauzy's minimal solutions of the BDD `f`, into `zdd`.
pub(crate) fn minsol(bdd: &Bdd, f: u32, zdd: &mut Zdd) -> Result<u32, FtaError> {
    let mut memo = FxHashMap::default();
    minsol_rec(bdd, f, zdd, &mut memo)
}

fn minsol_rec(
    bdd: &Bdd,
    f: u32,
    zdd: &mut Zdd,
    memo: &mut FxHashMap<u32, u32>,
) -> Result<u32, FtaError> {
    if f <= ONE {
        return Ok(f);
    }
    if let Some(&r) = memo.get(&f) {
        return Ok(r);
    }
    let n = bdd.t.node(f);
    let k = minsol_rec(bdd, n.lo, zdd, memo)?;
    let h = minsol_rec(bdd, n.hi, zdd, memo)?;
    let l = zdd.without(h, k)?;
    let r = zdd.mk(2 * n.var, k, l)?;
    memo.insert(f, r);
    Ok(r)
}

/// The prime implicants of the BDD `f` (which this may extend with the conjunctions of
/// cofactors it needs), into `zdd`.
pub(crate) fn prime_implicants(bdd: &mut Bdd, f: u32, zdd: &mut Zdd) -> Result<u32, FtaError> {
    let mut memo = FxHashMap::default();
    pi_rec(bdd, f, zdd, &mut memo)
}

fn pi_rec(
    bdd: &mut Bdd,
    f: u32,
    zdd: &mut Zdd,
    memo: &mut FxHashMap<u32, u32>,
) -> Result<u32, FtaError> {
    if f <= ONE {
        return Ok(f);
    }
    if let Some(&r) = memo.get(&f) {
        return Ok(r);
    }
    let n = bdd.t.node(f);
    let both = bdd.and(n.lo, n.hi)?;
    let c = pi_rec(bdd, both, zdd, memo)?;
    let p1 = pi_rec(bdd, n.hi, zdd, memo)?;
    let p0 = pi_rec(bdd, n.lo, zdd, memo)?;
    let pos = zdd.diff(p1, c)?;
    let neg = zdd.diff(p0, c)?;
    let lo = zdd.mk(2 * n.var + 1, c, neg)?;
    let r = zdd.mk(2 * n.var, lo, pos)?;
    memo.insert(f, r);
    Ok(r)
}

impl Products {
    /// The number of products, without enumerating them.
    pub fn count(&self) -> u128 {
        self.zdd.count(self.root)
    }

    /// The number of ZBDD nodes that hold the family.
    pub fn zbdd_size(&self) -> usize {
        self.zdd.t.reachable(self.root).len()
    }

    fn literal(&self, zvar: u32) -> Literal {
        Literal {
            event: self.event_of_level[(zvar / 2) as usize],
            negated: zvar % 2 == 1,
        }
    }

    /// The weight of a literal: p for a failed event, 1 − p for a negated one.
    fn weight(&self, zvar: u32, p_event: &[f64]) -> f64 {
        let l = self.literal(zvar);
        let p = p_event[l.event];
        if l.negated { 1.0 - p } else { p }
    }

    /// `dist[k]`: the number of products of order k (k literals), by one bottom-up pass
    /// (dist(v ? hi : lo)[k] = dist(lo)[k] + dist(hi)[k − 1]).
    pub fn distribution(&self) -> Vec<u128> {
        if self.root <= ONE {
            return if self.root == ONE { vec![1] } else { vec![] };
        }
        let order = self.zdd.t.reachable(self.root);
        let mut d: FxHashMap<u32, Vec<u128>> = FxHashMap::default();
        d.insert(ZERO, vec![]);
        d.insert(ONE, vec![1]);
        for i in order {
            let n = self.zdd.t.node(i);
            let (lo, hi) = (&d[&n.lo], &d[&n.hi]);
            let mut v = vec![0u128; lo.len().max(hi.len() + 1)];
            for (k, c) in lo.iter().enumerate() {
                v[k] = v[k].saturating_add(*c);
            }
            for (k, c) in hi.iter().enumerate() {
                v[k + 1] = v[k + 1].saturating_add(*c);
            }
            d.insert(i, v);
        }
        d.remove(&self.root).unwrap_or_default()
    }

    /// Σ over products of Π of their literals' probabilities: the rare-event approximation
    /// of P(top) (an upper bound for a coherent tree), by one bottom-up pass.
    pub fn rare_event(&self, p_event: &[f64]) -> f64 {
        self.weights(p_event)
            .get(&self.root)
            .copied()
            .unwrap_or(0.0)
    }

    fn weights(&self, p_event: &[f64]) -> FxHashMap<u32, f64> {
        let mut w: FxHashMap<u32, f64> = FxHashMap::default();
        w.insert(ZERO, 0.0);
        w.insert(ONE, 1.0);
        for i in self.zdd.t.reachable(self.root) {
            let n = self.zdd.t.node(i);
            let v = w[&n.lo] + self.weight(n.var, p_event) * w[&n.hi];
            w.insert(i, v);
        }
        w
    }

    /// For each basic event: (the number of products holding it, in either polarity; the
    /// sum of the probabilities of those products). One top-down pass of path counts and
    /// path weights over the ZBDD, no enumeration.
    pub fn per_event(&self, p_event: &[f64]) -> Vec<(u128, f64)> {
        let mut out = vec![(0u128, 0.0); p_event.len()];
        if self.root <= ONE {
            return out;
        }
        let order = self.zdd.t.reachable(self.root);
        let w = self.weights(p_event);
        let mut count: FxHashMap<u32, u128> = FxHashMap::default();
        count.insert(ZERO, 0);
        count.insert(ONE, 1);
        for &i in &order {
            let n = self.zdd.t.node(i);
            let c = count[&n.lo].saturating_add(count[&n.hi]);
            count.insert(i, c);
        }
        let mut paths: FxHashMap<u32, (u128, f64)> = FxHashMap::default();
        paths.insert(self.root, (1, 1.0));
        for &i in order.iter().rev() {
            let n = self.zdd.t.node(i);
            let (pc, pw) = paths.get(&i).copied().unwrap_or((0, 0.0));
            let q = self.weight(n.var, p_event);
            let l = self.literal(n.var);
            let o = &mut out[l.event];
            o.0 = o.0.saturating_add(pc.saturating_mul(count[&n.hi]));
            o.1 += pw * q * w[&n.hi];
            for (child, wc) in [(n.lo, 1.0), (n.hi, q)] {
                let e = paths.entry(child).or_insert((0, 0.0));
                e.0 = e.0.saturating_add(pc);
                e.1 += pw * wc;
            }
        }
        out
    }

    /// The products, each sorted by event index; refused (before any is listed) when there
    /// are more than `limit`.
    pub fn enumerate(&self, limit: usize) -> Result<Vec<Vec<Literal>>, FtaError> {
        if self.count() > limit as u128 {
            return Err(FtaError::Budget {
                what: "enumerated products",
                limit: limit as u64,
            });
        }
        let mut out = Vec::new();
        let mut cur = Vec::new();
        self.walk(self.root, &mut cur, &mut out);
        for p in &mut out {
            p.sort();
        }
        Ok(out)
    }

    fn walk(&self, z: u32, cur: &mut Vec<Literal>, out: &mut Vec<Vec<Literal>>) {
        if z == ZERO {
            return;
        }
        if z == ONE {
            out.push(cur.clone());
            return;
        }
        let n = self.zdd.t.node(z);
        self.walk(n.lo, cur, out);
        cur.push(self.literal(n.var));
        self.walk(n.hi, cur, out);
        cur.pop();
    }

    /// The min-cut upper bound 1 − Π_C (1 − P(C)) (Esary–Proschan, exact for disjoint cut
    /// sets, an upper bound for coherent trees). Needs the products one by one: refused past
    /// `limit` products.
    pub fn mcub(&self, p_event: &[f64], limit: usize) -> Result<f64, FtaError> {
        let sets = self.enumerate(limit)?;
        let mut log_keep = 0.0;
        for s in sets {
            let pc: f64 = s
                .iter()
                .map(|l| {
                    let p = p_event[l.event];
                    if l.negated { 1.0 - p } else { p }
                })
                .product();
            log_keep += (-pc).ln_1p();
        }
        Ok(-log_keep.exp_m1())
    }
}
