//! From a fault tree to its BDD: the variable order, then the gates bottom-up.
//!
//! The order is the depth-first, left-most order of first appearance from the top gate (the
//! classic heuristic of Fujita et al. 1988 and Rauzy 1993: events that meet in a gate get
//! neighbouring levels). Gates are built once each, in post-order, and shared.

use crate::FtaError;
use crate::bdd::{Bdd, ONE, ZERO};
use crate::model::{Arg, FaultTree, Formula, Op};

/// The variable order: the level of each basic event (None if the top does not reach it)
/// and the event at each level.
#[derive(Clone, Debug)]
pub struct Order {
    /// `level[e]`: the BDD variable of basic event `e`.
    pub level: Vec<Option<u32>>,
    /// `event[v]`: the basic event of BDD variable `v`.
    pub event: Vec<usize>,
}

/// Gates reachable from `top` in post-order (arguments before the gate), iteratively.
pub fn post_order(tree: &FaultTree, top: usize) -> Vec<usize> {
    let mut seen = vec![false; tree.gates.len()];
    let mut out = Vec::new();
    let mut stack: Vec<(usize, Vec<usize>, usize)> = Vec::new();
    seen[top] = true;
    stack.push((top, gate_args(&tree.gates[top].formula), 0));
    while let Some((g, kids, next)) = stack.last_mut() {
        if let Some(&k) = kids.get(*next) {
            *next += 1;
            if !seen[k] {
                seen[k] = true;
                let ks = gate_args(&tree.gates[k].formula);
                stack.push((k, ks, 0));
            }
        } else {
            out.push(*g);
            stack.pop();
        }
    }
    out
}

fn gate_args(f: &Formula) -> Vec<usize> {
    let mut v = Vec::new();
    fn walk(f: &Formula, v: &mut Vec<usize>) {
        for a in &f.args {
            match a {
                Arg::Gate(g) => v.push(*g),
                Arg::Formula(s) => walk(s, v),
                _ => {}
            }
        }
    }
    walk(f, &mut v);
    v
}

/// How the BDD's variable order is chosen from the tree's structure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Heuristic {
    /// Depth-first, left-most: events numbered as first met, descending into each gate
    /// argument in turn.
    #[default]
    DepthFirst,
    /// Depth-first, but at each gate its own basic events are numbered before its sub-gates
    /// are visited.
    EventsFirst,
    /// SCRAM's topological order (`pdag::TopologicalOrder` in its preprocessor): post-order,
    /// visiting a gate's sub-gates first and then numbering its own events, each group
    /// sorted by decreasing number of parents, so that widely shared nodes are placed first.
    Topological,
}

/// The variable order of the basic events under `top` by `heuristic`.
pub fn order(tree: &FaultTree, top: usize, heuristic: Heuristic) -> Order {
    match heuristic {
        Heuristic::DepthFirst => dfs_order(tree, top),
        Heuristic::EventsFirst => events_first_order(tree, top),
        Heuristic::Topological => topological_order(tree, top),
    }
}

/// The events and gates a gate's formula names (nested formulas flattened), with repeats.
fn formula_leaves(f: &Formula, events: &mut Vec<usize>, gates: &mut Vec<usize>) {
    for a in &f.args {
        match a {
            Arg::Basic(e) => events.push(*e),
            Arg::Gate(g) => gates.push(*g),
            Arg::Formula(s) => formula_leaves(s, events, gates),
            Arg::House(_) | Arg::Const(_) => {}
        }
    }
}

/// The first occurrence of each element, in order (argument lists are short).
fn distinct(v: Vec<usize>) -> Vec<usize> {
    let mut out = Vec::with_capacity(v.len());
    for x in v {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

fn topological_order(tree: &FaultTree, top: usize) -> Order {
    let post = post_order(tree, top);
    let (mut gate_parents, mut event_parents) = (
        vec![0u32; tree.gates.len()],
        vec![0u32; tree.basic_events.len()],
    );
    let mut leaves = vec![(Vec::new(), Vec::new()); tree.gates.len()];
    for &g in &post {
        let (mut es, mut gs) = (Vec::new(), Vec::new());
        formula_leaves(&tree.gates[g].formula, &mut es, &mut gs);
        let (es, gs) = (distinct(es), distinct(gs));
        es.iter().for_each(|&e| event_parents[e] += 1);
        gs.iter().for_each(|&k| gate_parents[k] += 1);
        leaves[g] = (es, gs);
    }
    for (es, gs) in &mut leaves {
        es.sort_by_key(|&e| std::cmp::Reverse(event_parents[e]));
        gs.sort_by_key(|&k| std::cmp::Reverse(gate_parents[k]));
    }
    let mut level = vec![None; tree.basic_events.len()];
    let mut event = Vec::new();
    let mut seen = vec![false; tree.gates.len()];
    // Iterative post-order over the sorted sub-gates; a gate's events are numbered on exit.
    let mut stack = vec![(top, 0usize)];
    seen[top] = true;
    while let Some((g, next)) = stack.last_mut() {
        let g = *g;
        if let Some(&k) = leaves[g].1.get(*next) {
            *next += 1;
            if !seen[k] {
                seen[k] = true;
                stack.push((k, 0));
            }
            continue;
        }
        stack.pop();
        for &e in &leaves[g].0 {
            if level[e].is_none() {
                level[e] = Some(event.len() as u32);
                event.push(e);
            }
        }
    }
    Order { level, event }
}

fn events_first_order(tree: &FaultTree, top: usize) -> Order {
    let mut level = vec![None; tree.basic_events.len()];
    let mut event = Vec::new();
    let mut seen = vec![false; tree.gates.len()];
    let mut stack: Vec<(Vec<Arg>, usize)> = Vec::new();
    let enter = |args: Vec<Arg>, level: &mut [Option<u32>], event: &mut Vec<usize>| {
        for a in &args {
            if let Arg::Basic(e) = a
                && level[*e].is_none()
            {
                level[*e] = Some(event.len() as u32);
                event.push(*e);
            }
        }
        (args, 0)
    };
    seen[top] = true;
    stack.push(enter(
        tree.gates[top].formula.args.clone(),
        &mut level,
        &mut event,
    ));
    while let Some((args, next)) = stack.last_mut() {
        let Some(a) = args.get(*next).cloned() else {
            stack.pop();
            continue;
        };
        *next += 1;
        match a {
            Arg::Gate(g) if !seen[g] => {
                seen[g] = true;
                let f = enter(tree.gates[g].formula.args.clone(), &mut level, &mut event);
                stack.push(f);
            }
            Arg::Formula(f) => {
                let f = enter(f.args, &mut level, &mut event);
                stack.push(f);
            }
            _ => {}
        }
    }
    Order { level, event }
}

/// The depth-first left-most order of the basic events under `top`.
pub fn dfs_order(tree: &FaultTree, top: usize) -> Order {
    let mut level = vec![None; tree.basic_events.len()];
    let mut event = Vec::new();
    let mut seen = vec![false; tree.gates.len()];
    // Explicit stack of argument lists, visited left to right.
    let mut stack: Vec<(Vec<Arg>, usize)> = vec![(tree.gates[top].formula.args.clone(), 0)];
    seen[top] = true;
    while let Some((args, next)) = stack.last_mut() {
        let Some(a) = args.get(*next).cloned() else {
            stack.pop();
            continue;
        };
        *next += 1;
        match a {
            Arg::Basic(e) if level[e].is_none() => {
                level[e] = Some(event.len() as u32);
                event.push(e);
            }
            Arg::Gate(g) if !seen[g] => {
                seen[g] = true;
                stack.push((tree.gates[g].formula.args.clone(), 0));
            }
            Arg::Formula(f) => stack.push((f.args, 0)),
            _ => {}
        }
    }
    Order { level, event }
}

/// The table is garbage-collected once it holds this many nodes (about 50 MB), and then
/// whenever it has grown to [`GC_GROWTH`] times the nodes the last collection kept.
const GC_MIN_NODES: usize = 1 << 20;

/// The growth between collections. Each collection costs a pass over the table and empties
/// the operation cache; on das9701 a factor 4 rather than 2 ran 13 collections instead of 30
/// for about the same peak (the budget's ¾ caps it, below), and a tenth of the build's time
/// had gone to collecting (docs/fta.md, "Speed").
const GC_GROWTH: usize = 4;

/// Builds the BDD of gate `top` under `order`; returns its root.
///
/// Gates are built once each, in post-order. A gate's BDD is dropped once the last gate that
/// uses it is built, and the table is then garbage-collected ([`crate::bdd::Table::collect`])
/// when it has grown past 2²⁰ nodes and four times its size after the last collection (or ¾
/// of the budget), so that the node budget bounds the memory held, not the work done. A gate
/// merged into its parent (an `and` or `or` used once, by a gate of the same connective) is
/// not built on its own. On return the table holds the top event's nodes only.
pub fn build(bdd: &mut Bdd, tree: &FaultTree, top: usize, order: &Order) -> Result<u32, FtaError> {
    let post = post_order(tree, top);
    let mut uses = vec![0u32; tree.gates.len()];
    for &g in &post {
        for k in gate_args(&tree.gates[g].formula) {
            uses[k] += 1;
        }
    }
    let mut done: Vec<Option<u32>> = vec![None; tree.gates.len()];
    let mut next_gc = GC_MIN_NODES;
    let merged = coalesced(tree, &post, &uses);
    for g in post {
        if merged[g] {
            continue;
        }
        let r = formula(bdd, tree, &tree.gates[g].formula, order, &done, &merged)?;
        done[g] = Some(r);
        for k in used_gates(tree, g, &merged) {
            uses[k] -= 1;
            if uses[k] == 0 {
                done[k] = None;
            }
        }
        if bdd.t.len() > next_gc.min(bdd.t.limit() / 4 * 3) {
            let live = collect_live(bdd, &mut done);
            next_gc = GC_MIN_NODES.max(GC_GROWTH * live);
        }
    }
    let mut root = [done[top].unwrap_or(ZERO)];
    bdd.t.collect(&mut root);
    Ok(root[0])
}

/// Gates merged into their parent (coalescing, as SCRAM's preprocessor does): an `and` or
/// `or` gate named once in the whole tree, as a direct argument of a gate of the same
/// connective. Its arguments are folded with its parent's, and its own BDD is never built.
fn coalesced(tree: &FaultTree, post: &[usize], uses: &[u32]) -> Vec<bool> {
    let mut merged = vec![false; tree.gates.len()];
    for &g in post {
        let f = &tree.gates[g].formula;
        if !matches!(f.op, Op::And | Op::Or) {
            continue;
        }
        for a in &f.args {
            if let Arg::Gate(k) = a
                && uses[*k] == 1
                && tree.gates[*k].formula.op == f.op
            {
                merged[*k] = true;
            }
        }
    }
    merged
}

/// The gates whose BDDs gate `g`'s build reads: its gate arguments, those of its merged
/// arguments in their place.
fn used_gates(tree: &FaultTree, g: usize, merged: &[bool]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut stack = gate_args(&tree.gates[g].formula);
    while let Some(k) = stack.pop() {
        if merged[k] {
            stack.extend(gate_args(&tree.gates[k].formula));
        }
        out.push(k);
    }
    out
}

/// Garbage-collects the table keeping the gates of `done`, rewritten in place; returns the
/// number of nodes left.
fn collect_live(bdd: &mut Bdd, done: &mut [Option<u32>]) -> usize {
    let mut roots: Vec<u32> = done.iter().flatten().copied().collect();
    bdd.t.collect(&mut roots);
    let mut it = roots.into_iter();
    for d in done.iter_mut().flatten() {
        *d = it.next().unwrap_or(ZERO);
    }
    bdd.t.len()
}

/// Builds one gate's BDD from its arguments' (`done`, indexed by gate, must hold every
/// sub-gate: build in [`post_order`]).
pub fn build_gate(
    bdd: &mut Bdd,
    tree: &FaultTree,
    gate: usize,
    order: &Order,
    done: &[Option<u32>],
) -> Result<u32, FtaError> {
    formula(bdd, tree, &tree.gates[gate].formula, order, done, &[])
}

fn arg(
    bdd: &mut Bdd,
    tree: &FaultTree,
    a: &Arg,
    order: &Order,
    done: &[Option<u32>],
    merged: &[bool],
) -> Result<u32, FtaError> {
    Ok(match a {
        Arg::Basic(e) => match order.level[*e] {
            Some(v) => bdd.var(v)?,
            None => ZERO,
        },
        Arg::House(h) => {
            if tree.house_events[*h].state {
                ONE
            } else {
                ZERO
            }
        }
        Arg::Const(c) => {
            if *c {
                ONE
            } else {
                ZERO
            }
        }
        // Post-order guarantees the gate is built.
        Arg::Gate(g) => done[*g].unwrap_or(ZERO),
        Arg::Formula(f) => formula(bdd, tree, f, order, done, merged)?,
    })
}

fn formula(
    bdd: &mut Bdd,
    tree: &FaultTree,
    f: &Formula,
    order: &Order,
    done: &[Option<u32>],
    merged: &[bool],
) -> Result<u32, FtaError> {
    let xs = flat_args(f, tree, merged)
        .into_iter()
        .map(|a| arg(bdd, tree, a, order, done, merged))
        .collect::<Result<Vec<_>, _>>()?;
    // Commutative folds combine the arguments from the deepest top variable up (as SCRAM
    // does): the small, low-level operands first, the large intermediate results last.
    let mut sorted = xs.clone();
    sorted.sort_by_key(|&x| std::cmp::Reverse(bdd.t.var(x)));
    let fold = |bdd: &mut Bdd, unit: u32, op: fn(&mut Bdd, u32, u32) -> Result<u32, FtaError>| {
        sorted.iter().try_fold(unit, |acc, &x| op(bdd, acc, x))
    };
    match f.op {
        Op::And => fold(bdd, ONE, Bdd::and),
        Op::Or => fold(bdd, ZERO, Bdd::or),
        Op::Xor => fold(bdd, ZERO, Bdd::xor),
        Op::Nand => {
            let r = fold(bdd, ONE, Bdd::and)?;
            bdd.not(r)
        }
        Op::Nor => {
            let r = fold(bdd, ZERO, Bdd::or)?;
            bdd.not(r)
        }
        Op::Not => bdd.not(xs[0]),
        Op::Null => Ok(xs[0]),
        Op::Imply => {
            let na = bdd.not(xs[0])?;
            bdd.or(na, xs[1])
        }
        Op::Iff => {
            let x = bdd.xor(xs[0], xs[1])?;
            bdd.not(x)
        }
        Op::Atleast(k) => Ok(at_least(bdd, &xs, k as usize + 1)?[k as usize]),
        Op::Cardinality(lo, hi) => {
            let t = at_least(bdd, &xs, hi as usize + 2)?;
            let above = bdd.not(t[hi as usize + 1])?;
            bdd.and(t[lo as usize], above)
        }
    }
}

/// A formula's arguments, each merged gate replaced by its own arguments (recursively).
fn flat_args<'t>(f: &'t Formula, tree: &'t FaultTree, merged: &[bool]) -> Vec<&'t Arg> {
    let mut out = Vec::with_capacity(f.args.len());
    let mut stack: Vec<&Arg> = f.args.iter().rev().collect();
    while let Some(a) = stack.pop() {
        match a {
            Arg::Gate(k) if merged.get(*k) == Some(&true) => {
                stack.extend(tree.gates[*k].formula.args.iter().rev())
            }
            _ => out.push(a),
        }
    }
    out
}

/// `t[j]` = "at least j of xs" for j < `m`, by the recurrence
/// atleast_j(x, rest) = (x ∧ atleast_{j−1}(rest)) ∨ atleast_j(rest), O(n·m) BDD operations.
fn at_least(bdd: &mut Bdd, xs: &[u32], m: usize) -> Result<Vec<u32>, FtaError> {
    let mut t = vec![ZERO; m];
    t[0] = ONE;
    for &x in xs.iter().rev() {
        for j in (1..m).rev() {
            let both = bdd.and(x, t[j - 1])?;
            t[j] = bdd.or(both, t[j])?;
        }
    }
    Ok(t)
}
